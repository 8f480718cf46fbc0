"""The interface sections: executables, ``--help``, node parameters, topics, stations, run files.

Kinds ``executables``, ``usage``, ``parameters``, ``topics``, ``stations``, ``mcap-size``.
"""
import importlib
import re

from vce_ros.devices import sensors
from vce_ros.docgen.common import (captured, code, console_scripts, design_record, entry_point,
                                   executable_module, g, msg_type, offline_file, table)
from vce_ros.engine import vocabulary
from vce_ros.engine.solvers.flowpath import STATIONS
from vce_ros.engine.solvers.steady import MIXER_INLETS
from vce_ros.nodes import live_view
from vce_ros.nodes import parameters as plant_params
from vce_ros.nodes import speed_controller as controller_node
from vce_ros.plant import param_table
from vce_ros.runs import outputs


def executables(_):
    """Console scripts of setup.py with the summary their --help starts with."""
    rows = []
    for prog in console_scripts():
        mod = importlib.import_module(executable_module(prog))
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
            "vce_speed_controller": controller_node.parameter_rows,
            "vce_live_view": live_view.CLI.rows}[prog]()
    return table(("parameter", "default", "allowed", "meaning"),
                 [(f"`{r.name}`", f"`{r.default}`", r.allowed, r.description) for r in rows])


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
        raise KeyError(f"topic {topic!r} has no unit in TOPIC_UNITS of {__name__}")
    return TOPIC_UNITS[key]


def _pattern(topic):
    topic = re.sub(r"^stations/s[^/]+/", "stations/s<label>/", topic)
    return re.sub(r"^components/[^/]+/", "components/<component>/", topic)


def topics(kind):
    """Command or output topics of vce_plant, relative to its namespace."""
    if kind == "commands":
        units = dict(param_table.COMMAND_UNITS,
                     mode="one of " + ", ".join(f"`{m}`" for m in vocabulary.MODES))
        return table(("topic", "type", "unit"), [(f"`{t}`", msg_type(c), units[t[4:]])
                                                  for t, c in outputs.COMMAND_TOPICS.items()])
    if kind == "devices":
        return _device_topics()
    rows = {}
    for topic, cls in outputs.output_topics(param_table.STATION_LABELS).items():
        rows.setdefault(_pattern(topic), (msg_type(cls), _unit(topic)))
    notes = {"stations/s<label>/static_pressure": " (" + ", ".join(MIXER_INLETS) + ")",
             "components/<component>/operating_point": " (" + ", ".join(outputs.COMPONENTS)
             + ")"}
    return table(("topic", "type", "unit and field"),
                 [(f"`{p}`", t, u + notes.get(p, "")) for p, (t, u) in rows.items()])


def _device_topics():
    """The actuator and sensed topics of vce_plant, with the sensor kind of each."""
    kinds = {outputs.SENSED + t: k for t, k, _ in sensors.channels(param_table.STATION_LABELS)}
    rows = {}
    for topic, cls in outputs.device_topics(param_table.STATION_LABELS).items():
        if topic in kinds:
            true = _pattern(topic[len(outputs.SENSED):])
            name, what = outputs.SENSED + true, f"as `{true}`, through a `{kinds[topic]}` sensor"
        else:
            unit = param_table.COMMAND_UNITS[topic.rsplit("/", 1)[-1]]
            name, what = topic, ("`vector.x` actuator position, `.y` its demand (the accepted "
                                 f"command), {unit}")
        rows.setdefault(name, (msg_type(cls), what))
    return table(("topic", "type", "unit and field"),
                 [(f"`{n}`", t, w) for n, (t, w) in rows.items()])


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
        raise KeyError(f"stations {missing} have no place in STATION_PLACES of {__name__}")
    return table(("label", "where", "Pt kPa", "Tt K", "W kg/s", "Ps kPa"), [
        (f"`{s}`", STATION_PLACES[s], g(st[s]["pt_pa"] / 1e3), f"{st[s]['tt_k']:.1f}",
         g(st[s]["w_kg_s"]), g(st[s]["ps_pa"] / 1e3) if "ps_pa" in st[s] else "")
        for s in STATION_PLACES])  # in flow order


def mcap_size(_):
    """Size of a run file per minute of model time (offline E2, the plant's layout)."""
    _, size, duration = offline_file()
    return (f"A run file of all default topics at 100 Hz (`vce_sim run "
            f"config/scenarios/e2_fuel_cut.yaml --out FILE`, the live plant's layout) takes "
            f"{size / duration * 60 / 1e6:.1f} MB per minute of model time.")
