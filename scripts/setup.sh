#!/usr/bin/env bash
# Create .venv (Python 3.11) and install vce_ros with its run and test dependencies.
# Quiet on success; on failure the pip log is printed.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3.11}
command -v "$PY" >/dev/null || PY=python3
[ -x .venv/bin/python ] || "$PY" -m venv .venv
log=$(mktemp)
if ! { .venv/bin/python -m pip install -q --upgrade pip &&
       .venv/bin/python -m pip install -q -r requirements-test.txt &&
       .venv/bin/python -m pip install -q -e . ; } >"$log" 2>&1; then
  grep -v "is ignored" "$log"; rm -f "$log"; exit 1
fi
rm -f "$log"
.venv/bin/python -c "import rclpy, numba, mcap, rosbags, vce_ros.engine.solvers.nr"
