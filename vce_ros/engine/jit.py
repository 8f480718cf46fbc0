"""numba's ``njit``, which every compiled kernel takes from here, and a cheaper numba start.

Seven costs are cut here: numba's import where no kernel runs, scipy.linalg's package init,
the registries numba loads before it takes a kernel from its cache, the parsing of a cached
kernel's bitcode, the compile of numba's runtime functions, half of LLVM's optimisation work
in a compile, and the compiles of one kernel for each constant it is called with.

**Lazy kernels.** ``njit`` returns a ``LazyKernel`` until the first kernel of the process
runs; that call (or reading an attribute numba's dispatcher has, such as ``overloads``)
runs ``activate``: numba is imported (0.2-0.4 s), every lazy kernel made its dispatcher, and
each module attribute that holds one replaced by it, so that numba finds dispatchers when it
resolves a kernel's globals; a kernel defined after that is a dispatcher at once. So the
engine, its design point (``design_memo``) and a node's parameter table load without numba:
``vce_plant --help`` and a refused command line take 0.35 s instead of 0.64 s (three runs
each, interleaved), and every kernel computes what it did.

**scipy.linalg.**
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

**Cached kernels without the compiler's registries.** Before it loads a kernel from its
on-disk cache, numba "refreshes" its target context: it imports and installs the typing and
lowering registries of everything it can compile (NumPy's array functions, typed containers,
jitclass, random generators ...): 0.1-0.15 s of every process that runs a kernel (``vce_sim
steady --fuel-flow 1.2 --json`` 0.63 s with them, 0.51 s without, medians of 7). A cached
kernel is machine code; to link it, numba needs only the symbols of its runtime (NRT,
initialised by ``rtsys.initialize``), of its C helpers and math functions (installed when
the target context is made) and the hash secrets ``numba.cpython.hashing`` installs at its
import. ``load_cached_without_refresh`` makes the cache load do just that, for the numba
versions of ``REFRESH_FREE_LOAD_VERSIONS`` (read in their sources: nothing else installs a
symbol). A kernel that is not in the cache is compiled
as before, and compiling refreshes the contexts itself (``CompilerBase.__init__``).
``test/test_jit.py`` checks the results equal those of numba's own load.

**Cached kernels without parsing their bitcode.** numba caches a kernel as its machine code
and its bitcode, which a later compile links in when it calls the kernel. At every load
numba parses the whole bitcode at once, only to learn the symbols the kernel defines (the
execution engine's lookups check them): 35-45 ms of ``vce_sim steady`` (7 kernels), more in a
node. ``load_cached_without_bitcode`` reads those names from the machine code's ELF symbol
table (``elf_symbols``; the same names as the bitcode's, ``test/test_jit.py``) and parses the
bitcode the first time a compile links the kernel (``_get_module_for_linking``). Where the
machine code is not 64-bit ELF, or for another numba, numba's own load runs.

**The runtime's functions from a cache too.** Every process that runs a kernel initialises
numba's runtime (NRT), which compiles its reference-counting functions from LLVM IR: 40-65
ms, the same machine code every time. ``load_runtime_from_cache`` makes that compile keep
its machine code and bitcode in a file (``nrt-<key>.bin``, the key hashing numba's and
llvmlite's versions, the CPU numba compiles for and the runtime's IR) in the first writable
folder of ``NUMBA_CACHE_DIR``, this package's ``engine/__pycache__`` and numba's per-user
cache, and later processes load it as numba loads a cached kernel. A file that is missing,
cut or of another key is compiled again (and rewritten); for another numba nothing changes.

**Kernels compiled at LLVM -O1.** numba optimises at -O3 unless told otherwise; ``activate``
sets ``NUMBA_OPT`` to ``COMPILE_OPT`` (1) before it imports numba, unless the variable is set
(the user's level wins) or numba was imported before (its settings are read at its import).
A cold compile of CLM_ImV's kernels in one process: 43 s against 55 s at -O3 (both at once,
two runs). The traces of E2 and E3 in all three solvers are equal to the bit. A step
takes as long for CLM_ImV and CLM_V (medians of the interleaved pairs' ratios 0.995 and 1.01,
``vce_sim bench``) and 12 % longer for NR, whose 25 ms steps cost a model second a tenth of
CLM_ImV's. Child processes inherit the variable, so they compile at the same level.

**One compile for all constant arguments.** A kernel that calls another has numba compile the
callee for the argument types of the call, and numba types a constant (a station index such
as ``S44``, a flag, an iteration limit) as a literal of its own value: ``flowpath.set_station``
was compiled 22 times, ``nr.solve`` 3 times (6.8 s), ``nr._jacobian`` twice. Every dispatcher
made here (``typed_on_plain_types``) takes the calling kernel's argument types without their
literal values, so one compile serves every call. Cold compiles, the old and the new code at
once: CLM_ImV's kernels 50.3 -> 41.6 s, CLM_V's and NR's 46.8 -> 41.1 s; the whole warm-up
(two processes) 46.2 -> 44.4 s and 38.6 -> 36.3 s, in two pairs. The traces of E2 and E3 in
the three solvers are equal to the bit and the steps as fast (``vce_sim bench``, interleaved).
No kernel here asks for a literal argument (``numba.literally``).
"""
import functools
import hashlib
import importlib
import importlib.machinery
import importlib.util
import os
import struct
import sys

