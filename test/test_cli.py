"""vce_sim as a user runs it: JSON fields of INTERFACE.md, exit codes, bad input."""
import json
import subprocess
import sys

import pytest

CMD = [sys.executable, "-m", "vce_ros.tools.cli"]


def run(*args):
    proc = subprocess.run(CMD + list(args), capture_output=True, text=True, timeout=600)
    return proc.returncode, proc.stdout, proc.stderr


def test_steady_json_fields():
    code, out, _ = run("steady", "--solver", "nr", "--fuel-flow", "1.588", "--json")
    assert code == 0
    d = json.loads(out)
    for key in ("solver", "converged", "residual", "nl_rpm", "nh_rpm", "thrust_n",
                "sfc_kg_per_n_h", "w2_kg_s", "fuel_flow_kg_s", "nozzle_flow_kg_s", "stations"):
        assert key in d
    assert d["converged"] is True
    for label in ("2", "21", "13", "224", "3", "4", "6", "163", "65", "7", "8"):
        assert {"pt_pa", "tt_k", "w_kg_s"} <= set(d["stations"][label])
    for label in ("13", "224", "6", "163"):
        assert d["stations"][label]["ps_pa"] > 0
    # the mixers are balanced at a steady state
    s = d["stations"]
    assert abs(s["13"]["ps_pa"] / s["224"]["ps_pa"] - 1) < 1e-8
    assert abs(s["163"]["ps_pa"] / s["6"]["ps_pa"] - 1) < 1e-8
    assert abs(d["nozzle_flow_kg_s"] + d["bleeds_kg_s"]["customer"] - d["w2_kg_s"]
               - d["fuel_flow_kg_s"]) < 1e-8  # the customer bleed leaves overboard


def test_steady_bad_fuel_is_clear_error():
    code, out, _ = run("steady", "--fuel-flow", "-3", "--json")
    assert code == 2
    assert "fuel flow" in json.loads(out)["error"]


