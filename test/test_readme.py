"""Every command example of the README runs as written.

The examples are the ``sh`` fenced blocks of README.md (inline code in the text shows
syntax, not examples). Each block runs as one bash script (``bash -e``) from the repository
root, with ``.venv/bin`` first on the PATH (what ``source .venv/bin/activate`` does), a
ROS_DOMAIN_ID of its own and localhost discovery. Each must exit 0 within ``TIMEOUT_S`` and
print no traceback. A block right after a line ``<!-- readme-test: skip (REASON) -->`` is not
run, REASON saying why (it needs a ROS 2 installation, or it is this test suite); no block
runs with reduced arguments. The examples write to ``out/`` (git-ignored) and
``bags/demo_*.mcap`` (git-ignored).

Blocks run ``JOBS`` at a time, in README order as far as the files they share allow
(``block_order``): the block that runs ``scripts/setup.sh`` comes before all others, and a
block waits for every earlier one it shares a file or folder under ``out/`` or ``bags/`` with
when either of them writes it (a later block may use the files of an earlier one:
``out/run.mcap``; ``mkdir -p out`` comes before every block using ``out/``). What a block
writes is read from its text (``block_files``).
"""
from __future__ import annotations

import concurrent.futures
import fnmatch
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from ros_helpers import domain

ROOT = Path(__file__).resolve().parents[1]
FIRST_DOMAIN_ID = domain(140)
TIMEOUT_S = 600
JOBS = int(os.environ.get("VCE_README_JOBS", "3"))  # blocks run at once (1: one after the other)
FENCE = re.compile(r"(?:<!-- readme-test: skip \((?P<skip>[^)]+)\) -->\n)?```sh\n(?P<body>.*?)```",
                   re.S)
# a path under out/ or bags/ (not the tail of another path, an option or a variable)
PATH = re.compile(r"(?<![\w./~$-])(?:out|bags)/[\w.*?/-]*")
# what comes right before a path that a command writes: an output option or parameter
# (--out X, --plots X, --npz=X, record:=X, -o X) or a redirection (> X, >> X, tee X)
WRITTEN_AFTER = re.compile(r"(?:--(?P<opt>[\w-]+)[ =]|(?P<param>\w+):=|-o |>>? *|\btee (?:-a )?)[\"']?$")
OUTPUT_NAME = re.compile(r"out|record|plot|npz|save|write|dest|dir")
MKDIR = re.compile(r"\bmkdir\b(?P<args>[^;&|#\n]*)")
COMMENT = re.compile(r"(?:^|(?<=\s))#.*$", re.M)


def blocks():
    """[(first line of the block, script, skip reason or None)] of README.md, in order."""
    text = (ROOT / "README.md").read_text()
    return [(m["body"].splitlines()[0], m["body"], m["skip"]) for m in FENCE.finditer(text)]


BLOCKS = blocks()


def shipped_files():
    """The files under out/ and bags/ a clone has (git's), which no example creates."""
    try:
        listed = subprocess.run(["git", "ls-files", "-z", "--", "out", "bags"], cwd=ROOT,
                                capture_output=True, text=True, timeout=30, check=True)
    except (OSError, subprocess.SubprocessError):
        return set()
    return set(filter(None, listed.stdout.split("\0")))


def block_files(scripts, shipped=frozenset()):
    """{index: {path: "w" or "r"}}: the paths under out/ and bags/ each script names.

    A path is written where it follows an output option or parameter (``--out``,
    ``--plots``, ``record:=`` ...) or a redirection, where it is a folder ``mkdir`` makes,
    and where an example names it first (neither it nor a folder of it below out/ or bags/
    came before, and it is not one of the clone's ``shipped`` files: something has to make
    it); read anywhere else. Shell comments do not count.
    ``scripts``: {index: script text}.
    """
    files, seen = {}, set()
    for index, script in scripts.items():
        text = COMMENT.sub("", script)
        access = {}
        for m in MKDIR.finditer(text):
            for arg in m["args"].split():
                if not arg.startswith("-") and re.fullmatch(r"(?:out|bags)(?:/[\w.-]+)*/?", arg):
                    access[arg.rstrip("/")] = "w"
        for m in PATH.finditer(text):
            path = m[0].rstrip("/.")
            before = WRITTEN_AFTER.search(text, 0, m.start())
            named = before and (before["opt"] or before["param"])
            writes = before is not None and (not named or OUTPUT_NAME.search(named))
            if writes or not (path in shipped or _named(path, seen)):
                access[path] = "w"
            else:
                access.setdefault(path, "r")
        seen.update(access)
        files[index] = access
    return files


