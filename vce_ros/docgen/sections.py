#!/usr/bin/env python3
"""Rewrite the generated blocks of README.md and docs/*.md from the code.

A generated block is the text between ``<!-- BEGIN generated:NAME -->`` and
``<!-- END generated:NAME -->``; NAME (``kind`` or ``kind:argument``) picks the function of
``KINDS`` that writes it. ``scripts/update_docs.py`` rewrites every block in place;
``--check`` writes nothing and exits 1 naming the stale blocks (``test/test_docs.py`` runs it).

Where the figures come from: the node parameter tables (``vce_ros.plant.node``,
``vce_ros.control.node``), the outputs module, the engine and its design point, argparse
and the nodes' ``--help``, runs made here (NR steady states, an offline run file, the speed
controller offline, linear models against 1 % steps, one short ``vce_sim`` call per JSON
table), and files the code wrote (``docs/paper/report.json`` by ``vce_sim paper``,
``config/volumes_tuned.yaml`` by ``vce_sim tune``/``scripts/e4_adaptive.py``). Nothing here
times anything: figures that are wall times come from those files. Run it after changing the
engine, a solver, a parameter, a topic or a command line (a few seconds; longer while numba
compiles after a change).
"""
from __future__ import annotations

import argparse
import contextlib
import fnmatch
import functools
import importlib
import io
import json
import math
import os
import re
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
FILES = ("README.md", "docs/INTERFACE.md", "docs/MODEL.md")
BLOCK = re.compile(r"(<!-- BEGIN generated:(?P<name>[^>]+?) -->\n)(?P<body>.*?)"
                   r"(<!-- END generated:(?P=name) -->)", re.S)
os.environ["COLUMNS"] = "100"  # argparse wraps help to the terminal width: fix it
os.chdir(ROOT)  # the vce_sim examples use paths relative to the repository
sys.path.insert(0, str(ROOT))

from vce_ros.control import law  # noqa: E402
from vce_ros.control import node as controller_node  # noqa: E402
from vce_ros.engine.definition import VOLUME_DUCTS, load_engine  # noqa: E402
from vce_ros.engine.health import HEALTH_KEYS, new_engine_health, with_health  # noqa: E402
from vce_ros.engine.resources import CONFIG_DIR  # noqa: E402
from vce_ros.engine.maps.tables import CompressorMap  # noqa: E402
from vce_ros.engine.scenario import Scenario  # noqa: E402
from vce_ros.engine.modes import mode_switch  # noqa: E402
from vce_ros.engine.solvers.flowpath import STATIONS  # noqa: E402
from vce_ros.engine.solvers.steady import MIXER_INLETS  # noqa: E402
from vce_ros.engine import reheat  # noqa: E402
from vce_ros.engine.solvers.flowpath import TRACE, U_A9R, U_WFAB  # noqa: E402
from vce_ros.engine.solvers.simulation import (Simulation, run_scenario,  # noqa: E402
                                               steady_record)
from vce_ros.engine.solvers.steady import Conditions  # noqa: E402
from vce_ros.engine.tuning import linear  # noqa: E402
from vce_ros.engine.vocabulary import COMPONENTS  # noqa: E402
from vce_ros.plant import core, faults, outputs, sensors  # noqa: E402
from vce_ros.plant import parameters as plant_params  # noqa: E402
from vce_ros.plant.runlog import read_run_metadata  # noqa: E402
from vce_ros.runs.runfile import run_to_file  # noqa: E402
from vce_ros.tools import batch, cli  # noqa: E402
from vce_ros.tools.study import Study  # noqa: E402
from vce_ros.tools.paper_fidelity import (T63_MEASURES, fidelity_table_lines,  # noqa: E402
                                          misses_lines)

E2 = f"{CONFIG_DIR}/scenarios/e2_fuel_cut.yaml"


# --------------------------------------------------------------------------- helpers

def table(header, rows):
    """A markdown table."""
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def code(text):
    """A fenced text block."""
    return "```text\n" + text.rstrip() + "\n```"


def g(x, digits=4):
    """A number in ``digits`` significant digits."""
    return f"{x:.{digits}g}"


def msg_type(cls):
    """ROS type name of a message class: std_msgs/Float64."""
    return f"{cls.__module__.split('.')[0]}/{cls.__name__}"


@functools.cache
def engine():
    """The packaged engine."""
    return load_engine()


@functools.cache
def design_record():
    """NR steady state at the engine's design point (a JSON-ready record)."""
    e = engine()
    return steady_record(e, "nr", Conditions(e, e.design_fuel_flow))


@functools.cache
def console_scripts():
    """Console script name -> (module, function), from setup.py."""
    text = (ROOT / "setup.py").read_text()
    return {m[0]: (m[1], m[2]) for m in re.findall(r'"(\w+) = ([\w.]+):(\w+)"', text)}


def captured(func, argv):
    """The stdout of ``func()`` run with ``sys.argv = argv`` (SystemExit caught)."""
    buf, old = io.StringIO(), sys.argv
    sys.argv = list(argv)
    try:
        with contextlib.redirect_stdout(buf):
            with contextlib.suppress(SystemExit):
                func()
    finally:
        sys.argv = old
    return buf.getvalue()


def entry_point(prog):
    """The function behind a console script."""
    module, func = console_scripts()[prog]
    return getattr(importlib.import_module(module), func)


@functools.cache
def vce_sim_json(*args):
    """The ``--json`` object of one vce_sim call (a run in this process)."""
    return json.loads(captured(cli.main, ["vce_sim", *args, "--json"]))


@functools.cache
def offline_file():
    """(metadata, bytes, model seconds) of an offline E2 run file (improved, 1 ms, 100 Hz)."""
    scen = Scenario.load(E2)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "e2.mcap")
        info = run_to_file(engine(), scen, path, "improved", 0.001).info
        return read_run_metadata(path), info["bytes"], scen.duration


# --------------------------------------------------------------------------- executables

def executables(_):
    """Console scripts of setup.py with the summary their --help starts with."""
    rows = []
    for prog, (module, _) in console_scripts().items():
        mod = importlib.import_module(module)
        summary = mod.CLI.summary if hasattr(mod, "CLI") else mod.DESCRIPTION
        rows.append((f"`{prog}`", summary))
    return table(("executable", "what it is (first lines of `--help`)"), rows)


def usage(arg):
    """``PROG [SUBCOMMAND] --help`` as printed."""
    prog, *sub = arg.split()
    return code(captured(entry_point(prog), [prog, *sub, "--help"]))


def parameters(prog):
    """Parameter table of a node (the rows its --help prints)."""
    rows = {"vce_plant": plant_params.parameter_rows,
            "vce_speed_controller": controller_node.parameter_rows}[prog]()
    return table(("parameter", "default", "allowed", "meaning"),
                 [(f"`{r.name}`", f"`{r.default}`", r.allowed, r.description) for r in rows])


# --------------------------------------------------------------------------- topics

