"""Time-stepped simulation of the engine with a chosen solver (plain Python driver).

``Simulation`` holds one engine, one solver and its state; the compiled loops of ``nr``,
``volumetric`` and ``improved`` (through ``steppers``) do the stepping (``advance`` at
constant commands, ``run_inputs`` over a per-step command array with a trace of the
``TRACE`` signals). Every solver starts from
the NR steady state at the initial commands (a trimmed engine).

Length: one driver of the three solvers: stepping with its failure handling (the offline
re-trim of ``Simulation.run_inputs``), settling, and the scenario runs built on them.
"""
import copy
import time
from dataclasses import dataclass

import numpy as np

from vce_ros.engine.definition import reference_volumes
from vce_ros.engine.health import health_dict, health_scales, health_table
from vce_ros.engine.inputs import InputError, shown
from vce_ros.engine.solvers import improved, volumetric
from vce_ros.engine.solvers.point import OperatingPoint
from vce_ros.engine.solvers.steppers import NRStepper, VolumetricStepper
from vce_ros.engine.solvers.flowpath import (I_STATUS, N_TRACE, TRACE, TRACE_COLUMN, U_MSV,
                                             U_WF, U_WFAB)
from vce_ros.engine.vocabulary import DEFAULT_STEP, MAX_STEP_S, SOLVERS, STEP_RANGE_S
from vce_ros.engine.solvers.status import OK, STATUS_TEXT
from vce_ros.engine.solvers.steady import (Conditions, flight_scales, operating_point_record,
                                           solve_nr_steady)
from vce_ros.engine.flight import fuel_range_factor
from vce_ros.engine.thermo.atmosphere import AMBIENT

HEALTH_HOLD_S = 0.05  # a scenario's health tables are held this long in a run (s)
# a scenario's flight condition is held this long (s): a climb at 200 m/s moves 2 m, Mach
# at 0.05/s moves 5e-4 in that time; the ambient is set outside the per-step kernels
AMBIENT_HOLD_S = 0.01
MAX_RUN_STEPS = 360_000  # steps of one offline run (3600 s at 10 ms; 360 bytes a step)
__all__ = ["TRACE", "Simulation", "run_scenario", "mixer_deviation_pct", "settle", "settle_at",
           "bench"]


class NoSteadyStart(InputError):
    """The trim finds no steady state at a simulation's initial commands and condition."""


