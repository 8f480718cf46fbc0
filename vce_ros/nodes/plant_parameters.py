"""A plant's parameters as the live view serves them to Foxglove (get, set, subscribe).

``PlantParameters`` keeps a copy of one plant's parameters: loaded once the plant's parameter
services are ready (asked again if a load fails), kept current from ``/parameter_events``
(each change handed on to the Foxglove clients). A get before the load is stored asks the
plant for the named parameters directly. Gets and sets come on the WebSocket server's
thread and wait (``wait_for``) for the node's executor to complete their calls.
"""
from __future__ import annotations

import threading

import foxglove
from rcl_interfaces.msg import ParameterEvent
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient

CALL_TIMEOUT_S = 10.0  # wall s a service call or parameter change from Foxglove may take


def wait_for(future, what):
    """The result of a future completed by the spinning executor (from another thread)."""
    done = threading.Event()
    future.add_done_callback(lambda _: done.set())
    if not done.wait(CALL_TIMEOUT_S):
        raise TimeoutError(f"{what}: no answer in {CALL_TIMEOUT_S:g} s")
    return future.result()


def to_foxglove(name, value):
    """A foxglove Parameter of a rcl ParameterValue (doubles keep their type)."""
    python = parameter_value_to_python(value)
    kind = {3: foxglove.ParameterType.Float64, 8: foxglove.ParameterType.Float64Array}.get(
        value.type)
    if isinstance(python, (list, tuple)) or hasattr(python, "tolist"):
        python = list(python)
    return foxglove.Parameter(name, value=python, type=kind)


class PlantParameters:
    """The parameters of the plant ``plant`` (a node name) seen from ``node`` (docstring)."""

    def __init__(self, node, plant, qos, publish):
        self.node, self.plant, self.publish = node, plant, publish
        self.values = {}  # parameter name -> its rcl ParameterValue
        self.state = "absent"  # "absent", "loading", "loaded" (all the plant's names)
        self.lock = threading.Lock()
        self.client = AsyncParameterClient(node, plant)
        node.create_subscription(ParameterEvent, "/parameter_events", self._on_event, qos)

    def look(self):
        """Load the plant's parameters if not yet loaded and its services are ready."""
        if self.state == "absent" and self.client.services_are_ready():
            self._load()

    def _load(self):
        self.state = "loading"

        def failed(future):
            if future.exception() is not None or future.result() is None:
                self.state = "absent"  # the next look asks again
                return True
            return False

        def got_values(names, future):
            if not failed(future):
                self._store(names, future.result().values, keep_newer=True)
                self.state = "loaded"

        def got_names(future):
            if not failed(future):
                names = list(future.result().result.names)
                self.client.get_parameters(names).add_done_callback(
                    lambda f: got_values(names, f))

        self.client.list_parameters().add_done_callback(got_names)

    def _store(self, names, values, keep_newer=False):
        """Keep ``values`` of ``names``; with ``keep_newer`` a value an event brought stays."""
        with self.lock:
            for name, value in zip(names, values):
                if not keep_newer or name not in self.values:
                    self.values[name] = value

    def _on_event(self, event):
        if event.node != self.plant:
            return
        changed = [*event.new_parameters, *event.changed_parameters]
        self._store([p.name for p in changed], [p.value for p in changed])
        if changed:
            self.publish([to_foxglove(p.name, p.value) for p in changed])

    def get(self, names):
        """Foxglove Parameters of the plant's ``names`` (all when empty).

        Before the first load is stored, named parameters are asked of the plant directly
        (a name it does not have is left out); a plant that does not answer gets a warning.
        """
        with self.lock:
            known = set(self.values)
        missing = [n for n in names if n not in known]
        if self.state != "loaded" and (missing or not names):
            try:
                self._ask(missing or list(wait_for(self.client.list_parameters(),
                                                   "list_parameters").result.names))
            except TimeoutError as exc:
                self.node.get_logger().warning(f"Foxglove: parameters of {self.plant}: {exc}")
        with self.lock:
            known = dict(self.values)
        return [to_foxglove(n, v) for n, v in known.items() if not names or n in names]

    def _ask(self, names):
        """Store the plant's values of ``names`` (one by one if one of them is unknown)."""
        values = wait_for(self.client.get_parameters(names), "get_parameters").values
        if len(values) == len(names) or len(names) == 1:
            self._store(names, values, keep_newer=True)
        else:  # the plant answers nothing at all for a list with an undeclared name
            for name in names:
                self._ask([name])

    def set(self, parameters):
        """Set the plant's parameters; their values after (a refused one keeps its value)."""
        with self.lock:
            known = dict(self.values)
        rcl = []
        for p in parameters:
            kind = Parameter.Type(known[p.name].type) if p.name in known else None
            value = p.get_value()
            if kind == Parameter.Type.DOUBLE and isinstance(value, int):
                value = float(value)
            rcl.append(Parameter(p.name, kind, value))
        results = wait_for(self.client.set_parameters(rcl), "set_parameters").results
        for p, result in zip(parameters, results):
            if not result.successful:
                self.node.get_logger().warning(f"Foxglove: {p.name} refused: {result.reason}")
        return self.get([p.name for p in parameters])
