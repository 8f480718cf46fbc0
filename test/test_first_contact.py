"""First contact: light CLI imports, players that wait for a late plant, a domain of its own.

- ``vce_sim --help`` imports no numba, and ``vce_sim steady`` none of python-control,
  matplotlib, scipy.signal, Dask or rclpy (``sys.modules`` of a fresh interpreter);
- ``vce_scenario`` started before its plant waits, says what for, and plays once the plant
  is up (the plant's run file holds the commands); with no plant it gives up after
  ``--wait-s`` with one line and exit code 1; a bad ``--wait-s`` is exit 2 and one line;
- ``PlantWait`` (the players' wait) and ``claim_domain`` (the demo's domain) without ROS;
- the executables' packages start numpy's OpenBLAS with one thread (no spinning thread a
  core), unless the user set ``OPENBLAS_NUM_THREADS``;
- a node's messages load their type supports without ROS's code generator, and still go
  through a publisher, a subscription and CDR serialisation.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ros_helpers import domain, start, stop, wait_exit
from vce_ros.plant.plant_wait import MATCH_DELAY_S, PlantWait, check_wait_s
from vce_ros.runs.runlog import read_messages
from vce_ros.tools.demo import claim_domain, lock_domain

ROOT = Path(__file__).resolve().parents[1]
LATE_DOMAIN = domain(104)
HEAVY = ("control", "matplotlib", "scipy.signal", "dask", "distributed", "pyarrow", "rclpy")


def _loaded_after(argv, run):
    """[heavy modules loaded, numba loaded] after ``vce_sim ARGV`` is parsed (and run).

    In a fresh interpreter, so that nothing of this test process counts.
    """
    code = ("import json, sys, io, contextlib\n"
            "from vce_ros.tools import cli\n"
            f"argv = {list(argv)!r}\n"
            "try:\n"
            "    with contextlib.redirect_stdout(io.StringIO()):\n"
            "        args = cli.build_parser(cli.requested(argv)).parse_args(argv)\n"
            "except SystemExit:\n"
            "    pass\n"
            + ("with contextlib.redirect_stdout(io.StringIO()):\n    args.func(args)\n"
               if run else "")
            + f"print(json.dumps([sorted(m for m in {HEAVY!r} if m in sys.modules), "
            "'numba' in sys.modules]))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.splitlines()[-1])


THREADS = ("import {package}, numpy, os\n"
           "print(len(os.listdir('/proc/self/task')), os.environ['OPENBLAS_NUM_THREADS'])")


@pytest.mark.parametrize("package", ["vce_ros.tools", "vce_ros.nodes"])
@pytest.mark.parametrize("asked, threads", [(None, "1 1"), ("2", "2 2")])
def test_executables_start_one_blas_thread_unless_asked(package, asked, threads):
    """The process's threads after numpy's import: the main one, and OpenBLAS's if asked."""
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    if asked is not None:
        env["OPENBLAS_NUM_THREADS"] = asked
    out = subprocess.run([sys.executable, "-c", THREADS.format(package=package)], env=env,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split()[-2:] == threads.split()


TYPE_SUPPORT = """
import sys
import vce_ros.nodes
import rclpy
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
rclpy.init()
node = rclpy.create_node("type_support_probe")
got = []
node.create_subscription(Float64, "probe", got.append, 10)
pub = node.create_publisher(Float64, "probe", 10)
for _ in range(200):
    pub.publish(Float64(data=1.5))
    rclpy.spin_once(node, timeout_sec=0.02)
    if got:
        break
msg = JointState(name=["nL"], position=[1.0], velocity=[2.0])
back = deserialize_message(serialize_message(msg), JointState)
print(sorted(m for m in sys.modules if m.startswith("rosidl_generator_py")), got[0].data,
      back.name, list(back.velocity))
"""


def test_nodes_load_message_type_supports_without_the_code_generator():
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain(112)))
    out = subprocess.run([sys.executable, "-c", TYPE_SUPPORT], env=env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    modules = "['rosidl_generator_py', 'rosidl_generator_py.import_type_support_impl']"
    assert out.stdout.split("\n")[0] == f"{modules} 1.5 ['nL'] [2.0]"


LOG_CALLER = """\
import inspect, sys
import vce_ros.nodes.node_main  # noqa: F401
import rclpy.logging
from rclpy.impl import rcutils_logger


def _no_source(*args, **kwargs):
    raise RuntimeError("a source file was read")


inspect.findsource = _no_source  # what inspect.getframeinfo(frame) calls to read a line


def caller():
    return rcutils_logger.CallerId(), sys._getframe().f_lineno


found, line = caller()
print(found.function_name, found.file_path == __file__, found.line_number == line)
rclpy.logging.get_logger("probe").info("hello", once=True)
"""


def test_node_loggers_name_their_caller_without_reading_its_source(tmp_path):
    script = tmp_path / "log_caller.py"
    script.write_text(LOG_CALLER)
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split("\n")[0] == "caller True True"
    assert "[probe]: hello" in out.stderr


def test_help_loads_no_numba():
    assert _loaded_after(["--help"], run=False) == [[], False]


def test_steady_loads_no_heavy_library():
    heavy, numba = _loaded_after(["steady", "--fuel-flow", "1.2"], run=True)
    assert heavy == [] and numba


def test_linearize_loads_python_control_only_for_a_response():
    heavy, numba = _loaded_after(["linearize", "--fuel-flow", "1.2"], run=True)
    assert heavy == [] and numba


def test_the_rule_sees_a_heavy_subcommand(tmp_path):
    """The same probe finds matplotlib where compare draws its figures."""
    bag = str(ROOT / "bags" / "e2_nr.mcap")
    heavy, _ = _loaded_after(["compare", bag, bag, "--plots", str(tmp_path / "plots")],
                             run=True)
    assert "matplotlib" in heavy


def test_plant_wait_goes_after_the_match_delay_and_gives_up_at_the_deadline():
    w = PlantWait("plant subscribed to /vce/cmd/fuel_flow", 10.0, now_s=100.0)
    assert "waiting for a plant subscribed to /vce/cmd/fuel_flow (up to 10 s" in \
        w.announcement()
    assert w.update(False, 105.0) == "waiting"
    assert w.update(True, 106.0) == "waiting"
    assert w.update(True, 106.0 + MATCH_DELAY_S) == "go"
    assert w.update(False, 109.0) == "waiting"  # lost again: the delay starts over
    assert w.update(True, 109.5) == "waiting"
    assert w.update(False, 110.5) == "gave_up"
    assert w.failure() == ("no plant subscribed to /vce/cmd/fuel_flow after 10 s (--wait-s); "
                           "nothing played")


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -1.0, 0.0, 1e9])
def test_bad_wait_is_refused(bad):
    with pytest.raises(ValueError, match="--wait-s"):
        check_wait_s(bad)
    assert check_wait_s(2) == 2.0


