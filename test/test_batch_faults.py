"""Faults offline: a batch over sensor fault kinds, and ``vce_sim run`` with a fault table.

The study runs the four sensor fault kinds on the Tt4 thermocouple and the nL pick-up
(modelled devices: lags, seeded noise, quantisation) on a short fuel cut, on the local
pool and on a two-worker Dask ``LocalCluster``: the same table. Against the fault-free case
(same noise draws): a bias shifts the final residual by the bias and the mean by the bias
times the share of the run it acts; a drift grows the residual at its rate; a stuck channel
holds the value the fault-free run sensed at the onset (read from that case's kept run
file); a dropout leaves the share of instants it lasts without a value. The true columns
do not move; a stuck fuel valve does move them (the fuel cut never reaches the engine).
"""
import csv
import json
import math

import pytest
import yaml

from ros_helpers import bag_series
from vce_ros.engine.inputs import InputError
from vce_ros.tools.batch import COLUMNS, FACTOR_COLUMNS, FINAL, run_batch
from vce_ros.tools.batch_faults import SENSED_COLUMNS
from vce_ros.tools.cli import main
from vce_ros.tools.study import Study

DURATION_S, ONSET_S, DROP_END_S = 2.0, 1.0, 1.5
CUT = {"name": "cut", "duration_s": DURATION_S,
       "commands": {"fuel_flow": [[0.0, 1.588], [0.5, 1.588], [0.6, 1.2], [2.0, 1.2]]}}
TT4, NL = "stations/s4/total_temperature", "rotor/low_speed"
SIZES = {TT4: ("tt4_k", "tt4", 20.0, 10.0), NL: ("nl_rpm", "nl", 50.0, 40.0)}  # bias, drift
FAULTS = [[]]
for _channel, (_, _, _bias, _drift) in SIZES.items():
    FAULTS += [f"bias sensed/{_channel} {_bias} start_s={ONSET_S}",
               f"drift sensed/{_channel} {_drift} start_s={ONSET_S}",
               f"stuck sensed/{_channel} start_s={ONSET_S}",
               f"dropout sensed/{_channel} start_s={ONSET_S} end_s={DROP_END_S}"]
FAULTS.append("stuck actuators/fuel_flow start_s=0.2")
STUDY = {"name": "sensor_faults", "scenario": "cut.yaml",
         "fixed": {"solver": "nr", "devices": "modelled"}, "grid": {"faults": FAULTS},
         "keep": [0]}
