"""Time-stepped simulation of the engine with a chosen solver (plain Python driver).

The NR solver steps through ``nr.transient_step``. Every solver starts from the NR steady
state at the initial commands (a trimmed engine).
"""
import time

import numpy as np
from numba import njit

from . import nr, volumetric
from .flowpath import A_FN, A_NH, A_NL, A_SFC, PS, PT, S13, S163, S2, S224, S3, S6, S4
from .flowpath import TT, U_WF, W
from .steady import (STATUS_TEXT, Conditions, normalisation, operating_point_record,
                     solve_nr_steady)

SOLVERS = ("improved", "conventional", "nr")
DEFAULT_STEP = {"improved": 0.001, "conventional": 0.001, "nr": 0.025}
TRACE = ("t_s", "fuel_flow_kg_s", "nl_rpm", "nh_rpm", "w2_kg_s", "pt3_pa", "tt4_k", "pt6_pa",
         "thrust_n", "sfc_kg_per_n_h", "ps13_pa", "ps224_pa", "ps163_pa", "ps6_pa", "residual")


class Simulation:
    """One engine, one solver, fixed step; commands held between calls of ``advance``.

    Every solver starts from the NR steady state at the initial commands (a trimmed
    engine). ``volumes`` (m^3, order I_s, I_d, II, III, IV, V) apply to the volumetric
    solvers; None takes the engine's reference volumes.
    """

    def __init__(self, engine, solver="improved", step=None, cond=None, volumes=None):
        if solver not in SOLVERS:
            raise ValueError(f"solver {solver!r} unknown; allowed: {', '.join(SOLVERS)}")
        self.engine, self.solver = engine, solver
        self.step_s = DEFAULT_STEP[solver] if step is None else float(step)
        if not (1e-4 <= self.step_s <= 0.1):
            raise ValueError(f"step {self.step_s!r} s outside the allowed 0.0001..0.1 s")
        self.cond = cond or Conditions(engine, engine.design_fuel_flow)
        status, err, x, st, ax = solve_nr_steady(engine, self.cond)
        if status != nr.OK:
            raise ValueError(f"no steady starting point at the initial commands "
                             f"(residual {err:.3g})")
        self.x, self.st, self.ax = x, st, ax
        self.nrm = normalisation(engine)
        self.jac = np.zeros((7, 7))
        self.volumes = np.array(engine.volumes if volumes is None else volumes, dtype=float)
        if self.volumes.shape != (volumetric.N_VOL,) or not np.all(self.volumes > 0):
            raise ValueError(f"volumes {volumes!r}: {volumetric.N_VOL} positive sizes in m^3 "
                             f"({', '.join(volumetric.VOLUME_LABELS)}) are required")
        self.xv = volumetric.initial_state(st, x, self.cond.u[3]) if solver != "nr" else None
        self.time_s = 0.0
        self.steps = 0
        self.status, self.residual = nr.OK, err

    def set_command(self, name, value):
        """Set a command (fuel_flow, nozzle_area, lpt_guide_area, mode); ValueError if bad."""
        self.cond.set(name, value)

    def advance(self, n=1):
        """Integrate n steps at the current commands; returns the worst status code."""
        e, c = self.engine, self.cond
        if self.solver == "nr":
            self.status, self.residual = nr.run_steps(
                e.prm, e.maps, e.scales, c.amb, c.u, c.u[3], self.nrm, self.x, self.jac,
                self.step_s, self.st, self.ax, n)
        else:
            self.status, self.failed_volume = volumetric.run_steps(
                e.prm, e.maps, e.scales, c.amb, c.u, self.volumes, self.step_s,
                self.solver == "improved", self.xv, self.st, self.ax, n)
            self.residual = 0.0
        self.time_s += n * self.step_s
        self.steps += n
        return self.status

    @property
    def ok(self):
        """True when the last step converged (NR) or stayed stable and physical."""
        return self.status == nr.OK

    def reason(self):
        """Text for a failed step, empty when fine."""
        if self.ok:
            return ""
        if self.solver == "nr":
            return STATUS_TEXT.get(self.status, "failed")
        return volumetric.describe(self.status, self.failed_volume, self.step_s, self.volumes)

    def record(self):
        """JSON-ready operating point at the start of the last step."""
        return operating_point_record(self.solver, self.ok, self.residual, self.st, self.ax,
                                      self.reason())

    def trace_row(self):
        """One row of the TRACE signals (SI)."""
        st, ax = self.st, self.ax
        return (self.time_s, self.cond.u[U_WF], ax[A_NL], ax[A_NH], st[S2, W], st[S3, PT],
                st[S4, TT], st[S6, PT], ax[A_FN], ax[A_SFC], st[S13, PS], st[S224, PS],
                st[S163, PS], st[S6, PS], self.residual)


