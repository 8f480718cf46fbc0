"""Adaptive virtual volume: cosine metric (Eqs. 19-20), PSO, tuning, tuned-table lookup."""
import ast
import math
import warnings

import numpy as np
import pytest
import yaml

from vce_ros.tools.cli import main
from vce_ros.engine.tuning import adaptive, fingerprint, pattern, pso
from vce_ros.engine.tuning.settings import PAPER, SETTINGS
from vce_ros.engine.tuning import cooperating as co
from vce_ros.engine.definition import load_engine, reference_volumes
from vce_ros.engine.solvers.improved import VOLUME_LABELS


def _curve(n=400):
    s = np.linspace(0.0, 1.0, n)
    return np.column_stack((1.0 - 0.2 * s, 1.0 - 0.25 * s - 0.05 * s ** 2))


def _lines(line):
    return {c: line for c in co.COMPONENTS}


def _rotate(line, deg):
    a = math.radians(deg)
    r = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    return (line - line[0]) @ r.T + line[0]


# ---- cosine similarity -----------------------------------------------------------------

def test_identical_lines_give_one_per_component_and_j_five():
    j, cos = co.j_metric(_lines(_curve()), _lines(_curve()))
    assert all(c == pytest.approx(1.0, abs=1e-12) for c in cos.values())
    assert j == pytest.approx(5.0, abs=1e-12)


def test_perpendicular_tangents_give_zero():
    t = np.linspace(0.0, 1.0, 100)
    horizontal = np.column_stack((t, np.zeros_like(t)))
    vertical = np.column_stack((np.zeros_like(t), t))
    assert co.cosine_similarity(horizontal, vertical) == pytest.approx(0.0, abs=1e-12)
    # a line run backwards has opposite tangents: -1
    assert co.cosine_similarity(horizontal, horizontal[::-1]) == pytest.approx(-1.0)


def test_translated_copy_scores_one_rotated_or_bent_copy_less():
    line = _curve()
    shifted = line + np.array([0.0, 0.03])  # pure translation in PR
    assert co.cosine_similarity(line, shifted) == pytest.approx(1.0, abs=1e-12)
    rotated = _rotate(line, 10.0)
    assert co.cosine_similarity(line, rotated) == pytest.approx(math.cos(math.radians(10)),
                                                                abs=1e-9)
    bent = line.copy()
    bent[:, 1] += 0.05 * np.sin(np.linspace(0, 3 * np.pi, len(line)))
    assert co.cosine_similarity(line, bent) < 0.99


def test_resampling_ignores_sampling_density_and_stationary_points():
    line = _curve(400)
    # same geometric line sampled unevenly, with a long stationary stretch at the start
    s = np.linspace(0.0, 1.0, 57) ** 3
    coarse = np.column_stack((1.0 - 0.2 * s, 1.0 - 0.25 * s - 0.05 * s ** 2))
    coarse = np.vstack([np.repeat(coarse[:1], 500, axis=0), coarse])
    assert co.cosine_similarity(line, coarse) > 0.9999


def test_lines_from_rows_normalise_by_the_reference():
    from vce_ros.engine.solvers.simulation import TRACE
    rows = np.zeros((3, len(TRACE)))
    for j, c in enumerate(co.COMPONENTS):
        rows[:, TRACE.index(f"wc_{c}_kg_s")] = [10.0 + j, 9.0, 8.0]
        rows[:, TRACE.index(f"pr_{c}")] = [2.0, 1.9, 1.8]
    lines = co.lines_from_rows(rows, TRACE, co.line_reference(rows, TRACE))
    assert lines["fan"][0] == pytest.approx([1.0, 1.0])
    assert lines["fan"][2] == pytest.approx([0.8, 0.9])


# ---- PSO -------------------------------------------------------------------------------

def _sphere(x):
    return -np.sum((x - np.array([0.3, -1.2, 2.0])) ** 2, axis=1)


def _rosenbrock(x):
    return -((1 - x[:, 0]) ** 2 + 100.0 * (x[:, 1] - x[:, 0] ** 2) ** 2)


def test_pso_finds_sphere_optimum():
    res = pso.maximize(_sphere, [-5] * 3, [5] * 3, particles=20, iterations=80, seed=3)
    assert res.x == pytest.approx([0.3, -1.2, 2.0], abs=1e-3)
    assert res.evaluations == 20 * 81
    assert all(b >= a for a, b in zip(res.history, res.history[1:]))


