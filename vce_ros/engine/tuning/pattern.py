"""Compass search (maximising): the local polish of the swarm's best point.

PSO finds the basin; near its best point the swarm has collapsed and moves by chance. The
compass search takes the best point further: each round evaluates the 2 d points one step
``h`` along each coordinate either way (together, as the swarm is evaluated, so a pool or a
cluster evaluates them at once), moves to the best of them if it is better, and otherwise
halves ``h``; it ends when ``h`` falls below ``min_step`` or after ``max_rounds``. It never
returns a point worse than the one it started from, and points stay inside the bounds.
"""
from dataclasses import dataclass

import numpy as np


@dataclass
class PolishResult:
    """Best position and value, the rounds that moved, number of evaluations."""

    x: np.ndarray
    f: float
    moves: int
    evaluations: int


def polish(evaluate, x0, f0, lower, upper, step, min_step, max_rounds=40):
    """Maximise ``evaluate`` (positions (p, d) -> values (p,)) from ``x0`` (value ``f0``)."""
    x, f = np.asarray(x0, dtype=float).copy(), float(f0)
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    directions = np.vstack((np.eye(len(x)), -np.eye(len(x))))
    h, moves, evaluations = float(step), 0, 0
    for _ in range(max_rounds):
        if h < min_step:
            break
        candidates = np.clip(x + h * directions, lower, upper)
        values = np.asarray(evaluate(candidates), dtype=float).reshape(len(candidates))
        values = np.where(np.isfinite(values), values, -np.inf)
        evaluations += len(candidates)
        k = int(np.argmax(values))
        if values[k] > f:
            x, f, moves = candidates[k].copy(), float(values[k]), moves + 1
        else:
            h *= 0.5
    return PolishResult(x, f, moves, evaluations)
