"""One place for each shared name: the literals that used to be copied appear only there.

Names and ranges in ``engine/vocabulary.py``, the topics' QoS profile in ``runs/qos.py``.
"""
import pathlib
import re

import pytest

from vce_ros.engine import vocabulary
from vce_ros.engine.thermo.atmosphere import AMBIENT

ROOT = pathlib.Path(__file__).resolve().parents[1]
# literal -> the files (relative to the repository) allowed to hold it
ONCE = {
    '"improved", "conventional", "nr"': {"vce_ros/engine/vocabulary.py"},
    '"fan", "cdfs", "hpc", "hpt", "lpt"': {"vce_ros/engine/vocabulary.py"},
    '"I_s", "I_d", "II", "III", "IV", "V"': {"vce_ros/engine/vocabulary.py"},
    '"fuel_flow", "nozzle_area", "lpt_guide_area"': {"vce_ros/engine/vocabulary.py"},
    '"improved": 0.001': {"vce_ros/engine/vocabulary.py"},
    '"single_bypass", "double_bypass"': set(),
    "288.15": {"vce_ros/engine/vocabulary.py", "vce_ros/engine/thermo/atmosphere.py"},
    "101325": {"vce_ros/engine/vocabulary.py", "vce_ros/engine/thermo/atmosphere.py"},
    "QoSHistoryPolicy.KEEP_LAST, depth=10": {"vce_ros/runs/qos.py"},
    '"double_bypass", 0.0': set(),
    '"2", "22", "25", "41", "44"': {"vce_ros/engine/vocabulary.py"},  # component inlets
}


def _sources():
    for folder in ("vce_ros", "scripts"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            yield path.relative_to(ROOT).as_posix(), path.read_text()


@pytest.mark.parametrize("literal", sorted(ONCE))
def test_shared_literal_is_written_in_one_place(literal):
    holders = {name for name, text in _sources() if literal in text}
    assert holders <= ONCE[literal], sorted(holders - ONCE[literal])


def test_vocabulary_is_consistent():
    assert set(vocabulary.DEFAULT_STEP) == set(vocabulary.SOLVERS) == set(vocabulary.MAX_STEP_S)
    assert all(vocabulary.STEP_RANGE_S[0] <= s <= vocabulary.MAX_STEP_S[k]
               for k, s in vocabulary.DEFAULT_STEP.items())
    assert vocabulary.COMMANDS == (vocabulary.NUMERIC_COMMANDS + ("mode",)
                                   + vocabulary.AMBIENT_COMMANDS + vocabulary.REHEAT_COMMANDS
                                   + vocabulary.GEOMETRY_COMMANDS)
    assert set(vocabulary.AMBIENT_COMMANDS) == set(AMBIENT)
    assert sorted(vocabulary.MODES.values()) == [0.0, 1.0]


def test_station_and_aux_constants_are_their_tables_rows():
    """The kernels' named indices are their tables' rows, each once.

    ``S<label>`` is the row of that label in ``STATIONS``; the ``A_*`` constants are one
    each of the rows of ``AUX``; the state indices are IntEnums numbered from 0 on.
    """
    from vce_ros.engine.solvers import collaborative, flowpath, nr, volumetric
    stations = {n: v for n, v in vars(flowpath).items() if re.fullmatch(r"S\d+", n)}
    assert stations == {"S" + label: i for i, label in enumerate(flowpath.STATIONS)}
    aux = sorted(v for n, v in vars(flowpath).items() if n.startswith("A_") and n != "A_"
                 and isinstance(v, int) and not n.startswith("AMB_"))
    assert aux == list(range(len(flowpath.AUX)))
    for enum in (collaborative.X, nr.XN, volumetric.XV):
        assert [int(m) for m in enum] == list(range(len(enum)))
