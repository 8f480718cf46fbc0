"""Suite-wide setup: the nodes the tests start take Ctrl-C as they would from a terminal.

A test runner started in the background of a non-interactive shell (``cmd &``, as CI jobs
often are) inherits SIGINT ignored, and children inherit that. Python then installs no
SIGINT handler, so a node signalled before ``rclpy.init`` (which installs its own handler
regardless) would ignore the signal and run on. Restoring Python's handler here makes every
child start with SIGINT at its default, as from a terminal.

Markers: ``install`` (test_install.py: a second venv with vce_ros installed from a wheel;
part of the normal suite, ``-m "not install"`` leaves it out).
"""
import signal

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


def pytest_configure(config):
    """Register the suite's markers."""
    config.addinivalue_line("markers", "install: installs vce_ros into a second venv "
                            "(a wheel and pip install DIR); part of the normal suite")