class Simulation:
    """One engine, one solver, fixed step; commands held between calls of ``advance``.

    ``volumes`` (m^3, in the order of ``volume_labels``: I_s I_d II III IV V for the
    conventional model, II III V for the improved one) apply to the volumetric solvers;
    None takes the engine's reference volumes (duct geometry for CLM_ImV, the virtual
    volumes of the engine file for CLM_V). A failed step keeps the
    last good state and time goes on; ``status`` and ``reason()`` tell, ``failures``
    counts the failed steps so far and ``split_steps`` the steps CLM_ImV took in sub-steps.
    ``health`` (a (5, 2) table of deltas, ``engine.health``) holds from the trim on and
    changes with ``set_health``. ``explicit_volumes``: CLM_ImV's volumes by explicit Euler,
    the paper's update (the E4 paper setting, ``tuning.settings.PAPER``);
    ``conservative_volumes``: by backward Euler on their mass and energy, iterated until
    each balances (``improved._implicit_volumes``; CLM_ImV only).
    """

    def __init__(self, engine, solver="improved", step=None, cond=None, volumes=None,
                 health=None, explicit_volumes=False, conservative_volumes=False):
        check_solver(solver)
        # a private copy of the map scaling: set_health rescales it in place, the steppers
        # (which read engine.scales every call) see the change, the caller's engine does not
        engine = self.engine = engine._replace(scales=engine.scales.copy())
        self.solver = solver
        self.health = engine.health.copy()
        if health is not None:
            self.set_health(health)
        self.step_s = DEFAULT_STEP[solver] if step is None else float(step)
        low, high = STEP_RANGE_S[0], MAX_STEP_S[solver]
        if not (low <= self.step_s <= high):
            raise InputError(f"step {self.step_s!r} s outside the allowed {low:g}..{high:g} s"
                             + ("" if high == STEP_RANGE_S[1] else f" of the {solver} solver"))
        self.cond = cond or Conditions(engine, engine.design_fuel_flow)
        # the steppers' engine: the same but for its map scaling at the flight condition
        # (health x Reynolds factors), rewritten in place when either changes
        self.stepping_engine = engine._replace(scales=flight_scales(engine, self.cond))
        status, err, x, st, ax = solve_nr_steady(engine, self.cond)
        if status != OK:
            raise NoSteadyStart(f"no steady starting point at the initial commands "
                                f"(residual {err:.3g})")
        self.st, self.ax = st, ax
        if solver == "nr":
            self.stepper = NRStepper(self.stepping_engine, x, self.cond.u[U_MSV], self.step_s)
        else:
            labels = solver_volume_labels(solver)
            vols = (reference_volumes(engine, labels, solver == "conventional")
                    if volumes is None else volumes)
            self.stepper = VolumetricStepper(self.stepping_engine, solver == "improved", vols,
                                             st, x, self.cond.u[U_MSV], self.step_s,
                                             explicit_volumes, conservative_volumes)
        self.time_s = 0.0
        self.steps = 0
        self.failures = 0
        self.split_steps = 0  # steps that CLM_ImV took in sub-steps after a failed try
        self.retrims = 0  # re-trims of ``run_inputs`` after a failed step
        self.first_failure = ""  # the text of the first step ``run_inputs`` saw fail
        self.status, self.residual, self.failed_where = OK, err, -1
        self._trace = np.zeros((0, N_TRACE))  # rows of advance_inputs (not kept)

    @property
    def volumes(self):
        """Volume sizes in use (m^3), empty for NR."""
        return self.stepper.volumes

    @property
    def volume_labels(self):
        """Labels of ``volumes``."""
        return self.stepper.volume_labels

    def hold(self, n=1):
        """Let n steps of model time pass with the state held (nothing integrated)."""
        self.time_s += n * self.step_s
        self.steps += n

    def set_health(self, health):
        """Change the health deltas ((5, 2), ``health.HEALTH_KEYS``); InputError if bad.

        The maps are rescaled from the next step on; the state stays (a sudden change, the
        engine responds as to a command step).
        """
        self.health = health_table(health)
        self.engine.scales[:] = health_scales(self.engine.new_scales, self.health)
        self._rescale()

    def _rescale(self):
        """The steppers' map scaling after a change of health or flight condition."""
        if hasattr(self, "stepping_engine"):
            self.stepping_engine.scales[:] = flight_scales(self.engine, self.cond)

    def set_command(self, name, value):
        """Set a command of ``vocabulary.COMMANDS``; InputError if bad.

        A flight-condition command (``AMBIENT_COMMANDS``) moves the ambient at once.
        """
        self.cond.set(name, value)
        if name in AMBIENT:
            self._rescale()

    def set_ambient(self, altitude_m, mach, isa_deviation_k):
        """Move to a flight condition at once (m, -, K); InputError if out of range."""
        self.cond.set_ambient(altitude_m, mach, isa_deviation_k)
        self._rescale()

    def _account(self, result, n):
        self.status, self.residual, failures, where, split = result
        self.failed_where = where if failures else -1
        self.failures += failures
        self.split_steps += split
        self.time_s += n * self.step_s
        self.steps += n
        return self.status

    def advance(self, n=1):
        """Integrate n steps at the current commands; returns the worst status code."""
        return self._account(self.stepper.advance(self.cond, self.st, self.ax, n), n)

    def advance_inputs(self, inputs):
        """Integrate one step per row of a command array (n, N_U); returns the worst status.

        The commands end at the last row's values (the live plant's actuator positions).
        """
        n = len(inputs)
        if len(self._trace) < n:  # grown, never shrunk
            self._trace = np.zeros((n, N_TRACE))
        self._run_rows(inputs, self._trace[:n])
        return self.status

    def _counts(self):
        """Model time (s), steps, failed steps and split steps so far."""
        return self.time_s, self.steps, self.failures, self.split_steps

    def _run_rows(self, inputs, rows):
        """The compiled loop over ``inputs`` (n >= 1 rows), traced into ``rows``; the result.

        A failed step keeps the last good state and the loop goes on (the live plant's
        ``Recovery`` then re-trims); the commands end at the last row's values.
        """
        result = self._account(self.stepper.run_inputs(self.cond.amb, inputs, self.time_s,
                                                       self.st, self.ax, rows), len(inputs))
        self.cond.u[:] = inputs[-1]
        return result

    def run_inputs(self, inputs, rows):
        """Step through a per-step command array (n, N_U), tracing into rows (n, N_TRACE).

        An offline run's stepping. A step that fails even in sub-steps leaves the last good
        state; when that state has no solution at the commands that follow, the next step
        fails too, and so would every later one. So at the first two failed steps in a row
        the steps are run again to the first of them only and the model is re-trimmed there
        at that step's commands (``retrim``, as the live plant recovers), and the run goes
        on from the steady state (``retrims`` counts them; with no steady state there the
        rest goes on from the good state). An isolated failed step, after which the run
        gets going by itself, is left as it is. Returns the number of steps done (all of
        them); the commands end at the last row's values.
        """
        n, done = len(inputs), 0
        while done < n:
            saved, counts = self.snapshot(), self._counts()
            if self._run_rows(inputs[done:], rows[done:]) == OK:
                return n
            failed = rows[done:, I_STATUS] != OK
            stuck = np.flatnonzero(failed[:-1] & failed[1:])
            if not len(stuck):
                return n
            first = done + int(stuck[0])
            self.restore(saved)  # again, to the first of the two failed steps, then re-trim
            self.time_s, self.steps, self.failures, self.split_steps = counts
            self._run_rows(inputs[done:first + 1], rows[done:first + 1])
            done = first + 1
            self.first_failure = self.first_failure or self.reason()
            if rows[first, I_STATUS] == OK:  # the second run got through it
                continue
            if not self.retrim():  # no steady state there: on from the good state
                self._run_rows(inputs[done:], rows[done:])
                return n
            self.retrims += 1
        return n

    @property
    def ok(self):
        """True when the last step (or every step of the last call) succeeded."""
        return self.status == OK

    def reason(self):
        """Text for a failed step, empty when fine."""
        return "" if self.ok else self.stepper.describe(self.status, self.failed_where)

    def point(self, saved=None):
        """The operating point now (``OperatingPoint``) on copies of the arrays.

        ``saved``: a ``snapshot`` just taken, whose station and aux copies it uses.
        """
        st, ax = (self.st.copy(), self.ax.copy()) if saved is None else saved[1:]
        return OperatingPoint(self.solver, self.ok, self.residual, self.reason(), st, ax,
                              self.engine.design.n_rpm, self.health)

    def record(self):
        """JSON-ready operating point at the start of the last step, with its health."""
        return self.point().record

    def state_vector(self):
        """Speeds and pressures that define the operating point (for settling checks)."""
        return self.stepper.state_vector()

    def snapshot(self):
        """The model state to come back to (solver state, stations); time is not part of it."""
        return self.stepper.snapshot(), self.st.copy(), self.ax.copy()

    def restore(self, saved):
        """Back to a ``snapshot``'s model state; model time and step count go on."""
        state, st, ax = saved
        self.stepper.restore(state)
        self.st[:], self.ax[:] = st, ax

    def retrim(self):
        """Re-seed the solver at the NR steady state of the held commands (a re-trim).

        Model time and step count go on. Returns True when the steady solve converged;
        otherwise the state is left as it was.
        """
        status, err, x, st, ax = solve_nr_steady(self.engine, self.cond)
        if status != OK:
            return False
        self.stepper.retrim(st, x, self.cond.u[U_MSV])
        self.st[:], self.ax[:] = st, ax
        self.status, self.residual, self.failed_where = OK, err, -1
        return True