def test_run_json_fields():
    code, out, _ = run("run", "config/scenarios/e3_fuel_ramp.yaml", "--solver", "nr", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["steps"] == 240 and d["step_s"] == 0.025
    assert set(d["mixer_ps_deviation_max_pct"]) == {"front", "rear"}
    assert d["final"]["fuel_flow_kg_s"] == 1.588
    assert d["wall_s"] > 0 and d["step_us_median"] > 0


def test_bench_json_has_nr():
    code, out, _ = run("bench", "--repeats", "1", "--json")
    assert code == 0
    assert json.loads(out)["nr"]["step_us"] > 0


def test_component_operating_points_match_their_stations():
    code, out, _ = run("steady", "--solver", "nr", "--fuel-flow", "1.2", "--json")
    d = json.loads(out)
    s, c = d["stations"], d["components"]
    assert abs(c["fan"]["pr"] - s["21"]["pt_pa"] / s["2"]["pt_pa"]) < 1e-9
    assert abs(c["hpc"]["pr"] - s["3"]["pt_pa"] / s["25"]["pt_pa"]) < 1e-9
    assert abs(c["hpt"]["pr"] - s["4"]["pt_pa"] / s["42"]["pt_pa"]) < 1e-9
    wc2 = s["2"]["w_kg_s"] * (s["2"]["tt_k"] / 288.15) ** 0.5 / (s["2"]["pt_pa"] / 101325.0)
    assert abs(c["fan"]["wc_kg_s"] / wc2 - 1) < 1e-12
    assert abs(c["lpt"]["nc_rpm"] * (s["44"]["tt_k"] / 288.15) ** 0.5 - d["nl_rpm"]) < 1e-6


def test_missing_or_broken_files_are_clear_errors(tmp_path):
    code, out, err = run("run", str(tmp_path / "none.yaml"), "--json")
    assert code == 2 and "No such file" in json.loads(out)["error"] and "Traceback" not in err
    bad = tmp_path / "bad.yaml"
    bad.write_text("commands: [1,\n")
    code, out, _ = run("run", str(bad), "--json")
    assert code == 2 and "not a valid scenario: YAML" in json.loads(out)["error"]
    code, out, _ = run("tune", "--step", "0", "--json")
    assert code == 2 and "0.0001..0.1 s" in json.loads(out)["error"]


def test_steady_health_option_wears_the_engine_and_bad_ones_exit_2():
    code, out, _ = run("steady", "--solver", "nr", "--fuel-flow", "1.588", "--json")
    new = json.loads(out)
    code, out, _ = run("steady", "--solver", "nr", "--fuel-flow", "1.588", "--health",
                       "fan.efficiency=-0.02", "--health", "hpc.flow=-0.01", "--json")
    worn = json.loads(out)
    assert code == 0 and worn["health"]["fan.efficiency"] == -0.02
    assert worn["health"]["hpc.flow"] == -0.01 and worn["health"]["lpt.flow"] == 0.0
    assert worn["nl_rpm"] < new["nl_rpm"] and worn["thrust_n"] < new["thrust_n"]
    for item, words in (("fan.eff=-0.02", ["'fan.eff=-0.02'", "fan.efficiency"]),
                        ("fan.efficiency=-0.5", ["'-0.5'", "-0.2..0.05"]),
                        ("fan.efficiency", ["KEY=DELTA"])):
        code, out, err = run("steady", "--fuel-flow", "1.588", "--health", item)
        assert code == 2 and out == "" and len(err.strip().splitlines()) == 1, err
        assert all(w in err for w in words), err


def test_steady_takes_the_variable_geometry():
    """--cdfs-igv-angle and --rvabi-area hold the geometry there instead of its schedule.

    Single-bypass at 1.4 kg/s: the guide vanes closed by 0.1 rad from their schedule cut the
    CDFS flow; a bad angle is exit 2 with one line naming it and the range.
    """
    args = ("steady", "--solver", "nr", "--fuel-flow", "1.4", "--mode", "single_bypass",
            "--json")
    scheduled = json.loads(run(*args)[1])
    angle = scheduled["geometry"]["cdfs_igv_angle_rad"] + 0.1
    code, out, _ = run(*args, "--cdfs-igv-angle", str(angle))
    closed = json.loads(out)
    assert code == 0 and closed["converged"]
    assert closed["geometry"]["cdfs_igv_angle_rad"] == angle
    assert closed["stations"]["22"]["w_kg_s"] < scheduled["stations"]["22"]["w_kg_s"] - 0.1
    rvabi = 0.9 * scheduled["geometry"]["rvabi_area_m2"]
    code, out, _ = run(*args, "--rvabi-area", str(rvabi))
    assert code == 0 and json.loads(out)["geometry"]["rvabi_area_m2"] == rvabi
    code, out, err = run("steady", "--fuel-flow", "1.4", "--cdfs-igv-angle", "5")
    assert code == 2 and err.strip().count("\n") == 0
    assert "5.0 rad" in err and "allowed" in err


def test_steady_says_when_the_fvabi_command_is_capped():
    """Double-bypass: the FVABI is at most what the open second bypass leaves of the front mixer.

    A larger --fvabi-area is held at that (the point's geometry shows it) and stderr says so
    in one line naming both; single-bypass, with the second bypass shut, takes it as given.
    """
    code, out, _ = run("steady", "--solver", "nr", "--fuel-flow", "1.4", "--json")
    design = json.loads(out)["geometry"]["fvabi_area_m2"]
    area = 1.2 * design
    code, out, err = run("steady", "--solver", "nr", "--fuel-flow", "1.4", "--json",
                         "--fvabi-area", str(area))
    assert code == 0 and json.loads(out)["geometry"]["fvabi_area_m2"] == design
    assert err.strip().count("\n") == 0 and f"{area:g} m^2" in err and f"{design:.6g}" in err
    code, out, err = run("steady", "--solver", "nr", "--fuel-flow", "1.4", "--json",
                         "--mode", "single_bypass", "--fvabi-area", str(area))
    assert code == 0 and json.loads(out)["geometry"]["fvabi_area_m2"] == area and err == ""


def test_linearize_says_when_the_fvabi_command_is_capped():
    """The linear model's trim is at the FVABI in effect, the steady state's, and it says so."""
    _, out, _ = run("steady", "--solver", "nr", "--fuel-flow", "1.4", "--json")
    steady = json.loads(out)["geometry"]
    area = 1.2 * steady["fvabi_area_m2"]
    code, out, err = run("linearize", "--fuel-flow", "1.4", "--json", "--fvabi-area", str(area))
    assert code == 0 and json.loads(out)["trim"]["geometry"] == pytest.approx(steady, rel=1e-12)
    assert err.startswith("vce_sim linearize: --fvabi-area") and err.strip().count("\n") == 0
    code, out, err = run("linearize", "--sweep", "1.0,1.4", "--json", "--fvabi-area", str(area))
    assert code == 0 and err.strip().count("\n") == 0 and f"{area:g} m^2" in err
    code, _, err = run("linearize", "--fuel-flow", "1.4", "--json")
    assert code == 0 and err == ""
