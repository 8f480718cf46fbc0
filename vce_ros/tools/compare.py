"""``vce_sim compare A.mcap B.mcap``: compare two run files (live ``vce_plant`` or offline).

Reading: every message of either file is read with ``vce_ros.plant.runlog.read_messages`` (a
crashed, truncated file reads up to its last whole chunk) and deserialized with rclpy;
topics are matched by their name relative to the plant namespace (``/vce`` or any other:
the namespace is whatever precedes ``rotor/low_speed``). Times are the messages' log times.

Time origin: each file's time axis starts at its **first command message** (any
``cmd/*`` topic), or at its first message if it holds no command. For ``vce_sim run
--out`` files that is model time 0 = scenario time 0; for a live plant driven by
``vce_scenario`` it is the start of playback. B is then interpolated linearly onto A's
sample times over the interval both files cover (from the later start to the earlier end,
and not before the origin). Option ``state_time`` (``--state-time``): the outputs published
after a model step describe the operating point at the *start* of that step (the flow path
is evaluated, then the states are integrated), so a sample stamped t is the state at t - dt;
with the option each file's outputs are moved back by its ``step_s`` (from its metadata),
which removes the 25 ms lag of an NR run at 25 ms against a 1 ms run.

Per signal (``SIGNALS``): ``rmse_pct`` = 100 sqrt(mean(((B - A) / A)^2)) and ``max_rel_pct``
= 100 max |B - A| / |A| over the common interval (the paper's Table 1 measures), and
``settled_max_rel_pct`` the same maximum over the last ``settled_s`` seconds (1 s default).

Mixer (paper Fig. 12): per file the largest change of Ps13/Ps224 (``front``) and Ps163/Ps6
(``rear``) from the value at the time origin, in percent.

Co-operating lines and J (paper Eqs. 19-20, ``vce_ros.engine.tuning.cooperating``): a line needs
each component's inlet corrected flow and its pressure ratio, i.e. the mass flow, total
pressure and temperature at its inlet and the total pressure at its exit (``COMPONENT_STATIONS``).
Run files carry the total pressures and temperatures of the published stations but only one
mass flow, the engine inlet air flow W2; so the fan line (W2, Pt2, Tt2, Pt21) is available
when stations 2 and 21 are published, and the CDFS, HPC, HPT and LPT lines are not: their
cosines and J are reported as null with the reason.
"""

from __future__ import annotations

import math
import os
from collections import defaultdict

import numpy as np
from rclpy.serialization import deserialize_message

from vce_ros.engine.definition import load_engine
from vce_ros.engine.tuning import cooperating
from vce_ros.plant.runlog import message_class, read_messages, read_run_metadata
from vce_ros.tools.plots import draw_fan_map, plt

RPM = 2.0 * math.pi / 60.0
# signal -> (relative topic, value getter); the Table 1 / Fig. 10 signals and the mixer statics
SIGNALS = {
    "nl_rpm": ("rotor/low_speed", lambda m: m.velocity[0] / RPM),
    "nh_rpm": ("rotor/high_speed", lambda m: m.velocity[0] / RPM),
    "w2_kg_s": ("air_flow", lambda m: m.vector.x),
    "pt3_pa": ("stations/s3/total_pressure", lambda m: m.fluid_pressure),
    "tt4_k": ("stations/s4/total_temperature", lambda m: m.temperature + 273.15),
    "pt6_pa": ("stations/s6/total_pressure", lambda m: m.fluid_pressure),
    "thrust_n": ("thrust", lambda m: m.wrench.force.x),
    "sfc_kg_per_n_h": ("sfc", lambda m: m.vector.x),
    "ps13_pa": ("stations/s13/static_pressure", lambda m: m.fluid_pressure),
    "ps224_pa": ("stations/s224/static_pressure", lambda m: m.fluid_pressure),
    "ps163_pa": ("stations/s163/static_pressure", lambda m: m.fluid_pressure),
    "ps6_pa": ("stations/s6/static_pressure", lambda m: m.fluid_pressure),
    "fuel_flow_kg_s": ("fuel_flow", lambda m: m.vector.x),
}
COMPONENTS = ("fan", "cdfs", "hpc", "hpt", "lpt")
# co-operating lines: (corrected flow kg/s, pressure ratio) of each rotating component,
# stored as the series wc_<component> and pr_<component>
LINE_SIGNALS = {f"line_{c}": (f"components/{c}/operating_point",
                              lambda m: (m.vector.x, m.vector.y)) for c in COMPONENTS}
