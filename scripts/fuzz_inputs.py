#!/usr/bin/env python3
"""Fuzz the shared input loaders with generated files of every kind (hypothesis).

    .venv/bin/python scripts/fuzz_inputs.py [--count 10000] [--seed 0]

``--count`` files in all, split evenly over the kinds (engine YAML, map, scenario, volumes
table, run file), drawn by the strategies of ``test/fuzz_cases.py`` and read by the real
loaders. Prints per kind and in total how many were generated, accepted, rejected (an
``InputError`` with a one-line message) and how many ended in anything else (tracebacks,
shown for the first few); exit code 1 if there was one.
"""
import argparse
import pathlib
import sys
import tempfile
import time
import traceback
from collections import Counter

from hypothesis import given, seed

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "test"))
import fuzz_cases  # noqa: E402 (test/ is put on the path first)

COLUMNS = ("generated", "accepted", "rejected", "tracebacks")
SHOWN_FAILURES = 3


def fuzz_kind(kind, count, seed_value, folder):
    """Counter of the outcomes of ``count`` generated files of ``kind``, and failures."""
    counts, failures = Counter(), []
    path = pathlib.Path(folder) / f"case_{kind}"

    @seed(seed_value)
    @fuzz_cases.fuzz_settings(count, seed_fixed=False)
    @given(data=fuzz_cases.STRATEGIES[kind])
    def one(data):
        path.write_bytes(data)
        counts["generated"] += 1
        try:
            counts[fuzz_cases.outcome(kind, path)[0]] += 1
        except Exception:  # the property broken: count it, keep the first few, go on
            counts["tracebacks"] += 1
            if len(failures) < SHOWN_FAILURES:
                failures.append(f"{kind} input {data[:200]!r}:\n{traceback.format_exc()}")

    one()
    return counts, failures


def main(argv=None):
    """Run the fuzz over every kind and print the counts; exit code 1 on a traceback."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--count", type=int, default=10000, help="files in all (default 10000)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    args = p.parse_args(argv)
    total, failures = Counter(), []
    t0 = time.perf_counter()
    print(f"{'kind':>10} " + " ".join(f"{c:>10}" for c in COLUMNS))
    with tempfile.TemporaryDirectory() as folder:
        for kind in fuzz_cases.KINDS:
            counts, bad = fuzz_kind(kind, max(1, args.count // len(fuzz_cases.KINDS)),
                                    args.seed, folder)
            total.update(counts)
            failures += bad
            print(f"{kind:>10} " + " ".join(f"{counts[c]:>10}" for c in COLUMNS), flush=True)
    print(f"{'total':>10} " + " ".join(f"{total[c]:>10}" for c in COLUMNS))
    print(f"wall time {time.perf_counter() - t0:.1f} s")
    for text in failures:
        print(text, file=sys.stderr)
    return 1 if total["tracebacks"] else 0


if __name__ == "__main__":
    sys.exit(main())
