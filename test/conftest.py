"""Suite-wide setup: the nodes the tests start take Ctrl-C as they would from a terminal.

A test runner started in the background of a non-interactive shell (``cmd &``, as CI jobs
often are) inherits SIGINT ignored, and children inherit that. Python then installs no
SIGINT handler, so a node signalled before ``rclpy.init`` (which installs its own handler
regardless) would ignore the signal and run on. Restoring Python's handler here makes every
child start with SIGINT at its default, as from a terminal.

Markers: ``install`` (test_install.py: a second venv with vce_ros installed from a wheel;
part of the normal suite, ``-m "not install"`` leaves it out); ``ros``, put here on every test
of a module that runs vce_ros executables over DDS or makes a ROS graph (``talks_ros``):
``-m "not ros"`` is the fast tier, which needs no ROS graph.

Order: the modules of ``FIRST`` (minutes each, spent in one module fixture) are collected
first, so that a parallel run (``scripts/test.sh``: pytest-xdist, one module per worker)
starts them at once instead of ending on them; the others keep their order.
"""
import ast
import functools
import signal

import pytest

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

# modules that run executables over DDS whatever they import
ROS_MODULES = {"test_readme.py", "test_install.py"}
# what a module imports when it runs nodes on a ROS domain or makes a graph of its own
ROS_HELPERS = {"domain", "child_env", "start", "running_plant", "Listener"}
RCLPY_GRAPH = {"rclpy", "rclpy.node", "rclpy.executors", "rclpy.context", "rclpy.action"}
# what a module's text names when it starts the nodes' modules or picks a ROS domain itself
NODE_WORDS = ("vce_ros.nodes.", "ROS_DOMAIN_ID")
FIRST = ("test_readme.py", "test_install.py")


@functools.lru_cache(maxsize=None)
def talks_ros(path):
    """Whether the test module at ``path`` runs vce_ros executables over DDS or makes a graph.

    It does when it is one of ``ROS_MODULES``, names a node module or ROS_DOMAIN_ID
    (``NODE_WORDS``), takes a ROS domain or starts nodes through ros_helpers
    (``ROS_HELPERS``, or ``import ros_helpers``), or imports rclpy itself or its node,
    executor or context modules. rclpy's serialization and QoS classes alone do not count.
    """
    if path.name in ROS_MODULES:
        return True
    text = path.read_text()
    if any(word in text for word in NODE_WORDS):
        return True
    for node in ast.walk(ast.parse(text, str(path))):
        if isinstance(node, ast.Import):
            if any(a.name in RCLPY_GRAPH or a.name == "ros_helpers" for a in node.names):
                return True
        elif isinstance(node, ast.ImportFrom) and node.module:
            names = {a.name for a in node.names}
            if node.module == "ros_helpers" and names & ROS_HELPERS:
                return True
            if node.module in RCLPY_GRAPH - {"rclpy"}:
                return True
            if node.module == "rclpy" and names - {"qos", "serialization", "duration", "time"}:
                return True
    return False


def pytest_configure(config):
    """Register the suite's markers."""
    config.addinivalue_line("markers", "install: installs vce_ros into a second venv "
                            "(a wheel and pip install DIR); part of the normal suite")
    config.addinivalue_line("markers", "ros: runs vce_ros executables over DDS or makes a ROS "
                            "graph (set by conftest.py per module); -m 'not ros' is the fast tier")


@pytest.hookimpl(tryfirst=True)  # before -m deselects by the marks
def pytest_collection_modifyitems(session, config, items):
    """Mark the tests of ROS modules ``ros``; collect the ``FIRST`` modules first."""
    for item in items:
        if item.path.suffix == ".py" and talks_ros(item.path):
            item.add_marker(pytest.mark.ros)
    rank = {name: k for k, name in enumerate(FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(FIRST)))
