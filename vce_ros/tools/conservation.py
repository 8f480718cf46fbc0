"""Mass and energy balance of each solver's volumes over a scenario, from their stations.

``audit`` (``scripts/conservation.py`` prints it) steps the scenario one model step at a
time. After each step it takes what each volume stores, the mass ``M = P V / (R(far) T)``
and the energy ``U = M (h(T, far) - R T)`` from the volume's states, and the volume's net
inflow of each from the stations the step set: the flows and enthalpies its equations take
(``VOLUMES``; the fuel's heat in the combustor and the afterburner). CLM_NR stores nothing:
its error is what its continuity and energy residuals leave at the places of CLM_ImV's
volumes. The cumulative error is the stored change less dt x the net inflow, summed over
the steps, with the flows at each step's start and at its end. It is given in kg and J, per
volume and in all, relative to the through-flow (dt x W2 summed) and to the fuel heat (dt x
the heat the burned fuel releases, summed), with the largest error of one step and when it
came.

The gas in a volume has the fuel-air ratio of its inflow (the quasi-steady composition),
so what a volume stores also changes, at the same P and T, when that ratio moves: no flow
brings that. The balance leaves it out of each step's change (the step's start state
valued at the composition its stations give, less the same state at the last step's),
and ``composition_mass_kg`` and ``composition_energy_j`` give it over the run.

For CLM_ImV the balance is also taken against the flows of each step's end state with the
step's own commands, the flow path evaluated afresh there (``_at_end_state``):
``mass_end_state`` and ``energy_end_state``. Backward Euler's volumes (``conservative``)
balance those within their iteration's tolerance; the default linearly implicit step, on P
and T, takes the end flows to first order only, so it does not (MODEL.md, section 3: what
the volumes conserve).
"""
import numpy as np

from vce_ros.engine.components.afterburner import reheat_heat
from vce_ros.engine.components.bleed import burner_air, core_fars
from vce_ros.engine.components.combustor import heat_release
from vce_ros.engine.resources import config_path
from vce_ros.engine.solvers import improved
from vce_ros.engine.solvers.collaborative import X
from vce_ros.engine.solvers.flowpath import (A_WNGV, FAR, N_TRACE, PT, S2, S3, S6, S7, S8, S13,
                                             S15, S21, S22, S24, S25, S27, S41, S43, S44, S5,
                                             S65, S224, TT, U_WF, U_WFAB, W)
from vce_ros.engine.solvers.simulation import Simulation, run_steps
from vce_ros.engine.solvers.volumetric import XV
from vce_ros.engine.thermo import gas

E2 = config_path("scenarios", "e2_fuel_cut.yaml")


def _core_air(prm, st, ax, u):
    """Into II: combustor air, NGV cooling and the fuel (kg/s)."""
    return burner_air(prm, st[S25, W]) + ax[A_WNGV] + u[U_WF]


def _enthalpy_flow(st, s):
    """W h(Tt, far) of station s (W)."""
    return st[s, W] * gas.h(st[s, TT], st[s, FAR])


def _fuel_heat(prm, st, u):
    """(Heat of the burned core fuel, of the afterburner fuel) (W)."""
    burned = core_fars(prm, u[U_WF], st[S25, W])[0]
    q_ab = (reheat_heat(u[U_WFAB], st[S65, W], st[S65, FAR], st[S65, PT], prm.t_fuel)[0]
            if u[U_WFAB] > 0.0 else 0.0)
    return heat_release(burned, prm.eta_c, prm.t_fuel), q_ab


def _energy_ii(prm, st, ax, u):
    air = burner_air(prm, st[S25, W]) + ax[A_WNGV]
    return air * gas.h(st[S3, TT], 0.0) + _fuel_heat(prm, st, u)[0] - _enthalpy_flow(st, S41)


def _energy_v(prm, st, ax, u, inflow=(S15, S6)):
    """Into V: the mixer's streams (CLM_ImV; CLM_V: its mixed stream 65), the reheat heat."""
    return (sum(_enthalpy_flow(st, s) for s in inflow) + _fuel_heat(prm, st, u)[1]
            - st[S8, W] * gas.h(st[S7, TT], st[S7, FAR]))