TRUE = [f"final_{k}" for k in FINAL] + ["tt4_max_k", "nl_max_rpm", "sm_fan_min"]


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sensor_faults")
    (tmp / "cut.yaml").write_text(yaml.safe_dump(CUT))
    (tmp / "study.yaml").write_text(yaml.safe_dump(STUDY))
    study = Study.load(tmp / "study.yaml")
    local, dask = tmp / "local" / "faults.csv", tmp / "dask" / "faults.csv"
    assert run_batch(study, str(local), workers=2)["failed"] == 0
    from dask.distributed import LocalCluster  # here: Dask takes 0.3 s to import

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        run_batch(study, str(dask), scheduler=cluster.scheduler_address)
    with open(local, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return local, dask, rows


def _num(row, column):
    return float(row[column])


def _case(rows, line):
    return next(r for r in rows if r["faults"] == line)


def test_local_pool_and_dask_give_the_same_table_with_the_sensed_columns(tables):
    local, dask, rows = tables
    assert local.read_bytes() == dask.read_bytes()
    assert list(rows[0]) == list(COLUMNS) and set(SENSED_COLUMNS) <= set(rows[0])
    assert {"devices", "faults"} <= set(FACTOR_COLUMNS)
    assert [r["devices"] for r in rows] == ["modelled"] * len(FAULTS)
    assert [r["faults"] for r in rows] == ["; ".join(f) if isinstance(f, list) else f
                                           for f in FAULTS]


@pytest.mark.parametrize("channel", [TT4, NL])
def test_each_sensor_fault_kind_shows_with_its_sign_and_the_truth_does_not_move(tables,
                                                                               channel):
    _, _, rows = tables
    q, name, bias, drift = SIZES[channel]
    clean = rows[0]
    assert _num(clean, f"sensed_missing_{name}") == 0.0
    cases = {kind: _case(rows, f"{kind} sensed/{channel} " + {
        "bias": f"{bias} ", "drift": f"{drift} "}.get(kind, "") + f"start_s={ONSET_S}"
        + (f" end_s={DROP_END_S}" if kind == "dropout" else ""))
        for kind in ("bias", "drift", "stuck", "dropout")}
    for row in cases.values():
        assert row["ok"] == "True"
        assert [row[c] for c in TRUE] == [clean[c] for c in TRUE]  # sensor faults: no feedback

    def shift(kind, stat):
        return _num(cases[kind], f"{stat}_{q}") - _num(clean, f"{stat}_{q}")

    active = (DURATION_S - ONSET_S) / DURATION_S  # the share of the run a fault acts
    assert shift("bias", "residual_final") == pytest.approx(bias, rel=1e-9)
    assert shift("bias", "sensed_mean") == pytest.approx(bias * active, rel=0.02)
    assert shift("drift", "residual_final") == pytest.approx(drift * (DURATION_S - ONSET_S),
                                                             rel=1e-9)
    assert 0.0 < shift("drift", "residual_mean") < shift("drift", "residual_final")
    missing = _num(cases["dropout"], f"sensed_missing_{name}")
    assert missing == pytest.approx((DROP_END_S - ONSET_S) / DURATION_S, abs=0.01)
    assert math.isfinite(_num(cases["dropout"], f"sensed_final_{q}"))  # back after end_s
    # stuck: the value the fault-free run sensed at the onset, held to the end
    times, values = bag_series(tables[0].parent / "faults_runs" / "case_00000.mcap",
                               ["sensed/" + channel])["sensed/" + channel]
    at_onset = values[min(range(len(times)), key=lambda i: abs(times[i] - ONSET_S))]
    assert _num(cases["stuck"], f"sensed_final_{q}") == pytest.approx(at_onset, abs=1e-6)
    assert _num(cases["stuck"], f"sensed_final_{q}") != _num(clean, f"sensed_final_{q}")


def test_a_stuck_fuel_valve_keeps_the_fuel_cut_from_the_engine(tables):
    _, _, rows = tables
    stuck, clean = _case(rows, "stuck actuators/fuel_flow start_s=0.2"), rows[0]
    assert _num(stuck, "final_nl_rpm") > _num(clean, "final_nl_rpm") + 500.0
    assert _num(stuck, "final_tt4_k") > _num(clean, "final_tt4_k") + 50.0


@pytest.mark.parametrize("change, message", [
    ({"grid": {"faults": ["bias sensed/rotor/low_sped 5"]}},
     "case 0: fault 'bias sensed/rotor/low_sped 5': no sensed channel"),
    ({"fixed": {"solver": "nr", "devices": "none"}},
     "case 1: devices none cannot inject the 1 fault"),
    ({"fixed": {"solver": "nr", "devices": "real"}}, "devices 'real' unknown; allowed: none"),
    ({"grid": {"fault.kind": ["bias"]}}, "fault.kind and fault.target go together"),
    ({"grid": {"faults": [3]}}, r"grid.faults\[0\] faults is the int 3; allowed: a fault line"),
])
def test_bad_fault_factors_are_refused_in_one_line_naming_the_case(change, message):
    with pytest.raises(InputError, match=message) as err:
        Study(dict(STUDY, **change), "study.yaml")
    assert "\n" not in str(err.value)


def test_a_fault_of_parts_is_sampled_and_its_value_goes_to_the_kinds_that_take_one():
    doc = {"scenario": "cut.yaml", "grid": {"fault.kind": ["bias", "stuck", "dropout"]},
           "fixed": {"fault.target": "sensed/" + NL},
           "sample": {"n": 2, "seed": 3, "ranges": {"fault.value": [-20.0, 20.0],
                                                    "fault.start_s": [0.5, 1.0]}}}
    from vce_ros.tools.study import case_faults
    lines = [case_faults(c) for c in Study(doc).cases()]
    assert len(lines) == 6 and all(len(x) == 1 for x in lines)
    bias, stuck, dropout = (x[0].split() for x in lines[:3])
    assert bias[:2] == ["bias", "sensed/" + NL] and -20.0 <= float(bias[2]) <= 20.0
    assert stuck[2].startswith("start_s=") and dropout[2].startswith("start_s=")
    assert 0.5 <= float(bias[3].split("=")[1]) <= 1.0


def test_vce_sim_run_injects_the_scenarios_fault_table_into_the_run_file(tmp_path, capsys):
    scen = dict(CUT, faults=[f"bias sensed/{NL} 50 start_s={ONSET_S}"])
    (tmp_path / "cut.yaml").write_text(yaml.safe_dump(scen))
    out = tmp_path / "cut.mcap"
    assert main(["run", str(tmp_path / "cut.yaml"), "--solver", "nr", "--out", str(out),
                 "--devices", "ideal", "--fault", "dropout sensed/fuel_flow", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["devices"] == "ideal" and len(result["faults"]) == 2
    series = bag_series(out, ["sensed/" + NL, NL, "sensed/fuel_flow", "faults"])
    true = dict(zip(*series[NL]))
    residual = {t: v - true[t] for t, v in zip(*series["sensed/" + NL]) if t in true}
    assert all(abs(r) < 1e-9 for t, r in residual.items() if t < ONSET_S - 1e-9)  # ideal
    assert all(r == pytest.approx(50.0) for t, r in residual.items() if t >= ONSET_S)
    assert series["sensed/fuel_flow"] == ([], [])  # dropped out from the start
    assert len(series["faults"][0]) == 2  # at t = 0 and at the bias's onset
    assert main(["run", str(tmp_path / "cut.yaml"), "--devices", "none"]) == 2
    assert "devices none cannot inject the 1 fault(s)" in capsys.readouterr().err
