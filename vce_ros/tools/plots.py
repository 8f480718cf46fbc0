"""Shared plotting pieces (matplotlib, Agg backend): the fan map in engine units."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402,F401  (re-exported for the report modules)
import numpy as np  # noqa: E402


def draw_fan_map(ax, engine, annotate=True):
    """Speed lines and surge line of the fan map, scaled to the engine (Wc kg/s, PR)."""
    fmap, sc = engine.maps[0], engine.scales[0]
    wc = sc[0] * np.asarray(fmap.wc)
    pr = sc[1] * (np.asarray(fmap.pr) - 1.0) + 1.0
    for i, speed in enumerate(fmap.speed):
        ax.plot(wc[i], pr[i], color="0.75", lw=0.8)
        if annotate:
            ax.annotate(f"{speed:g}", (wc[i, -1], pr[i, -1]), fontsize=7, color="0.5")
    ax.plot(wc[:, -1], pr[:, -1], color="k", lw=1.2, label="surge line")
    ax.set_xlabel("fan corrected flow Wc (kg/s)")
    ax.set_ylabel("fan pressure ratio")
    ax.grid(alpha=0.3)
