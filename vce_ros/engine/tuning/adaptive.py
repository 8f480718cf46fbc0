"""Adaptive virtual volume (paper section 2.4, Eqs. 19-20, Table 3): PSO-tuned volumes per step.

**Settings** (``tuning.settings``): the project's (``PROJECT``, the default, below) and the
paper's (``PAPER``: explicit Euler on the volumes, the paper's 1 ms volumes, free bounds, J
alone, its own table). A setting fixes the volume update, the benchmark's volumes, the
bounds, the objective's weights and the table; the benchmark carries it to every run.

**Benchmark.** CLM_ImV (``improved``) at 1 ms with the engine's geometric volumes (duct
area x length of the engine file: II combustor rear, III HPT-LPT duct, V afterburner rear;
a few ms of flow each) on the E4 deceleration. Those volumes are physical, not tuned, and
the benchmark is checked against CLM_NR at 1 ms (``scripts/fidelity.py``).

**Objective.** ``J`` of Eq. 20 (``cooperating.j_metric``) between the benchmark's lines and
those of a run at the step being tuned, all normalised by the benchmark's first point (the
design point), less a small weight per ms of speed lag against the benchmark and per % of
nL/nH RMSE against CLM_NR at 1 ms (fidelity to an independent reference, so the swarm
cannot buy J with a slow engine). A run with failed steps is a bad particle with ``J = 0``.

**Search.** PSO (``pso.maximize``) over log10 of the three volumes, each within the
setting's bounds (project: between its geometric size and ``VOLUME_GROWTH_MAX`` times it, a
virtual volume adds capacitance for a larger step, it never removes the engine's own), the
reference volumes seeded as particle 0 (so the tuned objective is never below the untuned
one), particles evaluated through an
``engine.executor.Executor`` (a local pool or a Dask cluster), each worker loading the
engine and computing the benchmark once; then a compass search (``pattern.polish``) from
the swarm's best point, down to 0.1 % steps of a volume.

**Table.** ``config/volumes_tuned.yaml``: one row per step (1 ms = the geometric volumes).
``adaptive_volumes(step)`` interpolates linearly in log(step) between rows, on
log(volume); a tabulated step returns exactly its row; outside the table the nearest row is
used and a ``ClampedStepWarning`` says so. The table records, under ``tuned_with``, the
fingerprints of the engine and of the model code it was tuned with (``tuning.fingerprint``),
and under ``objective`` what the swarm maximised; ``load_table`` warns once
(``fingerprint.StaleTableWarning``) when the fingerprints are not those of the code loading
it (and of ``engine`` when given): its volumes and J were tuned on another model.
``scripts/e4_adaptive.py OUTDIR`` tunes every step again and writes the table
(``write_table``).

Length: the objective, the swarm's evaluation and the table the tuning writes and the plant
reads share the benchmark and the row format; apart, each would import the other.
"""
import hashlib
import math
import pickle
import sys
import time
import warnings
from dataclasses import dataclass

import numpy as np
import yaml

from vce_ros.engine.inputs import InputError, Num, check_tree, clip, read_yaml

from vce_ros.engine.tuning import cooperating as co
from vce_ros.engine.tuning import fingerprint, pattern, pso
from vce_ros.engine.tuning.settings import PROJECT, SETTINGS
from vce_ros.engine.executor import Executor
from vce_ros.engine.definition import load_engine
from vce_ros.engine.resources import config_path
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.simulation import TRACE, run_scenario
from vce_ros.engine.solvers.improved import VOLUME_LABELS
from vce_ros.engine.solvers.steppers import VOLUME_RANGE_M3

