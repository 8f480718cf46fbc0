"""Linear models (engine.tuning.linear, ``vce_sim linearize``) against the nonlinear model.

- a 1 % fuel step: the linear model's nL and Fn changes stay within 2 % of the nonlinear
  (CLM_NR at 1 ms) changes over the first 2 s, at the design fuel flow and at 50 % of it;
- the steady gain -C A^-1 B + D matches the change between two NR steady states;
- shape, names and units, a stable A, python-control's StateSpace with the same names;
- the CLM_ImV model (rotor and volume states): its 1 % fuel step against CLM_ImV at 0.1 ms,
  its slow modes and steady gains the NR model's;
- the thrust trim gives the thrust asked for;
- ``vce_sim linearize --json --npz`` round trip (a process, and a sweep through ``main``);
  bad input exits 2 with one line.
"""
import json
import subprocess
import sys

import numpy as np
import pytest

from vce_ros.engine.definition import load_engine
from vce_ros.engine.inputs import InputError
from vce_ros.engine.solvers.steady import Conditions
from vce_ros.engine.tuning import linear
from vce_ros.tools import cli

CMD = [sys.executable, "-m", "vce_ros.tools.cli", "linearize"]
ENGINE = load_engine()
DESIGN_FUEL = ENGINE.design_fuel_flow


@pytest.fixture(scope="module", params=[1.0, 0.5], ids=["design", "half_fuel"])
def trimmed(request):
    cond = Conditions(ENGINE, request.param * DESIGN_FUEL)
    return cond, linear.linearize(ENGINE, cond)


def test_linear_fuel_step_follows_the_nonlinear_model(trimmed):
    cond, model = trimmed
    check = linear.step_check(ENGINE, cond, model, "fuel_flow_kg_s", 0.01, 2.0, 0.001, "nr")
    assert check["nl_rpm"]["change"] > 10.0 and check["thrust_n"]["change"] > 200.0
    for name in ("nl_rpm", "thrust_n"):
        assert check[name]["error_pct"] < 2.0, (name, check[name])


def test_volume_model_follows_clm_imv_and_keeps_the_rotor_modes():
    cond = Conditions(ENGINE, DESIGN_FUEL)
    model = linear.linearize(ENGINE, cond, "improved")
    rotor = linear.linearize(ENGINE, cond, "nr")
    assert model.a.shape == (8, 8) and model.stable()
    assert [n for n, _ in model.states][2:4] == ["pt_ii_pa", "tt_ii_k"]
    slow = sorted(model.eigenvalues(), key=lambda z: abs(z.real))[:2]
    np.testing.assert_allclose(slow, rotor.eigenvalues(), rtol=0.02)
    assert min(model.eigenvalues().real) < -100.0  # the volume modes: a few ms
    np.testing.assert_allclose(model.dc_gain()[:3], rotor.dc_gain()[:3], rtol=1e-3)
    check = linear.step_check(ENGINE, cond, model, "fuel_flow_kg_s", 0.01, 2.0, 1e-4)
    for name in ("nl_rpm", "thrust_n"):
        assert check[name]["error_pct"] < 2.0, (name, check[name])


def test_steady_gain_matches_two_steady_states(trimmed):
    cond, model = trimmed
    fuel = cond.u[0]
    delta = 1e-3 * fuel
    thrust = [linear.steady_thrust(ENGINE, Conditions(ENGINE, fuel), fuel + s * delta)
              for s in (1.0, -1.0)]
    gain = (thrust[0] - thrust[1]) / (2 * delta)
    assert model.dc_gain()[2, 0] == pytest.approx(gain, rel=2e-3)


def test_shape_names_and_a_stable_trim(trimmed):
    _, model = trimmed
    assert model.a.shape == (2, 2) and model.b.shape == (2, 3)
    assert model.c.shape == (8, 2) and model.d.shape == (8, 3)
    assert [n for n, _ in model.states] == ["nl_rpm", "nh_rpm"]
    assert [n for n, _ in model.inputs] == ["fuel_flow_kg_s", "nozzle_area_m2",
                                            "lpt_guide_area_m2"]
    assert dict(model.outputs)["thrust_n"] == "N"
    np.testing.assert_allclose(model.c[:2], np.eye(2), atol=1e-6)
    np.testing.assert_allclose(model.d[:2], 0.0, atol=1e-6)
    assert model.stable() and np.all(model.eigenvalues().real < -1.0)
    assert model.b[0, 0] > 0 and model.b[1, 0] > 0  # more fuel accelerates both rotors
    ss = model.to_statespace()
    assert ss.input_labels == [n for n, _ in model.inputs]
    assert ss.output_labels[2] == "thrust_n"
    np.testing.assert_allclose(ss.A, model.a)


def test_thrust_trim_gives_the_thrust():
    cond = Conditions(ENGINE, DESIGN_FUEL)
    fuel = linear.fuel_for_thrust(ENGINE, cond, 50000.0)
    assert 0.5 * DESIGN_FUEL < fuel < DESIGN_FUEL
    assert linear.steady_thrust(ENGINE, Conditions(ENGINE, fuel), fuel) == pytest.approx(
        50000.0, rel=1e-8)
    model = linear.linearize(ENGINE, cond)
    assert model.trim["y0"]["thrust_n"] == pytest.approx(50000.0, rel=1e-8)
    with pytest.raises(InputError, match="not reached"):
        linear.fuel_for_thrust(ENGINE, cond, 200000.0)


def test_cli_json_and_npz_round_trip(tmp_path, capsys):
    one, sweep = tmp_path / "one.npz", tmp_path / "sweep.npz"
    proc = subprocess.run(CMD + ["--fuel-flow", "1.2", "--json", "--npz", str(one)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    data = np.load(one)
    np.testing.assert_array_equal(data["a"], np.array(out["a"]))
    np.testing.assert_array_equal(data["d"], np.array(out["d"]))
    assert list(data["outputs"]) == [o["name"] for o in out["outputs"]]
    assert out["trim"]["u0"]["fuel_flow_kg_s"] == 1.2 and out["stable"] is True
    assert cli.main(["linearize", "--sweep", "0.8,1.2,1.588", "--npz", str(sweep),
                     "--json"]) == 0
    models = json.loads(capsys.readouterr().out)["models"]
    data = np.load(sweep)
    assert data["a"].shape == (3, 2, 2) and data["c"].shape == (3, 8, 2)
    np.testing.assert_array_equal(data["b"][1], np.array(models[1]["b"]))
    np.testing.assert_array_equal(data["u0"][:, 0], [0.8, 1.2, 1.588])


@pytest.mark.parametrize("args,words", [
    (["--fuel-flow", "-1"], "fuel flow -1.0 kg/s is outside"),
    (["--thrust", "2e5"], "thrust 200000 N is not reached"),
    (["--sweep", "0.6,x"], "sweep '0.6,x'"),
    (["--fuel-flow", "1.2", "--mach", "9"], "Mach"),
    (["--fuel-flow", "1.2", "--npz", "no_such_folder/sub/m.npz"], "no_such_folder")])
def test_bad_input_exits_2_with_one_line(args, words, capsys):
    assert cli.main(["linearize", *args]) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert out == "" and len(lines) == 1 and words in lines[0], err