def test_pso_finds_rosenbrock_optimum():
    res = pso.maximize(_rosenbrock, [-2, -2], [2, 2], particles=30, iterations=200, seed=5)
    assert res.x == pytest.approx([1.0, 1.0], abs=2e-2)
    assert res.f > -1e-3


def test_pso_is_reproducible_with_a_seed_and_respects_bounds():
    seen = []

    def f(x):
        seen.append(x.copy())
        return _sphere(x)

    a = pso.maximize(f, [0, 0, 0], [1, 1, 1], particles=8, iterations=10, seed=42)
    b = pso.maximize(_sphere, [0, 0, 0], [1, 1, 1], particles=8, iterations=10, seed=42)
    c = pso.maximize(_sphere, [0, 0, 0], [1, 1, 1], particles=8, iterations=10, seed=43)
    assert np.array_equal(a.x, b.x) and a.history == b.history
    assert not np.array_equal(a.x, c.x)
    allx = np.concatenate(seen)
    assert allx.min() >= 0.0 and allx.max() <= 1.0
    assert a.x == pytest.approx([0.3, 0.0, 1.0], abs=1e-2)  # optimum on the bounds


def test_pso_seeded_initial_particle_is_never_lost_and_nan_is_worst():
    def f(x):
        out = _sphere(x)
        out[x[:, 0] > 0.5] = np.nan
        return out

    res = pso.maximize(f, [-5] * 3, [5] * 3, particles=4, iterations=0, seed=1,
                       initial=[[0.3, -1.2, 2.0]])
    assert res.f == pytest.approx(0.0) and res.x == pytest.approx([0.3, -1.2, 2.0])


# ---- tuning on a short scenario ----------------------------------------------------------

SHORT_DECEL = {"name": "short_decel", "duration_s": 3.0, "mode": "double_bypass",
               "commands": {"fuel_flow": [[0.0, 1.588], [0.5, 1.588], [1.5, 1.2],
                                          [3.0, 1.2]]}}


def test_tuned_j_not_below_untuned_on_a_short_scenario():
    r = adaptive.tune(0.01, particles=4, iterations=2, seed=0, scenario=SHORT_DECEL,
                      workers=2, progress=False)
    assert r["objective_tuned"] >= r["objective_untuned"] and r["J_untuned"] > 0.0
    assert r["J_tuned"] <= 5.0 + 1e-12 and r["nr_rmse_pct_tuned"] > 0.0
    assert list(r["volumes_m3"]) == list(VOLUME_LABELS)
    geo = reference_volumes(load_engine(), VOLUME_LABELS)
    assert all(g * (1 - 1e-9) <= v <= g * adaptive.PROJECT.high * (1 + 1e-9)
               for g, v in zip(geo, r["volumes_m3"].values()))
    assert r["evaluations"] == 4 * 3 + r["polish_evaluations"]
    for k in ("lag_nl_ms_untuned", "lag_nl_ms_tuned", "lag_nh_ms_untuned", "lag_nh_ms_tuned"):
        assert math.isfinite(r[k])


def test_the_paper_setting_tunes_j_alone_with_explicit_volumes_free_to_shrink():
    r = adaptive.tune(0.01, particles=4, iterations=2, seed=0, scenario=SHORT_DECEL,
                      workers=2, progress=False, setting=PAPER)
    assert r["setting"] == "paper" and r["volume_update"] == "explicit Euler"
    assert r["lag_weight_per_ms"] == r["nr_weight_per_pct"] == 0.0
    assert r["objective_tuned"] == r["J_tuned"] and r["objective_untuned"] == r["J_untuned"]
    assert r["J_tuned"] >= r["J_untuned"] > 4.9
    ref = PAPER.reference(load_engine())
    assert all(g * PAPER.low * (1 - 1e-9) <= v <= g * PAPER.high * (1 + 1e-9)
               for g, v in zip(ref, r["volumes_m3"].values()))
    assert r["evaluations"] == 4 * 3 + r["polish_evaluations"]


