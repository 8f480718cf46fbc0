"""The design-point memo: a recalled design point is the computed one, to the last bit.

Any change to what it is computed from (a figure, a map, the engine code) computes it again.
"""
import os
import shutil

import numpy as np
import pytest
import yaml

from vce_ros.engine import design_memo
from vce_ros.engine.definition import DEFAULT_ENGINE, load_engine


@pytest.fixture
def memo(tmp_path, monkeypatch):
    """The memo in a folder of this test's own; its entries' paths."""
    folder = tmp_path / "memo"
    monkeypatch.setattr(design_memo, "_folders", lambda: (str(folder),))
    return lambda: sorted(folder.glob("*.json"))


def _same_design(a, b):
    """Whether two engines carry bit-identical design points, parameters and map scales."""
    return (a.prm == b.prm and np.array_equal(a.scales, b.scales)
            and np.array_equal(a.new_scales, b.new_scales)
            and a.design.stations == b.design.stations
            and all(np.array_equal(x, y) for x, y in zip(a.design, b.design)))


def _engine_copy(tmp_path, change=None):
    """A copy of the default engine file (maps by absolute path) with ``change(doc)`` made."""
    doc = yaml.safe_load(open(DEFAULT_ENGINE).read())
    doc["maps"] = {c: os.path.join(os.path.dirname(DEFAULT_ENGINE), m)
                   for c, m in doc["maps"].items()}
    if change:
        change(doc)
    path = tmp_path / f"e{len(list(tmp_path.glob('e*.yaml')))}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return str(path)


def test_a_recalled_design_point_is_the_computed_one(memo):
    computed = load_engine()
    assert len(memo()) == 1
    entry = memo()[0]
    stamp = entry.stat().st_mtime_ns
    recalled = load_engine()
    assert entry.stat().st_mtime_ns == stamp  # read, not written again
    assert _same_design(computed, recalled)
    assert computed.design.thrust > 0.0 and computed.prm.a8_design > 0.0


def test_a_changed_figure_or_map_is_computed_again(memo, tmp_path):
    base = load_engine(_engine_copy(tmp_path))
    more_fuel = load_engine(_engine_copy(
        tmp_path, lambda d: d["design"].update(fuel_flow_kg_s=d["design"]["fuel_flow_kg_s"]
                                               * 1.02)))
    assert len(memo()) == 2
    assert more_fuel.design.thrust > base.design.thrust  # a hotter design point: more thrust
    maps = tmp_path / "maps"
    shutil.copytree(os.path.join(os.path.dirname(DEFAULT_ENGINE), "..", "maps"), maps)
    fan = maps / "fan.map"
    fan.write_text(fan.read_text() + "\n")  # the same numbers, another file: another key
    load_engine(_engine_copy(tmp_path, lambda d: d["maps"].update(fan=str(fan))))
    assert len(memo()) == 3


@pytest.mark.parametrize("text", ["", "{not json", '{"cycle": {}, "scales": []}',
                                  '{"cycle": {"st": {"2": [1, 2]}, "powers": [1, 2]}, '
                                  '"scales": [[1, 2, 3, 4, 5]]}', "[1, 2]"])
def test_a_malformed_entry_is_computed_again_and_rewritten(memo, text):
    computed = load_engine()
    memo()[0].write_text(text)
    again = load_engine()
    assert _same_design(computed, again)
    assert memo()[0].read_text() != text


def test_without_a_folder_that_can_be_written_the_memo_is_off(tmp_path, monkeypatch):
    blocked = tmp_path / "file"
    blocked.write_text("a file where the folder would be")
    monkeypatch.setattr(design_memo, "_folders", lambda: (str(blocked / "memo"),
                                                          str(tmp_path / "user")))
    first = load_engine()
    assert [p.suffix for p in (tmp_path / "user").iterdir()] == [".json"]  # the next one
    monkeypatch.setattr(design_memo, "_folders", lambda: (str(blocked / "memo"),))
    assert _same_design(first, load_engine())  # none: computed each time
    assert not list(tmp_path.glob("**/*.tmp"))


def test_a_change_of_engine_code_changes_the_key(tmp_path, monkeypatch):
    copy = tmp_path / "engine"
    shutil.copytree(design_memo.ENGINE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(design_memo, "ENGINE_DIR", str(copy))
    digest = design_memo.code_digest.__wrapped__
    before = digest()
    (copy / "__pycache__").mkdir()
    (copy / "__pycache__" / "x.py").write_text("a = 1\n")  # compiled caches do not count
    assert digest() == before
    gas = copy / "thermo" / "gas.py"
    gas.write_text(gas.read_text() + "\n# one more line\n")
    assert digest() != before