def test_claim_domain_takes_a_free_id_and_the_users():
    first, lock = claim_domain({})
    try:
        assert 1 <= first <= 101
        assert lock_domain(first) is None  # held: nobody else gets it
        second, lock2 = claim_domain({})
        assert second != first and lock2 is not None
        lock2.close()
    finally:
        lock.close()
    assert claim_domain({"ROS_DOMAIN_ID": "7"}) == (7, None)
    with pytest.raises(ValueError, match="ROS_DOMAIN_ID 'x7'"):
        claim_domain({"ROS_DOMAIN_ID": "x7"})


@pytest.mark.parametrize("bad", ["nan", "inf", "-1"])
def test_scenario_refuses_a_bad_wait_in_one_line(tmp_path, bad):
    proc = start(tmp_path, "scenario", "vce_scenario", LATE_DOMAIN,
                 args=("e2_fuel_cut", "--wait-s", bad))
    assert wait_exit(proc, 60) == 2
    log = proc.log_path.read_text().strip().splitlines()
    assert len(log) == 1 and "--wait-s" in log[0] and "Traceback" not in log[0]


def test_scenario_without_a_plant_gives_up_in_one_line(tmp_path):
    proc = start(tmp_path, "scenario", "vce_scenario", LATE_DOMAIN,
                 args=("e2_fuel_cut", "--wait-s", "2", "--namespace", "/nobody"))
    assert wait_exit(proc, 60) == 1
    log = proc.log_path.read_text()
    errors = [line for line in log.splitlines() if "ERROR" in line]
    assert "waiting for a plant subscribed to /nobody/vce_plant/play (up to 2 s" in log
    assert len(errors) == 1 and "no plant subscribed to /nobody/vce_plant/play after 2 s" \
        in errors[0] and "Traceback" not in log


def test_scenario_waits_for_a_plant_that_starts_late(tmp_path):
    record = tmp_path / "late.mcap"
    player = start(tmp_path, "scenario", "vce_scenario", LATE_DOMAIN,
                   args=("e2_fuel_cut", "--wait-s", "120"))
    try:
        assert wait_exit_or_running(player, 4.0)  # still waiting, no plant yet
        plant = start(tmp_path, "plant", "vce_plant", LATE_DOMAIN,
                      params=(f"record:={record}",))
        try:
            assert wait_exit(player, 180) == 0, player.log_path.read_text()[-2000:]
        finally:
            stop(plant)
    finally:
        stop(player)
    fuel = [m for _, c, m in read_messages(record) if c.topic == "/vce/cmd/fuel_flow"]
    assert len(fuel) > 100  # E2 played at 100 Hz for its 6 s into the late plant
    assert "play E2_fuel_cut done at model time" in player.log_path.read_text()


def wait_exit_or_running(proc, seconds):
    """True when ``proc`` is still running after ``seconds``."""
    try:
        proc.wait(timeout=seconds)
    except subprocess.TimeoutExpired:
        return True
    return False


def test_demo_picks_its_own_domain_unless_one_is_set(tmp_path):
    """The demo prints the domain it runs on: ROS_DOMAIN_ID when set."""
    env = dict(os.environ, ROS_DOMAIN_ID="bad")
    out = subprocess.run([sys.executable, "-m", "vce_ros.tools.demo", "--bags", str(tmp_path)],
                         capture_output=True, text=True, env=env, timeout=60)
    assert out.returncode == 2 and out.stderr.strip().splitlines() == [
        "vce_demo: error: ROS_DOMAIN_ID 'bad': allowed 0..232"]
