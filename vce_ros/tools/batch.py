"""``vce_sim batch STUDY.yaml``: run a study's cases on an executor into one tidy table.

Each case (``tools.study``) is one ``run_case`` task, a pure function of the case dict: it
loads the engine and the scenario (cached per worker process), applies the case's health,
ambient, solver, step and volumes, runs the scenario and returns one row of ``COLUMNS``
(the case's factors, then what the run gave; no wall times, so the same study gives the
same table on any executor). The rows are written in case order as they come in (those
that finish early wait for their predecessors), so the driver holds a bounded window of
rows whatever the number of cases. ``--scheduler ADDRESS`` sends the tasks to a Dask
cluster instead of the local process pool (``engine.executor``): the same table.

A case with devices or faults runs through the plant's devices (``tools.batch_faults``):
its ``devices`` and ``faults`` columns say which, and the ``SENSED_COLUMNS`` give the
sensed nL and Tt4 and their residuals (sensed - true); without devices those are NaN.
"""
import copy
import csv
import functools
import math
import os
import time

from vce_ros.engine.definition import load_engine
from vce_ros.engine.executor import Executor
from vce_ros.engine.health import HEALTH_KEYS, with_health
from vce_ros.engine.inputs import InputError
from vce_ros.engine.output_files import open_output, output_dir
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.flowpath import TRACE
from vce_ros.engine.solvers.simulation import DEFAULT_STEP, run_scenario
from vce_ros.engine.thermo.atmosphere import AMBIENT
from vce_ros.runs.runfile import run_to_file
from vce_ros.tools.cluster_args import add_scheduler_arguments, cluster_security
from vce_ros.tools.batch_faults import SENSED_COLUMNS, case_devices, run_with_devices
from vce_ros.tools.volume_args import resolve_volumes
from vce_ros.tools.study import DEFAULT_SOLVER, Study

# column -> type; the factors, then the outcome of the run
FACTOR_COLUMNS = {"case": int, "scenario": str, "solver": str, "step_s": float, "volumes": str,
                  **{k: float for k in AMBIENT}, **{f"health.{k}": float for k in HEALTH_KEYS},
                  "devices": str, "faults": str}
FINAL = ("nl_rpm", "nh_rpm", "w2_kg_s", "thrust_n", "sfc_kg_per_n_h", "tt4_k")
EXTREMES = {"tt4_max_k": ("tt4_k", max), "nl_max_rpm": ("nl_rpm", max),
            "nh_max_rpm": ("nh_rpm", max), "sm_fan_min": ("sm_fan", min),
            "sm_cdfs_min": ("sm_cdfs", min), "sm_hpc_min": ("sm_hpc", min)}
OUTCOME_COLUMNS = {"ok": bool, "failed_steps": int, "reason": str,
                   **{f"final_{k}": float for k in FINAL}, **{k: float for k in EXTREMES},
                   **SENSED_COLUMNS, "run_file": str}
COLUMNS = {**FACTOR_COLUMNS, **OUTCOME_COLUMNS}


@functools.lru_cache(maxsize=4)
def _engine(path):
    return load_engine(path)


@functools.lru_cache(maxsize=16)
def _scenario(path, engine_path):
    return Scenario.load(path, _engine(engine_path))


def _case_inputs(case):
    """(engine with the case's health, scenario with its ambient, factor columns)."""
    engine = _engine(case["engine"])
    scen = copy.copy(_scenario(case["scenario"], case["engine"]))
    for k in AMBIENT:
        if f"ambient.{k}" in case:
            scen.hold_ambient(k, case[f"ambient.{k}"])
    health = engine.health.copy()
    for j, key in enumerate(HEALTH_KEYS):
        health.flat[j] = case.get(f"health.{key}", health.flat[j])
    solver = case.get("solver", DEFAULT_SOLVER)
    vols = case.get("volumes", "reference")
    row = {"case": case["case"], "scenario": case["scenario"], "solver": solver,
           "step_s": case.get("step", DEFAULT_STEP[solver]),
           "volumes": vols if isinstance(vols, str) else " ".join(f"{v!r}" for v in vols),
           **{k: getattr(scen, k) for k in AMBIENT},
           **{f"health.{k}": float(v) for k, v in zip(HEALTH_KEYS, health.flat)}}
    devices, lines = case_devices(case, scen)
    row.update(devices=devices, faults="; ".join(lines))
    return with_health(engine, health), scen, row, lines