def test_the_compass_search_climbs_to_the_peak_and_stays_in_bounds():
    peak = np.array([0.3, -0.2])

    def hill(x):
        return -np.sum((np.asarray(x) - peak) ** 2, axis=1)
    res = pattern.polish(hill, [0.0, 0.0], hill([[0.0, 0.0]])[0], [-1.0, -1.0], [1.0, 1.0],
                         0.1, 1e-4, max_rounds=200)
    assert np.allclose(res.x, peak, atol=1e-3) and res.moves > 0
    assert res.evaluations % 4 == 0  # each round: a step either way along both axes
    boxed = pattern.polish(hill, [0.0, 0.0], hill([[0.0, 0.0]])[0], [-1.0, 0.0], [0.1, 1.0],
                           0.1, 1e-4, max_rounds=200)
    assert np.allclose(boxed.x, [0.1, 0.0], atol=1e-3)  # the peak outside: on the bounds
    flat = pattern.polish(lambda x: np.zeros(len(x)), [0.5, 0.5], 0.0, [0, 0], [1, 1], 0.1,
                          0.01)
    assert np.array_equal(flat.x, [0.5, 0.5]) and flat.moves == 0  # never a worse point


def test_unstable_particle_is_a_bad_particle_not_a_crash():
    engine = load_engine()
    # a slam from idle to the fuel maximum: at 10 ms, volumes of 1e-4 m^3 (a hundred times
    # below the combustor's) fail within a few steps; at 1 ms the geometric ones run through
    scen = adaptive.load_scenario({"name": "slam", "duration_s": 1.0, "commands": {
        "fuel_flow": [[0.0, 0.3], [0.2, 0.3], [0.2, 1.8], [1.0, 1.8]]}})
    bench = adaptive.run_benchmark(engine, scen)
    r = adaptive.evaluate(engine, scen, 0.01, [1e-4] * len(VOLUME_LABELS), bench)
    assert not r["ok"] and r["J"] == 0.0
    same = adaptive.evaluate(engine, scen, 0.001, reference_volumes(engine, VOLUME_LABELS),
                             bench)
    assert same["ok"] and same["J"] == pytest.approx(5.0, abs=1e-12)


