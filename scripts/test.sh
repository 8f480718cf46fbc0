#!/usr/bin/env bash
# Set up (if needed) and run the whole test suite. Exit code 5 (no tests) is a failure.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
set +e
.venv/bin/python -m pytest -q test "$@"
code=$?
set -e
if [ "$code" -eq 5 ]; then echo "no tests ran"; exit 1; fi
exit "$code"