BENCHMARK_SOLVER = "improved"
BENCHMARK_STEP = 0.001
SCENARIO_PATH = config_path("scenarios", "e4_deceleration.yaml")
TABLE_PATH = PROJECT.table  # the table the plant and the offline runs read
TUNED_STEPS = (0.002, 0.005, 0.01, 0.02, 0.025)
DEFAULT_PARTICLES = 30
DEFAULT_LAG_WEIGHT = PROJECT.lag_weight  # J per ms of |lag|; 0 is the paper's (J alone)
DEFAULT_NR_WEIGHT = PROJECT.nr_weight    # J per % of nL + nH RMSE against CLM_NR at 1 ms
DEFAULT_ITERATIONS = 70
DEFAULT_SEED = 1
DEFAULT_WORKERS = 2
POLISH_STEP_LOG10 = 0.02  # the compass search after the swarm: first step, log10 (4.7 %)
POLISH_MIN_STEP_LOG10 = 5e-4  # and its last (0.12 %)
DEFAULT_POLISH_ROUNDS = 40  # at most, of the compass search (it ends at its last step first)


class ClampedStepWarning(UserWarning):
    """A step outside the tuned table: the nearest row's volumes are used."""




@dataclass
class Benchmark:
    """The benchmark run: trace rows, normalising reference point and co-operating lines."""

    rows: np.ndarray
    reference: dict
    lines: dict
    nr_rows: np.ndarray   # CLM_NR at 1 ms on the same scenario (the fidelity reference)
    explicit: bool = False  # its volume update, that of every run evaluated against it


def load_scenario(scenario=None, engine=None):
    """A Scenario from a path, a dict, a Scenario, or None (E4); checked against ``engine``."""
    if scenario is None:
        scenario = SCENARIO_PATH
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, dict):
        return Scenario(scenario, engine=engine)
    return Scenario.load(scenario, engine)


def run_benchmark(engine, scenario, volumes=None, setting=PROJECT):
    """Benchmark CLM_ImV run at 1 ms in ``setting`` (its reference volumes unless given)."""
    vols = setting.reference(engine) if volumes is None else volumes
    result = run_scenario(engine, scenario, BENCHMARK_SOLVER, BENCHMARK_STEP, vols,
                          explicit_volumes=setting.explicit)
    rows, final = result.rows, result.final
    if final["failed_steps"]:
        raise InputError(f"the benchmark run failed: {final['first_failure']}")
    ref = co.line_reference(rows, TRACE)
    nr_rows = run_scenario(engine, scenario, "nr", BENCHMARK_STEP).rows
    return Benchmark(rows, ref, co.lines_from_rows(rows, TRACE, ref), nr_rows,
                     setting.explicit)


def evaluate(engine, scenario, step, volumes, bench):
    """One run at ``step`` with ``volumes``: dict J, cos, ok, rows, wall_s (J = 0 if unstable).

    The volume update is the benchmark's (``Benchmark.explicit``).
    """
    try:
        result = run_scenario(engine, scenario, BENCHMARK_SOLVER, step,
                              np.asarray(volumes, dtype=float),
                              explicit_volumes=bench.explicit)
        rows, final, wall = result.rows, result.final, result.wall_s
    except ValueError as exc:
        return {"J": 0.0, "cos": {}, "ok": False, "rows": None, "wall_s": 0.0,
                "reason": str(exc)}
    if final["failed_steps"]:
        return {"J": 0.0, "cos": {}, "ok": False, "rows": rows, "wall_s": wall,
                "reason": final["first_failure"]}
    j, cos = co.j_metric(bench.lines, co.lines_from_rows(rows, TRACE, bench.reference))
    if not math.isfinite(j):
        j = 0.0
    return {"J": j, "cos": cos, "ok": True, "rows": rows, "wall_s": wall, "reason": ""}


def half_change_time(rows, name):
    """Time (s) at which a signal first crosses half-way from its first to its last value."""
    t = rows[:, 0]
    y = rows[:, TRACE.index(name)]
    target = y[0] + 0.5 * (y[-1] - y[0])
    past = (y - target) * np.sign(y[-1] - y[0]) >= 0.0
    k = int(np.argmax(past))
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (target - y[k - 1]) * (t[k] - t[k - 1]) / (y[k] - y[k - 1]))


