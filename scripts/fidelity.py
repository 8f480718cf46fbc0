#!/usr/bin/env python3
"""Fidelity of CLM_ImV against CLM_NR (1 ms both) over the transient set; --json for all."""
import argparse
import json

from vce_ros.engine.definition import load_engine
from vce_ros.tools.transients import fidelity_table


def _fmt(v, spec):
    return "-" if v is None else format(v, spec)


def main():
    """Print the fidelity table (markdown) or, with --json, all measures."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--engine", default=None, help="engine YAML (default: the packaged one)")
    ap.add_argument("--json", action="store_true", help="print the whole table as JSON")
    args = ap.parse_args()
    table = fidelity_table(load_engine(args.engine))
    if args.json:
        print(json.dumps(table, indent=1))
        return
    print("| scenario | t63 nL ImV/NR (ms) | t63 nH ImV/NR (ms) | worst RMSE % | worst settled |"
          " min SM fan ImV/NR | W2 kink ImV/NR | missed |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in table:
        t = {k: (_fmt(r["t63_s"][k] and 1e3 * r["t63_s"][k], ".0f"),
                 _fmt(r["t63_ref_s"][k] and 1e3 * r["t63_ref_s"][k], ".0f"))
             for k in ("nl_rpm", "nh_rpm")}
        worst = max(r["rmse_pct"], key=r["rmse_pct"].get)
        worst_s = max(r["settled_rmse"], key=r["settled_rmse"].get)
        print(f"| {r['scenario']} | {t['nl_rpm'][0]}/{t['nl_rpm'][1]} | {t['nh_rpm'][0]}/"
              f"{t['nh_rpm'][1]} | {worst} {r['rmse_pct'][worst]:.3f} | {worst_s} "
              f"{r['settled_rmse'][worst_s]:.1e} | {r['min_sm']['sm_fan']:.3f}/"
              f"{r['min_sm_ref']['sm_fan']:.3f} | {r['w2_kink']:.3g}/{r['w2_kink_ref']:.3g} | "
              f"{'; '.join(r['missed']) or 'none'} |")


if __name__ == "__main__":
    main()