from vce_ros.engine.cache_files import write_whole
from vce_ros.engine.elf_symbols import defined_symbols

BLAS_MODULE = "scipy.linalg.cython_blas"
# numba versions whose sources were read for the symbols a cached kernel links against
REFRESH_FREE_LOAD_VERSIONS = ("0.68",)
NUMBA_LOAD_OVERLOAD = None  # numba's own Cache.load_overload (refresh, then load), at activate
# numba's own CPUCodeLibrary._unserialize and _get_module_for_linking, at activate
NUMBA_UNSERIALIZE = NUMBA_MODULE_FOR_LINKING = None
RUNTIME_MAGIC = b"vce_ros-nrt-1\n"  # the runtime cache file's first bytes
RUNTIME_FROM_CACHE = False  # whether this process's runtime functions came from the cache
COMPILE_OPT = "1"  # LLVM optimisation level the kernels compile at, unless NUMBA_OPT is set


class LazyKernel:
    """A function ``njit`` will compile, made a numba dispatcher when a process first needs one.

    Calling it or reading an attribute of the dispatcher (``overloads`` ...) activates numba
    (``activate``), which swaps every lazy kernel of the loaded modules for its dispatcher.
    """

    def __init__(self, func, options):
        functools.update_wrapper(self, func)
        self.py_func, self.options, self.dispatcher = func, options, None
        _PENDING.append(self)

    def __call__(self, *args, **kwargs):
        return _dispatcher(self)(*args, **kwargs)

    def __getattr__(self, name):
        if name in ("py_func", "options", "dispatcher"):
            raise AttributeError(name)
        return getattr(_dispatcher(self), name)


_PENDING: list[LazyKernel] = []
_NUMBA = None  # the numba module once activated
# the modules imported whole before this one, which cannot hold a lazy kernel (``activate``
# does not look in them); those under way (importing this one) can
_EARLIER = frozenset(name for name, module in sys.modules.items()
                     if not getattr(getattr(module, "__spec__", None), "_initializing", False))


def njit(*args, **options):
    """Numba's ``njit``: lazy until the first kernel runs, a dispatcher after that.

    ``@njit`` or ``@njit(option=...)``, as numba's.
    """
    def decorate(func):
        if _NUMBA is None:
            return LazyKernel(func, options)
        return typed_on_plain_types(_NUMBA.njit(**options)(func))
    return decorate(args[0]) if args else decorate


