"""What a ``vce_sim paper`` report was made with, and whether it is still this code's.

A report (``report.json``) records ``made_with``: the fingerprints of the engine and of the
model code (``tuning.fingerprint``), of its own code (``REPORT_CODE``: the modules that
compute and check it) and the sha256 of both settings' tuned tables, whose rows E4 reports.
The repository's report (``docs/paper``) is regenerated with ``vce_sim paper docs/paper
--overwrite`` whenever one of them changes; ``test/test_paper.py`` fails on a stale one.
"""
import hashlib
import os

from vce_ros.engine.tuning.fingerprint import code_fingerprint, fingerprints, stale_keys
from vce_ros.engine.tuning.settings import SETTINGS

_PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # vce_ros
# what computes and checks a report, besides the model code (paths under vce_ros)
REPORT_CODE = ("tools/paper.py", "tools/paper_e4.py", "tools/paper_fidelity.py",
               "tools/transients.py", "tools/compare.py", "engine/tuning")


def made_with(engine):
    """{key: sha256 hex} of the engine, the model code, the report code and the two tables."""
    out = fingerprints(engine)
    out["report_code_sha256"] = code_fingerprint(REPORT_CODE, _PACKAGE_DIR)
    for name, setting in sorted(SETTINGS.items()):
        with open(setting.table, "rb") as fh:
            out[f"table_{name}_sha256"] = hashlib.sha256(fh.read()).hexdigest()
    return out


def staleness(report, engine):
    """Why a report (as read) is not this code's: list of texts, empty when it is."""
    made = report.get("made_with")
    if not isinstance(made, dict):
        return ["no made_with fingerprints (made before they were recorded)"]
    return stale_keys(made, made_with(engine))
