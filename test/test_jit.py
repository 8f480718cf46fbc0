"""engine.jit: a cheaper numba start that computes what numba's own start computes.

numba starts without scipy.linalg's package init, and its BLAS still works; cached kernels
load without numba's registries and without parsing their bitcode and give what numba's own
load gives; the symbols read from their machine code are those of their bitcode, and a new
kernel that calls one links it in; numba's runtime functions are compiled once, then loaded
from their cache file, and work the same; kernels compile at LLVM -O1 unless NUMBA_OPT says
otherwise, and once for a kernel's every constant argument.

Each case runs in a fresh interpreter (what a node or ``vce_sim`` start is), since a module
imported by this test process would already be in ``sys.modules``.
"""
import json
import os
import subprocess
import sys

import pytest

STEADY = """
import json, sys
from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.simulation import steady_record
from vce_ros.engine.solvers.steady import Conditions
engine = load_engine()
rec = steady_record(engine, "nr", Conditions(engine, 1.2))
print(json.dumps({"converged": bool(rec["converged"]),
                  "linalg": "scipy.linalg" in sys.modules,
                  "capsules": "scipy.linalg.cython_blas" in sys.modules}))
"""

BLAS = """
import json
import numpy as np
from vce_ros.engine.jit import njit
import scipy.linalg
from scipy.linalg import cython_blas

@njit
def dot(a, b):
    return np.dot(a, b)

a = np.arange(6.0).reshape(2, 3)
b = np.arange(3.0)
print(json.dumps({"numba": dot(a, b).tolist(), "numpy": (a @ b).tolist(),
                  "same_module": cython_blas.__name__,
                  "capi": len(cython_blas.__pyx_capi__)}))
"""

LOADS = """
import json, sys
from numba.core import caching, codegen
from vce_ros.engine import jit
jit.activate()  # numba and its kernels now (activated lazily, it would be at the first solve)
if sys.argv[1] == "numba":
    caching.Cache.load_overload = jit.NUMBA_LOAD_OVERLOAD
    codegen.CPUCodeLibrary._unserialize = classmethod(jit.NUMBA_UNSERIALIZE)
from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.simulation import steady_record
from vce_ros.engine.solvers.steady import Conditions
engine = load_engine()
recs = {s: steady_record(engine, s, Conditions(engine, 1.2)) for s in ("nr", "improved")}
print(json.dumps({"values": {s: {k: float(v) for k, v in r.items() if isinstance(v, float)}
                             for s, r in recs.items()},
                  "registries": "numba.np.random.generator_methods" in sys.modules,
                  "patched": caching.Cache.load_overload is not jit.NUMBA_LOAD_OVERLOAD}))
"""

# every cached kernel a steady solve of each solver loads: the symbols its machine code
# defines (elf_symbols) against those its bitcode defines (numba's way), and a kernel
# compiled here that calls one of them, which links its bitcode in (parsed then)
SYMBOLS = """
import json
import llvmlite.binding as ll
import numpy as np
from numba.core import codegen
from vce_ros.engine import jit
from vce_ros.engine.elf_symbols import defined_symbols
jit.activate()
libraries = []
def _unserialize(cls, cg, state):
    library = jit._unserialize_without_bitcode(cls, cg, state)
    libraries.append((state[2], library))
    return library
codegen.CPUCodeLibrary._unserialize = classmethod(_unserialize)
from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.simulation import steady_record
from vce_ros.engine.solvers.steady import Conditions
from vce_ros.engine.thermo import atmosphere
engine = load_engine()
for solver in ("nr", "improved", "conventional"):
    steady_record(engine, solver, Conditions(engine, 1.2))
same = []
for (obj, bitcode), library in libraries:
    module = ll.parse_bitcode(bitcode)
    names = {g.name for group in (module.functions, module.global_variables) for g in group
             if not g.is_declaration}
    same.append(names == defined_symbols(obj) and len(names) > 5)
@jit.njit
def twice_the_total_pressure(p0, t0, mach):
    return 2.0 * atmosphere.free_stream_total(p0, t0, mach)[0]
linked = twice_the_total_pressure(22632.0, 216.65, 0.8)
unparsed = sum(library.unparsed_bitcode is not None for _, library in libraries)
print(json.dumps({"same": same, "unparsed": unparsed, "linked": linked,
                  "cached": 2.0 * atmosphere.free_stream_total(22632.0, 216.65, 0.8)[0],
                  "runtime": jit.RUNTIME_FROM_CACHE}))
"""