def run_case(case):
    """One case of a study: a ``COLUMNS`` row (a failed or refused case has ok False)."""
    row = {k: "" if t is str else math.nan for k, t in COLUMNS.items()}
    row.update(case=case["case"], failed_steps=0, scenario=case["scenario"])
    try:
        engine, scen, factors, lines = _case_inputs(case)
        row.update(factors)
        solver, step, devices = factors["solver"], case.get("step"), factors["devices"]
        vols = case.get("volumes", "reference")
        vols = resolve_volumes([vols] if isinstance(vols, str) else vols, solver, step)
        if devices == "none":
            result = run_scenario(engine, scen, solver, step, vols)
        else:
            result = run_with_devices(engine, scen, solver, step, vols, devices, lines)
            row.update(result.sensed)
        rows, final, failures = result.rows, result.final, result.failed_steps
        if case["keep"] == "all" or (case["keep"] == "failed" and failures):
            name = f"case_{case['case']:05d}.mcap"
            run_to_file(engine, scen, os.path.join(case["keep_dir"], name), solver, step, vols,
                        devices=devices, faults=lines, overwrite=True)  # run_batch's folder
            row["run_file"] = os.path.join(os.path.basename(case["keep_dir"]), name)
    except (InputError, ValueError, ArithmeticError) as exc:  # no trim there, ...
        row.update(ok=False, reason=str(exc))
        return row
    row.update(ok=failures == 0, failed_steps=failures, reason=final["first_failure"])
    row.update({f"final_{k}": float(final["stations"]["4"]["tt_k"] if k == "tt4_k" else final[k])
                for k in FINAL})
    for col, (signal, pick) in EXTREMES.items():
        row[col] = float(pick(rows[:, TRACE.index(signal)]))
    return row


class TableWriter:
    """Rows of ``COLUMNS`` to a CSV (floats as their shortest exact text) or Parquet file.

    Parquet rows go out in row groups of ``ROW_GROUP``; both kinds hold at most that many
    rows in memory.
    """

    ROW_GROUP = 256

    def __init__(self, path, overwrite=False):
        """Create the table ``path``: a new file, or an existing one with ``overwrite``."""
        self.path, self.rows = str(path), 0
        parquet = self.path.endswith(".parquet")
        self._fh = open_output(self.path, "table", overwrite, binary=parquet)
        if parquet:
            import pyarrow as pa
            import pyarrow.parquet as pq
            kinds = {int: pa.int64(), float: pa.float64(), str: pa.string(), bool: pa.bool_()}
            self._schema = pa.schema([(k, kinds[t]) for k, t in COLUMNS.items()])
            self._pa, self._buffer = pa, []
            self._parquet = pq.ParquetWriter(self._fh, self._schema)
            self._csv = None
        else:
            self._csv = csv.writer(self._fh, lineterminator="\n")
            self._csv.writerow(COLUMNS)

    def write(self, row):
        """Append one row (a dict with every column)."""
        self.rows += 1
        if self._csv is not None:
            self._csv.writerow(repr(row[k]) if isinstance(row[k], float) else row[k]
                               for k in COLUMNS)
            return
        self._buffer.append(row)
        if len(self._buffer) >= self.ROW_GROUP:
            self._flush()

    def _flush(self):
        if self._buffer:
            self._parquet.write_table(self._pa.Table.from_pylist(self._buffer, self._schema))
            self._buffer = []

    def close(self):
        """Write what is buffered and close the file."""
        if self._csv is None:
            self._flush()
            self._parquet.close()
        self._fh.close()