def speed_lags_ms(rows, bench):
    """Lag (ms) of nL and nH against the benchmark at 50 % of the speed change (+ = later)."""
    return {f"lag_{s}_ms": 1e3 * (half_change_time(rows, f"{s}_rpm")
                                  - half_change_time(bench.rows, f"{s}_rpm"))
            for s in ("nl", "nh")}


# ---- swarm evaluation: tasks on an Executor, each a pure function of its inputs ----------

_STATE = {}  # per process: the last tuning context's digest -> (engine, scenario, bench)


def _context_key(context):
    return hashlib.sha256(pickle.dumps(context)).hexdigest()


def _context_state(context):
    """(engine, scenario, benchmark) of a tuning context, loaded once per process.

    ``context``: (engine path, scenario, setting name, step, lag weight, NR weight); the
    benchmark is a deterministic run, so a worker that computes it gets the driver's numbers.
    """
    key = _context_key(context)
    if key not in _STATE:
        engine_path, scenario, setting = context[:3]
        engine = load_engine(engine_path)
        scen = load_scenario(scenario, engine)
        _STATE.clear()
        _STATE[key] = (engine, scen, run_benchmark(engine, scen, setting=SETTINGS[setting]))
    return _STATE[key]


def nr_rmse_pct(rows, bench):
    """RMSE (%) of nL plus that of nH of a run against CLM_NR at 1 ms at the same times."""
    idx = np.clip(np.round(rows[:, 0] / BENCHMARK_STEP).astype(int), 0, len(bench.nr_rows) - 1)
    ref = bench.nr_rows[idx]
    return sum(100.0 * float(np.sqrt(np.mean((rows[:, TRACE.index(k)]
                                              / ref[:, TRACE.index(k)] - 1.0) ** 2)))
               for k in ("nl_rpm", "nh_rpm"))


def objective(ev, bench, lag_weight, nr_weight=DEFAULT_NR_WEIGHT):
    """PSO score of an evaluation: J (Eq. 20), less weights on speed lag and NR error.

    ``lag_weight`` per ms of nL and nH lag against the benchmark, ``nr_weight`` per % of nL
    and nH RMSE against CLM_NR at 1 ms; both 0 is the paper's objective (J alone).
    """
    if not ev["ok"]:
        return ev["J"]
    lags = speed_lags_ms(ev["rows"], bench)
    return (ev["J"] - lag_weight * (abs(lags["lag_nl_ms"]) + abs(lags["lag_nh_ms"]))
            - nr_weight * nr_rmse_pct(ev["rows"], bench))


def particle_objective(task):
    """PSO objective of one particle: ``task`` = (tuning context, log10 of the volumes)."""
    context, log_volumes = task
    engine, scen, bench = _context_state(context)
    step, lag_weight, nr_weight = context[3:]
    ev = evaluate(engine, scen, step, 10.0 ** np.asarray(log_volumes), bench)
    return objective(ev, bench, lag_weight, nr_weight)


def _progress_bar(total, enabled):
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=total, desc="PSO", unit="swarm", file=sys.stderr)


