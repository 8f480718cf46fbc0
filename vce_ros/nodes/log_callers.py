"""rclpy's loggers name their caller without reading its source file.

rclpy's ``RcutilsLogger`` finds the calling frame with ``inspect.getframeinfo(frame)``, which
reads one line of the caller's source and looks for its module in every loaded module
(``inspect.getmodule``), though only the frame's file name is used: 30-90 ms of CPU at a node's
first log lines, in every node and player. ``frame_files_only`` gives rclpy's logger module a
copy of ``inspect`` whose ``getframeinfo`` reads no source lines; what it logs (function, file,
line) is the same.
"""
import inspect
import types


def _frame_info(frame, context=0):
    """``inspect.getframeinfo`` without source lines (``context`` is ignored)."""
    return inspect.getframeinfo(frame, 0)


def frame_files_only():
    """Make rclpy's logger call ``_frame_info`` instead of ``inspect.getframeinfo``."""
    from rclpy.impl import rcutils_logger

    if getattr(rcutils_logger.inspect, "getframeinfo", None) is _frame_info:
        return
    light = types.ModuleType("inspect_without_source", inspect.__doc__)
    light.__dict__.update(vars(inspect))
    light.getframeinfo = _frame_info
    rcutils_logger.inspect = light
