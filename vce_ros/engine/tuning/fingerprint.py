"""Fingerprints of what a tuned volumes table was tuned with: the engine and the model code.

A table's volumes are tuned against runs of one engine (its file and maps) with one model
(the solvers and components that step it, the J metric that scores it); when either changes,
the volumes and the J columns of the table are those of another model: the table is stale.

* ``engine_fingerprint(engine)``: sha256 of the engine file's sha256 and its packed maps.
* ``model_fingerprint()``: sha256 of the model code, ``MODEL_CODE`` (the engine packages
  and modules that compute a run and its J), each module's syntax tree without its
  docstrings, so that a comment or a docstring does not make a table stale, a code change
  does.
"""
import ast
import hashlib
import os
from functools import lru_cache

_ENGINE_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # vce_ros/engine
# what a run of CLM_ImV and its J depend on, relative to vce_ros/engine (packages: every
# module in them)
MODEL_CODE = ("components", "maps", "solvers", "thermo", "definition.py", "flight.py",
              "health.py", "scenario.py", "tuning/cooperating.py")


def _without_docstrings(tree):
    """The syntax tree with the docstring of the module and of every class and function cut."""
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
                and body and isinstance(body[0], ast.Expr)
                and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)):
            node.body = body[1:] or [ast.Pass()]
    return tree


def _modules(entries=MODEL_CODE, base=_ENGINE_DIR):
    """The model code's module paths relative to ``base``, sorted."""
    out = []
    for entry in entries:
        path = os.path.join(base, entry)
        if os.path.isdir(path):
            out += [os.path.join(entry, f) for f in os.listdir(path) if f.endswith(".py")]
        else:
            out.append(entry)
    return sorted(out)


@lru_cache(maxsize=None)
def model_fingerprint():
    """sha256 (hex) of the model code's syntax trees without docstrings (module docstring)."""
    digest = hashlib.sha256()
    for rel in _modules():
        with open(os.path.join(_ENGINE_DIR, rel), encoding="utf-8") as fh:
            tree = _without_docstrings(ast.parse(fh.read()))
        digest.update(rel.replace(os.sep, "/").encode())
        digest.update(ast.dump(tree, include_attributes=False).encode())
    return digest.hexdigest()


def engine_fingerprint(engine):
    """sha256 (hex) of an engine: its file's sha256 and its packed maps (float64 bytes)."""
    digest = hashlib.sha256(engine.sha256.encode())
    digest.update(engine.packed_maps.tobytes())
    return digest.hexdigest()


def fingerprints(engine):
    """{engine_sha256, model_code_sha256} of ``engine`` and this model code."""
    return {"engine_sha256": engine_fingerprint(engine),
            "model_code_sha256": model_fingerprint()}