def _dispatcher(kernel):
    activate()
    return kernel.dispatcher


def activate():
    """Import numba, make every lazy kernel a dispatcher and put it where the modules hold it.

    Numba resolves a kernel's globals when it compiles or loads it, so every module's
    references to lazy kernels are replaced before any kernel runs.
    """
    global _NUMBA, NUMBA_LOAD_OVERLOAD
    if _NUMBA is not None:
        return
    holders = [m for name, m in sys.modules.items() if name not in _EARLIER]  # before numba's
    if "numba" not in sys.modules:  # numba reads its settings at its import
        os.environ.setdefault("NUMBA_OPT", COMPILE_OPT)
    import numba
    from numba.core import caching
    NUMBA_LOAD_OVERLOAD = caching.Cache.load_overload
    load_blas_capsules()
    load_cached_without_refresh()
    load_cached_without_bitcode()
    load_runtime_from_cache()
    for kernel in _PENDING:
        kernel.dispatcher = typed_on_plain_types(numba.njit(**kernel.options)(kernel.py_func))
    for module in holders:
        names = getattr(module, "__dict__", {})
        for name, value in list(names.items()):
            if isinstance(value, LazyKernel):
                names[name] = value.dispatcher
    _PENDING.clear()
    _NUMBA = numba


def typed_on_plain_types(dispatcher):
    """``dispatcher``, which a kernel calling it compiles for plain argument types.

    numba compiles a kernel called from another once for each set of argument types, and a
    constant argument (a station index, a flag, an iteration limit) has a literal type of its
    own value: ``set_station`` was compiled 22 times, ``nr.solve`` 3 times. Here the calling
    kernel's argument types lose their literal values, so one compile serves every call.
    """
    from numba.core import types
    template = dispatcher.get_call_template

    def get_call_template(args, kws):
        return template(tuple(types.unliteral(a) for a in args),
                        {k: types.unliteral(v) for k, v in kws.items()})

    dispatcher.get_call_template = get_call_template
    return dispatcher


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


def _load_overload_without_refresh(self, sig, target_context):
    """``Cache.load_overload`` with the runtime initialised instead of the context refreshed."""
    from numba.core.runtime import nrt
    nrt.rtsys.initialize(target_context)
    with self._guard_against_spurious_io_errors():
        return self._load_overload(sig, target_context)


def _numba_read_here() -> bool:
    """True if the installed numba is one of ``REFRESH_FREE_LOAD_VERSIONS``."""
    import numba
    return ".".join(numba.__version__.split(".")[:2]) in REFRESH_FREE_LOAD_VERSIONS


def load_cached_without_refresh() -> bool:
    """Make numba load cached kernels without its registries; True if this numba allows it."""
    from numba.core import caching
    if not _numba_read_here():
        return False
    importlib.import_module("numba.cpython.hashing")  # installs the hash secrets' symbols
    caching.Cache.load_overload = _load_overload_without_refresh
    return True


def _unserialize_without_bitcode(cls, codegen, state):
    """``CPUCodeLibrary._unserialize`` of a cached kernel, its bitcode kept unparsed."""
    name, kind, data = state
    symbols = defined_symbols(data[0]) if kind == "object" else None
    if symbols is None:
        return NUMBA_UNSERIALIZE(cls, codegen, state)
    library = codegen.create_library(name)
    library.enable_object_caching()
    library._set_compiled_object(data[0])
    library._finalize_final_module()
    codegen._engine._defined_symbols |= symbols
    library.unparsed_bitcode = data[1]
    return library


def _module_for_linking(library):
    """``_get_module_for_linking``, the kept bitcode parsed first (once)."""
    bitcode = getattr(library, "unparsed_bitcode", None)
    if bitcode is not None and library._shared_module is None:
        import llvmlite.binding as ll
        library._shared_module = ll.parse_bitcode(bitcode)
        library.unparsed_bitcode = None
    return NUMBA_MODULE_FOR_LINKING(library)


