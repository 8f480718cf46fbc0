"""Batch studies: validation, reproducible cases, the same table on a local pool and on Dask.

The Dask cases run on a ``dask.distributed.LocalCluster`` of two worker processes started
by the test (no cluster outside it); PSO tuning and the robustness grid through the
executor give the one-process results (same seed, same volumes).
"""
import csv
import json

import pyarrow.parquet as pq
import pytest
import yaml

from vce_ros.engine.definition import load_engine
from vce_ros.engine.executor import Executor
from vce_ros.engine.inputs import InputError
from vce_ros.engine.tuning import adaptive
from vce_ros.tools.batch import COLUMNS, run_batch
from vce_ros.tools.cli import main
from vce_ros.tools.study import Study
from vce_ros.tools.transients import robustness_cases, run_robustness

SHORT = {"name": "short", "duration_s": 1.0,
         "commands": {"fuel_flow": [[0.0, 1.588], [0.2, 1.588], [0.6, 1.3], [1.0, 1.3]]}}
STUDY = {"name": "wear", "scenario": "short.yaml", "fixed": {"solver": "nr"},
         "grid": {"health.fan.efficiency": [0.0, -0.02], "solver": ["nr", "improved"]},
         "sample": {"n": 2, "seed": 7, "ranges": {"ambient.altitude_m": [0.0, 2000.0],
                                                  "health.hpc.flow": [-0.02, 0.0]}},
         "keep": [1]}


@pytest.fixture(scope="module")
def cluster():
    from dask.distributed import LocalCluster  # here: Dask takes 0.3 s to import

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as c:
        yield c


@pytest.fixture()
def study_file(tmp_path):
    (tmp_path / "short.yaml").write_text(yaml.safe_dump(SHORT))
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(STUDY))
    return path


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_cases_are_the_sample_times_the_grid_and_the_same_from_the_seed(study_file):
    study = Study.load(study_file)
    cases = list(study.cases())
    assert len(study) == len(cases) == 2 * 2 * 2
    assert [c["case"] for c in cases] == list(range(8))
    assert [c["solver"] for c in cases[:4]] == ["nr", "improved"] * 2  # last varies fastest
    assert cases[0]["ambient.altitude_m"] == cases[3]["ambient.altitude_m"] \
        != cases[4]["ambient.altitude_m"]
    assert cases == list(Study.load(study_file).cases())
    other = dict(STUDY, sample=dict(STUDY["sample"], seed=8))
    assert list(Study(other).cases())[0]["ambient.altitude_m"] != cases[0]["ambient.altitude_m"]


@pytest.mark.parametrize("change, message", [
    ({"grid": {"health.fan.efficiency": [0.2]}},
     r"grid.health.fan.efficiency\[0\] health.fan.efficiency 0.2 is outside the allowed "
     r"-0.2..0.05"),
    ({"grid": {"thrust": [1.0]}}, "factor 'thrust' unknown; allowed: scenario, solver"),
    ({"fixed": {"solver": "euler"}}, "solver 'euler' unknown; allowed: improved"),
    ({"grid": {"solver": ["conventional"], "step": [0.005]}},
     "case 0: step 0.005 s outside the allowed 0.0001..0.002 s of the conventional solver"),
    ({"sample": {"n": 2, "ranges": {"solver": ["nr", "improved"]}}},
     "only numeric factors are sampled"),
    ({"table": "out.xlsx"}, "a file ending in .csv or .parquet is required"),
    ({"keep": "some"}, "keep 'some' unknown; allowed: none, failed, all"),
    ({"runs": 3}, "key 'runs' unknown"),
])
def test_bad_studies_are_refused_in_one_line(change, message):
    with pytest.raises(InputError, match=message) as err:
        Study(dict(STUDY, **change), "study.yaml")
    assert "\n" not in str(err.value)


def test_local_pool_and_dask_give_the_same_table_and_health_acts(study_file, tmp_path,
                                                                 cluster):
    local = tmp_path / "local" / "table.csv"
    dask = tmp_path / "dask" / "table.csv"
    study = Study.load(study_file)
    summary = run_batch(study, str(local), workers=2)
    assert summary["cases"] == 8 and summary["failed"] == 0 and summary["run_files"] == 1
    assert run_batch(study, str(dask), scheduler=cluster.scheduler_address)["workers"] == 2
    assert local.read_bytes() == dask.read_bytes()
    rows = _rows(local)
    assert list(rows[0]) == list(COLUMNS)
    assert [r["run_file"] for r in rows] == ["", "table_runs/case_00001.mcap"] + [""] * 6
    assert (tmp_path / "local" / "table_runs" / "case_00001.mcap").stat().st_size > 0
    for new, worn in ((rows[0], rows[2]), (rows[1], rows[3])):  # same point, fan worn
        assert float(worn["health.fan.efficiency"]) == -0.02
        assert float(worn["final_thrust_n"]) < float(new["final_thrust_n"])
        assert float(worn["final_tt4_k"]) > float(new["final_tt4_k"])
    nr, imv = rows[0], rows[1]  # the same case on two solvers: they end near each other
    assert float(imv["final_nl_rpm"]) == pytest.approx(float(nr["final_nl_rpm"]), rel=2e-3)


def test_parquet_table_and_a_case_that_cannot_start(tmp_path):
    (tmp_path / "short.yaml").write_text(yaml.safe_dump(SHORT))
    doc = dict(STUDY, grid={"ambient.altitude_m": [0.0, 20000.0]}, sample=None, keep="none")
    doc.pop("sample")
    path = tmp_path / "high.yaml"
    path.write_text(yaml.safe_dump(dict(doc, table="high.parquet")))
    code = main(["batch", str(path), "--workers", "1", "--json"])
    assert code == 1  # a case failed
    table = pq.read_table(tmp_path / "high.parquet").to_pylist()
    assert [r["ok"] for r in table] == [True, False]
    assert "no steady starting point" in table[1]["reason"]
    assert table[1]["altitude_m"] == 20000.0


def test_executor_map_keeps_the_order_and_refuses_bad_workers():
    with Executor(2) as ex:
        assert ex.map(abs, [-3, 2, -1, 0, -7]) == [3, 2, 1, 0, 7]
    with pytest.raises(InputError, match="workers 0: a whole number 1..256 is required"):
        Executor(0)


SHORT_DECEL = {"name": "short_decel", "duration_s": 1.5, "mode": "double_bypass",
               "commands": {"fuel_flow": [[0.0, 1.588], [0.3, 1.588], [0.9, 1.2],
                                          [1.5, 1.2]]}}


def test_pso_through_the_executor_gives_the_one_process_volumes(cluster):
    args = dict(particles=3, iterations=1, seed=3, scenario=SHORT_DECEL, progress=False)
    alone = adaptive.tune(0.01, workers=1, **args)
    pooled = adaptive.tune(0.01, workers=2, **args)
    dask = adaptive.tune(0.01, scheduler=cluster.scheduler_address, **args)
    assert alone["volumes_m3"] == pooled["volumes_m3"] == dask["volumes_m3"]
    assert alone["history"] == pooled["history"] == dask["history"]


def test_robustness_grid_on_the_executor_gives_the_in_process_results(cluster):
    engine = load_engine()
    cases = robustness_cases(engine, trims=[(engine.design_fuel_flow, "double_bypass")],
                             solvers=["nr"])[:4]
    alone = run_robustness(engine, cases)
    assert json.dumps(alone) == json.dumps(run_robustness(engine, cases, workers=2)) \
        == json.dumps(run_robustness(engine, cases, scheduler=cluster.scheduler_address))
    assert alone[1]["cases"] == 4
