"""``vce_sim paper``: the experiments E1-E6 rerun, self-checked.

CI reruns them on the reduced budget (``--quick``); the full report is the repository's
``docs/paper``, made by the README's ``vce_sim paper`` command (about a minute), and checked
here to be this code's (its ``made_with`` fingerprints) and to have passed every check.
"""
import copy
import json
import pathlib
import subprocess
import sys

from vce_ros.engine.definition import load_engine
from vce_ros.tools import paper_made_with

CLI = [sys.executable, "-m", "vce_ros.tools.cli"]
REPORT = pathlib.Path(__file__).resolve().parents[1] / "docs" / "paper" / "report.json"


def test_paper_quick(tmp_path):
    out_dir = tmp_path / "paper"
    proc = subprocess.run(CLI + ["paper", str(out_dir), "--quick", "--json"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    rep = json.loads(proc.stdout)
    assert rep["ok"] and rep["quick"]
    assert paper_made_with.staleness(rep, load_engine()) == []  # made by this code
    assert all(c["ok"] for c in rep["checks"].values()) and len(rep["checks"]) == 5
    assert rep["E1"]["improved"]["max_rel"] <= 5e-6
    assert max(rep["E3"]["improved"].values()) <= 0.01
    # the conventional model leaves the mixers unbalanced during the ramp (paper Fig. 12)
    assert rep["E3"]["conventional"]["front"] > 10 * max(*rep["E3"]["improved"].values(), 1e-3)
    # the paper's measure read as the balance: CLM_V's front/rear shape is the paper's
    conv, paper = rep["E3"]["conventional"], rep["paper"]["E3"]["conventional"]
    assert 0.7 < (conv["front"] / conv["rear"]) / (paper[0] / paper[1]) < 1.4
    # read as the steepest step, NR's would be far above the paper's 0.09 % at 25 ms
    steps = rep["E3_step_change"]
    assert min(steps["nr"].values()) > 3 * max(paper_nr := rep["paper"]["E3"]["nr"]), paper_nr
    assert all(0.0 < v < 5.0 for s in steps.values() for v in s.values())  # a ramp, no jumps
    for solver in ("nr", "conventional", "improved"):
        assert rep["E6"][solver]["step_us"] > 0
    for setting in ("project", "paper"):  # E4 in both settings, each from its own table
        e4 = rep["E4"][setting]
        assert e4["available"] and e4["rows"][0]["step_s"] == 0.001
    paper_e4 = rep["E4"]["paper"]
    assert paper_e4["update"] == "explicit Euler" and paper_e4["lag_weight"] == 0.0
    assert all(r["J_tuned"] > r["J_untuned"] for r in paper_e4["rows"][1:])
    for key in ("A8", "ALT"):
        assert all(p["sfc_kg_per_n_h"] > 0 for p in rep["E5"][key])
    names = {p.name for p in out_dir.iterdir()}
    assert {"report.md", "report.json", "fig10_time_histories.png", "fan_cooperating_line.png",
            "mixer_ratios.png", "e5_sfc_constant_thrust.png",
            "fig5_e4_steps_untuned_paper.png", "fig13_14_e4_tuned_project.png"} <= names
    text = (out_dir / "report.md").read_text()
    assert "Table 1" in text and "PASS" in text and "FAIL" not in text
    assert "### Project setting" in text and "### Paper setting" in text
    assert json.loads((out_dir / "report.json").read_text())["ok"] is True


def test_the_repositorys_full_report_is_this_codes_and_passed_every_check():
    """docs/paper (``vce_sim paper docs/paper --overwrite``): current, full, every check passed.

    Regenerate it when the test names a stale fingerprint (the engine, the model code, the
    report's code or a tuned table changed).
    """
    rep = json.loads(REPORT.read_text())
    assert paper_made_with.staleness(rep, load_engine()) == [], \
        "docs/paper is stale: run vce_sim paper docs/paper --overwrite"
    assert rep["quick"] is False and rep["ok"] is True
    assert len(rep["checks"]) == 5 and all(c["ok"] for c in rep["checks"].values())
    grid = rep["ImV"]["robustness"]  # the full grid: steps between every two trims, ...
    per = grid["per_solver"]
    assert sum(per[s]["cases"] for s in ("nr", "conventional", "improved")) > 500
    assert per["improved"]["failed_steps"] == per["nr"]["failed_steps"] == 0
    assert grid["non_finite_outputs"] == 0


def test_a_report_of_other_code_or_tables_is_stale():
    rep = json.loads(REPORT.read_text())
    for key in ("model_code_sha256", "report_code_sha256", "table_paper_sha256"):
        other = copy.deepcopy(rep)
        other["made_with"][key] = "0" * 64
        assert [text.split()[0] for text in paper_made_with.staleness(other, load_engine())] \
            == [key]
    del rep["made_with"]
    assert paper_made_with.staleness(rep, load_engine())[0].startswith("no made_with")
