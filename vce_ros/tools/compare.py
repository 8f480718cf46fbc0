"""``vce_sim compare A.mcap B.mcap``: compare two run files (live ``vce_plant`` or offline).

Reading: every message of either file is read with ``vce_ros.runs.runlog.read_messages`` (a
crashed, truncated file reads up to its last whole chunk); a signal's value is read from the
payload's bytes when it is the plant's type in little-endian CDR, else deserialized with rclpy;
topics are matched by their name relative to the plant namespace (``/vce`` or any other:
the namespace is whatever precedes ``rotor/low_speed``). Times are the messages' log times.

Time origin: each file's time axis starts at its **first command message** (any
``cmd/*`` topic), or at its first message if it holds no command. For ``vce_sim run
--out`` files that is model time 0 = scenario time 0; for a live plant driven by
``vce_scenario`` it is the start of playback; a ``commands_from`` re-run logs the recorded
commands at the model times of the original, so both files share the origin. Option
``state_time`` (``--state-time``): the outputs published after a model step describe the
operating point at the *start* of that step (the flow path is evaluated, then the states are
integrated), so a sample stamped t is the state at t - dt; with the option each file's outputs
are moved back by its ``step_s`` (from its metadata), which removes the 25 ms lag of an NR
run at 25 ms against a 1 ms run.

Common model times (``common_times``): both files are compared at the same instants of the
interval both cover (from the later start to the earlier end, not before the origin). A
live plant publishes at whatever model steps its ticks reach, so two files are in general
sampled at different instants, and interpolating one onto the other's instants turns a
sampling difference into a difference of the signals (a fuel step between two samples).
Therefore: when at least three quarters of the sparser file's samples are also samples of
the other (to 1 us: a deterministic re-run against a file that holds nearly every model
step, or two files on one schedule such as two ``vce_sim run --out`` files at the same
publish rate), the files are compared at exactly those shared model times, each with its
recorded values; otherwise both are interpolated linearly onto the sparser file's sample
times (exact for that file; a 10 ms file against a 25 ms one is compared at the 25 ms
samples). ``times`` in each signal's entry says which (``shared``, ``A`` or ``B``).

Per signal (``SIGNALS``): ``rmse_pct`` = 100 sqrt(mean(((B - A) / A)^2)) and ``max_rel_pct``
= 100 max |B - A| / |A| over the common model times (the paper's Table 1 measures), and
``settled_max_rel_pct`` the same maximum over the last ``settled_s`` seconds (1 s default).

Mixer (paper Fig. 12): per file the largest change of Ps13/Ps224 (``front``) and Ps163/Ps6
(``rear``) from the value at the time origin, in percent.

Co-operating lines and J (paper Eqs. 19-20, ``vce_ros.engine.tuning.cooperating``): each
rotating component's line is its ``components/<name>/operating_point`` (corrected flow,
pressure ratio) at the common model times of both files, divided by A's first point (so
identical runs score 5, and a file's detail between the other's samples does not count: of
a 1 ms and a 25 ms run J is higher than of each file's own samples); a
file without one of the five topics gives null cosines there and no J, with the reason.
Plots (``plot``, ``vce_ros.tools.plots``): each signal over its own samples with B - A on
the common model times in a panel below it, plain axes, legends naming what differs.

Length: one comparison, read both files, put them on common model times, the statistics, J,
the text report and the data of the figures, whose drawing lives in ``plots``.
"""

from __future__ import annotations

import json
import math
import os
import struct
from array import array
from collections import defaultdict
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from vce_ros.engine.definition import load_engine
from vce_ros.engine.inputs import InputError
from vce_ros.engine.output_files import output_dir
from vce_ros.engine.tuning import cooperating
from vce_ros.engine.vocabulary import COMPONENTS
from vce_ros.runs.cdr import (decode_first_double, decode_first_two_doubles,
                              decode_joint_velocity, is_little_endian_cdr)
from vce_ros.runs.outputs import is_device_topic
from vce_ros.runs.runlog import (METADATA_NAME, RunFileError, decode_message, message_class,
                                  read_messages)

RPM = 2.0 * math.pi / 60.0


class Field(NamedTuple):
    """How a signal is read from a message of its type: from the message, or from its bytes."""

    type_name: str
    of_message: Callable  # deserialized message -> value
    of_cdr: Callable  # little-endian CDR payload -> value (None: the field is missing)


