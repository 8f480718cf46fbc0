"""A small particle swarm optimiser (global-best PSO, maximising), pure numpy.

Standard update of Kennedy and Eberhart with an inertia weight (Shi and Eberhart) and the
constriction-equivalent defaults of Clerc and Kennedy (w = 0.7298, c1 = c2 = 1.49618):

    v <- w v + c1 r1 (p_best - x) + c2 r2 (g_best - x),   x <- x + v

with r1, r2 uniform in [0, 1) per particle and dimension, the velocity clamped to
``vmax_frac`` of the search range per dimension, and positions kept inside the bounds
(a particle that leaves the box is put back on the bound and that velocity component is
zeroed). The swarm is evaluated together: ``evaluate`` receives all positions (p, d) at
once and returns p objective values, so it may use several processes or a batched model.
A non-finite objective counts as minus infinity. With the same ``seed`` (or an equal
``numpy.random.Generator`` state) and a deterministic ``evaluate`` the run is reproducible.
``initial`` positions (e.g. the current best guess) replace the first random particles, so
the result is never worse than the best of them.
"""
from dataclasses import dataclass, field

import numpy as np


@dataclass
class PSOResult:
    """Best position and value, per-iteration best values, number of evaluations."""

    x: np.ndarray
    f: float
    history: list = field(default_factory=list)
    evaluations: int = 0


def maximize(evaluate, lower, upper, particles=16, iterations=30, seed=0, initial=None,
             inertia=0.7298, cognitive=1.49618, social=1.49618, vmax_frac=0.2,
             progress=None):
    """Maximise ``evaluate`` (positions (p, d) -> values (p,)) inside [lower, upper].

    ``seed`` is an int, None or a numpy Generator. ``progress`` is None or a callable called
    after each swarm evaluation with the current best value (e.g. a tqdm update).
    Returns a ``PSOResult``; ``history[0]`` is the best of the initial swarm.
    """
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    if lower.shape != upper.shape or lower.ndim != 1 or np.any(upper <= lower):
        raise ValueError("bounds must be 1-D arrays of equal length with upper > lower")
    if particles < 1 or iterations < 0:
        raise ValueError("particles >= 1 and iterations >= 0 are required")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    span = upper - lower
    vmax = vmax_frac * span
    x = lower + rng.random((particles, len(lower))) * span
    if initial is not None:
        init = np.atleast_2d(np.asarray(initial, dtype=float))[:particles]
        x[:len(init)] = np.clip(init, lower, upper)
    v = (rng.random(x.shape) * 2.0 - 1.0) * vmax

    def _eval(pos):
        f = np.asarray(evaluate(pos), dtype=float).reshape(len(pos))
        return np.where(np.isfinite(f), f, -np.inf)

    f = _eval(x)
    pbest, pbest_f = x.copy(), f.copy()
    g = int(np.argmax(pbest_f))
    history = [float(pbest_f[g])]
    evaluations = particles
    if progress is not None:
        progress(history[-1])
    for _ in range(iterations):
        r1 = rng.random(x.shape)
        r2 = rng.random(x.shape)
        v = (inertia * v + cognitive * r1 * (pbest - x) + social * r2 * (pbest[g] - x))
        v = np.clip(v, -vmax, vmax)
        x = x + v
        out = (x < lower) | (x > upper)
        x = np.clip(x, lower, upper)
        v[out] = 0.0
        f = _eval(x)
        evaluations += particles
        better = f > pbest_f
        pbest[better], pbest_f[better] = x[better], f[better]
        g = int(np.argmax(pbest_f))
        history.append(float(pbest_f[g]))
        if progress is not None:
            progress(history[-1])
    return PSOResult(pbest[g].copy(), float(pbest_f[g]), history, evaluations)