def _leaving(st, w, s):
    """Flow w (kg/s) leaving at the state of station s (W)."""
    return w * gas.h(st[s, TT], st[s, FAR])


def _mass_ii(prm, st, ax, u):
    return _core_air(prm, st, ax, u) - st[S41, W]


def _mass_iii(prm, st, ax, u):
    return st[S43, W] - st[S44, W]


def _energy_iii(prm, st, ax, u):
    return _enthalpy_flow(st, S43) - _enthalpy_flow(st, S44)


def _mass_v(prm, st, ax, u):
    return st[S65, W] + u[U_WFAB] - st[S8, W]


# solver -> [(label, index of its pressure in the state (temperature next; None: stores
# nothing), station whose fuel-air ratio it holds (None: air), net inflow of mass (prm, st,
# ax, u) -> kg/s, of energy -> W)]
_IMV = [("II", X.P_II, S41, _mass_ii, _energy_ii), ("III", X.P_III, S44, _mass_iii, _energy_iii),
        ("V", X.P_V, S7, _mass_v, _energy_v)]
VOLUMES = {
    "improved": _IMV,
    # no volumes: what enters each of CLM_ImV's volumes' places leaves it (stored 0)
    "nr": [(label, None, s, mass, energy) for label, _, s, mass, energy in _IMV],
    "conventional": [
        ("I,s", XV.PIS, None, lambda p, st, ax, u: st[S2, W] - st[S24, W] - st[S13, W],
         lambda p, st, ax, u: (st[S2, W] * gas.h(st[S21, TT], 0.0)
                               - _leaving(st, st[S24, W] + st[S13, W], S22))),
        ("I,d", XV.PID, None, lambda p, st, ax, u: st[S27, W] - st[S224, W],
         lambda p, st, ax, u: (st[S27, W] * gas.h(st[S24, TT], 0.0)
                               - _enthalpy_flow(st, S224))),
        ("II", XV.P2, S41, _mass_ii, _energy_ii),
        ("III", XV.P3, S44, _mass_iii, _energy_iii),
        ("IV", XV.P4, S6, lambda p, st, ax, u: st[S5, W] - st[S6, W],
         lambda p, st, ax, u: _enthalpy_flow(st, S5) - _enthalpy_flow(st, S6)),
        ("V", XV.P5, S7, _mass_v, lambda p, st, ax, u: _energy_v(p, st, ax, u, (S65,)))],
}


def _stored(volumes, x, sizes, st):
    """[(mass kg, energy J)] each volume stores at its states.

    R and h at the fuel-air ratio of the stations ``st`` (those the last step set: the ratio
    moves only while the fuel does).
    """
    out = []
    for (_, i, s, *_), v in zip(volumes, sizes if len(sizes) else [0.0] * len(volumes)):
        if i is None:
            out.append((0.0, 0.0))
            continue
        far = 0.0 if s is None else st[s, FAR]
        r = gas.gas_constant(far)
        m = x[i] * v / (r * x[i + 1])
        out.append((m, m * (gas.h(x[i + 1], far) - r * x[i + 1])))
    return out


def _nets(volumes, prm, st, ax, u):
    """[(net mass inflow kg/s, net energy inflow W)] of each volume."""
    return [(mass(prm, st, ax, u), energy(prm, st, ax, u)) for *_, mass, energy in volumes]


def _balance(change, net, dt, volumes, scale, column):
    """The cumulative error of one quantity (``column`` 0 mass, 1 energy) against ``net``."""
    return _errors(change[:len(net)] - dt * net, dt, volumes, scale, column)


def _errors(errors, dt, volumes, scale, column):
    """The cumulative error of one quantity from each step's errors (steps, volumes, 2)."""
    err = errors[:, :, column]
    total = err.sum(axis=1)
    worst = int(np.argmax(np.abs(total)))
    return {"error": float(total.sum()), "relative": float(total.sum()) / scale,
            "by_volume": {v[0]: float(e) for v, e in zip(volumes, err.sum(axis=0))},
            "largest_step_error": float(total[worst]), "largest_at_s": worst * dt}


