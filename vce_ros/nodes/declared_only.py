"""Parameters a node does not declare, refused by name at run time.

rclpy refuses a set of an undeclared parameter with "Invalid access to undeclared
parameter(s): []", which names nothing. ``DeclaredOnly`` refuses it as the start-up check
does (``plant.node_cli.unknown_parameter``): the name given and the nearest declared one.
"""
from __future__ import annotations

from rcl_interfaces.msg import SetParametersResult

from vce_ros.plant.node_cli import unknown_parameter


class DeclaredOnly:
    """Mixin before ``rclpy.node.Node``: a set naming an undeclared parameter is refused.

    Both the ``set_parameters`` and the ``set_parameters_atomically`` services go through
    ``set_parameters_atomically``; a refused set changes nothing.
    """

    def set_parameters_atomically(self, parameter_list):
        """Set as rclpy does, after a check that every name is declared."""
        unknown = [p.name for p in parameter_list if not self.has_parameter(p.name)]
        if unknown:
            declared = self.list_parameters([], 0).names
            return SetParametersResult(successful=False, reason=unknown_parameter(
                unknown[0], declared, self.get_name()))
        return super().set_parameters_atomically(parameter_list)
