"""Generated input files for every file kind, and the property their shared loaders must keep.

Used by ``test_fuzz_inputs.py`` (bounded, in CI) and ``scripts/fuzz_inputs.py`` (>= 10,000).
``STRATEGIES[kind]`` (hypothesis) draws the bytes of one file: random documents, a valid base
file with values replaced or keys deleted, or its text or bytes cut and garbled.
``outcome(kind, path)`` runs the real loaders of that kind on the file and returns
``("accepted", "")`` or ``("rejected", message)``; anything but ``InputError`` with a
non-empty one-line message of at most ``MAX_MESSAGE`` characters propagates (a failure).
"""
from __future__ import annotations

import copy
import functools
import os
import pathlib
import tempfile

import yaml
from hypothesis import HealthCheck, Phase, settings
from hypothesis import strategies as st
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String

from vce_ros.engine.definition import DEFAULT_ENGINE, load_engine
from vce_ros.engine.inputs import MAX_MESSAGE, InputError
from vce_ros.engine.maps.tables import read_map
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.tuning.adaptive import TABLE_PATH, load_table
from vce_ros.runs.command_table import CommandTable
from vce_ros.runs.runlog import RunLog
from vce_ros.runs.playlist import load_playlist
from vce_ros.runs.runfile import recover
from vce_ros.tools.compare import RunFile

ROOT = pathlib.Path(__file__).resolve().parents[1]
KINDS = ("engine", "map", "scenario", "volumes", "run")
QOS = QoSProfile(depth=10)


@functools.cache
def engine():
    """The packaged engine (the command ranges scenarios are checked against)."""
    return load_engine()


def _read_run(path):
    """Every run-file reader (commands_from, vce_replay, vce_sim compare, recover) on a file."""
    errors = []
    for read in (CommandTable.from_run_file, lambda p: load_playlist(p, "all"), RunFile,
                 lambda p: recover(p, overwrite=True)):  # each example: the same OUT
        try:
            read(path)
        except InputError as exc:
            errors.append(exc)
    if errors:
        raise errors[0]


LOADERS = {"engine": load_engine, "map": read_map,
           "scenario": lambda p: Scenario.load(p, engine()), "volumes": load_table,
           "run": _read_run}


def outcome(kind, path):
    """("accepted", "") or ("rejected", message) of the loaders of ``kind`` on ``path``."""
    try:
        LOADERS[kind](path)
    except InputError as exc:
        text = str(exc)
        assert text and "\n" not in text and len(text) <= MAX_MESSAGE, repr(text[:200])
        return "rejected", text
    return "accepted", ""


def fuzz_settings(examples, seed_fixed=True):
    """Hypothesis settings of a fuzz run: ``examples`` cases, no shrinking, no database."""
    return settings(max_examples=examples, deadline=None, database=None,
                    derandomize=seed_fixed, phases=(Phase.generate,),
                    suppress_health_check=list(HealthCheck))


# ---------------------------------------------------------------- base files

def engine_doc():
    """The packaged engine YAML as a dict, its map paths made absolute."""
    doc = yaml.safe_load(pathlib.Path(DEFAULT_ENGINE).read_text())
    base = pathlib.Path(DEFAULT_ENGINE).parent
    doc["maps"] = {k: str((base / v).resolve()) for k, v in doc["maps"].items()}
    return doc


def scenario_doc():
    """A small valid scenario with every command table."""
    return {"name": "fuzz", "duration_s": 0.5, "mode": "double_bypass",
            "ambient": {"altitude_m": 0.0, "mach": 0.0, "isa_deviation_k": 0.0},
            "commands": {"fuel_flow": [[0.0, 1.588], [0.2, 1.2]],
                         "nozzle_area": [[0.0, 0.1746]], "lpt_guide_area": [[0.0, 1.0]],
                         "mode": [[0.3, "single_bypass"]]}}


def volumes_doc():
    """The packaged tuned volumes table (two rows)."""
    doc = yaml.safe_load(pathlib.Path(TABLE_PATH).read_text())
    return {"labels": doc["labels"], "rows": doc["rows"][:2]}


MAP_TEXTS = tuple((ROOT / "config" / "maps" / f"{n}.map").read_text() for n in ("fan", "hpt"))
DOCS = {"engine": engine_doc(), "scenario": scenario_doc(), "volumes": volumes_doc()}
# messages of a small run file: (topic, type name, payload)
GOOD_MESSAGES = (
    ("/vce/cmd/fuel_flow", "std_msgs/msg/Float64", serialize_message(Float64(data=1.2))),
    ("/vce/cmd/mode", "std_msgs/msg/String", serialize_message(String(data="single_bypass"))),
    ("/vce/rotor/low_speed", "sensor_msgs/msg/JointState",
     serialize_message(JointState(name=["low_shaft"], velocity=[800.0]))),
)
MESSAGE_TYPES = ("std_msgs/msg/Float64", "std_msgs/msg/String", "sensor_msgs/msg/JointState")