def _at_end_state(sim, u):
    """Stations and aux of CLM_ImV's flow path at its state now with the commands u.

    An evaluation of its own: the loop solved afresh to its steady tolerance in copies, the
    run's arrays left as they are.
    """
    work = improved.new_work(sim.stepper.volumes, sim.stepper.x.copy())
    st, ax = sim.st.copy(), sim.ax.copy()
    improved.state_rates(sim.stepper.model, sim.cond.amb, u, work, st, ax,
                         np.zeros(improved.N_STATE))
    return st, ax


def _end_state_balance(volumes, prm, sizes, x_start, x_end, st, ax, u, dt):
    """[(mass error kg, energy error J)] of one step against the flows of its end state.

    ``st``, ``ax``: ``_at_end_state``'s; both states valued at their composition.
    """
    change = np.subtract(_stored(volumes, x_end, sizes, st), _stored(volumes, x_start, sizes, st))
    return change - dt * np.array(_nets(volumes, prm, st, ax, u))


def audit(engine, scenario, solver, step, conservative=False):
    """The mass and energy balance of ``solver``'s volumes over ``scenario`` (docstring).

    ``conservative``: CLM_ImV's volumes by backward Euler (``Simulation``'s
    ``conservative_volumes``). For CLM_ImV the balance against the flows of each step's end
    state (``_at_end_state``: the step's commands, a loop solved afresh) is given too.
    """
    sim = Simulation(engine, solver, step, scenario.start_conditions(engine),
                     conservative_volumes=conservative)
    n = run_steps(scenario.duration, sim.step_s)
    inputs = scenario.inputs(np.arange(n) * sim.step_s, engine)
    row, volumes, prm = np.zeros((1, N_TRACE)), VOLUMES[solver], engine.prm
    x, sizes, dt = sim.stepper.x, sim.stepper.volumes, sim.step_s
    stored, nets, inlet, heat, relabel, end_errors = [], [], [], [], [], []
    for k in range(n):  # after step k: x at its end, the stations at its start
        stored.append(_stored(volumes, x, sizes, sim.st))
        x_start = x.copy()
        sim.run_inputs(inputs[k:k + 1], row)
        if solver == "improved":
            end_errors.append(_end_state_balance(volumes, prm, sizes, x_start, x,
                                                 *_at_end_state(sim, inputs[k]), inputs[k], dt))
        # the step's start state valued at the composition the step's stations give
        relabel.append(np.subtract(_stored(volumes, x_start, sizes, sim.st), stored[-1]))
        nets.append(_nets(volumes, prm, sim.st, sim.ax, inputs[k]))
        inlet.append(sim.st[S2, W])
        heat.append(sum(_fuel_heat(prm, sim.st, inputs[k])))
    stored.append(_stored(volumes, x, sizes, sim.st))
    stored, nets = np.array(stored), np.array(nets)
    # step k: from its start to its end, but for the change of composition at its start
    change = np.diff(stored, axis=0) - np.array(relabel)
    through, fuel_heat = dt * float(np.sum(inlet)), dt * float(np.sum(heat))
    relabelled = np.array(relabel).sum(axis=(0, 1))
    out = {"solver": solver, "conservative": bool(conservative), "step_s": dt, "steps": n,
           "failed_steps": sim.failures,
           "through_flow_kg": through, "fuel_heat_j": fuel_heat,
           "stored_change_kg": float(stored[-1, :, 0].sum() - stored[0, :, 0].sum()),
           "composition_mass_kg": float(relabelled[0]),
           "composition_mass_of_through_flow": float(relabelled[0]) / through,
           "composition_energy_j": float(relabelled[1]),
           "composition_energy_of_fuel_heat": float(relabelled[1]) / fuel_heat}
    for end, net in (("start", nets), ("end", nets[1:])):
        out[f"mass_flows_at_{end}"] = _balance(change, net, dt, volumes, through, 0)
        out[f"energy_flows_at_{end}"] = _balance(change, net, dt, volumes, fuel_heat, 1)
    if end_errors:
        errors = np.array(end_errors)
        out["mass_end_state"] = _errors(errors, dt, volumes, through, 0)
        out["energy_end_state"] = _errors(errors, dt, volumes, fuel_heat, 1)
    return out
