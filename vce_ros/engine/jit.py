"""numba's ``njit``, which every compiled kernel takes from here, and a cheaper numba start.

The first time numba loads or compiles a function in a process, it imports its NumPy
implementations (``numba.np.arraymath``), which check that a BLAS is there by importing
``scipy.linalg.cython_blas``. That import runs the ``scipy.linalg`` package's init first:
0.15-0.2 s at every start of a node, a player or ``vce_sim steady`` (about a fifth of a steady
solve's whole process). The check runs then, not when numba is imported, so this module,
which every kernel module imports before it defines a kernel, loads the extension module
``scipy.linalg.cython_blas`` on its own, under its own name, without its package's init (20-40
ms, ``load_blas_capsules``): numba's check finds it in ``sys.modules``, and it is the module
numba's BLAS calls use (``test/test_jit.py`` runs ``np.dot`` in a kernel; the kernels here do
not need it: ``solvers/linalg.py`` solves the small systems itself). A later ``import
scipy.linalg`` (python-control, the linear-model subcommands) runs the package's init as usual,
and ``from scipy.linalg import cython_blas`` or ``import scipy.linalg.cython_blas`` give the
same module; only the attribute ``scipy.linalg.cython_blas`` of a package imported later is not
set (nothing here or in numba, scipy or python-control reads it so). Where scipy or that file
is not found, nothing is loaded and numba checks as it always does.
"""
import importlib.machinery
import importlib.util
import os
import sys

from numba import njit

BLAS_MODULE = "scipy.linalg.cython_blas"


def _blas_extension_path():
    """The file of scipy's ``linalg/cython_blas`` extension module, or None."""
    try:
        spec = importlib.util.find_spec("scipy")  # finds the package without importing it
    except (ImportError, ValueError):
        return None
    folders = spec.submodule_search_locations if spec is not None else None
    for folder in folders or ():
        for suffix in importlib.machinery.EXTENSION_SUFFIXES:
            path = os.path.join(folder, "linalg", "cython_blas" + suffix)
            if os.path.isfile(path):
                return path
    return None


def load_blas_capsules() -> bool:
    """Load ``scipy.linalg.cython_blas`` without ``scipy.linalg``'s init; True if it is loaded."""
    if BLAS_MODULE in sys.modules:
        return True
    path = _blas_extension_path()
    if path is None:
        return False
    spec = importlib.util.spec_from_file_location(BLAS_MODULE, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[BLAS_MODULE] = module
    try:
        spec.loader.exec_module(module)
    except (ImportError, OSError):
        del sys.modules[BLAS_MODULE]
        return False
    return True


load_blas_capsules()

__all__ = ["njit", "load_blas_capsules"]
