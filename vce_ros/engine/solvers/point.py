"""One instant's operating point: the arrays the model used, its JSON record when asked.

``OperatingPoint`` keeps the station table ``st`` and aux array ``ax`` of an instant (copies
that nobody writes to) with the solver's status. The live plant reads what it publishes from
the arrays at every sample (``st``, ``ax``, ``component_values``) and checks ``finite``; the
JSON-ready record of INTERFACE.md (``steady.operating_point_record``, with the health) is
built only when something asks for it (diagnostics, services, the CLI).
"""
from __future__ import annotations

import math
from functools import cached_property

import numpy as np

from vce_ros.engine.health import HEALTH_KEYS
from vce_ros.engine.jit import njit
from vce_ros.engine.solvers.flowpath import (A_FN, A_NH, A_NL, A_PRCDFS, A_PRFAN, A_PRHPC,
                                             A_PRHPT, A_PRLPT, A_SFC, A_WF, N_COLS, PS,
                                             PT, STATIONS, TT, W)
from vce_ros.engine.solvers.steady import (STATIC_STATIONS, component_array,
                                           operating_point_record)

# the aux entries a record publishes (speeds, thrust, SFC, fuel flow, component PRs)
PUBLISHED_AUX = np.array([A_NL, A_NH, A_FN, A_SFC, A_WF, A_PRFAN, A_PRCDFS, A_PRHPC,
                          A_PRHPT, A_PRLPT])
# the station cells a record publishes, as flat indices of the table: Pt, Tt, W of every
# station and Ps of the static stations
PUBLISHED_CELLS = np.array(
    [STATIONS.index(label) * N_COLS + col for label in STATIONS for col in (PT, TT, W)]
    + [STATIONS.index(label) * N_COLS + PS for label in sorted(STATIC_STATIONS)])


@njit(cache=True)
def all_finite_at(values, index) -> bool:
    """True when ``values[index]`` are all finite (1-D ``values``, integer ``index``)."""
    for i in index:
        if not math.isfinite(values[i]):
            return False
    return True


@njit(cache=True)
def published_finite(cells, aux, points) -> bool:
    """True when every number a record publishes is finite.

    ``PUBLISHED_CELLS`` of the flat station table ``cells``, ``PUBLISHED_AUX`` of ``aux``
    and every component point (``points``).
    """
    return (all_finite_at(cells, PUBLISHED_CELLS) and all_finite_at(aux, PUBLISHED_AUX)
            and np.isfinite(points).all())


class OperatingPoint:
    """The operating point of ``st`` / ``ax`` (not copied: pass arrays nobody changes).

    ``health``: the (5, 2) health deltas in force (``engine.health``); ``design_rpm``: the
    design speeds (nL, nH) for the overspeed check of the record.
    """

    def __init__(self, solver: str, ok: bool, residual: float, reason: str,
                 st: np.ndarray, ax: np.ndarray, design_rpm, health):
        self.solver, self.ok, self.residual, self.reason = solver, ok, residual, reason
        self.st, self.ax, self.design_rpm = st, ax, design_rpm
        self.health_values = np.array(health, dtype=float).ravel()  # HEALTH_KEYS order

    @cached_property
    def component_values(self) -> np.ndarray:
        """(5, 3) corrected flow, pressure ratio, corrected speed (``steady.component_array``)."""
        return component_array(self.st, self.ax)

    @cached_property
    def finite(self) -> bool:
        """True when every number a record publishes is finite.

        Station Pt, Tt, W (and Ps where the record has it), speeds, thrust, SFC, fuel flow,
        the component points.
        """
        return published_finite(self.st.reshape(-1), self.ax, self.component_values)

    @cached_property
    def record(self) -> dict:
        """The JSON-ready record of INTERFACE.md, with the health deltas."""
        rec = operating_point_record(self.solver, self.ok, self.residual, self.st, self.ax,
                                     self.design_rpm, self.reason)
        rec["health"] = dict(zip(HEALTH_KEYS, self.health_values.tolist()))
        return rec
