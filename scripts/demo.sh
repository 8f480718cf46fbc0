#!/usr/bin/env bash
# Set up (if needed) and run the main job: the live plant demo (vce_plant + E2 via vce_scenario,
# recorded to bags/). --offline prints the NR E1/E2 tables instead.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
.venv/bin/python -m vce_ros.tools.demo "$@"
