"""Whether numba's on-disk cache holds the solvers' compiled kernels.

The kernels are compiled with ``cache=True``: the first run after an install, a fresh clone
or an edit of an engine module compiles them (``COMPILE_S``, about a minute on two cores) and
writes them beside the modules (``__pycache__``) or, where that folder is read-only, to
numba's per-user cache (``~/.cache/numba``, or ``NUMBA_CACHE_DIR``). ``cold_solvers`` tells
an executable that it is about to compile, so that it can say so before it goes quiet;
``vce_sim warmup`` fills the cache ahead.
"""
from __future__ import annotations

COMPILE_S = 60  # s, a cold compile of one solver's kernels on two cores (vce_sim warmup)


def _entry_points(solver: str):
    """The compiled kernels a run of ``solver`` enters.

    The NR trim every start does, the solver's loops, and the finite check of the point the
    live plant takes every sample.
    """
    from vce_ros.engine.solvers import improved_run, nr, point, volumetric
    loops = {"nr": (nr.run_steps, nr.run_inputs), "improved": (improved_run.run_inputs,),
             "conventional": (volumetric.run_inputs,)}
    return (nr.solve, point.published_finite) + loops[solver]


def is_cached(kernel) -> bool:
    """True when numba's cache index of ``kernel`` holds a compiled version of its source.

    Reads numba's own index (a missing or stale one is empty); if numba's cache layout
    is not what this expects, answers True (say nothing rather than something wrong).
    """
    try:
        return bool(kernel._cache._cache_file._load_index())
    except (AttributeError, OSError):
        return True


def cold_solvers(solvers) -> list[str]:
    """Those of ``solvers`` whose kernels the next run compiles (their cache is cold)."""
    return [s for s in solvers if not all(is_cached(k) for k in _entry_points(s))]