TOPIC_UNITS = {
    "total_pressure": "Pa, total pressure of the station",
    "total_temperature": "degrees Celsius (as the message defines), total temperature",
    "static_pressure": "Pa, static pressure at a mixer inlet",
    "rotor/low_speed": "rad/s, `velocity[0]` of joint `low_shaft` (nL)",
    "rotor/high_speed": "rad/s, `velocity[0]` of joint `high_shaft` (nH)",
    "thrust": "N, net thrust in `wrench.force.x`",
    "sfc": "kg/(N h), specific fuel consumption in `vector.x`",
    "fuel_flow": "kg/s, main fuel flow applied, `vector.x`",
    "air_flow": "kg/s, engine inlet air flow W2, `vector.x`",
    "mode": "`single_bypass` or `double_bypass` (current MSV mode)",
    "operating_point": "`vector.x` corrected flow kg/s, `.y` total pressure ratio, `.z` "
                       "corrected speed rpm (co-operating line)",
    "health": "health deltas in use (relative, 0 = new engine), `data` 5 x 2 row-major: "
              "fan, cdfs, hpc, hpt, lpt x efficiency, flow (the `layout` labels name them); "
              "set by the `health.*` parameters",
}


def _unit(topic):
    key = topic if topic in TOPIC_UNITS else topic.rsplit("/", 1)[-1]
    if key not in TOPIC_UNITS:
        raise KeyError(f"topic {topic!r} has no unit in scripts/update_docs.py TOPIC_UNITS")
    return TOPIC_UNITS[key]


def _pattern(topic):
    topic = re.sub(r"^stations/s[^/]+/", "stations/s<label>/", topic)
    return re.sub(r"^components/[^/]+/", "components/<component>/", topic)


def topics(kind):
    """Command or output topics of vce_plant, relative to its namespace."""
    if kind == "commands":
        units = dict(core.COMMAND_UNITS, mode="one of " + ", ".join(f"`{m}`" for m in core.MODES))
        return table(("topic", "type", "unit"), [(f"`{t}`", msg_type(c), units[t[4:]])
                                                  for t, c in outputs.COMMAND_TOPICS.items()])
    if kind == "devices":
        return _device_topics()
    rows = {}
    for topic, cls in outputs.output_topics(core.STATION_LABELS).items():
        rows.setdefault(_pattern(topic), (msg_type(cls), _unit(topic)))
    notes = {"stations/s<label>/static_pressure": " (" + ", ".join(MIXER_INLETS) + ")",
             "components/<component>/operating_point": " (" + ", ".join(outputs.COMPONENTS)
             + ")"}
    return table(("topic", "type", "unit and field"),
                 [(f"`{p}`", t, u + notes.get(p, "")) for p, (t, u) in rows.items()])


def _device_topics():
    """The actuator and sensed topics of vce_plant, with the sensor kind of each."""
    kinds = {outputs.SENSED + t: k for t, k, _ in sensors.channels(core.STATION_LABELS)}
    rows = {}
    for topic, cls in outputs.device_topics(core.STATION_LABELS).items():
        if topic in kinds:
            true = _pattern(topic[len(outputs.SENSED):])
            name, what = outputs.SENSED + true, f"as `{true}`, through a `{kinds[topic]}` sensor"
        else:
            name, what = topic, ("`vector.x` actuator position, `.y` its demand (the accepted "
                                 f"command), {core.COMMAND_UNITS[topic.rsplit('/', 1)[-1]]}")
        rows.setdefault(name, (msg_type(cls), what))
    return table(("topic", "type", "unit and field"),
                 [(f"`{n}`", t, w) for n, (t, w) in rows.items()])


# --------------------------------------------------------------------------- engine

STATION_PLACES = {
    "0": "ambient", "2": "fan inlet (engine inlet)", "21": "fan exit",
    "22": "CDFS inlet (after the fan-CDFS duct)", "24": "CDFS exit", "25": "HPC inlet",
    "27": "first-bypass inlet", "13": "second-bypass exit = front-mixer (FVABI) outer inlet",
    "224": "first-bypass exit = front-mixer inner inlet",
    "3": "HPC exit = combustor inlet (bleed and cooling air leave)", "4": "combustor exit",
    "41": "HPT rotor inlet (NGV cooling in)", "42": "HPT rotor exit",
    "43": "HPT exit with the rotor cooling", "44": "LPT inlet (after the HPT-LPT duct)",
    "49": "LPT rotor exit", "5": "LPT exit with the LPT cooling",
    "6": "rear-mixer (RVABI) inner inlet", "15": "front-mixer exit (rear bypass inlet)",
    "163": "rear-bypass exit = rear-mixer outer inlet", "65": "rear-mixer exit",
    "7": "nozzle inlet (after the afterburner)", "8": "nozzle throat (area A8)",
}


def stations(_):
    """Station labels, where they are, and their state at the design point."""
    st = design_record()["stations"]
    missing = [s for s in STATIONS if s not in STATION_PLACES]
    if missing:
        raise KeyError(f"stations {missing} have no place in scripts/update_docs.py")
    return table(("label", "where", "Pt kPa", "Tt K", "W kg/s", "Ps kPa"), [
        (f"`{s}`", STATION_PLACES[s], g(st[s]["pt_pa"] / 1e3), f"{st[s]['tt_k']:.1f}",
         g(st[s]["w_kg_s"]), g(st[s]["ps_pa"] / 1e3) if "ps_pa" in st[s] else "")
        for s in STATION_PLACES])  # in flow order


def _engine_doc():
    with open(engine().path, encoding="utf-8") as fh:
        return yaml.safe_load(fh)


DESIGN_WHY = {
    "W2": "about 70 kN at a dry SFC near 0.08 kg/(N h)",
    "bypass": "total bypass ratio near 0.5 in double-bypass mode",
    "PR": "fan 3.5-4, CDFS low enough that the FVABI streams mix at moderate Mach",
    "eta": "current technology",
    "sigma1": "includes the FVABI inner-stream throttling",
    "mach": "the inner-stream areas follow from static-pressure balance",
    "speeds": "F110 class",
    "bleeds": "a fighter's cabin bleed; cooling of a 1800 K class HPT (Walsh & Fletcher ch. 5, 7)",
}