FIG10 = ("nl_rpm", "nh_rpm", "w2_kg_s", "pt3_pa", "tt4_k", "pt6_pa", "thrust_n",
         "sfc_kg_per_n_h")
LABELS = {"nl_rpm": "nL (rpm)", "nh_rpm": "nH (rpm)", "w2_kg_s": "W2 (kg/s)",
          "pt3_pa": "Pt3 (kPa)", "tt4_k": "Tt4 (K)", "pt6_pa": "Pt6 (kPa)",
          "thrust_n": "Fn (kN)", "sfc_kg_per_n_h": "SFC (kg/(N h))"}
SCALE = {"pt3_pa": 1e-3, "pt6_pa": 1e-3, "thrust_n": 1e-3}


class RunFile:
    """The series of one run file: ``series[name] = (t_s, values)`` relative to the origin."""

    def __init__(self, path, state_time=False):
        self.path = str(path)
        try:
            self.metadata = read_run_metadata(path)
        except KeyError:
            self.metadata = {}
        # outputs after a model step describe the operating point at the start of that step
        self.lag_s = (_num(self.metadata.get("step_s")) or 0.0) if state_time else 0.0
        wanted = dict(SIGNALS, **LINE_SIGNALS)
        raw = defaultdict(list)
        classes = {}
        self.topics = {}
        first_any = first_cmd = None
        ns = None
        by_suffix = {topic: name for name, (topic, _) in wanted.items()}
        names = {}  # topic -> signal name (or None), matched once per topic
        for schema, channel, message in read_messages(path):
            t = message.log_time
            first_any = t if first_any is None else min(first_any, t)
            topic = channel.topic
            if topic not in names:
                self.topics[topic] = schema.name if schema else ""
                names[topic] = None
                for suffix, name in by_suffix.items():
                    if "cmd/" in topic:
                        break
                    if (topic == ns + suffix) if ns is not None else (
                            topic == suffix or topic.endswith("/" + suffix)):
                        names[topic] = name
                        if ns is None:
                            ns = topic[: -len(suffix)]
                        break
            if "/cmd/" in topic or topic.startswith("cmd/"):
                first_cmd = t if first_cmd is None else min(first_cmd, t)
            name = names[topic]
            if name is None:
                continue
            cls = classes.get(schema.name)
            if cls is None:
                cls = classes[schema.name] = message_class(schema.name)
            value = wanted[name][1](deserialize_message(message.data, cls))
            if name.startswith("line_"):
                raw["wc_" + name[5:]].append((t, value[0]))
                raw["pr_" + name[5:]].append((t, value[1]))
            else:
                raw[name].append((t, value))
        if first_any is None:
            raise ValueError(f"{path}: no messages")
        self.namespace = (ns or "/").rstrip("/") or "/"
        self.origin_ns = first_cmd if first_cmd is not None else first_any
        self.origin = "first command" if first_cmd is not None else "first message"
        self.series = {}
        for name, pairs in raw.items():
            arr = np.array(pairs, dtype=float)
            t = (arr[:, 0] - self.origin_ns) * 1e-9 - self.lag_s
            order = np.argsort(t, kind="stable")
            t, v = t[order], arr[order, 1]
            keep = np.append(t[1:] != t[:-1], True)  # last value of a repeated stamp
            self.series[name] = (t[keep], v[keep])

    def has(self, *names):
        """True when every named series is present and non-empty."""
        return all(n in self.series and len(self.series[n][0]) for n in names)

    def at(self, name, t):
        """Series ``name`` interpolated at times t (s from the origin)."""
        ts, v = self.series[name]
        return np.interp(t, ts, v)

    def span(self, name):
        """(first, last) time of a series, not before the origin."""
        ts = self.series[name][0]
        return max(ts[0], 0.0), ts[-1]

    def line(self, component):
        """(t, corrected flow kg/s, pressure ratio) of a component, None if not published."""
        if not self.has("wc_" + component, "pr_" + component):
            return None
        t, wc = self.series["wc_" + component]
        keep = t >= 0.0
        return t[keep], wc[keep], self.series["pr_" + component][1][keep]

    def fan_line(self):
        """(t, corrected flow kg/s, pressure ratio) of the fan, or None if not published."""
        return self.line("fan")


def _rel_stats(a, b):
    den = np.abs(a)
    scale = float(np.max(den)) if len(den) else 1.0
    den = np.where(den > 0.0, den, scale or 1.0)
    rel = (b - a) / den
    return (float(100.0 * np.sqrt(np.mean(rel ** 2))), float(100.0 * np.max(np.abs(rel))))


