#!/usr/bin/env bash
# Create .venv (Python 3.11), install vce_ros with its run and test dependencies, compile the
# package's bytecode and the numba kernels every executable runs (vce_sim warmup: about a minute a solver on a cold
# cache, nothing once cached). The install runs again only when the requirements or the package's
# metadata changed (.venv/setup.stamp holds their hash). Quiet on success but for the
# warm-up's lines; on failure the installers' log is printed.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3.11}
command -v "$PY" >/dev/null || PY=python3
[ -x .venv/bin/python ] || "$PY" -m venv .venv
stamp=$(cat requirements.txt requirements-test.txt setup.py setup.cfg package.xml | sha256sum)

# uv installs the same packages as pip from the same sources in under half the time (it
# fetches and unpacks in parallel): pip's index, extra indexes, find-links and constraints
# (`pip config list`, PIP_* variables included; scripts/pip_sources.py) are handed to it.
# Where uv cannot be had or fails, pip does the install.
install_with_uv() {
  .venv/bin/python -m pip install -q uv || return 1
  local listed sources=()
  listed=$(.venv/bin/python -m pip config list | .venv/bin/python scripts/pip_sources.py) ||
    return 1
  [ -z "$listed" ] || mapfile -t sources <<<"$listed"
  UV_LINK_MODE=copy .venv/bin/python -m uv pip install -q --python .venv/bin/python \
    "${sources[@]}" -r requirements-test.txt -e .
}

install_with_pip() {
  .venv/bin/python -m pip install -q --upgrade pip &&
    .venv/bin/python -m pip install -q --no-compile -r requirements-test.txt &&
    .venv/bin/python -m pip install -q -e .
}

if [ "$(cat .venv/setup.stamp 2>/dev/null)" != "$stamp" ]; then
  log=$(mktemp)
  if ! { install_with_uv >"$log" 2>&1 || install_with_pip >>"$log" 2>&1; }; then
    grep -v "is ignored" "$log"; rm -f "$log"; exit 1
  fi
  rm -f "$log"
  # pip compiles no module (the packages' tens of thousands of files took half its time):
  # the bytecode of what is imported is written here, and by the warm-up's compiles below
  env -u PYTHONDONTWRITEBYTECODE .venv/bin/python - <<'EOF'
import ast, importlib, pathlib, sys
# every third-party module the package and its tests import, read from their sources
local = {p.stem for p in pathlib.Path("test").glob("*.py")} | {"vce_ros"}
names = set()
for path in [*pathlib.Path("vce_ros").rglob("*.py"), *pathlib.Path("test").glob("*.py")]:
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.add(node.module)
for name in sorted(names):
    if name.split(".")[0] not in sys.stdlib_module_names | local:
        importlib.import_module(name)
importlib.import_module("vce_ros.engine.solvers.nr")
EOF
  echo "$stamp" > .venv/setup.stamp
fi
# the package's own bytecode, written even where PYTHONDONTWRITEBYTECODE is set (every vce_sim
# call would otherwise compile some fifty modules from source: 0.1-0.2 s a call)
.venv/bin/python -m compileall -q vce_ros
env -u PYTHONDONTWRITEBYTECODE .venv/bin/vce_sim warmup
