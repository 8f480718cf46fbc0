"""``vce_sim paper --quick``: the experiments E1-E6 rerun on a reduced budget, self-checked."""
import json
import subprocess
import sys

CLI = [sys.executable, "-m", "vce_ros.tools.cli"]


def test_paper_quick(tmp_path):
    out_dir = tmp_path / "paper"
    proc = subprocess.run(CLI + ["paper", str(out_dir), "--quick", "--json"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    rep = json.loads(proc.stdout)
    assert rep["ok"] and rep["quick"]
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
