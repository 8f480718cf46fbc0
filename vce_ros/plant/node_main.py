"""The console-script main of a long-running node: init, spin, clean shutdown, exit code.

Ctrl-C and SIGTERM end the spin without a traceback (rclpy's signal handlers shut the
context down: Jazzy's ``ExternalShutdownException`` pattern); further signals are ignored
while the node cleans up (so a run file is always finished); a configuration error is one
line on stderr and exit code 2.
"""
import signal
import sys

import rclpy
from rclpy.executors import ExternalShutdownException


def spin_node(make_node, name, config_errors=(), on_close=None, argv=None):
    """Build the node with ``make_node()`` and spin it; returns the process exit code."""
    try:
        rclpy.init(args=sys.argv if argv is None else argv)
    except Exception as exc:  # rcl's argument / params-file parse errors
        print(f"[ERROR] [{name}]: bad command line or params file: {exc}", file=sys.stderr,
              flush=True)
        return 2
    try:
        node = make_node()
    except config_errors as exc:
        print(f"[ERROR] [{name}]: {exc}", file=sys.stderr, flush=True)
        rclpy.try_shutdown()
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        rclpy.try_shutdown()
        return 0
    try:
        try:
            rclpy.spin(node)
        except Exception:
            # a signal can shut the context down while the executor builds its wait set;
            # rclpy then raises RCLError("context is not valid") instead of
            # ExternalShutdownException (an Exception too)
            if node.context.ok():
                raise
    except KeyboardInterrupt:  # also when it lands while the handler above runs
        pass
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if on_close is not None:
            on_close(node)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0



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