def design_point(_):
    """The engine's design point: chosen figures (YAML) and results (design cycle, NR)."""
    e, rec, doc = engine(), design_record(), _engine_doc()["design"]
    st, pr, eff = rec["stations"], e.design.pr, doc["efficiency"]
    mach = doc["mixer_outer_mach"]
    rows = [
        ("fan inlet flow W2", f"{g(e.design.w2)} kg/s", DESIGN_WHY["W2"]),
        ("second / first bypass", f"{g(100 * st['13']['w_kg_s'] / st['2']['w_kg_s'], 3)} % "
         f"of W2 / {g(100 * st['224']['w_kg_s'] / st['24']['w_kg_s'], 3)} % of CDFS flow",
         DESIGN_WHY["bypass"]),
        ("PR fan / CDFS / HPC (OPR)", f"{pr[0]:g} / {pr[1]:g} / {pr[2]:g} "
         f"({g(pr[0] * pr[1] * pr[2], 3)})", DESIGN_WHY["PR"]),
        ("efficiency fan / CDFS / HPC / HPT / LPT",
         " / ".join(f"{eff[k]:g}" for k in COMPONENTS),
         DESIGN_WHY["eta"]),
        ("first-bypass recovery sigma1", f"{e.prm.sigma_1:g}", DESIGN_WHY["sigma1"]),
        ("mixer outer-stream Mach 13 / 163", f"{mach['front_13']:g} / {mach['rear_163']:g}",
         DESIGN_WHY["mach"]),
        ("nL / nH", f"{e.design.n_rpm[0]:g} / {e.design.n_rpm[1]:g} rpm", DESIGN_WHY["speeds"]),
        ("inertia low / high shaft", f"{e.prm.j_low:g} / {e.prm.j_high:g} kg m^2", ""),
        ("fuel flow", f"{e.design_fuel_flow:g} kg/s", "the paper's only design figure"),
        ("customer bleed / NGV / HPT rotor / LPT cooling", " / ".join(
            f"{100 * f:g} %" for f in (e.prm.f_bleed, e.prm.f_ngv, e.prm.f_rotor,
                                       e.prm.f_lpt_cool)) + " of W3", DESIGN_WHY["bleeds"]),
        ("Tt3 / Tt4 / Tt41 (result)", f"{st['3']['tt_k']:.0f} K / {st['4']['tt_k']:.0f} K / "
         f"{st['41']['tt_k']:.0f} K", "Tt41: the HPT rotor inlet, NGV cooling mixed in"),
        ("HPT / LPT expansion ratio (result)", f"{pr[3]:.3g} / {pr[4]:.3g}",
         "the shaft power balances"),
        ("net thrust / SFC (result)", f"{rec['thrust_n'] / 1e3:.2f} kN / "
         f"{rec['sfc_kg_per_n_h']:.4f} kg/(N h)", ""),
        ("A8 (result)", f"{e.prm.a8_design:.4f} m^2" + (", choked" if rec["nozzle_choked"]
                                                        else ""), "nozzle flow at design"),
        ("surge margin fan / CDFS / HPC", " / ".join(
            f"{100 * v:.0f} %" for v in rec["surge_margins"].values()), "map design points"),
    ]
    return table(("quantity", "value", "why"), rows)


def modes(_):
    """Both modes at design fuel and at equal thrust (``engine.modes.mode_switch``)."""
    sw = mode_switch(engine())
    rows = []
    for label, key, mode in (("design fuel", "design_fuel", "double_bypass"),
                             ("design fuel", "design_fuel", "single_bypass"),
                             ("single-bypass thrust", "equal_thrust", "double_bypass")):
        p = sw[key][mode]
        sm = p["surge_margins"]
        rows.append((f"{mode}, {label}", f"{p['fuel_flow_kg_s']:.4g}",
                     f"{p['thrust_n'] / 1e3:.2f}", f"{p['sfc_kg_per_n_h']:.4f}",
                     f"{p['bypass_ratio']:.3f}", f"{p['w2_kg_s']:.1f}",
                     f"{p['specific_thrust_n_s_per_kg']:.0f}",
                     f"{math.degrees(p['cdfs_igv_angle_rad']):.1f} / {p['fvabi_area_m2']:.4f}"
                     f" / {p['rvabi_area_m2']:.4f}",
                     f"{100 * sm['fan']:.0f} / {100 * sm['cdfs']:.0f} %"))
    text = table(("mode, point", "fuel kg/s", "Fn kN", "SFC kg/(N h)", "bypass ratio",
                  "W2 kg/s", "Fn/W2 N s/kg", "IGV deg / FVABI / RVABI m^2",
                  "surge margin fan / CDFS"), rows)
    return text + (f"\n\nBypass ratio {100 * sw['bypass_ratio_change']:.0f} % lower in "
                   "single-bypass mode at design fuel.")


def maps(_):
    """The packaged component maps: file, kind, grid, design point in map coordinates."""
    files = _engine_doc()["maps"]
    rows = []
    for name, m in zip(COMPONENTS, engine().maps):
        compressor = isinstance(m, CompressorMap)
        axis = m.beta if compressor else m.pr
        rows.append((name, f"`config/maps/{os.path.basename(files[name])}`",
                     "compressor" if compressor else "turbine",
                     f"{len(m.speed)} ({m.speed[0]:g}..{m.speed[-1]:g})",
                     f"{len(axis)} {'beta' if compressor else 'PR'} "
                     f"({axis[0]:g}..{axis[-1]:.3g})",
                     f"N {m.design[0]:g}, {'beta' if compressor else 'PR'} {m.design[1]:.4g}"))
    return table(("map", "file", "kind", "speed lines", "points per line", "design point"),
                 rows)


def volumes(solver):
    """The volumes a volumetric solver integrates: duct, its geometry, the reference size."""
    sim = Simulation(engine(), solver)
    geometry = _engine_doc().get("geometry", {})
    rows = []
    for label, size in zip(sim.volume_labels, sim.volumes):
        duct = VOLUME_DUCTS.get(label, "")
        shape = geometry.get(duct)
        rows.append((f"`{label}`", f"`{duct}`", f"{shape['area_m2']:g} m^2 x "
                     f"{shape['length_m']:g} m" if shape else "", f"{size:g}"))
    return table(("volume", "duct (engine YAML `geometry`)", "area x length",
                  f"reference size used by {solver} (m^3)"), rows)


def tuned_volumes(_):
    """The adaptive-volume table (config/volumes_tuned.yaml, written by the tuning)."""
    with open(f"{CONFIG_DIR}/volumes_tuned.yaml", encoding="utf-8") as fh:
        doc = yaml.safe_load(fh)
    labels = doc["labels"]
    rows = []
    for r in doc["rows"]:
        lags = (f"{r['lag_nl_ms_untuned']:+.2f} / {r['lag_nl_ms_tuned']:+.2f}"
                if "lag_nl_ms_tuned" in r else "benchmark")
        rows.append((f"{r['step_s'] * 1e3:g} ms", f"{r['J_untuned']:.4f}", f"{r['J_tuned']:.4f}",
                     lags, " ".join(f"{r['volumes_m3'][k]:.3g}" for k in labels),
                     f"{r['run_wall_s'] * 1e3:.1f}"))
    return table(("step", "J untuned", "J tuned", "nL lag untuned / tuned (ms)",
                  "volumes " + " ".join(labels) + " (m^3)", "10 s run (ms wall, as tuned)"),
                 rows)


def scenarios(_):
    """The packaged scenario files: name, duration and the first comment line."""
    rows = []
    for path in sorted(Path(CONFIG_DIR, "scenarios").glob("*.yaml")):
        scen = Scenario.load(str(path))
        first = path.read_text().splitlines()[0].lstrip("# ").strip()
        rows.append((f"`config/scenarios/{path.name}`", scen.name, f"{scen.duration:g} s",
                     first))
    return table(("file", "name", "duration", "what"), rows)


def studies(_):
    """The packaged study files: name, cases and the second comment line."""
    rows = []
    for path in sorted(Path(CONFIG_DIR, "studies").glob("*.yaml")):
        study = Study.load(str(path))
        what = path.read_text().splitlines()[1].lstrip("# ").strip()
        rows.append((f"`config/studies/{path.name}`", study.name, str(len(study)), what))
    return table(("file", "name", "cases", "what"), rows)


