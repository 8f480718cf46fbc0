#!/usr/bin/env python3
"""Batch speed-up on 1 and 2 local workers (medians), driver memory, Dask identity.

A study of ``--cases`` random-health cases (CLM_ImV at 1 ms on the E2 fuel cut, 6 s) runs
``--repeats`` times on a local pool of 1 and of 2 worker processes; the median wall times
give the speed-up. The machine's load average before and after says how busy it was. The
driver's peak traced memory (tracemalloc) is measured at a quarter of the cases and at all
of them (flat when the rows are streamed to the table). With ``--dask`` the study also runs
on a two-worker ``dask.distributed.LocalCluster`` and the tables are compared byte for byte.
"""
import argparse
import json
import os
import statistics
import tempfile
import time
import tracemalloc

from vce_ros.tools.batch import run_batch
from vce_ros.tools.study import Study

def study(folder, cases):
    """The benchmark study of ``cases`` cases (its file would be in ``folder``)."""
    return Study({"name": "bench", "scenario": "e2_fuel_cut",
                  "fixed": {"solver": "improved"},
                  "sample": {"n": cases, "seed": 1, "ranges": {
                      "health.fan.efficiency": [-0.03, 0.0],
                      "health.hpc.efficiency": [-0.03, 0.0],
                      "health.hpt.flow": [-0.02, 0.02]}}},
                 os.path.join(folder, "study.yaml"))


def timed(s, table, **where):
    """Wall time (s) of one batch run."""
    t0 = time.perf_counter()
    out = run_batch(s, table, overwrite=True, **where)  # the same table each run
    assert out["failed"] == 0, out
    return time.perf_counter() - t0


def peak_kib(s, table):
    """Peak memory (KiB) the driver traced during a 2-worker run."""
    tracemalloc.start()
    run_batch(s, table, workers=2, overwrite=True)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 1024.0


def main():
    """Run the benchmark and print its figures."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cases", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--dask", action="store_true", help="also compare with a LocalCluster")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        s = study(tmp, args.cases)
        table = os.path.join(tmp, "t.csv")
        timed(s, table, workers=2)  # warm the numba cache and the page cache
        walls = {w: [timed(s, table, workers=w) for _ in range(args.repeats)] for w in (1, 2)}
        out = {"cases": args.cases, "repeats": args.repeats,
               "wall_s_1_worker": statistics.median(walls[1]),
               "wall_s_2_workers": statistics.median(walls[2]), "walls_s": walls}
        out["speedup"] = out["wall_s_1_worker"] / out["wall_s_2_workers"]
        quarter = study(tmp, max(1, args.cases // 4))
        out["driver_peak_kib"] = {str(len(quarter)): peak_kib(quarter, table),
                                  str(len(s)): peak_kib(s, table)}
        if args.dask:
            from dask.distributed import LocalCluster
            local = open(table, "rb").read()
            with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                              dashboard_address=None) as cluster:
                out["wall_s_dask_2_workers"] = timed(s, table,
                                                     scheduler=cluster.scheduler_address)
            out["dask_table_identical"] = open(table, "rb").read() == local
    out["cpus"] = os.cpu_count()
    out["load_average_1_5_15_before"] = load_before
    out["load_average_1_5_15_after"] = os.getloadavg()
    if args.json:
        print(json.dumps(out))
        return
    print(f"{out['cases']} cases, median of {out['repeats']}: 1 worker "
          f"{out['wall_s_1_worker']:.1f} s, 2 workers {out['wall_s_2_workers']:.1f} s, "
          f"speed-up {out['speedup']:.2f}x on {out['cpus']} CPUs (load average before "
          f"{load_before[0]:.2f}, after {out['load_average_1_5_15_after'][0]:.2f})")
    print("driver peak traced memory, KiB: " + ", ".join(
        f"{k} cases {v:.0f}" for k, v in out["driver_peak_kib"].items()))
    if args.dask:
        print(f"Dask LocalCluster (2 workers): {out['wall_s_dask_2_workers']:.1f} s, table "
              + ("identical" if out["dask_table_identical"] else "DIFFERENT"))


if __name__ == "__main__":
    main()
