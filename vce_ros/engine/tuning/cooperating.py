"""Co-operating lines and their cosine similarity (paper Eqs. 19-20). Pure numpy.

A co-operating line of a rotating component is its trajectory in (corrected flow, pressure
ratio) over a transient, each coordinate divided by a reference value. ``lines_from_rows``
takes them from trace rows (``flowpath.TRACE`` columns); the reference is the benchmark's
first trace point by default, which for the E4 deceleration (it starts trimmed at the
design fuel flow) is the design point. Both lines of a comparison are always divided by the
*same* reference, so a shift of one line shows up as a shift, not as a rescaling.

Eq. 19 of the paper places ``n`` points evenly in corrected flow over the range both lines
cover and averages the cosine of the angle between the two tangents there. That assumes a
line that is a single-valued function of corrected flow. Over a transient it is not: the
CDFS and HPC lines hook back when the speeds undershoot and recover, and the turbines are
nearly choked (the HPT corrected flow moves by 0.1 % while its pressure ratio moves by 1 %,
and the line loops). This module therefore parametrises each line by its **normalised arc
length** in the normalised (flow, PR) plane, which reduces to "evenly along the flow" for a
straight monotone line and is defined for any line:

1. drop repeated points (a line does not move while the engine is steady, e.g. before the
   fuel ramp starts); stationary stretches carry no arc length, so they get no samples;
2. resample each line at ``n`` points evenly spaced in arc length from 0 to its total
   length (linear interpolation along the polyline), so sample ``k`` of the benchmark and
   sample ``k`` of the current line are "the same fraction of the way along";
3. tangents by central differences of the resampled points (``np.gradient``), which also
   averages out step-to-step numerical ripple shorter than one sample spacing;
4. ``cos_k = t_ref . t_cur / (|t_ref| |t_cur|)``, mean over ``k``; ``J`` is the sum over
   fan, CDFS, HPC, HPT and LPT (Eq. 20), 5 at most.

Both runs of E4 start at the same trimmed point and end at the same new steady state, so
matching by arc-length fraction pairs physically corresponding points. The measure is
geometric: a line that is only translated (every tangent unchanged) scores 1; a rotated or
bent line scores less.
"""
import numpy as np

from vce_ros.engine.vocabulary import COMPONENTS

DEFAULT_POINTS = 200


def _col(trace, name):
    return list(trace).index(name)


def lines_from_rows(rows, trace, reference=None):
    """Co-operating lines from trace rows: dict component -> (m, 2) array (wc/wc_ref, pr/pr_ref).

    ``reference`` is a dict component -> (wc_ref, pr_ref); None uses each line's first point.
    """
    rows = np.asarray(rows, dtype=float)
    out = {}
    for c in COMPONENTS:
        wc = rows[:, _col(trace, f"wc_{c}_kg_s")]
        pr = rows[:, _col(trace, f"pr_{c}")]
        w0, p0 = (wc[0], pr[0]) if reference is None else reference[c]
        out[c] = np.column_stack((wc / w0, pr / p0))
    return out


def line_reference(rows, trace):
    """Reference values per component: (corrected flow, pressure ratio) of the first row."""
    rows = np.asarray(rows, dtype=float)
    return {c: (float(rows[0, _col(trace, f"wc_{c}_kg_s")]),
                float(rows[0, _col(trace, f"pr_{c}")])) for c in COMPONENTS}


def resample(line, n=DEFAULT_POINTS, tol=1e-12):
    """Line (m, 2) resampled at n points evenly spaced in arc length (first to last point).

    Returns None when the line does not move (total length below ``tol``).
    """
    line = np.asarray(line, dtype=float)
    if len(line) < 2 or not np.all(np.isfinite(line)):
        return None
    seg = np.hypot(*np.diff(line, axis=0).T)
    keep = np.concatenate(([True], seg > tol))
    pts = line[keep]
    s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))))
    if len(pts) < 2 or s[-1] <= tol:
        return None
    q = np.linspace(0.0, s[-1], n)
    return np.column_stack((np.interp(q, s, pts[:, 0]), np.interp(q, s, pts[:, 1])))


def tangents(line, n=DEFAULT_POINTS):
    """Unit tangents (n, 2) of a line at n points evenly spaced in arc length (None: static)."""
    r = resample(line, n)
    if r is None:
        return None
    t = np.gradient(r, axis=0)
    norm = np.hypot(t[:, 0], t[:, 1])
    norm[norm == 0.0] = 1.0
    return t / norm[:, None]


def cosine_similarity(ref_line, line, n=DEFAULT_POINTS):
    """Eq. 19: mean cosine of the angle between the tangents of two lines (1 = same shape).

    Two static lines (neither moves) are identical: 1. One static and one moving: 0.
    """
    a, b = tangents(ref_line, n), tangents(line, n)
    if a is None and b is None:
        return 1.0
    if a is None or b is None:
        return 0.0
    return float(np.mean(np.sum(a * b, axis=1)))


def j_metric(ref_lines, lines, n=DEFAULT_POINTS):
    """Eq. 20: (J, dict component -> cosine) with J the sum over the five components."""
    cos = {c: cosine_similarity(ref_lines[c], lines[c], n) for c in COMPONENTS}
    return float(sum(cos.values())), cos


def smoothness(line, n=DEFAULT_POINTS):
    """Largest second difference along a line resampled at n points evenly in arc length.

    Divided by the sample spacing squared it is the largest curvature-like term; a ripple
    of the model (numerical oscillation) shows up as a large value. Returned raw (units of
    the normalised coordinates) together with the largest turning angle between successive
    tangents in degrees.
    """
    r = resample(line, n)
    if r is None:
        return 0.0, 0.0
    d2 = np.max(np.hypot(*np.diff(r, 2, axis=0).T))
    t = np.diff(r, axis=0)
    ang = np.arctan2(t[:, 1], t[:, 0])
    turn = np.abs((np.diff(ang) + np.pi) % (2 * np.pi) - np.pi)
    return float(d2), float(np.degrees(turn.max()) if len(turn) else 0.0)


def raw_second_difference(rows, trace, component, reference=None):
    """Largest step-to-step second difference of the normalised trace (wc, pr) of a component.

    Measured on the raw time trace (no resampling): a smooth line has a second difference of
    order (rate x step)^2; ringing of the volumes shows up as values far above that.
    """
    line = lines_from_rows(rows, trace, reference)[component]
    return float(np.max(np.abs(np.diff(line, 2, axis=0)))) if len(line) > 2 else 0.0


def rate_reversals(rows, trace, component, rel=1e-2):
    """Number of sign changes of the corrected-flow rate of a component over a trace.

    Only steps whose flow change exceeds ``rel`` of the largest change count, so the tiny
    residual motion of a settled engine is ignored; a smooth deceleration gives a handful,
    a ringing volume hundreds.
    """
    w = np.asarray(rows, dtype=float)[:, _col(trace, f"wc_{component}_kg_s")]
    d = np.diff(w)
    if not len(d) or not np.any(d):
        return 0
    sign = np.sign(d[np.abs(d) > rel * np.abs(d).max()])
    return int(np.count_nonzero(sign[1:] != sign[:-1]))
