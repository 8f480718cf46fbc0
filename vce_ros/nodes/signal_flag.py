"""A SIGINT/SIGTERM handler that only notes the signal: no import beyond the standard library.

The nodes' console scripts (``nodes.entry``) install it before the node's module is imported
(a second or two of rclpy, numba and the engine), so that Ctrl-C at any moment of a start ends
the process with exit 0 and no ``KeyboardInterrupt`` traceback; ``node_main.spin_node`` keeps
the one installed, or installs it.
"""
import signal

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class SignalFlag:
    """SIGINT/SIGTERM handler that notes the signal instead of raising ``KeyboardInterrupt``.

    Truthy once a signal has come. ``restore`` gives both signals their default handlers back.
    """

    def __init__(self):
        self.count = 0
        for sig in SIGNALS:
            signal.signal(sig, self._note)

    def _note(self, signum, frame):
        self.count += 1

    def __bool__(self):
        return self.count > 0

    @staticmethod
    def restore():
        """Default handlers again: SIGINT raises ``KeyboardInterrupt``, SIGTERM ends."""
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


def installed_flag() -> SignalFlag:
    """The ``SignalFlag`` handling SIGINT now, or a new one installed."""
    handler = signal.getsignal(signal.SIGINT)
    owner = getattr(handler, "__self__", None)
    return owner if isinstance(owner, SignalFlag) else SignalFlag()