_PRESSURE = Field("sensor_msgs/msg/FluidPressure", lambda m: m.fluid_pressure,
                  decode_first_double)
_X = Field("geometry_msgs/msg/Vector3Stamped", lambda m: m.vector.x, decode_first_double)
_SPEED = Field("sensor_msgs/msg/JointState", lambda m: m.velocity[0] / RPM,
               lambda data: _divided(decode_joint_velocity(data), RPM))
_KELVIN = Field("sensor_msgs/msg/Temperature", lambda m: m.temperature + 273.15,
                lambda data: decode_first_double(data) + 273.15)
_FORCE_X = Field("geometry_msgs/msg/WrenchStamped", lambda m: m.wrench.force.x,
                 decode_first_double)
_XY = Field("geometry_msgs/msg/Vector3Stamped", lambda m: (m.vector.x, m.vector.y),
            decode_first_two_doubles)
# signal -> (relative topic, its field); the Table 1 / Fig. 10 signals and the mixer statics
SIGNALS = {
    "nl_rpm": ("rotor/low_speed", _SPEED),
    "nh_rpm": ("rotor/high_speed", _SPEED),
    "w2_kg_s": ("air_flow", _X),
    "pt3_pa": ("stations/s3/total_pressure", _PRESSURE),
    "tt4_k": ("stations/s4/total_temperature", _KELVIN),
    "pt6_pa": ("stations/s6/total_pressure", _PRESSURE),
    "thrust_n": ("thrust", _FORCE_X),
    "sfc_kg_per_n_h": ("sfc", _X),
    "ps13_pa": ("stations/s13/static_pressure", _PRESSURE),
    "ps224_pa": ("stations/s224/static_pressure", _PRESSURE),
    "ps163_pa": ("stations/s163/static_pressure", _PRESSURE),
    "ps6_pa": ("stations/s6/static_pressure", _PRESSURE),
    "fuel_flow_kg_s": ("fuel_flow", _X),
}
# co-operating lines: (corrected flow kg/s, pressure ratio) of each rotating component,
# stored as the series wc_<component> and pr_<component>
LINE_SIGNALS = {f"line_{c}": (f"components/{c}/operating_point", _XY) for c in COMPONENTS}
FIG10 = ("nl_rpm", "nh_rpm", "w2_kg_s", "pt3_pa", "tt4_k", "pt6_pa", "thrust_n",
         "sfc_kg_per_n_h")
LABELS = {"nl_rpm": "nL (rpm)", "nh_rpm": "nH (rpm)", "w2_kg_s": "W2 (kg/s)",
          "pt3_pa": "Pt3 (kPa)", "tt4_k": "Tt4 (K)", "pt6_pa": "Pt6 (kPa)",
          "thrust_n": "Fn (kN)", "sfc_kg_per_n_h": "SFC (kg/(N h))"}
SCALE = {"pt3_pa": 1e-3, "pt6_pa": 1e-3, "thrust_n": 1e-3}


# signal values a compared file may hold (both files' series in memory: 16 bytes a value
# while read, 16 once sorted; a 100 Hz plant run gives about 2,600 a second)
MAX_SIGNAL_VALUES = 5_000_000


