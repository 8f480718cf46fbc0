"""A memo on disk of engine design points: what ``definition`` computes from an engine file.

The design cycle and the map scales of an engine take some twenty small compiled kernels,
and loading those from numba's cache costs a new process about 0.15 s, ten times the
arithmetic. The memo keeps the result of each engine file it has seen, as JSON (floats
round-trip exactly), under a key that is the sha256 of everything the result depends on:

* the engine document's groups the cycle reads and the bytes of its map files;
* the source of every module of the engine package (``vce_ros/engine``), byte for byte;
* the Python, numpy and numba versions.

A changed figure, map or line of engine code gives another key. A missing, unreadable or
malformed entry is computed again (and written again); where no folder can be written the
memo is off. The folder is the engine package's ``__pycache__/design_points`` (beside
numba's cache), or where that is read-only ``$XDG_CACHE_HOME/vce_ros`` (``~/.cache``).
"""
import functools
import hashlib
import json
import os
import sys
from importlib.metadata import version

import numpy as np

from vce_ros.engine.cache_files import write_whole

ENGINE_DIR = os.path.dirname(os.path.abspath(__file__))
FOLDER = "design_points"


@functools.cache
def code_digest() -> str:
    """sha256 of the engine package's sources and the versions that compute with them."""
    digest = hashlib.sha256(f"{sys.version}|{np.__version__}|{version('numba')}".encode())
    for root, dirs, files in os.walk(ENGINE_DIR):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        for name in sorted(f for f in files if f.endswith(".py")):
            path = os.path.join(root, name)
            digest.update(os.path.relpath(path, ENGINE_DIR).encode())
            with open(path, "rb") as fh:
                digest.update(hashlib.sha256(fh.read()).digest())
    return digest.hexdigest()


def key(groups: dict, map_paths) -> str:
    """The memo key of a design point computed from ``groups`` and the maps at ``map_paths``."""
    digest = hashlib.sha256(code_digest().encode())
    digest.update(json.dumps(groups, sort_keys=True, default=repr).encode())
    for path in map_paths:
        with open(path, "rb") as fh:
            digest.update(hashlib.sha256(fh.read()).digest())
    return digest.hexdigest()


def _folders():
    """Where the memo may live, in order of preference."""
    user = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return (os.path.join(ENGINE_DIR, "__pycache__", FOLDER), os.path.join(user, "vce_ros"))


def _encode(cycle: dict, scales: np.ndarray) -> str:
    return json.dumps({"cycle": cycle, "scales": scales.tolist()})


def _decode(text: str):
    """(cycle, scales) of an entry's text, in the types ``definition`` gives them."""
    doc = json.loads(text)
    cycle, scales = doc["cycle"], np.array(doc["scales"], dtype=np.float64)
    cycle["st"] = {label: tuple(state) for label, state in cycle["st"].items()}
    cycle["powers"] = tuple(cycle["powers"])
    if scales.shape != (5, 5) or not all(len(s) == 3 for s in cycle["st"].values()):
        raise ValueError("not a design point of this engine layout")
    return cycle, scales


def recall(memo_key: str):
    """(cycle, scales) kept under ``memo_key``, or None (absent, unreadable or malformed)."""
    for folder in _folders():
        try:
            with open(os.path.join(folder, memo_key + ".json"), encoding="utf-8") as fh:
                return _decode(fh.read())
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            continue
    return None


def keep(memo_key: str, cycle: dict, scales: np.ndarray) -> None:
    """Write an entry, whole, into the first folder that can be written (else none)."""
    data = _encode(cycle, scales).encode("utf-8")
    any(write_whole(folder, memo_key + ".json", data) for folder in _folders())