def run_scenario(engine, scenario, solver="nr", step=None, volumes=None):
    """Run a scenario.

    Returns (trace array with TRACE columns, final record, wall s, failed steps, median
    step time us).
    """
    cond = Conditions(engine, scenario.value("fuel_flow", 0.0), scenario.value("nozzle_area", 0.0),
              scenario.value("lpt_guide_area", 0.0), scenario.mode_at(0.0),
              scenario.altitude_m, scenario.mach, scenario.isa_deviation_k)
    sim = Simulation(engine, solver, step, cond, volumes)
    n = int(round(scenario.duration / sim.step_s))
    rows = np.empty((n, len(TRACE)))
    failures = 0
    step_times = np.empty(n)
    t0 = time.perf_counter()
    for i in range(n):
        ts = time.perf_counter()
        t = i * sim.step_s
        sim.cond.u[0] = scenario.value("fuel_flow", t)
        a8, alt = scenario.value("nozzle_area", t), scenario.value("lpt_guide_area", t)
        if a8 is not None:
            sim.cond.u[1] = a8
        if alt is not None:
            sim.cond.u[2] = alt
        sim.cond.set("mode", scenario.mode_at(t))
        if sim.advance(1) != nr.OK:
            failures += 1
        step_times[i] = time.perf_counter() - ts
        rows[i] = sim.trace_row()
        rows[i, 0] = t
    wall = time.perf_counter() - t0
    return rows, sim.record(), wall, failures, float(np.median(step_times) * 1e6)


def mixer_deviation_pct(rows):
    """Largest change (%) of Ps13/Ps224 and Ps163/Ps6 from their start values (paper Fig. 12)."""
    i = {k: j for j, k in enumerate(TRACE)}
    front = rows[:, i["ps13_pa"]] / rows[:, i["ps224_pa"]]
    rear = rows[:, i["ps163_pa"]] / rows[:, i["ps6_pa"]]
    return {"front": float(100 * np.max(np.abs(front / front[0] - 1))),
            "rear": float(100 * np.max(np.abs(rear / rear[0] - 1)))}


@njit(cache=True, error_model="numpy")
def _nr_bench_loop(prm, maps, sc, amb, u, nrm, x, jac, dt, st, ax, wf_t, wf_v, n):
    """NR transient over n steps with a fuel table; returns the worst status."""
    worst = 0
    for i in range(n):
        u[0] = np.interp(i * dt, wf_t, wf_v)
        status, _, _ = nr.transient_step(prm, maps, sc, amb, u, u[3], nrm, x, jac, dt, st, ax)
        worst = max(worst, status)
    return worst


def bench_nr(engine, scenario, step=0.025, repeats=5):
    """Median wall time per NR transient step (us) on a scenario, compiled loop."""
    tab = scenario.tables["fuel_flow"]
    n = int(round(scenario.duration / step))
    times = []
    for _ in range(repeats + 1):
        sim = Simulation(engine, "nr", step, Conditions(engine, tab[0, 1]))
        c = sim.cond
        t0 = time.perf_counter()
        _nr_bench_loop(engine.prm, engine.maps, engine.scales, c.amb, c.u, sim.nrm, sim.x,
                       sim.jac, step, sim.st, sim.ax, tab[:, 0].copy(), tab[:, 1].copy(), n)
        times.append((time.perf_counter() - t0) / n * 1e6)
    return float(np.median(times[1:]))