def _named(path, seen):
    """Whether ``path`` or a folder of it below out/ or bags/ is in ``seen``."""
    parts = path.split("/")
    return any("/".join(parts[:k]) in seen for k in range(2, len(parts) + 1))


def _overlap(a, b):
    """Whether paths ``a`` and ``b`` may be the same file, or one is a folder of the other."""
    if a == b or a.startswith(b + "/") or b.startswith(a + "/"):
        return True
    if any(c in a + b for c in "*?"):  # a pattern: the same or a folder of the other
        stem_a, stem_b = (re.split(r"[*?]", p, maxsplit=1)[0] for p in (a, b))
        return (fnmatch.fnmatch(a, b) or fnmatch.fnmatch(b, a)
                or stem_a.startswith(stem_b) or stem_b.startswith(stem_a))
    return False


def block_order(scripts, shipped=frozenset()):
    """{index: set of earlier indices it must wait for} of ``scripts`` ({index: text}).

    A block that runs scripts/setup.sh waits for every earlier block and every later block
    waits for it; otherwise a block waits for each earlier one with which it shares a path
    (``block_files``, ``_overlap``) that either of them writes.
    """
    files = block_files(scripts, shipped)
    setup = {i for i, s in scripts.items() if "scripts/setup.sh" in COMMENT.sub("", s)}
    order = {}
    for j in scripts:
        earlier = [i for i in scripts if i < j]
        if j in setup:
            order[j] = set(earlier)
            continue
        order[j] = {i for i in earlier if i in setup or any(
            _overlap(p, q) and "w" in (files[i][p], files[j][q])
            for p in files[i] for q in files[j])}
    return order


def domain_offset():
    """VCE_TEST_DOMAIN_OFFSET (``ros_helpers.domain``)."""
    return int(os.environ.get("VCE_TEST_DOMAIN_OFFSET", "0"))


