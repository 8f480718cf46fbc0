"""Sensors of the live plant (ROS-free, unit-tested): what a controller reads.

Every sensed channel is a true value seen through its sensor kind, sampled every
``sample_period_s`` of model time (at whole model steps: every ``max(1, round(T / step))``
steps, so the samples and so the sensed values do not depend on how the publish ticks fall)::

    y_k = a y_(k-1) + (1 - a) x_k,   a = exp(-T_s / tau)     (first-order lag, exact for a
                                                               held input; tau 0 = none)
    sensed_k = q round((y_k + sigma n_k) / q)                 (Gaussian noise, quantisation)

``n_k`` are standard normal draws of one ``numpy`` generator (PCG64) seeded by ``seed``, one
per channel and sample, so a run is reproducible (a ``commands_from`` re-run gives the same
sensed values). A publish tick publishes the latest sample (sample-and-hold, as a
controller's converter holds it). A sensor kind switched off (or the plant parameter
``sensors: ideal``) passes the true value at the publish tick unchanged.

Kinds, units and defaults (``config/devices.yaml``; typical of a fighter-engine control):

- ``temperature`` (K): thermocouples on every published station's Tt (Tt4/Tt6 as the hot
  section's thermocouple harness; the cold stations' probes alike): tau 1.0 s (sheathed
  thermocouples, 0.5-2 s class), sigma 1 K, q 0.5 K (12-bit over 2000 K);
- ``pressure`` (Pa): transducers on the published total and static pressures: tau 0.015 s
  (10-20 ms with their pneumatic lines), sigma 200 Pa, q 50 Pa (16-bit over 3.4 MPa);
- ``speed`` (rpm): magnetic speed pick-ups on nL and nH, frequency counted: tau 0.005 s,
  sigma 1 rpm, q 0.5 rpm;
- ``fuel_flow`` (kg/s): a turbine flow meter: tau 0.05 s, sigma 0.002 kg/s, q 0.001 kg/s;
- ``position`` (m^2): LVDTs on the A8 and ALT actuators: tau 0.005 s, sigma 1e-4 m^2,
  q 1e-4 m^2.
- ``sample_period_s`` 0.01 s: a FADEC's 100 Hz control loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vce_ros.engine.jit import njit
from vce_ros.engine.solvers.flowpath import (A_NH, A_NL, A_WF, N_AUX, N_COLS, PS, PT, STATIONS,
                                             TT, U_A8, U_ALT)
from vce_ros.engine.solvers.point import all_finite_at
from vce_ros.engine.solvers.steady import MIXER_INLETS
from vce_ros.engine.vocabulary import station_token

KINDS = ("temperature", "pressure", "speed", "fuel_flow", "position")
KIND_UNITS = {"temperature": "K", "pressure": "Pa", "speed": "rpm", "fuel_flow": "kg/s",
              "position": "m^2"}


@dataclass(frozen=True)
class SensorConfig:
    """One sensor kind: on/off, lag time constant (s), noise sigma and quantum (kind's unit)."""

    enabled: bool = True
    time_constant_s: float = 0.0
    noise_std: float = 0.0
    quantum: float = 0.0


def _station(label, column):
    return STATIONS.index(label) * N_COLS + column


N_ST = len(STATIONS) * N_COLS  # the flat index of ax[0] in state_values; u follows ax


def state_values(st, ax, u) -> np.ndarray:
    """The model's station table, aux array and commands in one flat array (channel indices)."""
    return np.concatenate((st.ravel(), ax, u))


def channels(stations) -> list[tuple[str, str, int]]:
    """(true topic, kind, index in ``state_values``) of every sensed channel for the stations.

    The values are those of the true topics (``operating_point_record``: Pt, Tt, Ps of the
    station table, nL, nH and the fuel flow of the aux array, the A8 and ALT positions).
    """
    out = []
    for label in stations:
        base = f"stations/{station_token(label)}/"
        out += [(base + "total_pressure", "pressure", _station(label, PT)),
                (base + "total_temperature", "temperature", _station(label, TT))]
        if label in MIXER_INLETS:
            out.append((base + "static_pressure", "pressure", _station(label, PS)))
    return out + [("rotor/low_speed", "speed", N_ST + A_NL),
                  ("rotor/high_speed", "speed", N_ST + A_NH),
                  ("fuel_flow", "fuel_flow", N_ST + A_WF),
                  ("actuators/nozzle_area", "position", N_ST + N_AUX + U_A8),
                  ("actuators/lpt_guide_area", "position", N_ST + N_AUX + U_ALT)]


@njit(cache=True)
def _measured(state, sigma, noise, quantised, quantum, out):
    """Noise and quantisation on the lag states, into ``out``.

    ``out = q round((state + sigma noise) / q)`` where the channel is ``quantised`` (round
    half to even, as ``np.round``), else ``state + sigma noise``.
    """
    for i in range(len(state)):
        noisy = state[i] + sigma[i] * noise[i]
        out[i] = np.rint(noisy / quantum[i]) * quantum[i] if quantised[i] else noisy


@njit(cache=True)
def _lagged_and_measured(state, lag, gain, values, index, sigma, noise, quantised, quantum,
                         out):
    """One sample, in place: the lag states, then ``_measured``.

    A lag state becomes ``lag state + gain x`` of its true value ``x = values[index]``.
    """
    for i in range(len(state)):
        state[i] = lag[i] * state[i] + gain[i] * values[index[i]]
    _measured(state, sigma, noise, quantised, quantum, out)


class Sensors:
    """Sampled, lagged, noisy, quantised copies of the true values (module docstring)."""

    def __init__(self, kinds: dict, sample_period_s: float, seed: int, step_s: float):
        self.kinds = kinds
        self.any_enabled = any(k.enabled for k in kinds.values())  # some kind is on
        self.every = max(1, int(round(sample_period_s / step_s)))
        self.period_s = self.every * step_s
        self.rng = np.random.default_rng(seed)
        self.samples = 0
        self.skipped = 0  # samples not taken: a non-finite true value (a failed step)
        self.channels: list = []
        self.topics: tuple[str, ...] = ()
        self.state = np.zeros(0)  # lag states of the channels (kind units)

    def set_channels(self, stations, values: np.ndarray) -> None:
        """Sense these stations (start-up, runtime change); new channels start settled.

        ``values``: the model's ``state_values`` now.
        """
        old = dict(zip(self.topics, self.state))
        self.channels = channels(stations)
        self.topics = tuple(c[0] for c in self.channels)
        self.index = np.array([c[2] for c in self.channels], dtype=np.intp)
        conf = [self.kinds[kind] for _, kind, _ in self.channels]
        self.enabled = np.array([c.enabled for c in conf])
        self.all_enabled = bool(self.enabled.all())
        self.lag = np.array([math.exp(-self.period_s / c.time_constant_s)
                             if c.enabled and c.time_constant_s > 0 else 0.0 for c in conf])
        self.gain = 1.0 - self.lag  # 1 where off: the state is the true value
        self.sigma = np.array([c.noise_std if c.enabled else 0.0 for c in conf])
        quantum = np.array([c.quantum if c.enabled else 0.0 for c in conf])
        self.quantised = quantum > 0
        self.quantum = np.where(self.quantised, quantum, 1.0)
        truth = values[self.index]
        self.state = np.array([old.get(t, x) for t, x in zip(self.topics, truth)])
        self.out = self._measure()

    def next_sample_step(self, steps: int) -> int:
        """The model step count of the next sample after ``steps``."""
        return (steps // self.every + 1) * self.every

    def due(self, steps: int) -> bool:
        """True when the step count ``steps`` is a sampling instant."""
        return steps % self.every == 0

    def sample(self, values: np.ndarray) -> None:
        """Take one sample of the true values (skipped if any is not finite).

        ``values``: the model's ``state_values`` now.
        """
        if not all_finite_at(values, self.index):
            self.skipped += 1
            return
        _lagged_and_measured(self.state, self.lag, self.gain, values, self.index, self.sigma,
                             self.rng.standard_normal(len(self.state)), self.quantised,
                             self.quantum, self.out)
        self.samples += 1

    def _measure(self) -> np.ndarray:
        """Noise and quantisation on the lag states (a new array)."""
        out = np.empty(len(self.state))
        _measured(self.state, self.sigma, self.rng.standard_normal(len(self.state)),
                  self.quantised, self.quantum, out)
        return out

    def sensed(self, values: np.ndarray) -> dict[str, float]:
        """True topic -> sensed value (kind units) to publish now (``values``: state_values)."""
        return dict(zip(self.topics, self.sensed_values(values).tolist()))

    def sensed_values(self, values: np.ndarray) -> np.ndarray:
        """The sensed values of ``topics`` (kind units) to publish now (``values``: state_values).

        The array the sensors hold (read it before the next sample) where every kind is on.
        """
        if self.all_enabled:
            return self.out
        return np.where(self.enabled, self.out, values[self.index])

    def diagnostics(self) -> list[tuple[str, str]]:
        """Key/values for ``/diagnostics``."""
        on = [k for k, c in self.kinds.items() if c.enabled]
        return [("sensors", ", ".join(on) or "ideal"),
                ("sensor_sample_period_s", f"{self.period_s:g}"),
                ("sensor_samples", str(self.samples)),
                ("sensor_samples_skipped", str(self.skipped))]