def mixer_ps_change_pct(run):
    """Largest change (%) of Ps13/Ps224 and Ps163/Ps6 from their value at the origin."""
    out = {}
    for key, (num, den) in (("front", ("ps13_pa", "ps224_pa")),
                            ("rear", ("ps163_pa", "ps6_pa"))):
        if not run.has(num, den):
            out[key] = None
            continue
        t = run.series[num][0]
        t = t[t >= 0.0]
        if not len(t):
            out[key] = None
            continue
        ratio = run.at(num, t) / run.at(den, t)
        start = float(np.interp(0.0, t, ratio))
        out[key] = float(100.0 * np.max(np.abs(ratio / start - 1.0)))
    return out


def co_operating_j(a, b):
    """Cosines of the co-operating lines of B against A (A is the benchmark) and J.

    Returns a dict: one entry per component (cosine or None), ``total`` (J or None),
    ``available`` (components computed) and ``reason`` when some are missing.
    """
    out = {c: None for c in COMPONENTS}
    for c in COMPONENTS:
        la, lb = a.line(c), b.line(c)
        if la is not None and lb is not None:
            w0, p0 = la[1][0], la[2][0]  # both lines divided by A's first point
            ref = np.column_stack((la[1] / w0, la[2] / p0))
            cur = np.column_stack((lb[1] / w0, lb[2] / p0))
            out[c] = cooperating.cosine_similarity(ref, cur)
    out["available"] = [c for c in COMPONENTS if out[c] is not None]
    missing = [c for c in COMPONENTS if out[c] is None]
    if missing:
        out["total"] = None
        out["reason"] = ("J needs all five co-operating lines; missing in a file: "
                         f"components/{{{','.join(missing)}}}/operating_point")
    else:
        out["total"] = float(sum(out[c] for c in COMPONENTS))
    return out


def compare(path_a, path_b, settled_s=1.0, state_time=False):
    """Compare run files A and B; returns (JSON-ready result, RunFile A, RunFile B).

    ``state_time``: shift each file's outputs back by its model step (metadata ``step_s``),
    i.e. to the time of the operating point they describe (a model step publishes the flow
    path evaluated at its start); off by default (the times as recorded).
    """
    a, b = RunFile(path_a, state_time), RunFile(path_b, state_time)
    signals = {}
    t_common = None
    for name in SIGNALS:
        if not (a.has(name) and b.has(name)):
            signals[name] = {"rmse_pct": None, "max_rel_pct": None,
                             "settled_max_rel_pct": None, "samples": 0,
                             "reason": "not in " + " and ".join(
                                 x for x, r in (("A", a), ("B", b)) if not r.has(name))}
            continue
        (a0, a1), (b0, b1) = a.span(name), b.span(name)
        lo, hi = max(a0, b0), min(a1, b1)
        ta, va = a.series[name]
        m = (ta >= lo - 1e-9) & (ta <= hi + 1e-9)
        t, va = ta[m], va[m]
        if len(t) == 0:
            signals[name] = {"rmse_pct": None, "max_rel_pct": None,
                             "settled_max_rel_pct": None, "samples": 0,
                             "reason": "no common time interval"}
            continue
        vb = b.at(name, t)
        rmse, mx = _rel_stats(va, vb)
        s = t >= t[-1] - settled_s
        signals[name] = {"rmse_pct": rmse, "max_rel_pct": mx,
                         "settled_max_rel_pct": _rel_stats(va[s], vb[s])[1],
                         "samples": int(len(t))}
        if t_common is None:
            t_common = (float(t[0]), float(t[-1]))
    result = {
        "a": {"path": a.path, "solver": a.metadata.get("solver"),
              "step_s": _num(a.metadata.get("step_s")), "origin": a.origin},
        "b": {"path": b.path, "solver": b.metadata.get("solver"),
              "step_s": _num(b.metadata.get("step_s")), "origin": b.origin},
        "time_origin": "each file's first command message (else its first message)",
        "common_interval_s": list(t_common) if t_common else None,
        "settled_window_s": settled_s,
        "state_time": bool(state_time),
        "signals": signals,
        "mixer_ps_change_pct": {"A": mixer_ps_change_pct(a), "B": mixer_ps_change_pct(b)},
        "J": co_operating_j(a, b),
    }
    return result, a, b