def run_block(index, script, tmp):
    """Run one block as a bash script; (exit code, output, seconds)."""
    path = tmp / f"block_{index}.sh"
    path.write_text(script)
    env = dict(os.environ, ROS_DOMAIN_ID=str(FIRST_DOMAIN_ID + index),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1",
               PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"])
    t0 = time.monotonic()
    proc = subprocess.Popen(["bash", "-e", str(path)], cwd=ROOT, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        return -1, out + f"\n(timed out after {TIMEOUT_S} s)", time.monotonic() - t0
    return proc.returncode, out, time.monotonic() - t0


def run_in_order(order, run, jobs):
    """{index: run(index)} for every index of ``order``, ``jobs`` calls at a time.

    An index starts once the indices it waits for (``order[index]``) have finished; the
    lowest index first among those ready.
    """
    results, running, waiting = {}, {}, sorted(order)
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        while waiting or running:
            for index in list(waiting):
                if len(running) >= max(1, jobs):
                    break
                if order[index] <= results.keys():
                    waiting.remove(index)
                    running[pool.submit(run, index)] = index
            done, _ = concurrent.futures.wait(running, return_when="FIRST_COMPLETED")
            for future in done:
                results[running.pop(future)] = future.result()
    return results


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """Every block that is not skipped, run in ``block_order``: index -> (code, output, s)."""
    tmp = tmp_path_factory.mktemp("readme")
    scripts = {i: script for i, (_, script, skip) in enumerate(BLOCKS) if skip is None}
    return run_in_order(block_order(scripts, shipped_files()),
                        lambda i: run_block(i, scripts[i], tmp), JOBS)


def test_readme_has_examples_and_says_how_to_get_the_commands():
    text = (ROOT / "README.md").read_text()
    assert len([b for b in BLOCKS if b[2] is None]) >= 6
    assert "source .venv/bin/activate" in text
    setup = next(script for _, script, skip in BLOCKS if "setup.sh" in script)
    assert setup.index("source .venv/bin/activate") < setup.index("vce_sim --help")


def test_block_order_keeps_blocks_that_share_files_in_readme_order():
    scripts = dict(enumerate([
        "./scripts/setup.sh\n",
        "mkdir -p out   # scratch (out/ignored.txt)\nvce_sim run x --out out/a.mcap\n",
        "vce_plant --ros-args -p record:=out/run.mcap &\nvce_sim compare out/run.mcap bags/e2.mcap\n",
        "vce_replay out/run.mcap\nvce_sim compare out/run.mcap out/b.mcap\n",
        "vce_plant --ros-args -p commands_from:=out/run.mcap -p record:=out/c.mcap\n",
        "vce_sim steady --fuel-flow 1.2\n",
        "vce_sim paper out/paper\n",
        "ls out/paper/fig.png > out/list.txt\n",
        "vce_plant --ros-args -p record:=out/run.mcap\n",
        "./scripts/demo.sh\n"]))
    files = block_files(scripts, shipped={"bags/e2.mcap"})
    assert files[1] == {"out": "w", "out/a.mcap": "w"}
    assert files[2] == {"out/run.mcap": "w", "bags/e2.mcap": "r"}
    assert files[3] == {"out/run.mcap": "r", "out/b.mcap": "w"}
    assert files[4] == {"out/run.mcap": "r", "out/c.mcap": "w"}
    assert files[7] == {"out/paper/fig.png": "r", "out/list.txt": "w"}
    order = block_order(scripts, shipped={"bags/e2.mcap"})
    assert order[0] == set()
    assert order[1] == {0}
    assert order[2] == {0, 1}  # mkdir -p out first
    assert order[3] == order[4] == {0, 1, 2}  # readers of out/run.mcap after its writer only
    assert order[5] == order[9] == {0}  # no files under out/ or bags/
    assert order[6] == {0, 1}
    assert order[7] == {0, 1, 6}
    assert order[8] == {0, 1, 2, 3, 4}  # a second writer after the readers of the first
    done = []
    run_in_order(order, lambda i: done.append(i), jobs=3)
    assert sorted(done) == sorted(scripts)
    assert all(done.index(i) < done.index(j) for j in order for i in order[j])


def test_domain_ids_of_modules_and_node_blocks_are_their_own():
    """No two test modules share a ROS domain id, nor one with a README block that runs nodes.

    The suite runs modules in parallel. A module's ids: its literal ``domain(N)`` calls and
    ``ROS_DOMAIN_ID`` values; a block's: FIRST_DOMAIN_ID + its index.
    """
    claims = {}
    literal = re.compile(r"\bdomain\((\d+)\)|ROS_DOMAIN_ID[\"']?\s*[:=]\s*[\"'](\d+)[\"']")
    for path in sorted(Path(__file__).parent.glob("test_*.py")):
        for base in {int(a or b) for a, b in literal.findall(path.read_text())}:
            claims.setdefault(base, set()).add(path.name)
    shared = {base: names for base, names in claims.items() if len(names) > 1}
    assert not shared, f"test modules sharing a ROS domain id: {shared}"
    nodes = re.compile(r"\b(?:vce_plant|vce_scenario|vce_replay|vce_speed_controller|ros2|demo\.sh)\b")
    taken = {FIRST_DOMAIN_ID - domain_offset() + i: first for i, (first, script, skip)
             in enumerate(BLOCKS) if skip is None and nodes.search(COMMENT.sub("", script))}
    clash = {base: (taken[base], claims[base]) for base in taken.keys() & claims.keys()
             if claims[base] != {Path(__file__).name}}
    assert not clash, f"README blocks on the domain id of a test module: {clash}"


@pytest.mark.parametrize("index", range(len(BLOCKS)), ids=[b[0] for b in BLOCKS])
def test_example_runs_as_written(index, results):
    first, script, skip = BLOCKS[index]
    if skip is not None:
        pytest.skip(skip)
    code, out, seconds = results[index]
    assert code == 0, f"README block starting {first!r} exited {code} after {seconds:.0f} s:\n{out[-4000:]}"
    assert "Traceback" not in out, out[-4000:]