class RunFile:
    """The series of one run file: ``series[name] = (t_s, values)`` relative to the origin."""

    def __init__(self, path, state_time=False):
        self.path = str(path)
        metadata = {}
        wanted = dict(SIGNALS, **LINE_SIGNALS)
        raw = defaultdict(lambda: (array("Q"), array("d")))  # name -> (log times ns, values)
        kept = 0
        self.topics = {}
        first_any = first_cmd = None
        ns = None
        by_suffix = {topic: name for name, (topic, _) in wanted.items()}
        names = {}  # topic -> signal name (or None), matched once per topic
        for schema, channel, message in read_messages(path, metadata):
            t = message.log_time
            first_any = t if first_any is None else min(first_any, t)
            topic = channel.topic
            if topic not in names:
                self.topics[topic] = schema.name if schema else ""
                names[topic] = None
                for suffix, name in by_suffix.items():
                    if "cmd/" in topic or is_device_topic(topic):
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
            value = signal_value(path, topic, t, schema, wanted[name][1], message.data)
            pairs = ((("wc_" + name[5:], value[0]), ("pr_" + name[5:], value[1]))
                     if name.startswith("line_") else ((name, value),))
            kept += len(pairs)
            if kept > MAX_SIGNAL_VALUES:
                raise RunFileError(f"{path}: more than {MAX_SIGNAL_VALUES} signal values to "
                                   "compare; allowed at most that many a file (a shorter "
                                   "run, or a recording split by record_max_duration_s)")
            for series, v in pairs:
                raw[series][0].append(t)
                raw[series][1].append(v)
        if first_any is None:
            raise RunFileError(f"{path}: no messages")
        self.metadata = metadata.get(METADATA_NAME, {})
        # outputs after a model step describe the operating point at the start of that step
        self.lag_s = (_num(self.metadata.get("step_s")) or 0.0) if state_time else 0.0
        self.namespace = (ns or "/").rstrip("/") or "/"
        self.origin_ns = first_cmd if first_cmd is not None else first_any
        self.origin = "first command" if first_cmd is not None else "first message"
        self.series = {}
        for name, (times, values) in raw.items():
            t = (np.frombuffer(times, np.uint64).astype(float) - self.origin_ns) * 1e-9 \
                - self.lag_s
            order = np.argsort(t, kind="stable")
            t, v = t[order], np.frombuffer(values, float)[order]
            keep = np.append(t[1:] != t[:-1], True)  # last value of a repeated stamp
            self.series[name] = (t[keep], v[keep])
        self.keys = {name: _keys(t) for name, (t, _) in self.series.items()}

    def has(self, *names):
        """True when every named series is present and non-empty."""
        return all(n in self.series and len(self.series[n][0]) for n in names)

    def at(self, name, t):
        """Series ``name`` interpolated at times t (s from the origin)."""
        ts, v = self.series[name]
        return np.interp(t, ts, v)

    def sample(self, name, keys):
        """Series ``name`` at model times ``keys`` (integer us from the origin).

        The recorded value where the file has a sample at that time, else linear
        interpolation between its samples.
        """
        own, (t, v) = self.keys[name], self.series[name]
        i = np.clip(np.searchsorted(own, keys), 0, len(own) - 1)
        return np.where(own[i] == keys, v[i], np.interp(keys * 1e-6, t, v))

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


def _divided(value, divisor):
    """``value / divisor``, None for None."""
    return None if value is None else value / divisor


def _where(path, topic, t_ns):
    """Where a message is, for an error's text."""
    return f"{path}: {topic} at log time {t_ns} ns"


def signal_value(path, topic, t_ns, schema, field, data):
    """A signal's value in one message; RunFileError if the message does not hold it.

    A payload of the field's own type in little-endian CDR (what rclpy writes here) is read
    from its bytes (about 1 us, against 20-40 us to deserialize it); any other goes through
    rclpy's deserializer and the message's attributes. The error's text is made only when
    there is one (this runs for every signal message of a file).
    """
    name = schema.name if schema else ""
    if name == field.type_name and is_little_endian_cdr(data):
        try:
            value = field.of_cdr(data)
        except (struct.error, IndexError):
            raise RunFileError(f"{_where(path, topic, t_ns)}: a payload of {len(data)} bytes is "
                               f"not a valid {name} message") from None
        if value is None:
            raise RunFileError(f"{_where(path, topic, t_ns)}: a {name} without the field read")
        return value
    where = _where(path, topic, t_ns)
    try:
        return field.of_message(decode_message(data, message_class(name, where), where))
    except (AttributeError, IndexError) as exc:
        raise RunFileError(f"{where}: a {name} without the field read ({exc})") from None


def _keys(t):
    """Times (s) as integer microseconds: samples within 1 us are at the same model time."""
    return np.round(np.asarray(t) * 1e6).astype(np.int64)


SHARED_FRACTION = 0.75  # shared samples needed (of the sparser file's) to compare on them


def common_times(keys_a, keys_b):
    """Model times (us) on which two series are compared, and which they are.

    Both arguments hold the sample times inside the common interval. Returns (keys, basis):
    the shared sample times (``shared``) when they are at least ``SHARED_FRACTION`` of the
    sparser file's, else the sparser file's own (``A`` or ``B``).
    """
    shared = np.intersect1d(keys_a, keys_b)
    sparse, tag = (keys_a, "A") if len(keys_a) <= len(keys_b) else (keys_b, "B")
    if len(shared) and len(shared) >= SHARED_FRACTION * len(sparse):
        return shared, "shared"
    return sparse, tag