LAZY = """
import json, sys
from vce_ros.plant import param_table
from vce_ros.engine.thermo import gas
from vce_ros.engine.solvers import steady
imported, kind = "numba" in sys.modules, type(gas.h).__name__
value = gas.h(1000.0, 0.0)
print(json.dumps({"imported": imported, "kind": kind, "value": value,
                  "after": "numba" in sys.modules, "kinds": sorted({type(gas.h).__name__,
                  type(steady.nr.solve).__name__, type(gas.cp).__name__})}))
"""


# the runtime's functions compiled once and then loaded from a cache file in a scratch folder
# (argv[1]); a kernel that allocates (the runtime's reference counting) and a steady solve
RUNTIME = """
import json, os, sys
import numpy as np
from vce_ros.engine import jit
jit._runtime_folders = lambda: [sys.argv[1]]
jit.activate()
from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.simulation import steady_record
from vce_ros.engine.solvers.steady import Conditions

@jit.njit
def ones_total(n):
    return np.ones(n).sum()

engine = load_engine()
rec = steady_record(engine, "improved", Conditions(engine, 1.2))
print(json.dumps({"from_cache": jit.RUNTIME_FROM_CACHE, "total": ones_total(7),
                  "values": {k: float(v) for k, v in rec.items() if isinstance(v, float)},
                  "files": {f: os.path.getsize(os.path.join(sys.argv[1], f))
                            for f in os.listdir(sys.argv[1])}}))
"""

# the LLVM optimisation level numba compiles at after activate, with numba imported first or
# not (argv[1]), and the NUMBA_OPT a child process inherits
OPT_LEVEL = """
import json, os, sys
if sys.argv[1] == "numba first":
    import numba
from vce_ros.engine import jit
jit.activate()
from numba.core import config
print(json.dumps({"opt": int(config.OPT), "inherited": os.environ.get("NUMBA_OPT")}))
"""

# a kernel calling another with three constant indices: how many compiles of the callee
CONSTANTS = """
import json
import numpy as np
from vce_ros.engine import jit
jit.activate()

@jit.njit
def put(a, i, value):
    a[i] = value

@jit.njit
def fill(a):
    put(a, 0, 1.0)
    put(a, 1, 2.0)
    put(a, 2, 4.0)
    return a.sum()

print(json.dumps({"sum": fill(np.zeros(3)),
                  "compiled": [[str(t) for t in sig] for sig in put.overloads]}))
"""


def _run(code, *args, env=None):
    out = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                         timeout=300, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_a_steady_solve_never_runs_scipy_linalg_s_package_init():
    got = _run(STEADY)
    assert got == {"converged": True, "linalg": False, "capsules": True}


def test_numba_s_blas_works_and_scipy_linalg_imports_after_the_early_load():
    got = _run(BLAS)
    assert got["numba"] == got["numpy"] == [5.0, 14.0]
    assert got["same_module"] == "scipy.linalg.cython_blas" and got["capi"] > 100


def test_cached_kernels_load_without_the_registries_and_equal_numba_s_own_load():
    ours, numbas = _run(LOADS, "ours"), _run(LOADS, "numba")
    assert (ours["patched"], ours["registries"]) == (True, False)
    assert (numbas["patched"], numbas["registries"]) == (False, True)
    assert len(ours["values"]["nr"]) > 10 and ours["values"]["improved"]["thrust_n"] > 1e4
    assert ours["values"] == numbas["values"]


