"""Linear models of the engine at a trim point: A, B, C, D from the model's own derivatives.

The inputs are fuel flow, A8 and ALT, the outputs nL, nH, net thrust Fn, Tt4, Pt3 and the
three surge margins. Two models (``linearize``'s ``solver``):

* ``nr`` (``RotorModel``), states nL, nH (rpm): at a state and inputs CLM_NR's five matching
  unknowns (pressure ratios) are solved at the given speeds and the flow path gives the
  rotor accelerations dn/dt = (30/pi)^2 P_net / (J n) (``shaft.speed_rate``) and the outputs;
* ``improved`` (``VolumeModel``), states nL, nH and the outlet Pt, Tt of CLM_ImV's volumes
  II, III and V: its collaborative update solved at the state (``improved.state_rates``)
  gives the rotor accelerations and the volume rates (paper Eqs. 1-6).

Each column of [A B; C D] is a central difference
about the trim, its step ``REL_STEP`` x the value of the state or input perturbed:

    dx/dt = A (x - x0) + B (u - u0),    y - y0 = C (x - x0) + D (u - u0).

The trim is the NR steady state at the commands (``Conditions``), or at the fuel flow that
gives a requested net thrust (``fuel_for_thrust``, a secant root find on the fuel flow).
``LinearModel`` holds the matrices with names and units and offers ``to_statespace()``
(python-control), ``to_json()`` and ``save_npz()``; ``step_check`` compares the linear
model's response to a small input step with the nonlinear model's (``Simulation``).
"""
import copy
import dataclasses

import numpy as np

from vce_ros.engine.definition import reference_volumes
from vce_ros.engine.inputs import InputError, check_choice, check_number
from vce_ros.engine.output_files import open_output
from vce_ros.engine.solvers import improved, nr
from vce_ros.engine.solvers.flowpath import (A_DNH, A_DNL, A_FN, A_NH, A_NL, A_SMCDFS, A_SMFAN,
                                             A_SMHPC, PT, S3, S4, TRACE, TT, U_A8, U_ALT, U_MSV,
                                             U_WF, new_tables)
from vce_ros.engine.solvers.simulation import Simulation
from vce_ros.engine.solvers.status import OK, STATUS_TEXT
from vce_ros.engine.solvers.steady import geometry_in_effect, kernel_model, solve_nr_steady

REL_STEP = 1e-4  # central-difference step, relative to the value perturbed
STATES = (("nl_rpm", "rpm"), ("nh_rpm", "rpm"))
VOLUME_STATES = (("pt_ii_pa", "Pa"), ("tt_ii_k", "K"), ("pt_iii_pa", "Pa"), ("tt_iii_k", "K"),
                 ("pt_v_pa", "Pa"), ("tt_v_k", "K"))  # CLM_ImV's volumes II, III, V
INPUTS = (("fuel_flow_kg_s", "kg/s"), ("nozzle_area_m2", "m^2"), ("lpt_guide_area_m2", "m^2"))
OUTPUTS = (("nl_rpm", "rpm"), ("nh_rpm", "rpm"), ("thrust_n", "N"), ("tt4_k", "K"),
           ("pt3_pa", "Pa"), ("sm_fan", "1"), ("sm_cdfs", "1"), ("sm_hpc", "1"))
INPUT_INDEX = (U_WF, U_A8, U_ALT)  # columns of B and D in the input array of the flow path
MAX_THRUST_N = 1e6
THRUST_TOL = 1e-9  # relative thrust error of the thrust trim
LOOP_RESIDUAL = 1e-9  # largest CLM_ImV loop residual of a derivative evaluation


class LinearisationError(InputError):
    """No linear model at the asked-for point (no trim, or the flow path failed there)."""


