"""Fault injection on the plant's sensed and actuated paths (ROS-free, unit-tested).

A fault is one line of text, ``KIND TARGET [VALUE] [start_s=T] [end_s=T]`` (the parameter
``faults`` of ``vce_plant`` is a list of them; a scenario file's ``faults:`` list too):

- on a sensed channel, ``TARGET`` = ``sensed/<topic>`` (``sensed/rotor/low_speed``,
  ``sensed/stations/s4/total_temperature``, ...), in the sensor kind's unit (K, Pa, rpm,
  kg/s, m^2; a temperature topic publishes degrees Celsius, the same differences):

  - ``bias B``: the sensed value plus B;
  - ``drift R``: plus R per second of model time since the onset (unit/s);
  - ``stuck [V]``: the value published at the onset held (or V);
  - ``dropout``: the sensed topic is not published at all (a dead channel; a reader sees
    the gap in time, as from a broken wire or a lost bus frame, rather than a NaN);

- on an actuator, ``TARGET`` = ``actuators/<command>`` (``fuel_flow``, ``nozzle_area``,
  ``lpt_guide_area``; a modelled actuator, ``actuators: modelled``):

  - ``stuck``: the position frozen at the onset (the demand still follows the accepted
    commands: ``.y`` of ``actuators/<command>``);
  - ``slow F``: the rate limit times F (0 < F <= 1; the actuator needs a rate limit).

``start_s`` and ``end_s`` are model times (s); without ``start_s`` (or with one already past)
a fault starts when it is given, without ``end_s`` it lasts. Faults act on the sensed and
actuated path only: the true topics stay the truth. Several faults on one channel add
(bias and drift); a stuck or dropout fault overrides them. ``FaultSet`` holds the faults,
their onsets and held values; ``devices.device_set.Devices`` steps it at every fault start and
end (whole model steps).
"""

from __future__ import annotations

import difflib
import functools
import json
import math
from dataclasses import dataclass, field

import numpy as np

from vce_ros.engine.inputs import InputError, check_number, shown
from vce_ros.engine.vocabulary import OK, WARN

SENSOR_KINDS = ("bias", "drift", "stuck", "dropout")
ACTUATOR_KINDS = ("stuck", "slow")
SENSED, ACTUATED = "sensed/", "actuators/"
# largest |bias| (unit), |drift| (unit/s) and stuck value of each sensor kind
SPAN = {"temperature": 3000.0, "pressure": 1e7, "speed": 30000.0, "fuel_flow": 10.0,
        "position": 10.0}
UNITS = {"temperature": "K", "pressure": "Pa", "speed": "rpm", "fuel_flow": "kg/s",
         "position": "m^2"}
LATEST_S = 1e7  # s, the latest start or end time accepted
SLOW_LOWEST = 1e-3  # the smallest rate factor of a slow actuator
SYNTAX = "KIND TARGET [VALUE] [start_s=T] [end_s=T]"


@dataclass(frozen=True)
class Fault:
    """One injected fault: kind, target, value (None: none given), start and end (s)."""

    kind: str
    target: str
    value: float | None
    start_s: float | None  # None: when given
    end_s: float
    unit: str
    text: str  # the line as given (its identity when the list is given again)

    @functools.cached_property
    def channel(self) -> str:
        """The true topic (sensor fault) or the command (actuator fault)."""
        return self.target.split("/", 1)[1]

    @functools.cached_property
    def on_sensor(self) -> bool:
        """True for a fault on a sensed channel."""
        return self.target.startswith(SENSED)

    def effect(self) -> str:
        """What it does, in words with its unit."""
        v, u = self.value, self.unit
        if self.kind == "bias":
            return f"{v:+g} {u} bias"
        if self.kind == "drift":
            return f"{v:+g} {u}/s drift"
        if self.kind == "slow":
            return f"rate limit x {v:g}"
        if self.kind == "stuck":
            return "position frozen" if not self.on_sensor else (
                "held at the onset value" if v is None else f"held at {v:g} {u}")
        return "not published"


def _nearest(word: str, allowed) -> str:
    near = difflib.get_close_matches(word, list(allowed), n=1, cutoff=0.0)
    return f"; did you mean {near[0]!r}?" if near else ""


