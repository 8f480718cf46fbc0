"""Every command example of the README runs as written.

The examples are the ``sh`` fenced blocks of README.md (inline code in the text shows
syntax, not examples). The blocks run in README order, each as one bash script
(``bash -e``) from the repository root, with ``.venv/bin`` first on the PATH (what
``source .venv/bin/activate`` does), a ROS_DOMAIN_ID of its own and localhost discovery; a
later block may use the files of an earlier one (``out/run.mcap``). Each must exit 0 within
``TIMEOUT_S`` and print no traceback. A block right after a line
``<!-- readme-test: skip (REASON) -->`` is not run, REASON saying why (it needs a ROS 2
installation, or it is this test suite); no block runs with reduced arguments. The examples
write to ``out/`` (git-ignored) and ``bags/demo_*.mcap`` (git-ignored).
"""
from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from ros_helpers import domain

ROOT = Path(__file__).resolve().parents[1]
FIRST_DOMAIN_ID = domain(80)
TIMEOUT_S = 600
FENCE = re.compile(r"(?:<!-- readme-test: skip \((?P<skip>[^)]+)\) -->\n)?```sh\n(?P<body>.*?)```",
                   re.S)


def blocks():
    """[(first line of the block, script, skip reason or None)] of README.md, in order."""
    text = (ROOT / "README.md").read_text()
    return [(m["body"].splitlines()[0], m["body"], m["skip"]) for m in FENCE.finditer(text)]


BLOCKS = blocks()


def run_block(index, script, tmp):
    """Run one block as a bash script; (exit code, output)."""
    path = tmp / f"block_{index}.sh"
    path.write_text(script)
    env = dict(os.environ, ROS_DOMAIN_ID=str(FIRST_DOMAIN_ID + index),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1",
               PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"])
    proc = subprocess.Popen(["bash", "-e", str(path)], cwd=ROOT, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        return -1, out + f"\n(timed out after {TIMEOUT_S} s)"
    return proc.returncode, out


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """Every block that is not skipped, run in README order: index -> (code, output)."""
    tmp = tmp_path_factory.mktemp("readme")
    return {i: run_block(i, script, tmp) for i, (_, script, skip) in enumerate(BLOCKS)
            if skip is None}


def test_readme_has_examples_and_says_how_to_get_the_commands():
    text = (ROOT / "README.md").read_text()
    assert len([b for b in BLOCKS if b[2] is None]) >= 6
    assert "source .venv/bin/activate" in text
    setup = next(script for _, script, skip in BLOCKS if "setup.sh" in script)
    assert setup.index("source .venv/bin/activate") < setup.index("vce_sim --help")


@pytest.mark.parametrize("index", range(len(BLOCKS)), ids=[b[0] for b in BLOCKS])
def test_example_runs_as_written(index, results):
    first, script, skip = BLOCKS[index]
    if skip is not None:
        pytest.skip(skip)
    code, out = results[index]
    assert code == 0, f"README block starting {first!r} exited {code}:\n{out[-4000:]}"
    assert "Traceback" not in out, out[-4000:]