def test_cached_kernels_define_the_symbols_of_their_bitcode_and_link_into_a_new_kernel():
    got = _run(SYMBOLS)
    assert len(got["same"]) >= 6 and all(got["same"]), got["same"]
    # parsed: free_stream_total's, linked, and the runtime's (every new kernel links it),
    # which is among the loaded libraries when it came from its cache file
    assert got["unparsed"] == len(got["same"]) - 1 - got["runtime"]
    assert got["linked"] == pytest.approx(got["cached"], rel=1e-14)
    assert 6.5e4 < got["linked"] < 7.3e4  # Pa: twice pt0 at 11 km, Mach 0.8 (34.6 kPa)


def test_the_engine_and_the_plants_parameters_load_without_numba_until_a_kernel_runs():
    """Kernels are lazy (``jit.LazyKernel``) until the first one runs.

    A node's --help or a refused argument never imports numba; the first kernel that runs
    makes them all numba's dispatchers, in every module that holds one, so that numba finds
    dispatchers when it resolves a kernel's globals.
    """
    got = _run(LAZY)
    assert (got["imported"], got["kind"], got["after"]) == (False, "LazyKernel", True)
    assert got["kinds"] == ["CPUDispatcher"] and 7.0e5 < got["value"] < 8.0e5  # J/kg at 1000 K


def test_the_runtime_s_functions_are_compiled_once_then_loaded_and_work_the_same(tmp_path):
    first = _run(RUNTIME, str(tmp_path))
    (name, size), = first["files"].items()
    assert not first["from_cache"] and name.startswith("nrt-") and size > 1000
    second = _run(RUNTIME, str(tmp_path))
    assert second["from_cache"] and second["files"] == first["files"]
    (tmp_path / name).write_bytes((tmp_path / name).read_bytes()[:size // 2])  # cut
    third = _run(RUNTIME, str(tmp_path))
    assert not third["from_cache"] and third["files"] == first["files"]  # compiled, rewritten
    for got in (second, third):
        assert got["total"] == first["total"] == 7.0
        assert got["values"] == first["values"] and first["values"]["thrust_n"] > 1e4


def test_a_runtime_cache_file_goes_whole_to_the_first_folder_that_takes_it(tmp_path,
                                                                          monkeypatch):
    from vce_ros.engine import jit
    blocked, full, taken = tmp_path / "a_file", tmp_path / "full", tmp_path / "taken"
    blocked.write_text("not a folder")
    full.mkdir()
    monkeypatch.setattr(jit, "_runtime_folders", lambda: [str(blocked), str(full), str(taken)])
    real_replace = jit.os.replace

    def replace(src, dst):  # the second folder fails at the last step, as a full disk would
        if str(full) in str(dst):
            raise OSError(28, "No space left on device")
        return real_replace(src, dst)

    monkeypatch.setattr(jit.os, "replace", replace)
    jit._write_runtime("nrt-key.bin", (b"machine code", b"bitcode"))
    assert list(full.iterdir()) == [] and [p.name for p in taken.iterdir()] == ["nrt-key.bin"]
    assert jit._read_runtime(taken / "nrt-key.bin") == (b"machine code", b"bitcode")
    (taken / "nrt-key.bin").write_bytes((taken / "nrt-key.bin").read_bytes()[:-1])
    assert jit._read_runtime(taken / "nrt-key.bin") is None  # cut: compiled again


@pytest.mark.parametrize("asked,first,opt,inherited", [
    (None, "ours", 1, "1"),          # numba's -O3 default lowered to jit.COMPILE_OPT
    ("3", "ours", 3, "3"),           # the user's NUMBA_OPT wins
    (None, "numba first", 3, None),  # numba imported before: its settings stand
])
def test_kernels_compile_at_o1_unless_numba_opt_is_set(asked, first, opt, inherited):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_OPT"}
    if asked is not None:
        env["NUMBA_OPT"] = asked
    assert _run(OPT_LEVEL, first, env=env) == {"opt": opt, "inherited": inherited}


def test_a_kernel_called_with_constants_is_compiled_once_for_their_plain_types():
    got = _run(CONSTANTS)
    assert got["sum"] == 7.0
    assert got["compiled"] == [["array(float64, 1d, C)", "int64", "float64"]]