def tune(step, particles=DEFAULT_PARTICLES, iterations=DEFAULT_ITERATIONS, seed=DEFAULT_SEED,
         scenario=None, engine_path=None, workers=DEFAULT_WORKERS, progress=None,
         lag_weight=None, nr_weight=None, scheduler=None, security=None, setting=PROJECT,
         polish_rounds=DEFAULT_POLISH_ROUNDS):
    """Tune the volumes for ``step`` (s) by PSO on ``scenario`` (default E4) in ``setting``.

    Returns a JSON-ready dict: step_s, volumes_m3 (label -> m^3), J_untuned, J_tuned, the
    per-component cosines, wall_s (tuning time), run_wall_s (the tuned run), speed lags
    before and after, evaluations, the PSO settings and the setting's name and volume
    update. The weights default to the setting's. ``progress`` True/False forces the
    tqdm bar on or off (None: only on a terminal). The swarm is evaluated in this process
    (``workers`` 1), on a local pool of ``workers`` processes or on the Dask cluster at
    ``scheduler`` (``engine.executor``, with the TLS ``security``): the same particles and
    objectives either way. The swarm's best point is then polished by a compass search
    (``pattern.polish``, evaluated the same way, at most ``polish_rounds`` rounds: 0 takes the
    swarm's best as it is); ``evaluations`` counts both.
    """
    if not (1e-4 <= step <= 0.1):
        raise InputError(f"step {step!r} s outside the allowed 0.0001..0.1 s")
    lag_weight = setting.lag_weight if lag_weight is None else lag_weight
    nr_weight = setting.nr_weight if nr_weight is None else nr_weight
    t0 = time.perf_counter()
    engine = load_engine(engine_path)
    scen = load_scenario(scenario, engine)
    bench = run_benchmark(engine, scen, setting=setting)
    ref_vol = setting.reference(engine)
    untuned = evaluate(engine, scen, step, ref_vol, bench)
    lower, upper = np.log10(ref_vol * setting.low), np.log10(ref_vol * setting.high)
    bar = _progress_bar(iterations + 1, progress)

    def _tick(best):
        if bar is not None:
            bar.update(1)
            bar.set_postfix(J=f"{best:.6f}")

    context = (engine_path, scen, setting.name, step, lag_weight, nr_weight)
    _STATE.clear()
    _STATE[_context_key(context)] = (engine, scen, bench)  # this process has them already
    pool = Executor(workers, scheduler, security) if workers > 1 or scheduler else None

    def _evaluate(x):
        tasks = [(context, xi) for xi in x]
        return (pool.map(particle_objective, tasks) if pool is not None
                else [particle_objective(t) for t in tasks])
    try:
        res = pso.maximize(_evaluate, lower, upper, particles, iterations, seed,
                           initial=np.log10(ref_vol)[None, :], progress=_tick)
        pol = pattern.polish(_evaluate, res.x, res.f, lower, upper, POLISH_STEP_LOG10,
                             POLISH_MIN_STEP_LOG10, polish_rounds)
    finally:
        if pool is not None:
            pool.close()
        if bar is not None:
            bar.close()
    best = 10.0 ** pol.x
    tuned = evaluate(engine, scen, step, best, bench)
    if not tuned["ok"] or (objective(tuned, bench, lag_weight, nr_weight)
                           < objective(untuned, bench, lag_weight, nr_weight)):
        best, tuned = ref_vol, untuned  # cannot happen: the reference is seeded
    wall = time.perf_counter() - t0
    run_walls = [tuned["wall_s"]] + [evaluate(engine, scen, step, best, bench)["wall_s"]
                                     for _ in range(2)]
    out = {"step_s": float(step),
           "volumes_m3": {k: float(v) for k, v in zip(VOLUME_LABELS, best)},
           "J_untuned": untuned["J"], "J_tuned": tuned["J"],
           "cos_untuned": untuned["cos"], "cos_tuned": tuned["cos"],
           "wall_s": wall, "run_wall_s": float(np.median(run_walls)),
           "evaluations": res.evaluations + pol.evaluations,
           "polish_rounds": polish_rounds, "polish_evaluations": pol.evaluations,
           "polish_moves": pol.moves,
           "particles": particles, "iterations": iterations,
           "lag_weight_per_ms": lag_weight, "nr_weight_per_pct": nr_weight,
           "seed": seed, "scenario": scen.name, "history": res.history,
           "setting": setting.name, "volume_update": setting.update}
    for tag, r in (("untuned", untuned), ("tuned", tuned)):
        if r["ok"]:
            for k, v in speed_lags_ms(r["rows"], bench).items():
                out[f"{k}_{tag}"] = v
            out[f"nr_rmse_pct_{tag}"] = nr_rmse_pct(r["rows"], bench)
        out[f"objective_{tag}"] = objective(r, bench, lag_weight, nr_weight)
    return out