def settle(sim, tol=1e-12, chunk_s=0.5, max_time_s=400.0):
    """Run a simulation at constant commands until its state stops changing.

    Settled when, over ``chunk_s`` of simulated time, no state (speed, volume pressure and
    temperature) changes by more than ``tol`` relative. Returns (settled, last change).
    """
    n = max(1, int(round(chunk_s / sim.step_s)))
    change = np.inf
    while sim.time_s < max_time_s:
        before = sim.state_vector()
        if sim.advance(n) != OK:
            return False, change
        change = float(np.max(np.abs(sim.state_vector() / before - 1.0)))
        if change <= tol:
            return True, change
    return False, change


def settle_at(sim, cond, fuel_rate=0.5, **settle_args):
    """Move a simulation to ``cond``'s flight condition and commands, then let it settle.

    A volumetric model is a live plant: a large fuel step is a violent transient, so the
    fuel flows (main and afterburner) are ramped at ``fuel_rate`` kg/s^2 each (as an
    operator or a control law would) and the model then runs until it settles
    (``settle``). Returns (settled, last change).
    """
    sim.set_ambient(**cond.ambient)
    fuel = [U_WF, U_WFAB]  # main and afterburner fuel, both ramped
    wf_target, held = cond.u[fuel], sim.cond.u[fuel]
    sim.cond.u[:] = cond.u
    sim.cond.u[fuel] = held
    n = max(1, int(round(0.01 / sim.step_s)))
    while np.max(np.abs(sim.cond.u[fuel] - wf_target)) > 1e-12:
        dwf = fuel_rate * n * sim.step_s
        sim.cond.u[fuel] = np.clip(wf_target, sim.cond.u[fuel] - dwf, sim.cond.u[fuel] + dwf)
        if sim.advance(n) != OK:
            return False, np.inf
    return settle(sim, **settle_args)


