#!/usr/bin/env bash
# Set up (if needed) and run the main job: E1 steady sweep and E2 transient with CLM_NR.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
.venv/bin/python -m vce_ros.demo "$@"