# ---- the tuned table ---------------------------------------------------------------------

# a row of the tuned table: its step and one volume per label (other keys are kept)
ROW_SCHEMA = {"step_s": Num(1e-4, 0.1, "s"),
              "volumes_m3": {k: Num(*VOLUME_RANGE_M3, "m^3") for k in VOLUME_LABELS}}


def load_table(path=None, engine=None):
    """Rows of the tuned table, sorted by step: list of dicts step_s, volumes (6,) m^3, ...

    The shared loader of volumes tables: InputError (one line) for a table it cannot use;
    a ``fingerprint.StaleTableWarning`` (once) for one tuned with another model code or,
    when given, another ``engine`` (``fingerprint.staleness``).
    """
    path = path or TABLE_PATH
    doc = read_yaml(path, "volumes table")
    rows = doc.get("rows")
    if not isinstance(rows, list) or not rows:
        raise InputError(f"{clip(path)}: rows is {'empty' if rows == [] else 'not a list'}; "
                         "allowed: a list of rows with step_s and volumes_m3 ("
                         + ", ".join(VOLUME_LABELS) + ")")
    out = []
    for i, row in enumerate(rows):
        r = check_tree(row, ROW_SCHEMA, f"{clip(path)}: rows[{i}]")
        out.append(dict(r, volumes=np.array([r["volumes_m3"][k] for k in VOLUME_LABELS])))
    out.sort(key=lambda r: r["step_s"])
    steps = [r["step_s"] for r in out]
    if len(set(steps)) != len(steps):
        raise InputError(f"{clip(path)}: two rows for one step_s; allowed: one row per step")
    fingerprint.warn_if_stale(path, doc, engine)
    return out


def adaptive_lookup(step, table=None):
    """(volumes (6,) m^3, note) for a step (s); note is empty inside the table.

    Linear in log(step) between the neighbouring rows, on log(volume) (geometric
    interpolation); a tabulated step returns its row exactly; outside the table the nearest
    row, with a note saying so. ``table`` is a list of rows as from ``load_table`` or None.
    """
    rows = load_table() if table is None else table
    step = float(step)
    if not (step > 0.0 and math.isfinite(step)):
        raise InputError(f"step {step!r} s must be positive")
    steps = np.array([r["step_s"] for r in rows])
    for r in rows:
        if math.isclose(step, r["step_s"], rel_tol=1e-9):
            return np.array(r["volumes"], dtype=float), ""
    if step < steps[0] or step > steps[-1]:
        r = rows[0] if step < steps[0] else rows[-1]
        note = (f"step {step:g} s outside the tuned table ({steps[0]:g}..{steps[-1]:g} s): "
                f"using the {r['step_s']:g} s row's volumes unchanged")
        return np.array(r["volumes"], dtype=float), note
    k = int(np.searchsorted(steps, step)) - 1
    a, b = rows[k], rows[k + 1]
    f = (math.log(step) - math.log(a["step_s"])) / (math.log(b["step_s"]) - math.log(a["step_s"]))
    logv = (1.0 - f) * np.log(a["volumes"]) + f * np.log(b["volumes"])
    return np.exp(logv), ""


def adaptive_volumes(step, table=None):
    """Tuned volumes (6,) m^3 for a step (s); warns ``ClampedStepWarning`` outside the table."""
    vols, note = adaptive_lookup(step, table)
    if note:
        warnings.warn(note, ClampedStepWarning, stacklevel=2)
    return vols