def _num(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def _label(run, default):
    solver = run.metadata.get("solver")
    step = _num(run.metadata.get("step_s"))
    if solver:
        return f"{default}: {solver}" + (f" {step * 1e3:g} ms" if step else "")
    return f"{default}: {os.path.basename(run.path)}"


def _engine_for(run):
    path = run.metadata.get("engine_path")
    try:
        return load_engine(path if path and os.path.isfile(path) else None)
    except (OSError, ValueError, KeyError):
        return load_engine()


def plot(a, b, outdir):
    """Write fig10_time_histories.png, mixer_ratios.png, fan_cooperating_line.png."""
    os.makedirs(outdir, exist_ok=True)
    la, lb = _label(a, "A"), _label(b, "B")
    files = []
    fig, axes = plt.subplots(4, 2, figsize=(11, 11), sharex=True)
    for ax, name in zip(axes.flat, FIG10):
        k = SCALE.get(name, 1.0)
        for run, lab, style in ((a, la, "-"), (b, lb, "--")):
            if run.has(name):
                t, v = run.series[name]
                ax.plot(t, v * k, style, label=lab, lw=1.2)
        ax.set_ylabel(LABELS[name])
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time from first command (s)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Time histories (cf. paper Fig. 10)")
    fig.tight_layout()
    files.append(os.path.join(outdir, "fig10_time_histories.png"))
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for ax, (num, den, title) in zip(axes, (("ps13_pa", "ps224_pa", "Ps13 / Ps224 (front)"),
                                            ("ps163_pa", "ps6_pa", "Ps163 / Ps6 (rear)"))):
        for run, lab, style in ((a, la, "-"), (b, lb, "--")):
            if run.has(num, den):
                t = run.series[num][0]
                ax.plot(t, run.at(num, t) / run.at(den, t), style, label=lab, lw=1.2)
        ax.set_ylabel(title)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("time from first command (s)")
    fig.suptitle("Mixer static-pressure ratios (cf. paper Fig. 12)")
    fig.tight_layout()
    files.append(os.path.join(outdir, "mixer_ratios.png"))
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)

    lines = [(r.fan_line(), lab, style) for r, lab, style in ((a, la, "-"), (b, lb, "--"))]
    if any(line is not None for line, _, _ in lines):
        engine = _engine_for(a)
        fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(13, 5.5))
        for ax in (ax0, ax1):
            draw_fan_map(ax, engine, annotate=ax is ax0)
            for line, lab, style in lines:
                if line is not None:
                    ax.plot(line[1], line[2], style, lw=1.5, label=lab)
        pts = np.concatenate([np.column_stack(line[1:]) for line, _, _ in lines
                              if line is not None])
        (x0, y0), (x1, y1) = pts.min(axis=0), pts.max(axis=0)
        dx, dy = max(x1 - x0, 1e-3 * x1), max(y1 - y0, 1e-3 * y1)
        ax1.set_xlim(x0 - 0.15 * dx, x1 + 0.15 * dx)
        ax1.set_ylim(y0 - 0.15 * dy, y1 + 0.15 * dy)
        ax0.set_title("fan map: speed lines (relative corrected speed)")
        ax1.set_title("co-operating lines (zoom)")
        ax0.legend(fontsize=8, loc="lower right")
        fig.suptitle("Fan co-operating lines (cf. paper Fig. 11)")
        fig.tight_layout()
        files.append(os.path.join(outdir, "fan_cooperating_line.png"))
        fig.savefig(files[-1], dpi=110)
        plt.close(fig)
    return files


def format_text(result):
    """Human-readable table of a comparison."""
    lines = [f"A: {result['a']['path']} ({result['a']['solver']})",
             f"B: {result['b']['path']} ({result['b']['solver']})",
             f"time origin: {result['time_origin']}; common interval "
             f"{result['common_interval_s']} s",
             f"{'signal':>16} {'RMSE %':>11} {'max rel %':>11} {'settled max %':>14}"]
    for name, s in result["signals"].items():
        if s["rmse_pct"] is None:
            lines.append(f"{name:>16} {'n/a':>11} ({s['reason']})")
        else:
            lines.append(f"{name:>16} {s['rmse_pct']:11.4g} {s['max_rel_pct']:11.4g} "
                         f"{s['settled_max_rel_pct']:14.4g}")
    m = result["mixer_ps_change_pct"]
    for key in ("A", "B"):
        f, r = m[key]["front"], m[key]["rear"]
        lines.append(f"mixer Ps ratio change {key}: front {_fmt(f)} %, rear {_fmt(r)} %")
    j = result["J"]
    lines.append("co-operating lines: " + ", ".join(
        f"{c} {_fmt(j[c])}" for c in COMPONENTS) + f"; J {_fmt(j['total'])}")
    if j.get("reason"):
        lines.append("  " + j["reason"])
    if result.get("plots"):
        lines.append("plots: " + ", ".join(result["plots"]))
    return "\n".join(lines)


def _fmt(x):
    return "n/a" if x is None else f"{x:.5g}"