def paired(a, b, name):
    """(t_s, A values, B values, basis) of series ``name`` on common model times, or None."""
    if not (a.has(name) and b.has(name)):
        return None
    (a0, a1), (b0, b1) = a.span(name), b.span(name)
    lo, hi = _keys([max(a0, b0), min(a1, b1)])
    inside = [k[(k >= lo) & (k <= hi)] for k in (a.keys[name], b.keys[name])]
    if not all(len(k) for k in inside):
        return None
    keys, basis = common_times(*inside)
    return keys * 1e-6, a.sample(name, keys), b.sample(name, keys), basis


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
        wc, pr = paired(a, b, "wc_" + c), paired(a, b, "pr_" + c)
        if wc is not None and pr is not None and np.array_equal(wc[0], pr[0]):
            w0, p0 = wc[1][0], pr[1][0]  # both lines divided by A's first point
            ref = np.column_stack((wc[1] / w0, pr[1] / p0))
            cur = np.column_stack((wc[2] / w0, pr[2] / p0))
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


COMMON_TIMES_TEXT = ("both files on common model times: the sample times they share when at "
                     "least 3/4 of the sparser file's samples are shared (times 'shared'), "
                     "else both interpolated linearly onto the sparser file's sample times "
                     "(times 'A' or 'B')")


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
        pair = paired(a, b, name)
        if pair is None:
            missing = [x for x, r in (("A", a), ("B", b)) if not r.has(name)]
            signals[name] = {"rmse_pct": None, "max_rel_pct": None,
                             "settled_max_rel_pct": None, "samples": 0, "times": None,
                             "reason": ("not in " + " and ".join(missing)) if missing
                             else "no common time interval"}
            continue
        t, va, vb, basis = pair
        rmse, mx = _rel_stats(va, vb)
        s = t >= t[-1] - settled_s
        signals[name] = {"rmse_pct": rmse, "max_rel_pct": mx,
                         "settled_max_rel_pct": _rel_stats(va[s], vb[s])[1],
                         "samples": int(len(t)), "times": basis}
        if t_common is None:
            t_common = (float(t[0]), float(t[-1]))
    result = {
        "a": {"path": a.path, "solver": a.metadata.get("solver"),
              "step_s": _num(a.metadata.get("step_s")), "origin": a.origin},
        "b": {"path": b.path, "solver": b.metadata.get("solver"),
              "step_s": _num(b.metadata.get("step_s")), "origin": b.origin},
        "time_origin": "each file's first command message (else its first message)",
        "common_times": COMMON_TIMES_TEXT,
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


LABEL_IGNORED = {"started_utc", "engine_path", "scenario_path", "node", "time_origin", "record",
                 "parameters", "package_version"}


def _configuration(run):
    """A file's configuration: its metadata with the plant's parameters flattened in."""
    meta = dict(run.metadata)
    try:
        params = json.loads(meta.get("parameters") or "{}")
    except ValueError:
        params = {}
    meta.update(params if isinstance(params, dict) else {})
    return {k: str(v) for k, v in meta.items() if k not in LABEL_IGNORED}


def legend_labels(a, b, most=3):
    """Legend labels of A and B that name what differs between their configurations.

    Up to ``most`` differing metadata keys or plant parameters (solver, step_s, ...); file
    names when the configurations are the same.
    """
    ca, cb = _configuration(a), _configuration(b)
    keys = sorted(k for k in set(ca) | set(cb) if ca.get(k) != cb.get(k))
    if not keys:
        same = " (same configuration)"
        return (f"A: {os.path.basename(a.path)}{same}", f"B: {os.path.basename(b.path)}{same}")
    more = f" (+{len(keys) - most} more)" if len(keys) > most else ""

    def text(tag, conf):
        shown = ", ".join(f"{k} {os.path.basename(conf.get(k, '-'))[:24] or chr(39) * 2}"
                          for k in keys[:most])
        return f"{tag}: {shown}{more}"
    return text("A", ca), text("B", cb)


def _engine_for(run):
    path = run.metadata.get("engine_path")
    try:
        return load_engine(path if path and os.path.isfile(path) else None)
    except InputError:
        return load_engine()


def _rel_pct(pair):
    """(t, 100 (B - A) / |A|) of a ``paired`` result."""
    t, va, vb, _ = pair
    return t, 100.0 * (vb - va) / np.where(va != 0.0, np.abs(va), 1.0)


def _curves(runs, labels, name, value):
    return [(r.series[name][0], value(r, r.series[name][0]), lab, style)
            for r, lab, style in zip(runs, labels, ("-", "--")) if r.has(name)]


def _history_panels(a, b, labels):
    """Panels of the Fig. 10 signals: both files' samples, B - A (%) on common times."""
    from vce_ros.tools import plots  # matplotlib: only when plotting

    panels = []
    for name in FIG10:
        k = SCALE.get(name, 1.0)
        pair = paired(a, b, name)
        panels.append(plots.Panel(LABELS[name], _curves(
            (a, b), labels, name, lambda r, t, n=name: r.series[n][1] * k),
            None if pair is None else _rel_pct(pair), "B - A (%)"))
    return panels


def _mixer_panels(a, b, labels):
    """Panels of Ps13/Ps224 and Ps163/Ps6: both files, B - A on common times."""
    from vce_ros.tools import plots  # matplotlib: only when plotting

    panels = []
    for num, den, title in (("ps13_pa", "ps224_pa", "Ps13 / Ps224"),
                            ("ps163_pa", "ps6_pa", "Ps163 / Ps6")):
        pn, pd = paired(a, b, num), paired(a, b, den)
        diff = None
        if pn is not None and pd is not None and np.array_equal(pn[0], pd[0]):
            diff = (pn[0], pn[2] / pd[2] - pn[1] / pd[1])
        curves = [c for c in _curves((a, b), labels, num,
                                     lambda r, t: r.at(num, t) / r.at(den, t)) if b.has(den)
                  and a.has(den)]
        panels.append(plots.Panel(title, curves, diff, "B - A"))
    return panels


def plot(a, b, outdir, overwrite=False):
    """Write fig10_time_histories.png, mixer_ratios.png, fan_cooperating_line.png.

    ``outdir`` is new or empty, or its files are replaced with ``overwrite``
    (``engine.output_files.output_dir``).

    Returns the paths written (no fan figure when neither file has the fan line).
    """
    from vce_ros.tools import plots  # matplotlib: only when plotting

    output_dir(outdir, "--plots", overwrite)
    labels = legend_labels(a, b)
    files = [plots.paired_figure(_history_panels(a, b, labels), 2,
                                 os.path.join(outdir, "fig10_time_histories.png"),
                                 "Time histories (cf. paper Fig. 10); below each: B - A on "
                                 "common model times", (11, 13)),
             plots.paired_figure(_mixer_panels(a, b, labels), 1,
                                 os.path.join(outdir, "mixer_ratios.png"),
                                 "Mixer static-pressure ratios (cf. paper Fig. 12)", (8, 7))]
    lines = [(*line[1:], lab, style) for line, lab, style in
             zip((a.line("fan"), b.line("fan")), labels, ("-", "--")) if line is not None]
    if lines:
        diffs = [(*_rel_pct(pair), text) for pair, text in
                 ((paired(a, b, "wc_fan"), "corrected flow"),
                  (paired(a, b, "pr_fan"), "pressure ratio")) if pair is not None]
        files.append(plots.fan_lines_figure(_engine_for(a), lines, diffs, os.path.join(
            outdir, "fan_cooperating_line.png")))
    return files


def format_text(result):
    """Human-readable table of a comparison."""
    lines = [f"A: {result['a']['path']} ({result['a']['solver']})",
             f"B: {result['b']['path']} ({result['b']['solver']})",
             f"time origin: {result['time_origin']}; common interval "
             f"{result['common_interval_s']} s",
             _times_text(result),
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


def _times_text(result):
    """How the common model times were chosen, in words (from the first compared signal)."""
    s = next((s for s in result["signals"].values() if s["times"]), None)
    if s is None:
        return "no common model times"
    if s["times"] == "shared":
        return (f"compared at the {s['samples']} model times both files sampled (recorded "
                "values, no interpolation)")
    return (f"both files interpolated linearly onto {s['times']}'s {s['samples']} sample "
            "times (the sparser file; the files share too few sample times)")


def _fmt(x):
    return "n/a" if x is None else f"{x:.5g}"