def _target(text: str, kind: str, target: str, sensed: dict, actuators: dict):
    """(kind list, unit, span) of a fault's target; InputError naming what is allowed."""
    where = f"fault {shown(text)}"
    if target.startswith(SENSED):
        topic = target[len(SENSED):]
        if topic not in sensed:
            raise InputError(f"{where}: no sensed channel {shown(target)}"
                             + _nearest(target, [SENSED + t for t in sensed])
                             + " (allowed: sensed/<a published sensed topic>)")
        if kind not in SENSOR_KINDS:
            raise InputError(f"{where}: kind {shown(kind)} unknown for a sensor; allowed: "
                             + ", ".join(SENSOR_KINDS))
        return UNITS[sensed[topic]], SPAN[sensed[topic]]
    if target.startswith(ACTUATED):
        name = target[len(ACTUATED):]
        if name not in actuators:
            raise InputError(f"{where}: no actuator {shown(target)}; allowed: " + ", ".join(
                ACTUATED + a for a in actuators))
        if kind not in ACTUATOR_KINDS:
            raise InputError(f"{where}: kind {shown(kind)} unknown for an actuator; allowed: "
                             + ", ".join(ACTUATOR_KINDS))
        if kind not in actuators[name]:
            raise InputError(f"{where}: {kind} needs a modelled actuator"
                             + (" with a rate limit (full_travel_s > 0)" if kind == "slow"
                                else "") + f"; {target} has none (actuators, devices_file)")
        return "", 1.0
    raise InputError(f"{where}: target {shown(target)}: allowed sensed/<topic> or "
                     "actuators/<command>")


def _value(text: str, kind: str, raw, unit: str, span: float, on_sensor: bool):
    """The checked value of a fault kind (None where it takes none)."""
    where = f"fault {shown(text)}: {kind}"
    takes = "optional" if kind == "stuck" and on_sensor else (
        "none" if kind in ("dropout", "stuck") else "required")
    if raw is None:
        if takes == "required":
            raise InputError(f"{where} needs a value; syntax: {SYNTAX}")
        return None
    if takes == "none":
        raise InputError(f"{where} takes no value here; got {shown(raw)}")
    if kind == "slow":
        return check_number(f"{where} factor", raw, SLOW_LOWEST, 1.0, "")
    if kind == "stuck":
        return check_number(f"{where} value", raw, 0.0, span, unit)
    return check_number(f"{where} value", raw, -span, span,
                        unit + ("/s" if kind == "drift" else ""))


def parse_fault(text, sensed: dict, actuators: dict) -> Fault:
    """One fault line (``SYNTAX``); InputError of one line naming the value and what is allowed.

    ``sensed``: true topic -> sensor kind of the sensed channels; ``actuators``: command ->
    the actuator kinds that can act on it (none for an ideal actuator).
    """
    if not isinstance(text, str):
        raise InputError(f"fault {shown(text)} is not a text; syntax: {SYNTAX}")
    words = text.split()
    if len(words) < 2:
        raise InputError(f"fault {shown(text)}: syntax: {SYNTAX}")
    kind, target, rest = words[0], words[1], words[2:]
    if kind not in SENSOR_KINDS + ACTUATOR_KINDS:
        raise InputError(f"fault {shown(text)}: kind {shown(kind)} unknown; allowed: "
                         + ", ".join(dict.fromkeys(SENSOR_KINDS + ACTUATOR_KINDS)))
    unit, span = _target(text, kind, target, sensed, actuators)
    times, raw = {}, None
    for word in rest:
        key, eq, value = word.partition("=")
        if eq:
            if key not in ("start_s", "end_s"):
                raise InputError(f"fault {shown(text)}: option {shown(key)} unknown; allowed: "
                                 "start_s, end_s")
            times[key] = check_number(f"fault {shown(text)}: {key}", value, 0.0, LATEST_S, "s")
        elif raw is None:
            raw = word
        else:
            raise InputError(f"fault {shown(text)}: one value only; syntax: {SYNTAX}")
    start, end = times.get("start_s"), times.get("end_s", math.inf)
    if end <= (start or 0.0):
        raise InputError(f"fault {shown(text)}: end_s {end:g} s must be after start_s "
                         f"{start or 0.0:g} s")
    return Fault(kind, target, _value(text, kind, raw, unit, span, target.startswith(SENSED)),
                 start, end, unit,
                 " ".join(words))


def parse_faults(texts, sensed: dict, actuators: dict) -> list[Fault]:
    """A list of fault lines; a kind given twice on one target is refused."""
    if not isinstance(texts, (list, tuple)):
        raise InputError(f"faults {shown(texts)} is not a list of texts; syntax of each: "
                         f"{SYNTAX}")
    out, seen = [], set()
    for text in texts:
        fault = parse_fault(text, sensed, actuators)
        if (fault.kind, fault.target) in seen:
            raise InputError(f"faults: {fault.kind} on {fault.target} is given twice")
        seen.add((fault.kind, fault.target))
        out.append(fault)
    return out


@dataclass
class _State:
    """A fault in the set: its start (s), onset (s, None before) and held value."""

    fault: Fault
    start_s: float
    onset_s: float | None = None
    ended: bool = False
    held: float | None = None