BATCH_COLUMNS = {  # column, or a glob of columns -> meaning
    "case": "case number (the study's order: sample point, then grid)",
    "scenario": "scenario file or packaged name", "solver": "solver",
    "step_s": "model step, s", "volumes": "`reference`, `adaptive` or the sizes, m^3",
    "altitude_m": "flight altitude, m", "mach": "flight Mach number",
    "isa_deviation_k": "ambient deviation from ISA, K",
    "health.*": "health deltas in use (relative, 0 = new engine)",
    "ok": "true when every step succeeded", "failed_steps": "failed model steps",
    "reason": "first failure, or why the case could not start ('' if none)",
    "final_*": "at the end of the run: nL, nH rpm, W2 kg/s, net thrust N, SFC kg/(N h), "
               "Tt4 K",
    "*_max*": "largest over the run: Tt4 K, nL, nH rpm",
    "sm_*_min": "smallest surge margin over the run (fraction): fan, CDFS, HPC",
    "devices": "devices around the model: `none`, `ideal` or `modelled` (the plant's)",
    "faults": "the fault lines injected, `; `-separated: the case's, then its scenario's",
    "sensed_final_*": "last sensed value (faults applied; NaN without devices): nL rpm, Tt4 K",
    "sensed_mean_*": "mean sensed value over the instants that have one: nL rpm, Tt4 K",
    "residual_*": "sensed - true at the same instant: last, mean and largest absolute (peak)",
    "sensed_missing_*": "share of the instants without a sensed value (a dropout), 0..1",
    "run_file": "the case's run file, relative to the table's folder ('' if not kept)",
}


def batch_columns(_):
    """The columns of a ``vce_sim batch`` table, checked against ``batch.COLUMNS``."""
    loose = [c for c in batch.COLUMNS if not any(fnmatch.fnmatch(c, k) for k in BATCH_COLUMNS)]
    if loose:
        raise KeyError(f"batch columns {loose} need a meaning in BATCH_COLUMNS of "
                       "scripts/update_docs.py")
    rows = [(", ".join(f"`{c}`" for c in batch.COLUMNS if fnmatch.fnmatch(c, k)), v)
            for k, v in BATCH_COLUMNS.items()]
    return table(("column", "meaning"), rows)


# --------------------------------------------------------------------------- figures

def dataset(_):
    """The degradation data set's figures, from docs/degradation/summary.json (its script's)."""
    d = json.loads((ROOT / "docs/degradation/summary.json").read_text())
    lo, mid, hi = d["life_cycles_min_median_max"]
    return (f"{d['engines']} engines (seed {d['seed']}), {d['rows']} cycles in all, lives "
            f"{lo} / {mid} / {hi} cycles (shortest / median / longest), "
            f"{len(d['conditions'])} flight conditions, {len(d['sensors'])} sensor channels "
            f"({', '.join(d['sensors'])}) with {100 * d['noise_relative']:g} % noise; failure "
            f"at an HPC efficiency delta of {100 * d['failure_hpc_efficiency_delta']:g} %.\n")


def envelope_figures(_):
    """The envelope grid's figures, from docs/envelope/summary.json (scripts/envelope.py's)."""
    d = json.loads((ROOT / "docs/envelope/summary.json").read_text())
    lo, hi = d["lapse_over_reference_cold"]
    sfc_lo, sfc_hi = d["sfc_range"]
    rows = [(f"{r['altitude_m'] / 1e3:g}", f"{r['mach']:g}", g(r["fuel_flow_kg_s"]),
             f"{r['tt4_k']:.0f}", f"{r['thrust_n'] / 1e3:.1f}", f"{r['lapse']:.3f}",
             f"{max(r['reference_lapse'], 0.0):.3f}", g(r["sfc_kg_per_n_h"]),
             f"{r['nl_pct']:.1f}", f"{max(r['difference'].values()):.1e}")
            for r in d["rows"] if r["mach"] in (0.0, 0.5, 1.0, 1.5, 2.0)]
    text = (f"{d['points']} steady states inside the envelope (altitude 0 ... "
            f"{d['altitude_max_m'] / 1e3:g} km, Mach to {d['mach_max']:g}, q "
            f"{d['q_min_pa'] / 1e3:g} ... {d['q_max_pa'] / 1e3:g} kPa), dry at the Tt4 "
            f"schedule (throttle ratio {d['throttle_ratio']:g}), in "
            f"{', '.join(d['solvers'])}: all converged: {d['all_converged']}; largest "
            f"relative difference from NR (thrust, SFC, nL, nH, W2) "
            f"{d['largest_difference']:.1e}; points off a map: {d['off_map_points']}. Thrust "
            f"lapse over Mattingly's military lapse where theta0 <= TR: {lo:.2f} ... {hi:.2f}; "
            f"SFC {sfc_lo:.3f} ... {sfc_hi:.3f} kg/(N h). Every point at Mach 0, 0.5, 1, 1.5 "
            "and 2:\n\n")
    return text + table(("altitude km", "Mach", "Wf kg/s", "Tt4 K", "Fn kN", "F/F_SLS",
                         "Mattingly", "SFC kg/(N h)", "nL %", "largest diff."), rows)


def envelope_reheat(_):
    """Max reheat over the envelope grid, from docs/envelope/summary.json."""
    d = json.loads((ROOT / "docs/envelope/summary.json").read_text())
    lo, hi = d["reheat_thrust_ratio"]
    rows = [(f"{r['altitude_m'] / 1e3:g}", f"{r['mach']:g}", g(x["afterburner_fuel_flow_kg_s"]),
             f"{x['nozzle_exit_ratio']:.3f}", f"{x['thrust_n'] / 1e3:.1f}",
             f"{x['thrust_ratio']:.3f}", g(x["sfc_kg_per_n_h"]),
             f"{max(x['difference'].values()):.1e}")
            for r in d["rows"] if r["mach"] in (0.0, 0.5, 1.0, 1.5, 2.0)
            for x in [r["reheat"]] if "error" not in x]
    text = (f"Max reheat (Tt7 at its limit, A9/A8 at full expansion, the dry point's main "
            f"fuel) at the {d['points']} points: {d['reheat_points']} lit, "
            f"{d['reheat_failed']} without a max-reheat point; all converged in "
            f"{', '.join(d['solvers'])}: {d['reheat_all_converged']}; largest relative "
            f"difference from NR {d['reheat_largest_difference']:.1e}; net thrust over the dry "
            f"point's {lo:.2f} ... {hi:.2f} (the ram drag is the same, so the ratio grows with "
            "Mach). Every point at Mach 0, 0.5, 1, 1.5 and 2:\n\n")
    return text + table(("altitude km", "Mach", "Wf,AB kg/s", "A9/A8", "Fn kN", "F/F_dry",
                         "SFC kg/(N h)", "largest diff."), rows)