def corrected_design_fuel(engine, cond):
    """The design fuel flow at ``cond``'s flight condition in corrected terms (kg/s).

    ``W_f,design delta0 sqrt(theta0)`` (``engine.flight.fuel_range_factor``; the design
    value itself at sea-level static ISA), within ``cond``'s fuel range: by similarity
    close to the design point's corrected operating point, where a trim converges.
    """
    low, high, _ = cond.limits["fuel_flow"]
    wf = engine.design_fuel_flow * fuel_range_factor(**cond.ambient)
    return min(high, max(low, wf))


def _trimmed_start(engine, solver, step, cond):
    """A simulation trimmed at ``cond``'s flight condition.

    At the design point's corrected fuel flow and areas (``corrected_design_fuel``), else
    (no trim there: a hot ram condition) at ``cond``'s own commands.
    """
    try:
        return Simulation(engine, solver, step, Conditions(
            engine, corrected_design_fuel(engine, cond), mode=cond.mode, **cond.ambient))
    except InputError:
        return Simulation(engine, solver, step, copy.deepcopy(cond))


def solver_volume_labels(solver):
    """Labels of the volumes a solver integrates (empty for NR)."""
    check_solver(solver)
    return {"improved": improved.VOLUME_LABELS, "conventional": volumetric.VOLUME_LABELS,
            "nr": ()}[solver]


def check_solver(solver):
    """Raise InputError unless ``solver`` is one of ``SOLVERS``."""
    if solver not in SOLVERS:
        raise InputError(f"solver {shown(solver)} unknown; allowed: {', '.join(SOLVERS)}")


# the step a volumetric steady state is settled at when none is given: the largest each
# solver runs robustly (the same state to 1e-13 as at 1 ms, in a sixth of the time)
SETTLE_STEP_S = {"improved": 0.01, "conventional": MAX_STEP_S["conventional"]}


def steady_record(engine, solver, cond, step=None):
    """Steady operating point: NR solve, or a volumetric run settled from a trimmed start.

    The volumetric start is an NR trim at ``cond``'s flight condition (``_trimmed_start``),
    never sea level; the fuel is then ramped to ``cond``'s and the model left to settle. A
    steady state does not depend on the step (at rest every update of the states is zero):
    without ``step`` the run goes at ``SETTLE_STEP_S`` and, if it does not settle there, again
    at the solver's own step.
    """
    check_solver(solver)
    if solver == "nr":
        status, err, _, st, ax = solve_nr_steady(engine, cond)
        rec = operating_point_record(solver, status == OK, err, st, ax, engine.design.n_rpm,
                                     "" if status == OK else STATUS_TEXT[status])
        rec["health"] = health_dict(engine.health)
        return rec
    for settle_step in ((step,) if step is not None else
                        (SETTLE_STEP_S[solver], DEFAULT_STEP[solver])):
        sim = _trimmed_start(engine, solver, settle_step, cond)
        settled, change = settle_at(sim, cond)
        if settled and sim.ok:
            break
    rec = sim.record()
    rec["converged"], rec["residual"] = settled and sim.ok, change
    rec["settle_time_s"] = sim.time_s
    if not settled and sim.ok:
        rec["reason"] = f"did not settle within {sim.time_s:.0f} s (last change {change:.2e})"
    return rec


@dataclass(frozen=True)
class RunResult:
    """One offline run: what ``run_scenario`` gives."""

    rows: np.ndarray     # (steps, N_TRACE): one row of TRACE columns a model step
    final: dict          # the last step's record, with failed_steps, first_failure
    wall_s: float        # wall time of the run, s
    failed_steps: int    # steps that failed (each kept the last good state)
    step_us: float       # median wall time of one model step, us