@dataclasses.dataclass
class LinearModel:
    """A, B, C, D about a trim (x0 states, u0 inputs, y0 outputs), names and units beside.

    ``trim`` (JSON-ready) holds the model linearised (``solver``), the ``mode``, the
    ``ambient`` (p0_pa, t0_k, pt0_pa, tt0_k, v0_m_s), ``x0``, ``u0`` and ``y0`` keyed by
    name, the variable geometry in effect (``geometry``), the state rates there
    (``trim_rates``, about 0) and the difference step (``rel_step``).
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    trim: dict
    states: tuple = STATES
    inputs: tuple = INPUTS
    outputs: tuple = OUTPUTS

    def eigenvalues(self):
        """Eigenvalues of A (1/s), sorted by real part."""
        return np.sort_complex(np.linalg.eigvals(self.a))

    def stable(self):
        """True when every eigenvalue of A has a negative real part."""
        return bool(np.all(self.eigenvalues().real < 0.0))

    def dc_gain(self):
        """Steady output change per unit input change, -C A^-1 B + D (output unit / input unit)."""
        return self.d - self.c @ np.linalg.solve(self.a, self.b)

    def to_statespace(self):
        """The model as a ``control.StateSpace`` with the state, input and output names.

        python-control (and the SciPy and matplotlib it imports, about 1 s) is imported here,
        by what uses it, not with this module.
        """
        import control

        return control.ss(self.a, self.b, self.c, self.d, states=_names(self.states),
                          inputs=_names(self.inputs), outputs=_names(self.outputs))

    def to_json(self):
        """JSON-ready dict: names with units, matrices as nested lists, eigenvalues, gains."""
        eig = self.eigenvalues()
        return {"trim": self.trim,
                "states": _named(self.states), "inputs": _named(self.inputs),
                "outputs": _named(self.outputs),
                "a": self.a.tolist(), "b": self.b.tolist(), "c": self.c.tolist(),
                "d": self.d.tolist(),
                "eigenvalues": [[float(e.real), float(e.imag)] for e in eig],
                "stable": self.stable(), "dc_gain": self.dc_gain().tolist()}

    def save_npz(self, path):
        """Write a, b, c, d, x0, u0, y0 and the names and units to the ``.npz`` file path."""
        save_models_npz(path, [self], stacked=False)


def _names(pairs):
    return [name for name, _ in pairs]


def _named(pairs):
    return [{"name": name, "unit": unit} for name, unit in pairs]


def save_models_npz(path, models, stacked=True, overwrite=False):
    """Write models to the ``.npz`` file ``path`` (the name as given, no suffix added).

    A new file, or an existing one with ``overwrite`` (``engine.output_files``).

    ``stacked``: every array with a first axis over the models (a sweep); else the one
    model's arrays as they are.
    """
    def stack(get):
        values = [np.asarray(get(m), dtype=float) for m in models]
        return np.stack(values) if stacked else values[0]
    first = models[0]
    with open_output(path, "--npz", overwrite, binary=True) as fh:
        np.savez(fh, a=stack(lambda m: m.a), b=stack(lambda m: m.b), c=stack(lambda m: m.c),
                 d=stack(lambda m: m.d),
                 x0=stack(lambda m: list(m.trim["x0"].values())),
                 u0=stack(lambda m: list(m.trim["u0"].values())),
                 y0=stack(lambda m: list(m.trim["y0"].values())),
                 states=_names(first.states), inputs=_names(first.inputs),
                 outputs=_names(first.outputs), state_units=[u for _, u in first.states],
                 input_units=[u for _, u in first.inputs],
                 output_units=[u for _, u in first.outputs])


def _outputs(st, ax):
    """The OUTPUTS at a solved flow path (stations ``st``, aux ``ax``)."""
    return np.array([ax[A_NL], ax[A_NH], ax[A_FN], st[S4, TT], st[S3, PT], ax[A_SMFAN],
                     ax[A_SMCDFS], ax[A_SMHPC]])


class RotorModel:
    """CLM_NR at fixed ambient and MSV: (speeds, inputs) -> (dn/dt, outputs).

    ``x0``: the trim's states (nL, nH rpm) from the NR steady unknowns ``x_nr``.
    """

    states = STATES

    def __init__(self, engine, cond, x_nr):
        self.engine, self.cond = engine, cond
        self.x_nr = np.array(x_nr, dtype=float)
        self.x0 = self.x_nr[nr.XN.NL:nr.XN.NH + 1].copy()
        self.model = kernel_model(engine, cond)

    def evaluate(self, speeds_rpm, commands):
        """Rotor accelerations (rpm/s) and the outputs at speeds (nL, nH) and commands.

        ``commands`` are the three inputs (fuel flow, A8, ALT); the matching is solved from
        the trim's pressure ratios with a fresh Jacobian. LinearisationError if it fails.
        """
        x = self.x_nr.copy()
        x[nr.XN.NL:nr.XN.NH + 1] = speeds_rpm
        u = _commands(self.cond, commands)
        st, ax = new_tables()
        jac = np.zeros((nr.N_UNKNOWNS, nr.N_UNKNOWNS))
        res = np.empty(nr.N_UNKNOWNS)
        status, err, _ = nr.solve(self.model, self.cond.amb, u, u[U_MSV], x, nr.N_TRANSIENT,
                                  jac, 60, st, ax)
        if status != OK:
            raise LinearisationError(f"the flow path does not match at nL {x[nr.XN.NL]:.6g} "
                                     f"rpm, nH {x[nr.XN.NH]:.6g} rpm ({STATUS_TEXT[status]}, "
                                     f"residual {err:.3g}) near {self.cond.held_text()}")
        nr.residuals(self.model, self.cond.amb, u, u[U_MSV], x, st, ax, res)
        return np.array([ax[A_DNL], ax[A_DNH]]), _outputs(st, ax)


class VolumeModel:
    """CLM_ImV at fixed ambient and MSV: rotor and volume states -> (their rates, outputs).

    The states: nL, nH and (Pt, Tt) of volumes II, III and V (``VOLUME_STATES``), the
    engine's reference volumes; ``x0`` from the NR steady state (``improved.initial_state``).
    """

    states = STATES + VOLUME_STATES

    def __init__(self, engine, cond, x_nr, stations):
        self.engine, self.cond = engine, cond
        self.x_imv = improved.initial_state(stations, x_nr, cond.u[U_MSV])
        self.x0 = self.x_imv[:improved.N_DYNAMIC].copy()
        self.vols = reference_volumes(engine, improved.VOLUME_LABELS)
        self.model = kernel_model(engine, cond)

    def evaluate(self, states, commands):
        """State rates (rpm/s, Pa/s, K/s) and the outputs at the states and commands."""
        work = improved.new_work(self.vols, self.x_imv.copy())
        work.x[:improved.N_DYNAMIC] = states
        st, ax = new_tables()
        rates = np.empty(improved.N_DYNAMIC)
        ok, err = improved.state_rates(self.model, self.cond.amb,
                                       _commands(self.cond, commands), work, st, ax, rates)
        if not ok or err > LOOP_RESIDUAL:
            raise LinearisationError(f"the collaborative update does not converge (residual "
                                     f"{err:.3g}) near {self.cond.held_text()}")
        return rates, _outputs(st, ax)


def _commands(cond, commands):
    """The flow path's input array: ``cond``'s with the three INPUTS set to ``commands``."""
    u = cond.u.copy()
    u[list(INPUT_INDEX)] = commands
    return u


LINEAR_SOLVERS = ("nr", "improved")  # the models linearised: RotorModel, VolumeModel


def linearize(engine, cond, solver="nr", rel_step=REL_STEP):
    """LinearModel of a solver's model about the NR steady state at ``cond`` (Conditions).

    ``solver`` "nr": ``RotorModel``; "improved": ``VolumeModel`` (LINEAR_SOLVERS).
    """
    check_choice("solver", solver, LINEAR_SOLVERS)
    status, err, x_nr, st, ax = solve_nr_steady(engine, cond)
    if status != OK:
        raise LinearisationError(f"no steady state at {cond.held_text()} "
                                 f"({STATUS_TEXT[status]}, residual {err:.3g})")
    model = RotorModel(engine, cond, x_nr) if solver == "nr" else VolumeModel(engine, cond,
                                                                                x_nr, st)
    x0 = model.x0
    u0 = cond.u[list(INPUT_INDEX)].copy()
    z0 = np.concatenate([x0, u0])
    n = len(x0)
    rates0, y0 = model.evaluate(x0, u0)
    columns = []
    for j, value in enumerate(z0):
        h = rel_step * abs(value)
        ends = []
        for sign in (1.0, -1.0):
            z = z0.copy()
            z[j] += sign * h
            ends.append(np.concatenate(model.evaluate(z[:n], z[n:])))
        columns.append((ends[0] - ends[1]) / (2.0 * h))
    jac = np.array(columns).T  # rows: rates then outputs; columns: states then inputs
    k = len(rates0)
    trim = {"mode": cond.mode, "ambient": dict(zip(("p0_pa", "t0_k", "pt0_pa", "tt0_k",
                                                      "v0_m_s"), cond.amb.tolist())),
            "solver": solver, "x0": dict(zip(_names(model.states), x0.tolist())),
            "u0": dict(zip(_names(INPUTS), u0.tolist())),
            "y0": dict(zip(_names(OUTPUTS), y0.tolist())),
            "geometry": geometry_in_effect(ax), "trim_rates": rates0.tolist(),
            "rel_step": rel_step}
    return LinearModel(jac[:k, :n], jac[:k, n:], jac[k:, :n], jac[k:, n:], trim, model.states)


def steady_thrust(engine, cond, fuel_flow):
    """Net thrust (N) of the NR steady state at ``cond`` with the fuel flow set; None if none."""
    cond.set("fuel_flow", fuel_flow)
    status, _, _, _, ax = solve_nr_steady(engine, cond)
    return float(ax[A_FN]) if status == OK else None


def fuel_for_thrust(engine, cond, thrust_n, max_iter=30):
    """Fuel flow (kg/s) whose NR steady state gives net thrust ``thrust_n`` at ``cond``.

    Secant iteration on the fuel flow from the design fuel flow, kept within the engine's
    fuel range; ``cond`` is left at the fuel flow found. InputError when the thrust is not
    a number in 1..MAX_THRUST_N N or is not reached within the fuel range.
    """
    target = check_number("thrust", thrust_n, 1.0, MAX_THRUST_N, "N")
    low, high, _ = cond.limits["fuel_flow"]
    w0 = engine.design_fuel_flow
    f0 = steady_thrust(engine, cond, w0)
    if f0 is None:
        raise LinearisationError(f"no steady state at the design fuel flow with "
                                 f"{cond.held_text()}")
    w1 = min(high, max(low, w0 * target / f0))
    for _ in range(max_iter):
        f1 = steady_thrust(engine, cond, w1)
        if f1 is None:
            break
        if abs(f1 - target) <= THRUST_TOL * target:
            return w1
        if f1 == f0:
            break
        w0, f0, w1 = w1, f1, min(high, max(low, w1 - (f1 - target) * (w1 - w0) / (f1 - f0)))
    raise InputError(f"thrust {target:g} N is not reached by a steady state within the fuel "
                     f"flow {low:g}..{high:g} kg/s (last tried {w1:.6g} kg/s)")


def nonlinear_step(engine, cond, input_name, rel_size, duration_s, step_s, solver="nr"):
    """Output changes of the nonlinear model after an input step of ``rel_size`` x its value.

    ``Simulation`` with ``solver`` at ``step_s`` from the steady state at ``cond`` (not
    changed); the step is applied at t = 0. Returns (t s, dict output name -> change of
    that output, in its unit); each row is the state at the start of a step (``TRACE``).
    """
    sim = Simulation(engine, solver, step_s, copy.deepcopy(cond))
    n = int(round(duration_s / step_s))
    inputs = np.tile(sim.cond.u, (n + 2, 1))
    inputs[1:, INPUT_INDEX[_names(INPUTS).index(input_name)]] *= 1.0 + rel_size
    rows = np.zeros((n + 2, len(TRACE)))
    sim.run_inputs(inputs, rows)
    if sim.failures:
        raise LinearisationError(f"the nonlinear {solver} run of the step failed: "
                                 f"{sim.reason()}")
    changes = {name: rows[1:, TRACE.index(name)] - rows[0, TRACE.index(name)]
               for name in _names(OUTPUTS)}
    return rows[1:, 0] - step_s, changes


def linear_step(model, input_name, rel_size, t_s):
    """Output changes of the linear model (dict name -> array) after the same input step."""
    col = _names(model.inputs).index(input_name)
    u = np.zeros((len(model.inputs), len(t_s)))
    u[col] = rel_size * model.trim["u0"][input_name]
    import control

    resp = control.forced_response(model.to_statespace(), t_s, u)
    return {name: resp.outputs[i] for i, name in enumerate(_names(model.outputs))}


def step_check(engine, cond, model, input_name="fuel_flow_kg_s", rel_size=0.01,
               duration_s=2.0, step_s=0.001, solver=None):
    """The linear model's step response against the nonlinear model's, per output.

    The nonlinear model is ``solver``'s (default: the one linearised) at ``step_s``.
    For each output: ``change`` (nonlinear, at the end, output unit), ``largest_change``
    (largest |change| over the run) and ``error_pct``: the largest |linear - nonlinear|
    over the run in % of ``largest_change``.
    """
    t, nonlinear = nonlinear_step(engine, cond, input_name, rel_size, duration_s, step_s,
                                  solver or model.trim["solver"])
    linear = linear_step(model, input_name, rel_size, t)
    out = {}
    for name, change in nonlinear.items():
        scale = float(np.max(np.abs(change)))
        error = float(np.max(np.abs(linear[name] - change)))
        out[name] = {"change": float(change[-1]), "largest_change": scale,
                     "error_pct": 100.0 * error / scale if scale > 0.0 else 0.0}
    return out