def reheat_figures(_):
    """Sea-level static dry and reheat (NR) and the E7 reheat cycle in the three solvers."""
    e = engine()
    dry = design_record()
    points = [("max dry (design point)", dry, 0.0, 1.0)]
    for label, best in (("max reheat, convergent", False), ("max reheat, C-D", True)):
        cond = Conditions(e, e.design_fuel_flow)
        cond, rec = (reheat.max_reheat(e, cond) if best else reheat.trim_tt7(e, cond))
        points.append((label, rec, cond.u[U_WFAB], cond.u[U_A9R]))
    rows = [(label, g(r["afterburner_fuel_flow_kg_s"]), f"{ratio:.3f}",
             f"{r['tt7_k']:.0f}", g(r["nozzle_throat_m2"]), f"{r['thrust_n'] / 1e3:.2f}",
             f"{r['thrust_n'] / dry['thrust_n']:.3f}", g(r["sfc_kg_per_n_h"]),
             f"{r['gross_thrust_coefficient']:.4f}", g(r["pressure_ratios"]["fan"]))
            for label, r, _, ratio in points]
    out = table(("sea level static", "Wf,AB kg/s", "A9/A8", "Tt7 K", "A8 m^2", "Fn kN",
                 "F/F_dry", "SFC kg/(N h)", "Cfg", "PR fan"), rows)
    sc = Scenario.load("e7_reheat", e)
    i = {k: j for j, k in enumerate(TRACE)}
    cycle = []
    for solver in ("improved", "nr", "conventional"):
        result = run_scenario(e, sc, solver)
        trace, rec, failures = result.rows, result.final, result.failed_steps
        pr = trace[:, i["pr_fan"]]
        cycle.append((solver, str(failures), f"{100 * np.max(np.abs(pr / pr[0] - 1)):.2f}",
                      f"{np.min(trace[:, i['sm_fan']]):.3f}",
                      f"{np.max(trace[:, i['tt7_k']]):.0f}",
                      f"{np.max(trace[:, i['thrust_n']]) / 1e3:.2f}",
                      f"{abs(trace[-1, i['thrust_n']] / trace[0, i['thrust_n']] - 1):.1e}"))
    return out + "\n\nThe E7 reheat cycle (`config/scenarios/e7_reheat.yaml`, default " \
        "steps):\n\n" + table(("solver", "failed steps", "largest fan PR change %",
                                 "lowest fan SM", "peak Tt7 K", "peak Fn kN",
                                 "end thrust vs start"), cycle)


def health(_):
    """NR at design fuel: change of Tt4, nL, nH, W2, thrust and SFC per 2 % health delta."""
    e = engine()
    cond = Conditions(e, e.design_fuel_flow)
    new = design_record()
    rows = []
    for i, key in enumerate(HEALTH_KEYS):
        h = new_engine_health()
        h.flat[i] = -0.02
        rec = steady_record(with_health(e, h), "nr", cond)
        rows.append([f"`{key}` -2 %"] + [
            f"{100 * (get(rec) / get(new) - 1):+.2f}" for get in (
                lambda r: r["stations"]["4"]["tt_k"], lambda r: r["nl_rpm"],
                lambda r: r["nh_rpm"], lambda r: r["w2_kg_s"], lambda r: r["thrust_n"],
                lambda r: r["sfc_kg_per_n_h"])])
    return table(("delta", "Tt4 %", "nL %", "nH %", "W2 %", "Fn %", "SFC %"), rows)

def fault_ranges(_):
    """The values a fault line takes, by sensor kind (``vce_ros.plant.faults``)."""
    rows = [(f"`{kind}`", f"-{span:g}..{span:g} {faults.UNITS[kind]}",
             f"-{span:g}..{span:g} {faults.UNITS[kind]}/s", f"0..{span:g} {faults.UNITS[kind]}")
            for kind, span in faults.SPAN.items()]
    return table(("sensor kind", "bias B", "drift R", "stuck V"), rows) + (
        f"\n\n`slow F` on an actuator: F in {faults.SLOW_LOWEST:g}..1; `start_s`, `end_s`: "
        f"0..{faults.LATEST_S:g} s of model time, `end_s` after `start_s`.")


def e1(_):
    """NR steady states of E1 at five fuel levels."""
    e, rows = engine(), []
    for frac in (1.0, 0.8, 0.6, 0.4, 0.3):
        rec = steady_record(e, "nr", Conditions(e, frac * e.design_fuel_flow))
        rows.append((f"{rec['fuel_flow_kg_s']:.4f}", f"{rec['nl_rpm']:.1f}",
                     f"{rec['nh_rpm']:.1f}", f"{rec['thrust_n'] / 1e3:.2f}",
                     f"{rec['sfc_kg_per_n_h']:.5f}", f"{rec['stations']['4']['tt_k']:.1f}"))
    return table(("Wf kg/s", "nL rpm", "nH rpm", "Fn kN", "SFC kg/(N h)", "Tt4 K"), rows)


@functools.cache
def paper_report():
    """docs/paper/report.json, written by ``vce_sim paper docs/paper``."""
    return json.loads((ROOT / "docs" / "paper" / "report.json").read_text())


def paper(_):
    """Measures of the paper report beside the paper's numbers."""
    r, p = paper_report(), paper_report()["paper"]
    solvers = ("nr", "conventional", "improved")
    e1_rel = ["-"] + [f"{r['E1'][s]['max_rel']:.2g}" for s in solvers[1:]]
    e3 = [f"{r['E3'][s]['front']:.2g} / {r['E3'][s]['rear']:.2g}" for s in solvers]
    e6 = [f"{r['E6'][s]['step_us']:.1f} us ({r['E6'][s]['step_s'] * 1e3:g} ms)" for s in solvers]
    rows = [("E1 largest relative difference from NR", *e1_rel,
             f"ImV {p['E1']['max_rel_pct'] / 100:.2g}"),
            ("E3 mixer Ps ratio change front / rear, %", *e3,
             ", ".join(f"{a:g}/{b:g}" for a, b in (p["E3"][s] for s in solvers))),
            ("E6 time per model step, median", *e6,
             " / ".join(f"{p['E6'][s]:g} us" for s in solvers))]
    text = table(("measure", "CLM_NR", "CLM_V", "CLM_ImV", "paper (NR / V / ImV)"), rows)
    return text + (f"\n\nFrom `docs/paper/report.json` (engine `{r['engine']}`, "
                   f"{'quick' if r['quick'] else 'full'} run, {r['wall_s']:.1f} s wall on the "
                   "machine that wrote it).")


def imv_fidelity(_):
    """CLM_ImV against CLM_NR (1 ms both) per scenario, and the robustness counts."""
    imv = paper_report()["ImV"]
    text = "\n".join(fidelity_table_lines(imv["table"]))
    rob = imv["robustness"]["per_solver"]
    counts = table(("solver", "cases", "cases with failed steps", "non-finite outputs",
                    "cases ringing"),
                   [(k, v["cases"], v["cases_with_failed_steps"], v["non_finite_outputs"],
                     v["cases_ringing"]) for k, v in rob.items()])
    t63 = [f"- {what}: " + ", ".join(f"{k} {100 * v:.1f} %" for k, v in
                                      imv["robustness"][key].items())
           for key, what in T63_MEASURES if imv["robustness"].get(key)]
    small = (f"\n\nThe same study with every volume x {imv['small_volumes']:g} misses:\n\n"
             + "\n".join(misses_lines(imv["table_small_volumes"]))) if "small_volumes" in imv \
        else ""
    return (text + small + "\n\nLoop gain of the direct (substitution) form of the update at "
            f"design: {imv['loop_gain']:.2f}. Robustness grid (every command to the ends of its "
            "range, steps and ramps, several trims, both modes, every supported step):\n\n"
            + counts + ("\n\nWith the tuned volumes, largest change of the nL t63 against 1 ms "
                        "at 2, 5 and 10 ms:\n\n" + "\n".join(t63) if t63 else ""))


