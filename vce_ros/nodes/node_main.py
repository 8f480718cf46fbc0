"""The console-script main of every node: init, spin, clean shutdown.

Before rclpy starts, ``plant.node_cli.check_command_line`` reads the command line (help,
ROS arguments, unknown parameters; one line on stderr and exit 2 on an error).

Bad input (``InputError``: a file or value refused by its loader) while the node is made is
one line on stderr and exit code 2, never a traceback.

Ctrl-C and SIGTERM end the spin without a traceback and without a FATAL log: rclpy's own
signal handlers are not installed (they would shut the context down at once, under a
callback that is still publishing), and the Python handler (``signal_flag.SignalFlag``,
installed by the console script before the module was imported) only notes the signal, so
no ``KeyboardInterrupt`` lands inside a callback (a run file half-way through a chunk or a
split stays whole). The spin ends when the callback in hand returns (within
``SHUTDOWN_CHECK_S`` of an idle wait); a signal while the module was imported ends the
process before rclpy starts, one while the node is being made after the constructor;
further signals are ignored while the node cleans up, so a run file is always finished; the
context is shut down last. A configuration error is one line on stderr and exit code 2.

Every node and player imports this module; importing it makes rclpy's loggers name their
caller without reading its source (``log_callers``).
"""
import signal
import sys

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.signals import SignalHandlerOptions

from vce_ros.engine.inputs import MAX_MESSAGE, InputError, clip
from vce_ros.plant.node_cli import check_command_line
from vce_ros.nodes.dds_threads import dds_event_nice, quiet_dds_event_threads
from vce_ros.nodes.log_callers import frame_files_only
from vce_ros.nodes.signal_flag import installed_flag

frame_files_only()  # before any node logs


def spin_node(make_node, name, config_errors=(), on_close=None, argv=None, cli=None):
    """Build the node with ``make_node()`` and spin it; returns the process exit code.

    The node's ``executor_kind`` (one of ``plant.param_table.EXECUTORS``) says which
    executor spins it.

    With ``cli`` (a ``NodeCli``) the command line is checked first (``check_command_line``):
    help and command-line errors return without initialising rclpy.
    """
    argv = sys.argv if argv is None else argv
    code = None if cli is None else check_command_line(cli, argv)
    if code is not None:
        return code
    try:
        nice = dds_event_nice()
    except InputError as exc:
        print(f"[ERROR] [{name}]: {exc}", file=sys.stderr, flush=True)
        return 2
    signalled = installed_flag()
    if signalled:  # while the node's module was imported
        return 0
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # rcl's argument / params-file parse errors
        print(f"[ERROR] [{name}]: bad command line or params file: "
              f"{clip(exc, MAX_MESSAGE)}", file=sys.stderr, flush=True)
        return 2
    try:
        node = make_node()
    except (InputError, ParameterException, *config_errors) as exc:  # rclpy's own too
        print(f"[ERROR] [{name}]: {exc}", file=sys.stderr, flush=True)
        rclpy.try_shutdown()
        return 2
    try:
        if node.context.ok() and not signalled:  # no signal while the node was made
            executor = make_executor(node.executor_kind, node.context)
            executor.add_node(node)
            quiet_dds_event_threads(nice)
        while node.context.ok() and not signalled and not getattr(node, "finished", False):
            executor.spin_once(timeout_sec=SHUTDOWN_CHECK_S)
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if on_close is not None:
            on_close(node)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


# a signal does not wake a wait that has no timer in it (an idle lockstep controller): the
# spin looks at the signal flag this often, s
SHUTDOWN_CHECK_S = 0.25


def make_executor(kind, context):
    """The executor a node spins in (``kind`` one of ``plant.param_table.EXECUTORS``).

    ``events``: rclpy's C++ EventsExecutor, one wake-up per event; ``single``: the
    SingleThreadedExecutor, which rebuilds its wait set at every wake-up.
    """
    return EventsExecutor(context=context) if kind == "events" else SingleThreadedExecutor(
        context=context)


def spin_until_done(node, tick):
    """Spin a short-lived node while ``tick()`` returns a spin timeout (s); None ends it.

    Ctrl-C ends it cleanly too; the node is destroyed and rclpy shut down either way.
    """
    try:
        while rclpy.ok():
            timeout = tick()
            if timeout is None:
                break
            rclpy.spin_once(node, timeout_sec=timeout)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
