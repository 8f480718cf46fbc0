#!/usr/bin/env python3
"""Fuzz the ROS-free plant core with random command sequences (hypothesis).

    .venv/bin/python scripts/fuzz_commands.py [--count 10000] [--seed 0] [--workers 2]

``--count`` sequences in all, drawn by ``test/command_cases.py`` (with command ranges the
engine's or widened) and run on a fresh core each (``check_sequence``: nothing raises, model
time goes on, finite outputs, held commands in range, every command accepted or rejected, the
design state back within 5 s). The sequences are split over ``--workers`` processes, each
drawing from its own seed (``seed * workers + worker``), so no two workers run the same
sequences. Prints per worker and in total how many
were generated, passed and failed (shown for the first few, with the sequence), and how many
of the passed ones went through a failed model step and recovered; exit code 1 if one
failed. Each worker says on stderr how far it is every 500 sequences.
"""
import argparse
import concurrent.futures
import multiprocessing
import pathlib
import sys
import time
import traceback
from collections import Counter

from hypothesis import given, seed

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "test"))
import command_cases  # noqa: E402 (test/ is put on the path first)
import fuzz_cases  # noqa: E402

COLUMNS = ("generated", "passed", "failed", "recovered")
SHOWN_FAILURES = 3
PROGRESS_EVERY = 500  # sequences between a worker's progress lines (stderr)


def fuzz_worker(count, seed_value):
    """Counter of the outcomes of ``count`` sequences drawn from ``seed_value``, and failures."""
    counts, failures = Counter(), []

    @seed(seed_value)
    @fuzz_cases.fuzz_settings(count, seed_fixed=False)
    @given(command_cases.CASES)
    def one(case):
        counts["generated"] += 1
        if counts["generated"] % PROGRESS_EVERY == 0:
            print(f"seed {seed_value}: {counts['generated']} of {count} sequences, "
                  f"{counts['failed']} failed", file=sys.stderr, flush=True)
        try:
            episodes = command_cases.check_sequence(*case)
            counts["passed"] += 1
            counts["recovered"] += episodes > 0
        except Exception:  # the property broken: count it, keep the first few, go on
            counts["failed"] += 1
            if len(failures) < SHOWN_FAILURES:
                failures.append(f"seed {seed_value} ranges and sequence {case!r}:\n"
                                f"{traceback.format_exc()}")

    one()
    return counts, failures


def main(argv=None):
    """Run the sequences over the workers and print the counts; exit code 1 on a failure."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--count", type=int, default=10000, help="sequences in all (default 10000)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    args = p.parse_args(argv)
    if args.count < 1 or args.workers < 1:
        p.error("--count and --workers must be at least 1")
    shares = [args.count // args.workers + (w < args.count % args.workers)
              for w in range(args.workers)]
    seeds = [args.seed * args.workers + w for w in range(args.workers)]
    total, failures = Counter(), []
    t0 = time.perf_counter()
    print(f"{'worker':>8} {'seed':>8} " + " ".join(f"{c:>10}" for c in COLUMNS), flush=True)
    with concurrent.futures.ProcessPoolExecutor(
            args.workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        jobs = {pool.submit(fuzz_worker, n, s): (w, s)
                for w, (n, s) in enumerate(zip(shares, seeds)) if n}
        for job in concurrent.futures.as_completed(jobs):
            counts, bad = job.result()
            total.update(counts)
            failures += bad
            w, s = jobs[job]
            print(f"{w:>8} {s:>8} " + " ".join(f"{counts[c]:>10}" for c in COLUMNS),
                  flush=True)
    print(f"{'total':>17} " + " ".join(f"{total[c]:>10}" for c in COLUMNS))
    print(f"wall time {time.perf_counter() - t0:.1f} s")
    for text in failures[:SHOWN_FAILURES]:
        print(text, file=sys.stderr)
    return 1 if total["failed"] else 0


if __name__ == "__main__":
    sys.exit(main())