def controller(_):
    """The speed controller offline: a step of the nL demand to 8000 rpm (improved, 1 ms)."""
    e, wf0, target, t_step = engine(), 1.3365, 8000.0, 0.5
    sim = Simulation(e, "improved", 0.001, Conditions(e, wf0))
    nl0 = sim.record()["nl_rpm"]
    cfg = law.ControlConfig()
    res = law.closed_loop(sim, law.SpeedController(cfg, wf0),
                          lambda t: nl0 if t < t_step else target, 6.0, 0.01, 0.03)
    i = next(k for k, t in enumerate(res["t_s"]) if t >= t_step)
    m = law.step_metrics([t - t_step for t in res["t_s"][i:]], res["nl_rpm"][i:], nl0, target)
    settle = "never" if math.isinf(m["settling_time_s"]) else f"{m['settling_time_s']:.2f} s"
    return (f"Offline (`closed_loop`, improved model at 1 ms, control every 10 ms with a 30 ms "
            f"measurement delay, default gains): nL {nl0:.0f} -> {target:.0f} rpm, overshoot "
            f"{m['overshoot_pct']:.1f} %, 2 % settling in {settle}, Tt4 at most "
            f"{max(res['tt4_k']):.0f} K (limit {cfg.tt4_limit_k:.0f} K).")


LINEAR_STEPS = (("fuel_flow_kg_s", "fuel flow"), ("nozzle_area_m2", "A8"),
                ("lpt_guide_area_m2", "ALT"))
LINEAR_CHECKS = (("nr", 0.001, LINEAR_STEPS), ("improved", 0.0001, LINEAR_STEPS),
                 ("improved", 0.001, LINEAR_STEPS[:1]))  # (model, nonlinear step s, inputs)


def linear_models(_):
    """Linear models against the nonlinear model: 1 % input steps at two trims."""
    e, rows = engine(), []
    for share in (1.0, 0.5):
        cond = Conditions(e, share * e.design_fuel_flow)
        for solver, step, inputs in LINEAR_CHECKS:
            model = linear.linearize(e, cond, solver)
            slow = min(model.eigenvalues(), key=lambda z: abs(z.real))
            for name, label in inputs:
                c = linear.step_check(e, cond, model, name, 0.01, 2.0, step)
                rows.append((f"{100 * share:.0f} %", f"{solver}, {len(model.states)} states, "
                             f"{step * 1e3:g} ms", f"{slow.real:.2f} +/- {abs(slow.imag):.2f}j",
                             f"{min(model.eigenvalues().real):.0f}", f"+1 % {label}",
                             f"{c['nl_rpm']['change']:+.1f}", f"{c['nl_rpm']['error_pct']:.2f}",
                             f"{c['thrust_n']['change']:+.0f}",
                             f"{c['thrust_n']['error_pct']:.2f}"))
    return ("The linear models against their nonlinear models over the first 2 s after a 1 % "
            "input step at t = 0, at the design fuel flow and at 50 % of it; error: the "
            "largest |linear - nonlinear| change in % of the largest nonlinear change (the "
            "target: under 2 % for the fuel step). The volume modes are faster than a 1 ms "
            "step, which CLM_ImV then integrates with a lag of its own (its Fn in the first "
            "ms):\n\n"
            + table(("trim fuel", "model, nonlinear step", "slow eigenvalues, 1/s",
                     "fastest, 1/s", "step", "nL change at 2 s, rpm", "nL error %",
                     "Fn change at 2 s, N", "Fn error %"), rows))


def mcap_size(_):
    """Size of a run file per minute of model time (offline E2, the plant's layout)."""
    _, size, duration = offline_file()
    return (f"A run file of all default topics at 100 Hz (`vce_sim run "
            f"config/scenarios/e2_fuel_cut.yaml --out FILE`, the live plant's layout) takes "
            f"{size / duration * 60 / 1e6:.1f} MB per minute of model time.")


# --------------------------------------------------------------------------- JSON fields