def run_file_bytes(messages):
    """The bytes of a run file (RunLog) holding ``messages``: (topic, type name, payload)."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "run.mcap")
        types = {}
        with RunLog(path, {"clock": "offline"}) as log:
            for i, (topic, type_name, data) in enumerate(messages):
                if types.setdefault(topic, type_name) != type_name:
                    topic = f"{topic}_{i}"  # one type per topic, as a writer keeps it
                log.add_channel(topic, type_name, lambda: "float64 data", {})
                log.write_serialized(topic, data, (i + 1) * 10_000_000)
        return pathlib.Path(path).read_bytes()


# ---------------------------------------------------------------- strategies

SPECIAL_TEXTS = ("double_bypass", "single_bypass", ".nan", "-.inf", "1e999", "", "x" * 300,
                 "!!python/object:os.system", "../maps/fan.map", "/etc/passwd")
scalars = st.one_of(
    st.none(), st.booleans(), st.integers(min_value=-10**30, max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
    st.sampled_from(SPECIAL_TEXTS), st.sampled_from((0, 1, -1, 0.5, 1e-9, 1e9, 1e308)))
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=4)),
    max_leaves=8)


def _dump(doc):
    return yaml.safe_dump(doc, allow_unicode=True).encode("utf-8", "surrogatepass")


@st.composite
def mutated_doc(draw, base):
    """``base`` (a YAML document) with one to four values replaced, scaled, deleted or added."""
    doc = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 4))):
        parent, key, node = None, None, doc
        while isinstance(node, (dict, list)) and node and draw(st.integers(0, 3)):
            key = draw(st.sampled_from(list(node) if isinstance(node, dict)
                                       else list(range(len(node)))))
            parent, node = node, node[key]
        if parent is None:
            continue
        op = draw(st.sampled_from(("replace", "delete", "add", "scale", "scale")))
        if op == "scale" and isinstance(node, (int, float)) and not isinstance(node, bool):
            parent[key] = node * draw(st.sampled_from(SCALES))
        elif op == "delete":
            del parent[key]
        elif op == "add" and isinstance(parent, dict):
            parent[draw(st.text(max_size=8))] = draw(values)
        else:
            parent[key] = draw(values)
    return _dump(doc)


SCALES = (0.0, 0.3, 0.8, 0.95, 1.05, 1.3, 3.0, 30.0, -1.0)
GARBAGE = (b"\x00", b"\xff", b":", b"- ", b"[", b"]", b"{", b"}", b"\n", b"\t", b"'", b'"',
           b"&a ", b"*a", b"!!python/object:os.system ", b"%YAML 9.9\n", b"nan", b"-1e999",
           b"#", b"---\n", b"1" * 40)


@st.composite
def mutated_bytes(draw, base):
    """``base`` with one to three edits: cut, bytes flipped, garbage inserted, a span repeated."""
    data = bytearray(base)
    for _ in range(draw(st.integers(1, 3))):
        i = draw(st.integers(0, len(data)))
        op = draw(st.sampled_from(("cut", "flip", "insert", "repeat", "delete")))
        if op == "cut":
            del data[i:]
        elif op == "flip" and i < len(data):
            data[i] ^= draw(st.integers(1, 255))
        elif op == "insert":
            data[i:i] = draw(st.sampled_from(GARBAGE) | st.binary(max_size=8))
        elif op == "repeat":
            data[i:i] = data[i:i + draw(st.integers(1, 64))]
        else:
            del data[i:i + draw(st.integers(1, 64))]
    return bytes(data)


def _yaml_kind(base_text, doc):
    return st.one_of(
        values.map(_dump), mutated_doc(doc), mutated_bytes(base_text),
        st.binary(max_size=200), st.text(max_size=200).map(lambda t: t.encode("utf-8", "replace")))


messages = st.lists(st.one_of(
    st.sampled_from(GOOD_MESSAGES),
    st.tuples(st.sampled_from([m[0] for m in GOOD_MESSAGES] + ["/vce/thrust", "/x"]),
              st.sampled_from(list(MESSAGE_TYPES) + ["no_such/msg/Type", "os/path/join", ""]),
              st.binary(max_size=24))), min_size=0, max_size=6)
GOOD_RUN = run_file_bytes(GOOD_MESSAGES)

STRATEGIES = {
    "engine": _yaml_kind(_dump(DOCS["engine"]), DOCS["engine"]),
    "scenario": _yaml_kind(_dump(DOCS["scenario"]), DOCS["scenario"]),
    "volumes": _yaml_kind(_dump(DOCS["volumes"]), DOCS["volumes"]),
    "map": st.one_of(st.sampled_from(MAP_TEXTS).map(str.encode).flatmap(mutated_bytes),
                     st.binary(max_size=200)),
    "run": st.one_of(messages.map(run_file_bytes), mutated_bytes(GOOD_RUN),
                     messages.map(run_file_bytes).flatmap(mutated_bytes),
                     st.binary(max_size=200)),
}