def write_table(results, engine, path=None, bench_wall_s=None, setting=PROJECT):
    """Write ``setting``'s tuned table (or one at ``path``): benchmark row, tune() rows.

    The 1 ms benchmark row holds the setting's reference volumes; one row per result.
    """
    rows = [{"step_s": BENCHMARK_STEP,
             "volumes_m3": dict(zip(VOLUME_LABELS, map(float, setting.reference(engine)))),
             "J_untuned": 5.0, "J_tuned": 5.0, "run_wall_s": bench_wall_s,
             "note": f"benchmark ({setting.reference_text})"}]
    for r in sorted(results, key=lambda r: r["step_s"]):
        row = {k: r[k] for k in ("step_s", "volumes_m3", "J_untuned", "J_tuned", "run_wall_s")}
        row["tuning_wall_s"] = r["wall_s"]
        for k in ("objective_untuned", "objective_tuned", "lag_nl_ms_untuned",
                  "lag_nl_ms_tuned", "lag_nh_ms_untuned", "lag_nh_ms_tuned",
                  "nr_rmse_pct_untuned", "nr_rmse_pct_tuned"):
            if k in r:
                row[k] = r[k]
        row["pso"] = {k: r[k] for k in ("particles", "iterations", "seed", "evaluations",
                                        "polish_evaluations", "polish_moves")}
        rows.append(row)
    header = (f"# Adaptive virtual volumes (paper Table 3 analog) for CLM_ImV on E4, the "
              f"{setting.name}\n# setting (volumes by {setting.update}), written by\n"
              "# scripts/e4_adaptive.py / vce_ros.engine.tuning.adaptive.write_table. "
              "Volumes in m^3\n"
              "# (order II, III, V), J of Eq. 20 against the 1 ms benchmark, run_wall_s:\n"
              "# wall time of the 10 s run, lags in ms at 50 % of the speed change against\n"
              "# the benchmark (+ = later), nr_rmse_pct: nL + nH RMSE % against CLM_NR at\n"
              "# 1 ms. adaptive_volumes() interpolates linearly in log(step) on log(volume).\n"
              "# tuned_with: fingerprints of the engine and the model code it was tuned with\n"
              "# (engine.tuning.fingerprint); regenerate with scripts/e4_adaptive.py OUTDIR.\n")
    with open(path or setting.table, "w", encoding="utf-8") as fh:
        fh.write(header)
        yaml.safe_dump({"benchmark": {"solver": BENCHMARK_SOLVER, "step_s": BENCHMARK_STEP,
                                      "scenario": "config/scenarios/e4_deceleration.yaml",
                                      "setting": setting.name,
                                      "volume_update": setting.update},
                        "tuned_with": fingerprint.fingerprints(engine),
                        "objective": _objective_doc(results),
                        "labels": list(VOLUME_LABELS), "rows": _plain(rows)}, fh,
                       sort_keys=False)


def _objective_doc(results):
    """What the table's PSO maximised: the weights of ``objective`` (the same in every row)."""
    weights = {(r["lag_weight_per_ms"], r["nr_weight_per_pct"]) for r in results}
    if len(weights) != 1:
        raise InputError(f"tune results with {len(weights)} different objectives; allowed: one "
                         "objective a table")
    lag, nr = weights.pop()
    return {"maximised": "J (Eq. 20) - lag_weight_per_ms (|nL lag| + |nH lag|) ms "
                         "- nr_weight_per_pct (nL + nH RMSE against CLM_NR at 1 ms) %",
            "lag_weight_per_ms": lag, "nr_weight_per_pct": nr}


def _plain(obj):
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    return obj


def benchmark_smoothness(engine, scenario, scales=(0.1, 0.3, 1.0, 1.5, 3.0), setting=PROJECT):
    """Smoothness figures of ``setting``'s benchmark for its volumes scaled together."""
    out = []
    for s in scales:
        rows = run_scenario(engine, scenario, BENCHMARK_SOLVER, BENCHMARK_STEP,
                            setting.reference(engine) * s,
                            explicit_volumes=setting.explicit).rows
        rec = {"scale": s, "steps": len(rows),
               "fan_max_second_difference": co.raw_second_difference(rows, TRACE, "fan"),
               "rate_reversals": {c: co.rate_reversals(rows, TRACE, c)
                                  for c in co.COMPONENTS}}
        out.append(rec)
    return out
