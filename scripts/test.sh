#!/usr/bin/env bash
# Set up (if needed) and run the whole test suite. Exit code 5 (no tests) is a failure.
# In parallel by default: pytest-xdist, VCE_TEST_WORKERS workers (4 on two cores: the DDS
# tests wait much of their time), each test module on one worker (--dist loadfile: a
# module's tests share its ROS domain and fixtures), in collection order (test/conftest.py
# puts the longest modules first).
# Arguments go to pytest after these: -n 0 runs serially, -m "not ros" is the fast tier (no
# ROS graph).
set -euo pipefail
cd "$(dirname "$0")/.."
# Bytecode is written: the suite starts some hundreds of Python processes, and with
# PYTHONDONTWRITEBYTECODE set each would compile every module it imports from source again
# (about 2 s of CPU for a node; it nearly doubles the suite's CPU time).
unset PYTHONDONTWRITEBYTECODE
./scripts/setup.sh
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
# one OpenBLAS thread in every process of the suite too (the test workers, the scripts the
# tests run), as the executables take it (vce_ros/engine/blas_threads.py)
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
set +e
.venv/bin/python -m pytest -q -n "${VCE_TEST_WORKERS:-4}" --dist loadfile --no-loadscope-reorder \
  test "$@"
code=$?
set -e
if [ "$code" -eq 5 ]; then echo "no tests ran"; exit 1; fi
exit "$code"
