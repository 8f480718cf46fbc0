"""``vce_plant_managed``: ``vce_plant`` as a managed (lifecycle) node, ``/vce/vce_plant``.

The same plant, parameters, topics and services as ``vce_plant``, driven through the
``lifecycle_msgs`` services (``~/change_state``, ``~/get_state``, ...) as nav2's and
ros2_control's lifecycle managers drive their nodes:

- unconfigured (at start): the parameters are declared (``-p``, params files, launch files
  set them as for ``vce_plant``); no model, no topics but the lifecycle and parameter ones.
- configure: load the engine, trim, make the publishers, services and the run file
  (``record``); the model is held at its trim (inactive).
- activate: model time runs, the outputs, ``/clock`` and ``/diagnostics`` are published.
- deactivate: the model is held where it is (model time stops, nothing is published).
- cleanup: the run file is closed (readable), the model, publishers and services go.
- shutdown (from any state): as cleanup, then the process exits 0.

A second configure after cleanup starts again from the trim at the same parameters (the
restart-only ones are read-only), into a new run file if ``record`` is set (the old one is
overwritten: give each run its own path).
"""
from __future__ import annotations

import dataclasses
import sys

from rclpy.lifecycle import LifecycleNodeMixin, TransitionCallbackReturn
from rclpy.node import Node

from vce_ros.nodes.node_main import spin_node
from vce_ros.nodes.parameters import CLI as PLANT_CLI
from vce_ros.nodes.parameters import DEFAULT_NAMESPACE, NODE_NAME
from vce_ros.nodes.plant_node import PlantNode
from vce_ros.plant.param_table import param_specs
from vce_ros.plant.start import ConfigError

ENTITY_KINDS = ("publishers", "subscriptions", "timers", "services", "clients")
CLI = dataclasses.replace(
    PLANT_CLI, prog="vce_plant_managed",
    summary="vce_plant as a managed (lifecycle) node: configure loads and trims, activate "
    "steps and publishes, deactivate holds the model, cleanup closes the run file, shutdown "
    "exits, through the lifecycle_msgs services (docs/INTERFACE.md).",
    example="vce_plant_managed --ros-args -p clock:=sim -p record:=run.mcap")


class ManagedPlant(LifecycleNodeMixin, PlantNode):
    """``PlantNode`` whose construction waits for configure and whose stepping for activate."""

    def __init__(self):
        Node.__init__(self, NODE_NAME, namespace=DEFAULT_NAMESPACE)
        LifecycleNodeMixin.__init__(self)
        self.runlog = None
        self.finished = False
        self.active = False
        self._built = None  # entities made by configure, {kind: set}; None: unconfigured
        self.values = {}
        self.executor_kind = self._declare_one(param_specs()["executor"])

    def declare_parameter(self, name, value=None, descriptor=None, ignore_override=False):
        """Declare once: a second configure reads the value declared at the first."""
        if self.has_parameter(name):
            return self.get_parameter(name)
        return super().declare_parameter(name, value, descriptor, ignore_override)

    def set_paused(self, paused):
        """Pause or resume model time; an inactive plant stays held (``~/pause false`` too)."""
        super().set_paused(paused or not self.active)

    def _entities(self):
        return {kind: set(getattr(self, kind)) for kind in ENTITY_KINDS}

    def on_configure(self, state):
        """Load the engine and trim (``PlantNode.build``); held until activate."""
        before = self._entities()
        try:
            self.build()
        except ConfigError as exc:
            self.get_logger().error(f"configure failed: {exc}")
            self._destroy_built(before)
            return TransitionCallbackReturn.FAILURE
        self._built = {k: v - before[k] for k, v in self._entities().items()}
        self.set_paused(True)
        self.get_logger().info("configured: the model is at its trim, held until activate")
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state):
        """Model time runs, outputs are published."""
        self.active = True
        self.set_paused(False)
        self.get_logger().info("active: stepping and publishing")
        return super().on_activate(state)

    def on_deactivate(self, state):
        """Hold the model where it is."""
        self.active = False
        self.set_paused(True)
        self.get_logger().info(f"inactive: the model is held at {self.sim.time_s:.3f} s")
        return super().on_deactivate(state)

    def on_cleanup(self, state):
        """Close the run file, drop the model and what configure made."""
        self._release()
        self.get_logger().info("cleaned up: unconfigured")
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state):
        """Release what configure made (if it ran) and end the spin: exit 0."""
        self.active = False
        self._release()
        self.finished = True
        return TransitionCallbackReturn.SUCCESS

    def _release(self):
        self.close_log()
        self.runlog = None
        if self._built is not None:
            self.remove_on_set_parameters_callback(self._check_parameters)
            self.remove_post_set_parameters_callback(self._apply_parameters)
            self._destroy_built(None)
        self._built = None

    def _destroy_built(self, before):
        """Destroy the entities configure made (``before``: those there before it)."""
        made = self._built if before is None else {
            k: v - before[k] for k, v in self._entities().items()}
        for kind, entities in made.items():
            destroy = getattr(self, "destroy_" + kind[:-1])
            for entity in entities:
                destroy(entity)


def main(args=None):
    """Console script ``vce_plant_managed``."""
    return spin_node(ManagedPlant, NODE_NAME, (), PlantNode.close_log, args, CLI)


if __name__ == "__main__":
    sys.exit(main())
