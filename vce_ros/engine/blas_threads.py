"""One BLAS thread for the executables, unless the user asks for more (no numpy import here).

numpy's OpenBLAS starts a thread per core when it loads, and they spin: on two cores about
0.2 s of CPU time of every ``vce_sim`` call, node and player that runs the model (``vce_sim
steady --fuel-flow 1.2 --json``: 0.81 s of CPU with them, 0.57 s with one; medians of 5), and
a core taken from a plant running beside it. The model's linear algebra is on matrices of a
few rows (``solvers/linalg.py`` solves them itself); batch studies and tuning run in processes.
So ``vce_ros.nodes`` and ``vce_ros.tools``, the packages of the console scripts, ask for one
thread before anything loads numpy. A library user importing ``vce_ros.engine`` alone is left
as they are.
"""
import os

BLAS_THREADS_VARIABLE = "OPENBLAS_NUM_THREADS"


def one_blas_thread() -> None:
    """Set ``OPENBLAS_NUM_THREADS=1`` unless it is set (it takes effect if numpy is not loaded)."""
    os.environ.setdefault(BLAS_THREADS_VARIABLE, "1")
