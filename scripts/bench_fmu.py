"""Cost of the FMU against vce_sim run: E2, improved solver, 1 ms model step (medians).

``python scripts/bench_fmu.py [--repeats N] [--fmu FILE]`` times ``vce_sim run e2_fuel_cut
--solver improved --step 0.001 --devices ideal`` (the FMU's numbers) called in this process
(``cli.main``, the whole call: engine and scenario loaded, trim, 6000 steps) and fmpy's
``simulate_fmu`` of the FMU (``vce_sim fmu``) through E2 at a 10 ms communication step in a
host process (``test/fmu_host.py``: FMU unpacked and loaded, trim, 600 communication steps,
every output recorded). Each side runs once to warm up and then ``N`` times; prints one JSON
object with the medians (s) and their ratio (the target: at most 1.5), and the median of the
same run without devices (the fuel interpolated at every model step, no per-instant work).
Also the largest relative difference of the FMU's outputs from both runs' traces.
"""
import argparse
import contextlib
import io
import json
import math
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from vce_ros.tools.cli import main as vce_sim

ROOT = Path(__file__).resolve().parents[1]
E2 = ROOT / "config" / "scenarios" / "e2_fuel_cut.yaml"
RUN = ["run", str(E2), "--solver", "improved", "--step", "0.001", "--json"]
HELD = ["--devices", "ideal"]  # the commands held between 10 ms instants, as the FMU's
RAD_S = 2.0 * math.pi / 60.0  # per rpm
TRACE_COLUMNS = {"rotor.low_speed": ("nl_rpm", RAD_S), "rotor.high_speed": ("nh_rpm", RAD_S),
                 "thrust.net": ("thrust_n", 1.0), "sfc": ("sfc_kg_per_n_h", 1.0),
                 "stations.s3.total_pressure": ("pt3_pa", 1.0),
                 "stations.s4.total_temperature": ("tt4_k", 1.0),
                 "stations.s6.total_pressure": ("pt6_pa", 1.0),
                 "surge_margin.fan": ("sm_fan", 1.0), "surge_margin.cdfs": ("sm_cdfs", 1.0),
                 "surge_margin.hpc": ("sm_hpc", 1.0)}  # FMU output -> trace column, factor


def run_times(repeats, extra=()):
    """Wall times (s) of ``vce_sim run`` in this process, after one warm-up call."""
    times = []
    for _ in range(repeats + 1):
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):
            vce_sim(RUN + list(extra))
        times.append(time.perf_counter() - t0)
    return times[1:]


def fmu_run(fmu, repeats, folder):
    """The FMU through E2 in fmpy: wall times (s) after one warm-up, and its outputs."""
    out = Path(folder) / "host.json"
    subprocess.run([sys.executable, str(ROOT / "test" / "fmu_host.py"), str(fmu), str(out),
                    "--step", "0.01", "--stop", "6.0", "--scenario", str(E2),
                    "--repeats", str(repeats + 1)], check=True, capture_output=True)
    doc = json.loads(out.read_text())
    if doc["error"]:
        raise SystemExit(f"the FMU failed: {doc['error']}")
    return doc["wall_s"][1:], {k: np.array(v) for k, v in doc["result"].items()}


def agreement(outputs, folder, extra=()):
    """Largest relative difference of the FMU's outputs from the trace of ``vce_sim run``.

    Over the outputs the trace has (speeds, thrust, SFC, Pt3, Tt4, Pt6, surge margins), at
    every 10 ms instant but t = 0 (trace row 10 j - 1 is the state published at instant j).
    """
    csv = Path(folder) / f"trace{len(extra)}.csv"
    with contextlib.redirect_stdout(io.StringIO()):
        vce_sim(RUN + list(extra) + ["--csv", str(csv)])
    trace = np.genfromtxt(csv, delimiter=",", names=True)[9::10]
    worst = 0.0
    for name, (column, scale) in TRACE_COLUMNS.items():
        ref = trace[column] * scale
        worst = max(worst, float(np.max(np.abs(outputs[name][1:] / ref - 1.0))))
    return worst


def main():
    """Build the FMU if none is given, time both sides, print the JSON summary."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=7, help="timed runs of each side")
    p.add_argument("--fmu", default=None, help="FMU to time (default: built now)")
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        fmu = args.fmu or Path(folder) / "engine.fmu"
        if args.fmu is None:
            with contextlib.redirect_stdout(io.StringIO()):
                vce_sim(["fmu", str(fmu), "--solver", "improved", "--step", "0.001"])
        fmu_s, outputs = fmu_run(fmu, args.repeats, folder)
        held_rel, plain_rel = agreement(outputs, folder, HELD), agreement(outputs, folder)
    run_s, plain_s = run_times(args.repeats, HELD), run_times(args.repeats)
    out = {"repeats": args.repeats, "vce_sim_run_median_s": statistics.median(run_s),
           "fmu_median_s": statistics.median(fmu_s),
           "ratio": statistics.median(fmu_s) / statistics.median(run_s),
           "vce_sim_run_no_devices_median_s": statistics.median(plain_s),
           "ratio_no_devices": statistics.median(fmu_s) / statistics.median(plain_s),
           "max_rel_difference": held_rel, "max_rel_difference_no_devices": plain_rel,
           "vce_sim_run_s": run_s, "fmu_s": fmu_s}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
