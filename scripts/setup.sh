#!/usr/bin/env bash
# Create .venv (Python 3.11) and install vce_ros with its run and test dependencies.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3.11}
command -v "$PY" >/dev/null || PY=python3
[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip 2>&1 | grep -v "is ignored" || true
.venv/bin/python -m pip install -q -r requirements-test.txt 2>&1 | grep -v "is ignored" || true
.venv/bin/python -m pip install -q -e . 2>&1 | grep -v "is ignored" || true
.venv/bin/python -c "import rclpy, numba, mcap, rosbags, vce_ros.engine.nr" 