def load_cached_without_bitcode() -> bool:
    """Make numba load cached kernels without parsing their bitcode; True if this numba allows.

    For the numba versions of ``REFRESH_FREE_LOAD_VERSIONS``, whose ``CPUCodeLibrary`` was read.
    """
    global NUMBA_UNSERIALIZE, NUMBA_MODULE_FOR_LINKING
    from numba.core.codegen import CPUCodeLibrary
    if not _numba_read_here():
        return False
    if NUMBA_UNSERIALIZE is None:
        NUMBA_UNSERIALIZE = CPUCodeLibrary._unserialize.__func__
        NUMBA_MODULE_FOR_LINKING = CPUCodeLibrary._get_module_for_linking
    CPUCodeLibrary._unserialize = classmethod(_unserialize_without_bitcode)
    CPUCodeLibrary._get_module_for_linking = _module_for_linking
    return True


def _runtime_folders():
    """Where the runtime cache file may be: NUMBA_CACHE_DIR, engine/__pycache__, numba's own."""
    from numba.core import config
    from numba.misc.appdirs import AppDirs
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "__pycache__")
    return [f for f in (config.CACHE_DIR, here, AppDirs("numba", "numba").user_cache_dir) if f]


def _runtime_key(ir_module, codegen) -> str:
    """The cache key of the runtime's machine code: versions, target CPU and its IR (hex)."""
    import llvmlite
    import numba
    text = repr((numba.__version__, llvmlite.__version__, codegen.magic_tuple(), str(ir_module)))
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def _read_runtime(path):
    """(object code, bitcode) of a runtime cache file, None if it is missing or cut."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError:
        return None
    start = len(RUNTIME_MAGIC) + 16
    if not data.startswith(RUNTIME_MAGIC) or len(data) < start:
        return None
    sizes = struct.unpack_from("<QQ", data, len(RUNTIME_MAGIC))
    if start + sum(sizes) != len(data):
        return None
    return data[start:start + sizes[0]], data[start + sizes[0]:]


def _write_runtime(name, blobs) -> None:
    """Write a runtime cache file, whole, into the first folder that takes it."""
    data = RUNTIME_MAGIC + struct.pack("<QQ", *map(len, blobs)) + b"".join(blobs)
    any(write_whole(folder, name, data) for folder in _runtime_folders())


def _compile_runtime_cached(ctx):
    """``nrtdynmod.compile_nrt_functions``, its machine code taken from or put into the cache."""
    global RUNTIME_FROM_CACHE
    from numba.core.runtime import nrtdynmod
    ir_module, library = nrtdynmod.create_nrt_module(ctx)
    codegen = ctx.codegen()
    name = f"nrt-{_runtime_key(ir_module, codegen)}.bin"
    for folder in _runtime_folders():
        blobs = _read_runtime(os.path.join(folder, name))
        if blobs is not None:
            RUNTIME_FROM_CACHE = True
            return codegen.unserialize_library((library.name, "object", blobs))
    library.enable_object_caching()
    library.add_ir_module(ir_module)
    library.finalize()
    _write_runtime(name, library.serialize_using_object_code()[2])
    return library


def load_runtime_from_cache() -> bool:
    """Make numba's runtime take its compiled functions from the cache; True if it will.

    For the numba versions of ``REFRESH_FREE_LOAD_VERSIONS`` (whose ``rtsys.initialize`` was
    read), and only before the runtime is initialised.
    """
    from numba.core.runtime import nrt, nrtdynmod
    if not _numba_read_here() or nrt.rtsys._init:
        return False
    nrtdynmod.compile_nrt_functions = _compile_runtime_cached
    return True


__all__ = ["njit", "activate", "load_blas_capsules", "load_cached_without_refresh",
           "load_cached_without_bitcode", "load_runtime_from_cache", "NUMBA_LOAD_OVERLOAD"]