def test_cli_tune_json(capsys):
    """The JSON of a tune without the compass search: the swarm's runs only, its best kept."""
    import json
    code = main(["tune", "--step", "0.01", "--particles", "2", "--iterations", "1",
                 "--polish-rounds", "0", "--workers", "1", "--no-progress", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    for k in ("step_s", "volumes_m3", "J_untuned", "J_tuned", "wall_s"):
        assert k in out
    assert len(out["volumes_m3"]) == len(VOLUME_LABELS)
    assert out["objective_tuned"] >= out["objective_untuned"]
    assert (out["polish_rounds"], out["polish_evaluations"], out["polish_moves"]) == (0, 0, 0)
    assert out["evaluations"] == 2 * (1 + 1)


# ---- tuned table -------------------------------------------------------------------------

def _table():
    v1 = np.array([0.5, 0.5, 0.3, 0.5, 0.5, 1.0])
    v10 = np.array([5.0, 0.05, 3.0, 0.5, 0.1, 10.0])
    return [{"step_s": 0.001, "volumes": v1}, {"step_s": 0.01, "volumes": v10}]


def test_adaptive_volumes_tabulated_step_returns_its_row():
    t = _table()
    assert np.array_equal(adaptive.adaptive_volumes(0.001, t), t[0]["volumes"])
    assert np.array_equal(adaptive.adaptive_volumes(0.01, t), t[1]["volumes"])


def test_adaptive_volumes_interpolates_monotonically_in_log_step():
    t = _table()
    mid = adaptive.adaptive_volumes(math.sqrt(0.001 * 0.01), t)
    assert mid == pytest.approx(np.sqrt(t[0]["volumes"] * t[1]["volumes"]))
    steps = np.geomspace(0.001, 0.01, 30)
    vols = np.array([adaptive.adaptive_volumes(s, t) for s in steps])
    d = np.diff(vols, axis=0)
    sign = np.sign(t[1]["volumes"] - t[0]["volumes"])
    assert np.all(d * sign >= -1e-15)


def test_adaptive_volumes_clamps_outside_the_table_with_a_warning():
    t = _table()
    with pytest.warns(adaptive.ClampedStepWarning, match="outside the tuned table"):
        v = adaptive.adaptive_volumes(0.05, t)
    assert np.array_equal(v, t[1]["volumes"])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        adaptive.adaptive_volumes(0.004, t)
    with pytest.raises(ValueError):
        adaptive.adaptive_volumes(0.0, t)


def test_shipped_table_has_the_benchmark_row_and_tuned_rows():
    engine = load_engine()
    rows = adaptive.load_table()
    steps = [r["step_s"] for r in rows]
    assert steps[0] == 0.001 and {0.002, 0.005, 0.01} <= set(steps)
    assert np.array_equal(rows[0]["volumes"], reference_volumes(engine, VOLUME_LABELS))
    for r in rows[1:]:    # PSO's score (J less lag and NR-error weights) never gets worse
        score = {k: r[f"J_{k}"] - adaptive.DEFAULT_LAG_WEIGHT * (
            abs(r[f"lag_nl_ms_{k}"]) + abs(r[f"lag_nh_ms_{k}"]))
            - adaptive.DEFAULT_NR_WEIGHT * r[f"nr_rmse_pct_{k}"] for k in ("tuned", "untuned")}
        assert score["tuned"] >= score["untuned"] - 1e-9, r["step_s"]
        assert np.array_equal(adaptive.adaptive_volumes(r["step_s"]), r["volumes"])


# ---- what a table was tuned with ---------------------------------------------------------

@pytest.mark.parametrize("setting", sorted(SETTINGS))
def test_the_packaged_table_was_tuned_with_this_engine_and_model_code(setting):
    """CI's stale-table check: regenerate with ``scripts/e4_adaptive.py OUTDIR --setting S``."""
    path = SETTINGS[setting].table
    doc = yaml.safe_load(open(path, encoding="utf-8"))
    assert fingerprint.staleness(doc, load_engine()) == []
    assert doc["benchmark"]["setting"] == setting
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        adaptive.load_table(path, engine=load_engine())


def test_the_paper_settings_table_raises_j_at_every_step_from_the_papers_volumes():
    rows = adaptive.load_table(PAPER.table)
    assert np.array_equal(rows[0]["volumes"], PAPER.reference(load_engine()))
    assert [r["step_s"] for r in rows] == [0.001, *adaptive.TUNED_STEPS]
    untuned = [r["J_untuned"] for r in rows[1:]]
    assert all(a > b for a, b in zip(untuned, untuned[1:]))  # Fig. 5a: J falls with the step
    for r in rows[1:]:
        assert r["J_tuned"] > r["J_untuned"] and r["objective_tuned"] == r["J_tuned"]


def _table_file(tmp_path, name, **tuned_with):
    """A copy of the packaged table with its fingerprints replaced (None: removed)."""
    doc = yaml.safe_load(open(adaptive.TABLE_PATH, encoding="utf-8"))
    doc.pop("tuned_with", None)
    if tuned_with:
        doc["tuned_with"] = tuned_with
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def test_a_stale_table_warns_once_naming_what_changed(tmp_path):
    engine = load_engine()
    now = fingerprint.fingerprints(engine)
    other_code = _table_file(tmp_path, "code.yaml", engine_sha256=now["engine_sha256"],
                             model_code_sha256="0" * 64)
    with pytest.warns(fingerprint.StaleTableWarning, match="model_code_sha256 000000000000"):
        adaptive.load_table(other_code, engine)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        adaptive.load_table(other_code, engine)  # once
    other_engine = _table_file(tmp_path, "engine.yaml", engine_sha256="1" * 64,
                               model_code_sha256=now["model_code_sha256"])
    with pytest.warns(fingerprint.StaleTableWarning, match="engine_sha256 111111111111"):
        adaptive.load_table(other_engine, engine)
    with pytest.warns(fingerprint.StaleTableWarning, match="no tuned_with"):
        adaptive.load_table(_table_file(tmp_path, "none.yaml"))
    current = _table_file(tmp_path, "current.yaml", **now)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rows = adaptive.load_table(current, engine)
    assert len(rows) == len(yaml.safe_load(current.read_text())["rows"])


def test_the_code_fingerprint_sees_code_not_docstrings_or_comments():
    def dump(source):
        return ast.dump(fingerprint._without_docstrings(ast.parse(source)))

    base = 'def f(x):\n    """Twice x."""\n    return 2.0 * x\n'
    assert dump(base) == dump('def f(x):\n    """Two x."""\n    return 2.0 * x  # doubled\n')
    assert dump(base) != dump('def f(x):\n    """Twice x."""\n    return 2.1 * x\n')
    assert dump('def f():\n    """Only a docstring."""\n') == dump("def f():\n    pass\n")
    assert len(fingerprint.model_fingerprint()) == 64