def _beside(study, path):
    """A file the study names: beside the study file if there, else as given."""
    here = os.path.join(study.base_dir, path)
    return here if study.base_dir and os.path.isfile(here) else path


def _tasks(study, engine, keep_dir):
    """The study's cases as ``run_case`` inputs (lazily: one at a time)."""
    for case in study.cases():
        case["scenario"] = _beside(study, case["scenario"])
        keep = ("all" if case["case"] in study.keep else "none") \
            if isinstance(study.keep, frozenset) else study.keep
        yield dict(case, engine=engine, keep=keep if keep_dir else "none", keep_dir=keep_dir)


def run_batch(study, table, workers=1, scheduler=None, overwrite=False, security=None):
    """Run every case of ``study`` into ``table``; returns the JSON-ready summary.

    Run files asked for by the study's ``keep`` go to ``<table without suffix>_runs/``
    (the table's ``run_file`` column names them relative to the table's folder). The table
    and that folder are new, or replaced with ``overwrite`` (``engine.output_files``).
    ``security``: the TLS of a Dask ``scheduler`` (``engine.executor.tls_security``).
    """
    engine = study.engine and os.path.join(study.base_dir, study.engine)
    for scen in {c["scenario"] for c in study.cases()}:  # a bad file: refused before the run
        _scenario(_beside(study, scen), engine)
    keep_dir = "" if study.keep == "none" else os.path.splitext(table)[0] + "_runs"
    writer = TableWriter(table, overwrite)
    t0 = time.perf_counter()
    waiting, next_case, failed, kept = {}, 0, 0, 0
    try:
        if keep_dir:
            output_dir(keep_dir, "kept run files", overwrite)
        with Executor(workers, scheduler, security) as ex:
            for i, row in ex.imap(run_case, _tasks(study, engine, keep_dir)):
                waiting[i] = row
                while next_case in waiting:  # in case order: the table is the same each time
                    done = waiting.pop(next_case)
                    failed += not done["ok"]
                    kept += bool(done["run_file"])
                    writer.write(done)
                    next_case += 1
            workers = ex.workers
    finally:
        writer.close()
    return {"study": study.name, "cases": writer.rows, "failed": failed, "ok": failed == 0,
            "table": table, "run_files": kept,
            "runs_dir": keep_dir, "workers": workers, "scheduler": scheduler or "",
            "wall_s": time.perf_counter() - t0}


def add_batch_arguments(b):
    """Add the arguments of ``vce_sim batch`` to its parser ``b``."""
    b.add_argument("study", help="study YAML (vce_ros.tools.study)")
    b.add_argument("--out", default=None, help="table to write (.csv or .parquet; default: "
                   "the study's table)")
    b.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                   help="local worker processes")
    add_scheduler_arguments(b, "run on the Dask cluster of this scheduler instead "
                            "(default: the local pool)")


def show_batch(out):
    """Human summary of ``vce_sim batch``."""
    print(f"{out['study']}: {out['cases']} cases, {out['failed']} failed, "
          f"{out['wall_s']:.1f} s on {out['workers']} workers"
          + (f" at {out['scheduler']}" if out["scheduler"] else "") + f" -> {out['table']}"
          + (f" ({out['run_files']} run files in {out['runs_dir']})" if out["run_files"]
             else ""))


def run_batch_args(args):
    """``vce_sim batch`` for the parsed arguments: the summary."""
    study = Study.load(args.study)
    table = args.out or (study.table and os.path.join(study.base_dir, study.table))
    if not table:
        raise InputError("no table to write: give --out FILE (.csv or .parquet) or the "
                         "study's table")
    if not table.endswith((".csv", ".parquet")):
        raise InputError(f"--out {table!r}: a file ending in .csv or .parquet is required")
    return run_batch(study, table, args.workers, args.scheduler, args.overwrite,
                     cluster_security(args))
