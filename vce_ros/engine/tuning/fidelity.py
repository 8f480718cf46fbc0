"""Fidelity of a transient against an independent reference run (CLM_NR at the same step).

Both runs are traces with the ``TRACE`` columns on the same time grid. Measures:

* ``t63_<speed>_s``: time from the first command change to 63 % of the speed's total change
  (value before the change to the last value); None when the change is under 0.2 %;
* ``rmse_pct``: RMSE over the whole run of the relative difference of nL, nH, W2, Pt3, Pt6
  and Fn, in %; ``settled_rmse``: the same over the settled segments only (before the first
  command change, and the last ``SETTLED_TAIL_S`` of the run), relative (not %);
* ``min_sm``: the smallest surge margin of fan, CDFS and HPC over the run (fraction);
* ``w2_kink``: the largest step-to-step second difference of W2 (kg/s), a measure of kinks;
* ``ringing_steps(rows)``: steps at which W2 reverses twice running (by ``RINGING_KG_S``).
"""
import numpy as np

from vce_ros.engine.solvers.flowpath import TRACE_COLUMN

RMSE_SIGNALS = ("nl_rpm", "nh_rpm", "w2_kg_s", "pt3_pa", "pt6_pa", "thrust_n")
SPEEDS = ("nl_rpm", "nh_rpm")
MARGINS = ("sm_fan", "sm_cdfs", "sm_hpc")
COMMAND_COLUMNS = ("fuel_flow_kg_s", "nozzle_area_m2", "lpt_guide_area_m2", "msv_opening")
SETTLED_TAIL_S = 0.5
RINGING_KG_S = 0.5  # W2 reversals larger than this (both ways) count as ringing


def first_change_time(rows):
    """Model time (s) of the first step that runs on a changed command (or MSV opening).

    A row holds the state at the start of its step and the command held over that step,
    so this is when the engine first feels the change, whatever the step size.
    """
    cmds = rows[:, [TRACE_COLUMN[c] for c in COMMAND_COLUMNS]]
    moved = np.any(np.abs(cmds - cmds[0]) > 1e-12 * np.maximum(np.abs(cmds[0]), 1.0), axis=1)
    return float(rows[int(np.argmax(moved)) if moved.any() else 0, 0])


def t63(rows, name, t_start):
    """Time (s) after t_start to reach 63.2 % of the total change of a signal; None if tiny.

    The crossing is interpolated linearly between the two rows around it, so runs at
    different steps are measured alike.
    """
    t, y = rows[:, 0], rows[:, TRACE_COLUMN[name]]
    before = y[t <= t_start]
    y0 = before[-1] if len(before) else y[0]
    change = y[-1] - y0
    if abs(change) < 2e-3 * abs(y0):
        return None
    gap = (y - (y0 + 0.632 * change)) * np.sign(change)
    past = (gap >= 0.0) & (t > t_start)
    if not past.any():
        return None
    k = int(np.argmax(past))
    frac = gap[k] / (gap[k] - gap[k - 1]) if t[k - 1] >= t_start and gap[k] > gap[k - 1] else 0.0
    return float(t[k] - frac * (t[k] - t[k - 1]) - t_start)


def ringing_steps(rows, threshold_kg_s=RINGING_KG_S):
    """Steps at which W2 reverses direction twice running, by over ``threshold_kg_s`` each.

    Step-to-step ringing of a numerical mode (a volume faster than the step, relaxed badly)
    shows here; the jump and rebound of W2 at a command step (one reversal) does not count.
    """
    d = np.diff(rows[:, TRACE_COLUMN["w2_kg_s"]])
    flip = (np.abs(d[1:]) > threshold_kg_s) & (np.abs(d[:-1]) > threshold_kg_s) \
        & (np.sign(d[1:]) != np.sign(d[:-1]))
    return int(np.count_nonzero(flip[1:] & flip[:-1]))


def _relative_rmse(a, b, mask):
    return float(np.sqrt(np.mean((a[mask] / b[mask] - 1.0) ** 2))) if mask.any() else 0.0


def fidelity(rows, ref):
    """Measures of ``rows`` against ``ref`` (dict, JSON-ready); both on one time grid."""
    n = min(len(rows), len(ref))
    rows, ref = rows[:n], ref[:n]
    t = ref[:, 0]
    t_start = first_change_time(ref)
    settled = (t < t_start) | (t >= t[-1] - SETTLED_TAIL_S)
    every = np.ones(n, dtype=bool)
    out = {"t_start_s": t_start, "rmse_pct": {}, "settled_rmse": {}, "t63_s": {},
           "t63_ref_s": {}, "min_sm": {}, "min_sm_ref": {}}
    for k in RMSE_SIGNALS:
        a, b = rows[:, TRACE_COLUMN[k]], ref[:, TRACE_COLUMN[k]]
        out["rmse_pct"][k] = 100.0 * _relative_rmse(a, b, every)
        out["settled_rmse"][k] = _relative_rmse(a, b, settled)
    for k in SPEEDS:
        out["t63_s"][k], out["t63_ref_s"][k] = t63(rows, k, t_start), t63(ref, k, t_start)
    for k in MARGINS:
        out["min_sm"][k] = float(rows[:, TRACE_COLUMN[k]].min())
        out["min_sm_ref"][k] = float(ref[:, TRACE_COLUMN[k]].min())
    w2 = TRACE_COLUMN["w2_kg_s"]
    out["w2_kink"] = float(np.abs(np.diff(rows[:, w2], 2)).max()) if n > 2 else 0.0
    out["w2_kink_ref"] = float(np.abs(np.diff(ref[:, w2], 2)).max()) if n > 2 else 0.0
    return out


def t63_error(fid, name):
    """Relative t63 difference of a speed against the reference; 0 when either is None."""
    a, b = fid["t63_s"][name], fid["t63_ref_s"][name]
    return 0.0 if a is None or b is None or b <= 0.0 else a / b - 1.0


def meets_targets(fid, t63_tol=0.03, rmse_pct=0.2, settled=1e-5, sm_points=0.01):
    """List of the targets a fidelity dict misses (empty when all are met).

    Targets: speed t63 within ``t63_tol`` of the reference, RMSE within ``rmse_pct`` %,
    settled RMSE within ``settled``, each smallest surge margin within ``sm_points`` of the
    reference's, and W2 no more kinked than the reference.
    """
    missed = [f"t63 {k} {t63_error(fid, k):+.1%}" for k in SPEEDS
              if abs(t63_error(fid, k)) > t63_tol]
    missed += [f"rmse {k} {v:.3f} %" for k, v in fid["rmse_pct"].items() if v > rmse_pct]
    missed += [f"settled {k} {v:.1e}" for k, v in fid["settled_rmse"].items() if v > settled]
    missed += [f"min sm {k} {fid['min_sm'][k] - fid['min_sm_ref'][k]:+.4f}" for k in MARGINS
               if abs(fid["min_sm"][k] - fid["min_sm_ref"][k]) > sm_points]
    if fid["w2_kink"] > fid["w2_kink_ref"] * (1.0 + 1e-9):
        missed.append(f"w2 kink {fid['w2_kink']:.3g} > {fid['w2_kink_ref']:.3g}")
    return missed