JSON_CALLS = {
    "steady": (("steady", "--solver", "nr", "--fuel-flow", "1.588"),),
    "run": (("run", "config/scenarios/e3_fuel_ramp.yaml", "--solver", "nr"),),
    "bench": (("bench", "--repeats", "1"),),
    "tune": (("tune", "--step", "0.005", "--particles", "2", "--iterations", "0", "--workers",
              "1", "--no-progress"),),
    "compare": (("compare", "bags/e2_improved.mcap", "bags/e2_nr.mcap"),),
    "linearize": (("linearize", "--thrust", "50000"),),
}
RECOVER_SOURCE = "bags/e2_nr.mcap"  # recover: into a scratch folder
RUN_FILE_OPTIONS = ("--out", "--csv")  # run: keys that appear with these options
_OPERATING_POINT = "the steady fields (keys as in `steady`)"
FIELDS = {  # meaning of every key; an automatic list of sub-keys follows unless it says "keys"
    "steady": {
        "solver": "`improved`, `conventional` or `nr`",
        "converged": "true when the solver reached a steady state inside the maps, not past a "
                     "surge line, not overspeed (exit code 1 if not)",
        "residual": "NR: largest normalised residual; volumetric: relative state change over "
                    "the last 0.5 s",
        "reason": "why it did not converge ('' when it did)",
        "surge": "compressors past their surge line (then not converged: not a stable point)",
        "lean_limit": "true when the combustor fuel-air ratio is below its lean limit",
        "rich_limit": "true when the combustor fuel-air ratio is above its rich limit",
        "settle_time_s": "volumetric: model time run until settled, s",
        "nl_rpm": "low-shaft speed, rpm (null if not converged)",
        "nh_rpm": "high-shaft speed, rpm",
        "thrust_n": "net thrust, N",
        "gross_thrust_n": "gross thrust, N",
        "sfc_kg_per_n_h": "specific fuel consumption, kg/(N h)",
        "w2_kg_s": "engine inlet air flow W2, kg/s",
        "fuel_flow_kg_s": "main fuel flow, kg/s: the one asked for (also when not converged)",
        "nozzle_flow_kg_s": "nozzle flow W8, kg/s",
        "msv_opening": "mode selection valve opening, 1 open (double-bypass) .. 0 shut",
        "pressure_ratios": "total pressure ratio of each turbomachine (turbines: expansion)",
        "surge_margins": "surge margin of each compressor, fraction",
        "off_map": "components whose map look-up was clamped at the map edge (then not "
                   "converged)",
        "overspeed": "rotors above 105 % of design speed, with their % of design (then not "
                     "converged)",
        "nozzle_choked": "true when the nozzle throat is choked",
        "afterburner_fuel_flow_kg_s": "kg/s, afterburner fuel flow (0: dry)",
        "reheat_lit": "true when the afterburner flame burns (flame factor above 0)",
        "flame_factor": "0 ... 1, afterburner efficiency over its stable value (blow-out 0, "
                        "light-off 1)",
        "tt7_k": "K, afterburner exit (nozzle inlet) total temperature",
        "tt7_limit": "true when Tt7 is above the afterburner limit (2050 K)",
        "nozzle_throat_m2": "m^2, nozzle throat in use (the A8 command, opened with reheat)",
        "gross_thrust_coefficient": "Cfg, gross thrust over nozzle flow x the velocity of full "
                                    "expansion to p0",
        "bleeds_kg_s": "kg/s, the flows taken from the HPC exit (MODEL.md section 3.6): the "
                       "overboard customer bleed and the HPT NGV, HPT rotor and LPT cooling",
        "geometry": "the variable geometry in use (commanded or on its default schedule): "
                    "`cdfs_igv_angle_rad` CDFS guide vane angle (rad, positive closing), "
                    "`fvabi_area_m2` first-bypass inlet of the front mixer, `rvabi_area_m2` "
                    "bypass inlet of the rear mixer (m^2)",
        "components": "operating point of each rotating component: corrected flow kg/s, "
                      "pressure ratio, corrected speed rpm",
        "stations": "station states (labels: docs/MODEL.md), `ps_pa` where computed (mixer "
                    "inlets 13, 224, 6, 163)",
        "health": "health deltas in use, relative to the new engine (0 = new): "
                  "`<component>.efficiency` and `<component>.flow` of fan, cdfs, hpc, hpt, lpt",
        "inputs": "the inputs asked for, defaults filled in (A8, ALT: the engine's design)",
        "last_iterate": "only when not converged: the solver's last state, not an operating "
                        "point (keys as the top level)",
    },
    "run": {
        "solver": "solver of the run", "scenario": "scenario name", "step_s": "model step, s",
        "steps": "model steps run", "wall_s": "wall time of the run, s",
        "step_us_median": "median wall time of one model step, us",
        "failed_steps": "model steps that failed (the run holds the last good state and goes on)",
        "ok": "true when no step failed (exit code 1 if not)",
        "first_failure": "what the first failed step reported ('' if none)",
        "final": "the operating point at the end: " + _OPERATING_POINT,
        "mixer_ps_deviation_max_pct": "largest change of Ps13/Ps224 (`front`) and Ps163/Ps6 "
                                      "(`rear`) from the start, % (paper Fig. 12)",
        "csv": "with --csv: the CSV file written",
        "out": "with --out: the run file written, messages and bytes",
        "devices": "`none`, `ideal` or `modelled` (--devices; modelled by default when there "
                   "are faults)",
        "faults": "the fault lines injected: the scenario's fault table, then --fault",
        "sensed": "with devices and without --out: the sensed nL and Tt4 and their residuals "
                  "(the batch table's sensed columns)",
    },
    "bench": {
        "scenario": "scenario timed (E2 by default)",
        "nr": "`step_us`: median wall time of one model step, us, at `step_s`: its step, s",
        "conventional": "as `nr`", "improved": "as `nr`",
    },
    "tune": {
        "step_s": "model step tuned for, s",
        "volumes_m3": "tuned virtual volumes, m^3, by label",
        "J_untuned": "J (Eq. 20) of the reference volumes at this step",
        "J_tuned": "J of the tuned volumes",
        "cos_untuned": "cosine of each co-operating line (Eq. 19), reference volumes",
        "cos_tuned": "cosine of each co-operating line, tuned volumes",
        "wall_s": "tuning wall time, s", "run_wall_s": "wall time of one 10 s run, s",
        "evaluations": "model runs of the swarm", "particles": "swarm size",
        "iterations": "PSO iterations", "lag_weight_per_ms": "objective: J less this per ms "
        "of nL + nH lag", "seed": "random seed", "scenario": "scenario tuned on (E4)",
        "history": "best objective after each iteration",
        "lag_nl_ms_untuned": "nL lag at 50 % of the change against the benchmark, ms",
        "lag_nh_ms_untuned": "nH lag, ms", "lag_nl_ms_tuned": "nL lag, tuned, ms",
        "lag_nh_ms_tuned": "nH lag, tuned, ms",
        "nr_weight_per_pct": "objective: J less this per % of nL + nH RMSE against NR at 1 ms",
        "nr_rmse_pct_untuned": "nL + nH RMSE against NR at 1 ms, %, reference volumes",
        "nr_rmse_pct_tuned": "the same, tuned volumes",
        "objective_untuned": "PSO objective (J less the lag and NR weights), reference volumes",
        "objective_tuned": "PSO objective, tuned volumes",
    },
    "batch": {
        "study": "study name", "cases": "cases run (rows of the table)",
        "failed": "cases with a failed step or that could not start",
        "ok": "true when no case failed (exit code 1 if not)",
        "table": "the table written", "run_files": "run files kept",
        "runs_dir": "their folder ('' if none kept)",
        "workers": "worker processes (of the Dask cluster with --scheduler)",
        "scheduler": "the Dask scheduler address ('' for the local pool)",
        "wall_s": "wall time of the whole batch, s",
    },
    "compare": {
        "a": "file A: `path`, `solver`, `step_s`, `origin` (what its t = 0 is)",
        "b": "file B: as `a`",
        "time_origin": "what t = 0 is in each file",
        "common_times": "how the common model times are chosen",
        "common_interval_s": "[first, last] common model time, s",
        "settled_window_s": "length of the final window of `settled_max_rel_pct`, s",
        "state_time": "true with --state-time",
        "signals": "per signal: `rmse_pct`, `max_rel_pct`, `settled_max_rel_pct` of B against "
                   "A, `samples` compared, `times` (`shared`, `A` or `B`: which keys)",
        "mixer_ps_change_pct": "per file: largest change of the mixer Ps ratios, % (keys "
                               "`A`, `B`; each `front`, `rear`)",
        "J": "cosine of each co-operating line by component (Eq. 19), `total`: J (Eq. 20), "
             "`available`: the components both files have (null cosines and `reason` else)",
    },
    "recover": {
        "path": "the file read", "out": "the file written",
        "messages": "messages copied (each as it was)", "channels": "channels copied",
        "damaged_chunks": "damaged chunks skipped",
        "damage": "what was skipped, one text each (damaged chunks, a torn record, messages "
                  "on channels never defined)",
        "unknown_type_messages": "messages copied of a type not installed here (or without "
                                 "a ROS 2 schema)",
        "unknown_types": "those messages by type name",
        "undecodable_messages": "messages copied whose payload does not decode as its type",
        "undecodable_topics": "those messages by topic",
        "ok": "true when every message copied decodes as its type (exit code 1 if not)",
        "start_ns": "first log time copied, ns", "end_ns": "last log time copied, ns",
        "duration_s": "log time spanned, s", "bytes": "size of the file written",
    },
    "paper": {
        "quick": "true with --quick", "engine": "engine name",
        "engine_sha256": "sha256 of the engine file",
        "paper": "the paper's own numbers (keyed by experiment)",
        "E1": "steady sweep against NR (paper Table 1)",
        "E2": "E2 run files, plots, signals and J (Fig. 10/11)",
        "E3": "mixer Ps ratio change per solver, % (Fig. 12)",
        "E4": "adaptive-volume table rows (Table 3)",
        "E5": "SFC against A8 and ALT at constant thrust, and against thrust",
        "E6": "time per model step per solver (Table 2)",
        "ImV": "CLM_ImV against NR: `table` (fidelity per scenario), `loop_gain` (direct "
               "form of the collaborative update), `robustness` (grid counts per solver)",
        "checks": "the report's self-checks (keyed by text): value, ok",
        "ok": "true when every check passed (exit code 1 if not)",
        "wall_s": "wall time of the whole report, s",
    },
    "linearize": {
        "solver": "model linearised: `nr` (states nL, nH) or `improved` (also Pt and Tt of "
                  "the volumes II, III, V)",
        "thrust_target_n": "net thrust asked for with --thrust, N (null otherwise)",
        "trim": "the trim point: `mode`, `ambient` (p0_pa, t0_k, pt0_pa, tt0_k, v0_m_s), "
                "`solver`, `x0` states, `u0` inputs, `y0` outputs (keyed by name), "
                "`geometry` (the variable geometry in effect: `cdfs_igv_angle_rad`, "
                "`fvabi_area_m2`, `rvabi_area_m2`; an FVABI command above what the open "
                "second bypass leaves is held there, and `vce_sim linearize` says so in one "
                "stderr line), "
                "`trim_rates` (state rates there, about 0, in the states' units per s), "
                "`rel_step` (the central-difference step, relative)",
        "states": "`name` and `unit` of each state (rows of A and B, columns of A and C)",
        "inputs": "`name` and `unit` of each input (columns of B and D)",
        "outputs": "`name` and `unit` of each output (rows of C and D; surge margins as "
                   "fractions)",
        "a": "A, d(dx/dt)/dx, 1/s (list of rows)", "b": "B, d(dx/dt)/du",
        "c": "C, dy/dx", "d": "D, dy/du",
        "eigenvalues": "eigenvalues of A, [real, imaginary] 1/s",
        "stable": "true when every eigenvalue has a negative real part",
        "dc_gain": "steady gain -C A^-1 B + D (rows outputs, columns inputs)",
        "models": "with --sweep (instead of the keys above but `solver`): one object per fuel "
                  "flow with `trim`, `states` ... `dc_gain`",
        "npz": "the .npz written with --npz: arrays a, b, c, d, x0, u0, y0 (stacked on a "
               "first axis for a sweep), names and units",
    },
    "metadata": {
        "source": "`vce_sim run` (the live plant writes `node` instead)",
        "package_version": "vce_ros version", "solver": "solver", "step_s": "model step, s",
        "volumes_m3": "virtual volumes used, m^3 (JSON list)",
        "engine_path": "engine YAML", "engine_sha256": "its sha256",
        "engine_name": "its name", "scenario": "scenario name",
        "scenario_path": "scenario file", "scenario_sha256": "its sha256",
        "publish_rate_hz": "messages per second per topic",
        "published_stations": "station labels published (JSON list)",
        "devices": "`none`, `ideal` or `modelled`: the plant's actuators and sensors around "
                   "the model", "faults": "the fault lines injected (JSON list)",
        "clock": "`offline` (live plant: `wall` or `sim`)",
        "time_origin": "what log time 0 is", "started_utc": "when the run started (ISO 8601)",
    },
}


