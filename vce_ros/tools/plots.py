"""Shared plotting pieces (matplotlib, Agg backend).

The fan map in engine units, plain axes (no offset), value panels with a difference panel
below them, and the fan co-operating-line figure of ``vce_sim compare``.
"""
from typing import NamedTuple

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402,F401  (re-exported for the report modules)
import numpy as np  # noqa: E402

from vce_ros.engine.components.turbomachine import Scale  # noqa: E402
from vce_ros.engine.output_files import open_output  # noqa: E402
from vce_ros.engine.vocabulary import Component  # noqa: E402

TIME_LABEL = "model time from the first command (s)"


def draw_fan_map(ax, engine, annotate=True):
    """Speed lines and surge line of the fan map, scaled to the engine (Wc kg/s, PR)."""
    fmap, sc = engine.maps[Component.FAN], engine.scales[Component.FAN]
    wc = sc[Scale.WC] * np.asarray(fmap.wc)
    pr = sc[Scale.PR] * (np.asarray(fmap.pr) - 1.0) + 1.0
    for i, speed in enumerate(fmap.speed):
        ax.plot(wc[i], pr[i], color="0.75", lw=0.8)
        if annotate:
            ax.annotate(f"{speed:g}", (wc[i, -1], pr[i, -1]), fontsize=7, color="0.5")
    ax.plot(wc[:, -1], pr[:, -1], color="k", lw=1.2, label="surge line")
    ax.set_xlabel("fan corrected flow Wc (kg/s)")
    ax.set_ylabel("fan pressure ratio")
    ax.grid(alpha=0.3)


def plain_axes(ax):
    """Tick labels without an offset ("1e-10+1"): the values as they are."""
    ax.ticklabel_format(useOffset=False)
    ax.grid(alpha=0.3)


class Panel(NamedTuple):
    """One value panel with its difference panel below (``paired_figure``).

    ``curves``: [(t, y, label, style)]; ``diff``: (t, d) or None.
    """

    ylabel: str
    curves: list
    diff: tuple | None
    diff_label: str


def paired_axes(fig, rows, cols, top=3.0):
    """A rows x cols grid of (value axes, difference axes below it); x shared in a pair."""
    grid = fig.add_gridspec(2 * rows, cols, height_ratios=[top, 1.0] * rows)
    pairs = []
    for r in range(rows):
        for c in range(cols):
            value = fig.add_subplot(grid[2 * r, c])
            diff = fig.add_subplot(grid[2 * r + 1, c], sharex=value)
            value.tick_params(labelbottom=False)
            pairs.append((value, diff))
    return pairs


def draw_panel(pair, panel):
    """Draw a ``Panel`` on a (value, difference) pair of axes."""
    value, lower = pair
    for t, y, label, style in panel.curves:
        value.plot(t, y, style, label=label, lw=1.2)
    if panel.diff is not None:
        lower.plot(panel.diff[0], panel.diff[1], color="tab:red", lw=1.0)
    lower.axhline(0.0, color="0.5", lw=0.6)
    value.set_ylabel(panel.ylabel)
    lower.set_ylabel(panel.diff_label, fontsize=7)
    plain_axes(value)
    plain_axes(lower)


def paired_figure(panels, cols, path, title, size, xlabel=TIME_LABEL):
    """Panels on a grid of ``cols`` columns, the legend in the first; writes the PNG."""
    fig = plt.figure(figsize=size)
    pairs = paired_axes(fig, -(-len(panels) // cols), cols)
    for pair, panel in zip(pairs, panels):
        draw_panel(pair, panel)
    for _, lower in pairs[-cols:]:
        lower.set_xlabel(xlabel)
    pairs[0][0].legend(fontsize=8)
    return save(fig, path, title)


def fan_lines_figure(engine, lines, diffs, path):
    """Fan map with co-operating lines, a zoom on them, and their difference against time.

    ``lines``: [(corrected flow kg/s, PR, label, style)]; ``diffs``: [(t, d %, label)].
    """
    fig, (ax0, ax1, ax2) = plt.subplots(1, 3, figsize=(18, 5.5))
    for ax in (ax0, ax1):
        draw_fan_map(ax, engine, annotate=ax is ax0)
        for wc, pr, label, style in lines:
            ax.plot(wc, pr, style, lw=1.5, label=label)
    pts = np.concatenate([np.column_stack((wc, pr)) for wc, pr, _, _ in lines])
    (x0, y0), (x1, y1) = pts.min(axis=0), pts.max(axis=0)
    dx, dy = max(x1 - x0, 1e-3 * x1), max(y1 - y0, 1e-3 * y1)
    ax1.set_xlim(x0 - 0.15 * dx, x1 + 0.15 * dx)
    ax1.set_ylim(y0 - 0.15 * dy, y1 + 0.15 * dy)
    for t, d, label in diffs:
        ax2.plot(t, d, lw=1.2, label=label)
    ax2.set_xlabel(TIME_LABEL)
    ax2.set_ylabel("B - A (%)")
    for ax, title in ((ax0, "fan map: speed lines (relative corrected speed)"),
                      (ax1, "co-operating lines (zoom)"),
                      (ax2, "fan: B - A on common model times")):
        plain_axes(ax)
        ax.set_title(title)
    ax0.legend(fontsize=8, loc="lower right")
    if diffs:
        ax2.legend(fontsize=8)
    return save(fig, path, "Fan co-operating lines (cf. paper Fig. 11)")


def save(fig, path, title):
    """Title, tight layout, write the PNG, close; returns the path."""
    fig.suptitle(title)
    fig.tight_layout()
    return write_png(fig, path)


def write_png(fig, path, dpi=110):
    """Write ``fig`` as the PNG ``path`` and close it; returns the path.

    ``path`` lies in an output folder already taken by ``engine.output_files.output_dir``
    (new, empty or to be overwritten): a file there is replaced, a symbolic link refused.
    """
    with open_output(path, "plot", overwrite=True, binary=True) as fh:
        fig.savefig(fh, format="png", dpi=dpi)
    plt.close(fig)
    return path