@dataclass
class FaultSet:
    """The injected faults: when each starts and ends, and what it does to a sensed value."""

    states: list = field(default_factory=list)
    changes: int = 0  # starts, ends and new lists so far (a change to report)
    next_change_s: float = math.inf  # model time of the next start or end (inf: none)

    def replace(self, faults: list, now_s: float) -> None:
        """A new list (given at model time ``now_s``); a fault given again keeps its state."""
        old = {s.fault.text: s for s in self.states}
        self.changes += bool(faults or self.states)
        self.states = [old.get(f.text) or _State(f, now_s if f.start_s is None else f.start_s)
                       for f in faults]
        self._next_change()

    @property
    def active(self) -> list:
        """The faults acting now."""
        return [s.fault for s in self.states if s.onset_s is not None and not s.ended]

    def _next_change(self) -> None:
        times = [s.start_s if s.onset_s is None else s.fault.end_s
                 for s in self.states if not s.ended]
        self.next_change_s = min(times, default=math.inf)

    def update(self, now_s: float, sensed: dict) -> bool:
        """Start and end the faults due at ``now_s``; True if any did.

        ``sensed``: true topic -> sensed value now (before faults); a stuck sensor without a
        value holds the value published at its onset.
        """
        changed = False
        for s in self.states:
            f = s.fault
            if s.onset_s is None and not s.ended and s.start_s <= now_s + 1e-12:
                if now_s >= f.end_s:
                    s.ended = True
                else:
                    s.onset_s = now_s
                    if f.kind == "stuck" and f.on_sensor and f.channel in sensed:
                        s.held = f.value if f.value is not None else self._faulted(
                            f.channel, sensed[f.channel], now_s, skip=s)
                changed = True
            elif s.onset_s is not None and not s.ended and now_s >= f.end_s - 1e-12:
                s.ended, changed = True, True
        self.changes += changed
        self._next_change()
        return changed

    def _faulted(self, channel: str, value: float, now_s: float, skip=None):
        """``value`` of ``channel`` through the active sensor faults (None: dropped out)."""
        out, extra = value, 0.0
        for s in self.states:
            f = s.fault
            if s is skip or s.onset_s is None or s.ended or not f.on_sensor or \
                    f.channel != channel:
                continue
            if f.kind == "dropout":
                return None
            if f.kind == "stuck":
                return s.held if s.held is not None else value
            extra += f.value * (now_s - s.onset_s if f.kind == "drift" else 1.0)
        return out + extra

    def apply_sensed(self, sensed: dict, now_s: float) -> dict:
        """The sensed values (true topic -> value) with the active faults; dropouts left out."""
        targets = {f.channel for f in self.active if f.on_sensor}
        if not targets:
            return sensed
        out = dict(sensed)
        for channel in targets.intersection(sensed):
            value = self._faulted(channel, sensed[channel], now_s)
            if value is None:
                del out[channel]
            else:
                out[channel] = value
        return out

    def apply_sensed_values(self, topics: tuple, values, now_s: float) -> tuple:
        """(topics, values) of the sensed values with the active faults; dropouts left out.

        ``topics`` and ``values`` (an array) themselves while no sensor fault is active.
        """
        if not any(f.on_sensor for f in self.active):
            return topics, values
        out = self.apply_sensed(dict(zip(topics, values.tolist())), now_s)
        return tuple(out), np.array(list(out.values()))

    def actuator(self, command: str) -> tuple[bool, float]:
        """(frozen, rate factor) of a command's actuator under the active faults."""
        frozen, factor = False, 1.0
        for f in self.active:
            if not f.on_sensor and f.channel == command:
                frozen |= f.kind == "stuck"
                factor *= f.value if f.kind == "slow" else 1.0
        return frozen, factor

    def _state_text(self, s: _State) -> str:
        f = s.fault
        if s.ended:
            return (f"ended at {f.end_s:.3f} s" if s.onset_s is not None else
                    "ended before its start") + f": {f.effect()}"
        if s.onset_s is None:
            return f"pending from {s.start_s:.3f} s: {f.effect()}"
        until = "" if f.end_s == math.inf else f" until {f.end_s:.3f} s"
        return f"active since {s.onset_s:.3f} s{until}: {f.effect()}"

    def status(self) -> tuple[int, str, list[tuple[str, str]]]:
        """Level, message and key/values (one per fault) for ``/diagnostics``."""
        active = self.active
        kv = [("faults_active", str(len(active)))]
        kv += [(f"{s.fault.kind} {s.fault.target}", self._state_text(s)) for s in self.states]
        if not active:
            return OK, "no injected fault active" + (
                f" ({len(self.states)} listed)" if self.states else ""), kv
        return WARN, f"{len(active)} injected fault(s) active: " + "; ".join(
            f"{f.kind} {f.target}" for f in active), kv

    def record(self, now_s: float) -> str:
        """JSON text of every fault and its state at ``now_s`` (the run file's ``faults``)."""
        return json.dumps({"model_time_s": now_s, "faults": [
            {"kind": s.fault.kind, "target": s.fault.target, "value": s.fault.value,
             "unit": s.fault.unit, "start_s": s.start_s,
             "end_s": None if s.fault.end_s == math.inf else s.fault.end_s,
             "onset_s": s.onset_s, "active": s.onset_s is not None and not s.ended,
             "text": s.fault.text} for s in self.states]}, sort_keys=True)