def _describe(value):
    if isinstance(value, dict) and value and all(isinstance(v, dict) for v in value.values()):
        inner = sorted({k for v in value.values() for k in v})
        return f"keyed by {', '.join(map(str, value))}; each: {', '.join(inner)}"
    if isinstance(value, dict):
        return "keys: " + ", ".join(map(str, value))
    return ""


def _meaning(note, value):
    """A key's note, with its sub-keys listed unless the note names them all or says "as"."""
    named = isinstance(value, dict) and all(f"`{k}`" in note for k in value)
    whole = named or "keys" in note or "keyed" in note or note.startswith("as `")
    auto = "" if whole else _describe(value)
    return f"{note}; {auto}" if auto else note


def _json_objects(command):
    objects = [vce_sim_json(*args) for args in JSON_CALLS.get(command, ())]
    if command == "run":
        with tempfile.TemporaryDirectory() as tmp:
            extra = (RUN_FILE_OPTIONS[0], f"{tmp}/run.mcap", RUN_FILE_OPTIONS[1], f"{tmp}/r.csv")
            objects.append(json.loads(captured(cli.main, ["vce_sim", *JSON_CALLS["run"][0],
                                                          *extra, "--json"])))
    if command == "steady":  # the shape of a result that did not converge
        objects.append(cli.not_converged(objects[0]))
    if command == "linearize":  # a sweep with its .npz: the keys only it gives
        with tempfile.TemporaryDirectory() as tmp:
            objects.append(json.loads(captured(cli.main, [
                "vce_sim", "linearize", "--sweep", "0.8,1.588", "--npz", f"{tmp}/m.npz",
                "--json"])))
    if command == "paper":
        objects.append(paper_report())
    if command == "batch":  # the table into a scratch folder
        with tempfile.TemporaryDirectory() as tmp:
            objects.append(json.loads(captured(cli.main, [
                "vce_sim", "batch", "config/studies/fan_wear.yaml", "--out", f"{tmp}/t.csv",
                "--workers", "2", "--json"])))
    if command == "recover":
        with tempfile.TemporaryDirectory() as tmp:
            objects.append(json.loads(captured(cli.main, ["vce_sim", "recover", RECOVER_SOURCE,
                                                          f"{tmp}/r.mcap", "--json"])))
    return objects


def json_fields(command):
    """Keys of ``vce_sim COMMAND --json`` (from real calls) with their meaning."""
    merged = {}
    for obj in _json_objects(command):
        for k, v in obj.items():
            merged.setdefault(k, v)
    notes = FIELDS[command]
    missing = [k for k in merged if k not in notes]
    if missing:
        raise KeyError(f"vce_sim {command} --json keys {missing} need a meaning in FIELDS "
                       "of scripts/update_docs.py")
    return table(("key", "meaning"), [(f"`{k}`", _meaning(notes[k], v))
                                      for k, v in merged.items()])


def metadata(_):
    """Keys of the metadata record of an offline run file, with their meaning."""
    meta, notes = offline_file()[0], FIELDS["metadata"]
    missing = [k for k in meta if k not in notes]
    if missing:
        raise KeyError(f"run-file metadata keys {missing} need a meaning in FIELDS of "
                       "scripts/update_docs.py")
    return table(("key", "meaning"), [(f"`{k}`", notes[k]) for k in meta])


KINDS = {"executables": executables, "usage": usage, "parameters": parameters,
         "topics": topics, "stations": stations, "design-point": design_point, "maps": maps,
         "volumes": volumes, "tuned-volumes": tuned_volumes, "scenarios": scenarios, "e1": e1,
         "paper": paper, "imv-fidelity": imv_fidelity, "controller": controller,
         "mcap-size": mcap_size, "json": json_fields, "metadata": metadata,
         "linear": linear_models, "health": health, "dataset": dataset, "studies": studies,
         "envelope": envelope_figures, "envelope-reheat": envelope_reheat,
         "reheat": reheat_figures, "modes": modes,
         "batch-columns": batch_columns, "fault-ranges": fault_ranges}


# --------------------------------------------------------------------------- rewriting

def render(name):
    """Body of block ``name`` (``kind`` or ``kind:argument``)."""
    kind, _, arg = name.partition(":")
    if kind not in KINDS:
        raise KeyError(f"unknown generated block {name!r}; kinds: {', '.join(KINDS)}")
    return KINDS[kind](arg).rstrip() + "\n"


def rewrite(text):
    """(new text, names of the blocks that changed)."""
    changed = []

    def one(m):
        body = render(m["name"])
        if body != m["body"]:
            changed.append(m["name"])
        return m.group(1) + body + m.group(4)
    return BLOCK.sub(one, text), changed


def main(argv=None):
    """Rewrite (or with --check only compare) the generated blocks; exit code."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 if a block is stale")
    args = p.parse_args(argv)
    stale = []
    for rel in FILES:
        path = ROOT / rel
        new, changed = rewrite(path.read_text())
        stale += [f"{rel}: {name}" for name in changed]
        if changed and not args.check:
            path.write_text(new)
    for line in stale:
        print(("stale " if args.check else "updated ") + line)
    return 1 if stale and args.check else 0


if __name__ == "__main__":
    sys.exit(main())
