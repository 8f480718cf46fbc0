"""Fuzz: every executable's command line with hostile values, as processes (a sample).

``scripts/fuzz_arguments.py`` runs at least 2,000 invocations; this runs a fixed-seed sample
of the same generator in CI: no traceback, no hang, no other exit code, and every exit 2
one line. The sample must reach the executables (not all refused at the first argument).
"""
import importlib.util
from collections import Counter
from pathlib import Path

from ros_helpers import domain

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "fuzz_arguments.py"
SAMPLE = 40


def _fuzzer():
    spec = importlib.util.spec_from_file_location("fuzz_arguments", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_sample_of_fuzzed_command_lines_ends_cleanly():
    fuzzer = _fuzzer()
    counts, failures = fuzzer.worker(SAMPLE, 7, domain(109), fuzzer.NODE_TIMEOUT_S)
    total = sum(counts.values(), Counter())
    assert failures == [], [(kind, fuzzer.shown(argv), tail) for kind, _, argv, tail
                            in failures]
    assert sum(total.values()) == SAMPLE
    assert total["refused"] > 0 and total["ok"] + total["interrupted"] > 0, total
    assert len(counts) >= 8, sorted(counts)  # the sample spreads over the executables