def run_steps(duration_s, step_s):
    """Model steps of a run of ``duration_s`` at ``step_s`` (s); InputError beyond the limit."""
    n = int(round(duration_s / step_s))
    if n > MAX_RUN_STEPS:
        raise InputError(f"a run of {duration_s:g} s at a {step_s:g} s step takes {n} model "
                         f"steps; at most {MAX_RUN_STEPS} are allowed (a larger step or a "
                         "shorter scenario)")
    return n


def run_scenario(engine, scenario, solver="nr", step=None, volumes=None, chunk=200,
                 explicit_volumes=False):
    """Run a scenario file's command tables with one solver; a ``RunResult``.

    ``step_us`` is the median over chunks of ``chunk`` steps. A failed step keeps the last
    good state and the run goes on; the record's ``failed_steps`` and ``first_failure`` say so, and
    ``split_steps`` counts the steps CLM_ImV took in sub-steps. The scenario's health tables
    (if any) are applied at the start of each chunk and held over it (chunks then span at
    most ``HEALTH_HOLD_S``); a moving flight condition likewise, at each chunk's middle
    (chunks of at most ``AMBIENT_HOLD_S``). ``explicit_volumes`` as for ``Simulation``.
    """
    sim = Simulation(engine, solver, step, scenario.start_conditions(engine), volumes,
                     scenario.health_at(0.0, engine), explicit_volumes)
    n = run_steps(scenario.duration, sim.step_s)
    inputs = scenario.inputs(np.arange(n) * sim.step_s, engine)
    rows = np.zeros((n, N_TRACE))
    per_step, first_failure = [], ""
    for hold_s, held in ((HEALTH_HOLD_S, scenario.health_tables),
                         (AMBIENT_HOLD_S, scenario.ambient_changes)):
        if held:
            chunk = max(1, min(chunk, int(round(hold_s / sim.step_s))))
    t0 = time.perf_counter()
    for start in range(0, n, chunk):
        if scenario.health_tables:  # held over a chunk (degradation is slow)
            sim.set_health(scenario.health_at(start * sim.step_s, engine))
        if scenario.ambient_changes:  # held over a chunk, at the chunk's middle
            sim.set_ambient(**scenario.ambient_at((start + 0.5 * chunk) * sim.step_s))
        tc = time.perf_counter()
        got = sim.run_inputs(inputs[start:start + chunk], rows[start:start + chunk])
        per_step.append((time.perf_counter() - tc) / max(got, 1))
        first_failure = first_failure or sim.first_failure or sim.reason()
    wall = time.perf_counter() - t0
    rec = sim.record()
    rec["failed_steps"], rec["first_failure"] = sim.failures, first_failure
    rec["split_steps"], rec["retrims"] = sim.split_steps, sim.retrims
    return RunResult(rows, rec, wall, sim.failures, float(np.median(per_step) * 1e6))


def mixer_deviation_pct(rows):
    """Largest change (%) of Ps13/Ps224 and Ps163/Ps6 from their start values (paper Fig. 12)."""
    i = TRACE_COLUMN
    front = rows[:, i["ps13_pa"]] / rows[:, i["ps224_pa"]]
    rear = rows[:, i["ps163_pa"]] / rows[:, i["ps6_pa"]]
    return {"front": float(100 * np.max(np.abs(front / front[0] - 1))),
            "rear": float(100 * np.max(np.abs(rear / rear[0] - 1)))}


def mixer_inlet_step_change_pct(rows):
    """Largest change (%) of a mixer inlet's static pressure from one step to the next.

    ``front``: the larger of Ps13's and Ps224's, ``rear``: of Ps163's and Ps6's; the
    steepest step of Fig. 12's curves (E3's second reading of the paper's measure).
    """
    def steepest(*keys):
        columns = [rows[:, TRACE_COLUMN[k]] for k in keys]
        return max(float(100 * np.max(np.abs(np.diff(c) / c[:-1]))) for c in columns)

    return {"front": steepest("ps13_pa", "ps224_pa"), "rear": steepest("ps163_pa", "ps6_pa")}


def bench(engine, scenario, solver, step=None, repeats=5):
    """Median wall time of one model step (us) over a scenario, compiled loop, warm cache."""
    times = []
    for _ in range(repeats + 1):
        result = run_scenario(engine, scenario, solver, step, chunk=1 << 30)
        times.append(result.wall_s / len(result.rows) * 1e6)
    return float(np.median(times[1:]))
