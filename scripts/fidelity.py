#!/usr/bin/env python3
"""Fidelity of CLM_ImV against CLM_NR (1 ms both) over the transient set; --json for all."""
import argparse
import json

from vce_ros.engine.definition import load_engine
from vce_ros.tools.paper_fidelity import fidelity_table_lines
from vce_ros.tools.transients import fidelity_table


def main():
    """Print the fidelity table (markdown) or, with --json, all measures."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--engine", default=None, help="engine YAML (default: the packaged one)")
    ap.add_argument("--json", action="store_true", help="print the whole table as JSON")
    args = ap.parse_args()
    table = fidelity_table(load_engine(args.engine))
    print(json.dumps(table, indent=1) if args.json else "\n".join(fidelity_table_lines(table)))


if __name__ == "__main__":
    main()
