"""Fingerprints of what a tuned volumes table was tuned with: the engine and the model code.

A table's volumes are tuned against runs of one engine (its file and maps) with one model
(the solvers and components that step it, the J metric that scores it); when either changes,
the volumes and the J columns of the table are those of another model: the table is stale.

A table records them under ``tuned_with`` (``fingerprints``); ``staleness`` says why a table
is stale, ``warn_if_stale`` warns once (``StaleTableWarning``).

* ``engine_fingerprint(engine)``: sha256 of the engine file's sha256 and its packed maps.
* ``model_fingerprint()``: sha256 of the model code, ``MODEL_CODE`` (the engine packages
  and modules that compute a run and its J), each module's syntax tree without its
  docstrings, so that a comment or a docstring does not make a table stale, a code change
  does (``code_fingerprint``: the same of other modules, as ``vce_sim paper``'s report
  records its own code's).
"""
import ast
import hashlib
import os
import warnings
from functools import lru_cache

from vce_ros.engine.inputs import clip


class StaleTableWarning(UserWarning):
    """A tuned table whose engine or model code fingerprint is not the current one."""


_WARNED_STALE = set()  # (path, reasons) already warned about in this process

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
def code_fingerprint(entries=MODEL_CODE, base=_ENGINE_DIR):
    """sha256 (hex) of the syntax trees, without docstrings, of the modules of ``entries``.

    ``entries``: paths under ``base``, of packages (every module in them) or modules.
    """
    digest = hashlib.sha256()
    for rel in _modules(entries, base):
        with open(os.path.join(base, rel), encoding="utf-8") as fh:
            tree = _without_docstrings(ast.parse(fh.read()))
        digest.update(rel.replace(os.sep, "/").encode())
        digest.update(ast.dump(tree, include_attributes=False).encode())
    return digest.hexdigest()


def model_fingerprint():
    """sha256 (hex) of the model code, ``MODEL_CODE`` (``code_fingerprint``)."""
    return code_fingerprint()


def stale_keys(recorded, now):
    """Texts naming each fingerprint of ``now`` (key -> hex) that ``recorded`` does not hold."""
    return [f"{key} {str(recorded.get(key))[:12]} is not the current {value[:12]}"
            for key, value in now.items() if recorded.get(key) != value]


def engine_fingerprint(engine):
    """sha256 (hex) of an engine: its file's sha256 and its packed maps (float64 bytes)."""
    digest = hashlib.sha256(engine.sha256.encode())
    digest.update(engine.packed_maps.tobytes())
    return digest.hexdigest()


def fingerprints(engine):
    """{engine_sha256, model_code_sha256} of ``engine`` and this model code."""
    return {"engine_sha256": engine_fingerprint(engine),
            "model_code_sha256": model_fingerprint()}


def staleness(doc, engine=None):
    """Why a table document (as read) is stale: list of texts, empty when current.

    Its ``tuned_with`` fingerprints against this model code and, when given, ``engine``'s;
    a table without them is stale.
    """
    tuned_with = doc.get("tuned_with")
    if not isinstance(tuned_with, dict):
        return ["no tuned_with fingerprints (tuned before they were recorded)"]
    now = {"model_code_sha256": model_fingerprint()}
    if engine is not None:
        now["engine_sha256"] = engine_fingerprint(engine)
    return stale_keys(tuned_with, now)


def warn_if_stale(path, doc, engine=None):
    """``StaleTableWarning`` once per table and reasons in this process."""
    reasons = staleness(doc, engine)
    key = (os.path.abspath(path), tuple(reasons))
    if reasons and key not in _WARNED_STALE:
        _WARNED_STALE.add(key)
        warnings.warn(f"{clip(path)} is stale: {'; '.join(reasons)}; its volumes and J were "
                      "tuned on another model (regenerate: scripts/e4_adaptive.py OUTDIR)",
                      StaleTableWarning, stacklevel=3)
