"""The paper sections: E1, the paper report, CLM_ImV fidelity, the controller, linear models.

Kinds ``e1``, ``paper``, ``imv-fidelity``, ``controller``, ``linear``.
"""
import math

from vce_ros.control import law
from vce_ros.docgen.common import engine, paper_report, table
from vce_ros.engine.solvers.simulation import Simulation, steady_record
from vce_ros.engine.solvers.steady import Conditions
from vce_ros.engine.tuning import linear
from vce_ros.tools.paper_fidelity import T63_MEASURES, fidelity_table_lines, misses_lines


def e1(_):
    """NR steady states of E1 at five fuel levels."""
    e, rows = engine(), []
    for frac in (1.0, 0.8, 0.6, 0.4, 0.3):
        rec = steady_record(e, "nr", Conditions(e, frac * e.design_fuel_flow))
        rows.append((f"{rec['fuel_flow_kg_s']:.4f}", f"{rec['nl_rpm']:.1f}",
                     f"{rec['nh_rpm']:.1f}", f"{rec['thrust_n'] / 1e3:.2f}",
                     f"{rec['sfc_kg_per_n_h']:.5f}", f"{rec['stations']['4']['tt_k']:.1f}"))
    return table(("Wf kg/s", "nL rpm", "nH rpm", "Fn kN", "SFC kg/(N h)", "Tt4 K"), rows)


def paper(_):
    """Measures of the paper report beside the paper's numbers."""
    r, p = paper_report(), paper_report()["paper"]
    solvers = ("nr", "conventional", "improved")
    e1_rel = ["-"] + [f"{r['E1'][s]['max_rel']:.2g}" for s in solvers[1:]]
    e3 = [f"{r['E3'][s]['front']:.2g} / {r['E3'][s]['rear']:.2g}" for s in solvers]
    e6 = [f"{r['E6'][s]['step_us']:.1f} us ({r['E6'][s]['step_s'] * 1e3:g} ms)" for s in solvers]
    rows = [("E1 largest relative difference from NR", *e1_rel,
             f"ImV {p['E1']['max_rel_pct'] / 100:.2g}"),
            ("E3 mixer Ps ratio change front / rear, %", *e3,
             ", ".join(f"{a:g}/{b:g}" for a, b in (p["E3"][s] for s in solvers))),
            ("E6 time per model step, median", *e6,
             " / ".join(f"{p['E6'][s]:g} us" for s in solvers))]
    text = table(("measure", "CLM_NR", "CLM_V", "CLM_ImV", "paper (NR / V / ImV)"), rows)
    return text + (f"\n\nFrom `docs/paper/report.json` (engine `{r['engine']}`, "
                   f"{'quick' if r['quick'] else 'full'} run, {r['wall_s']:.1f} s wall on the "
                   "machine that wrote it).")


def imv_fidelity(_):
    """CLM_ImV against CLM_NR (1 ms both) per scenario, and the robustness counts."""
    imv = paper_report()["ImV"]
    text = "\n".join(fidelity_table_lines(imv["table"]))
    rob = imv["robustness"]["per_solver"]
    counts = table(("solver", "cases", "cases with failed steps", "non-finite outputs",
                    "cases ringing"),
                   [(k, v["cases"], v["cases_with_failed_steps"], v["non_finite_outputs"],
                     v["cases_ringing"]) for k, v in rob.items()])
    t63 = [f"- {what}: " + ", ".join(f"{k} {100 * v:.1f} %" for k, v in
                                      imv["robustness"][key].items())
           for key, what in T63_MEASURES if imv["robustness"].get(key)]
    small = (f"\n\nThe same study with every volume x {imv['small_volumes']:g} misses:\n\n"
             + "\n".join(misses_lines(imv["table_small_volumes"]))) if "small_volumes" in imv \
        else ""
    return (text + small + "\n\nLoop gain of the direct (substitution) form of the update at "
            f"design: {imv['loop_gain']:.2f}. Robustness grid (every command to the ends of its "
            "range, steps and ramps, several trims, fuel steps between every two fuel trims, both "
            "modes, every supported step):\n\n"
            + counts + ("\n\nWith the tuned volumes, largest change of the nL t63 against 1 ms "
                        "at 2, 5 and 10 ms:\n\n" + "\n".join(t63) if t63 else ""))


def controller(_):
    """The speed controller offline: a step of the nL demand to 8000 rpm (improved, 1 ms)."""
    e, wf0, target, t_step = engine(), 1.3365, 8000.0, 0.5
    sim = Simulation(e, "improved", 0.001, Conditions(e, wf0))
    nl0 = sim.record()["nl_rpm"]
    cfg = law.ControlConfig()
    res = law.closed_loop(sim, law.SpeedController(cfg, wf0),
                          lambda t: nl0 if t < t_step else target, 6.0, 0.01, 0.03)
    i = next(k for k, t in enumerate(res["t_s"]) if t >= t_step)
    m = law.step_metrics([t - t_step for t in res["t_s"][i:]], res["nl_rpm"][i:], nl0, target)
    settle = "never" if math.isinf(m["settling_time_s"]) else f"{m['settling_time_s']:.2f} s"
    return (f"Offline (`closed_loop`, improved model at 1 ms, control every 10 ms with a 30 ms "
            f"measurement delay, default gains): nL {nl0:.0f} -> {target:.0f} rpm, overshoot "
            f"{m['overshoot_pct']:.1f} %, 2 % settling in {settle}, Tt4 at most "
            f"{max(res['tt4_k']):.0f} K (limit {cfg.tt4_limit_k:.0f} K).")


LINEAR_STEPS = (("fuel_flow_kg_s", "fuel flow"), ("nozzle_area_m2", "A8"),
                ("lpt_guide_area_m2", "ALT"))
LINEAR_CHECKS = (("nr", 0.001, LINEAR_STEPS), ("improved", 0.0001, LINEAR_STEPS),
                 ("improved", 0.001, LINEAR_STEPS[:1]))  # (model, nonlinear step s, inputs)


def linear_models(_):
    """Linear models against the nonlinear model: 1 % input steps at two trims."""
    e, rows = engine(), []
    for share in (1.0, 0.5):
        cond = Conditions(e, share * e.design_fuel_flow)
        for solver, step, inputs in LINEAR_CHECKS:
            model = linear.linearize(e, cond, solver)
            slow = min(model.eigenvalues(), key=lambda z: abs(z.real))
            for name, label in inputs:
                c = linear.step_check(e, cond, model, name, 0.01, 2.0, step)
                rows.append((f"{100 * share:.0f} %", f"{solver}, {len(model.states)} states, "
                             f"{step * 1e3:g} ms", f"{slow.real:.2f} +/- {abs(slow.imag):.2f}j",
                             f"{min(model.eigenvalues().real):.0f}", f"+1 % {label}",
                             f"{c['nl_rpm']['change']:+.1f}", f"{c['nl_rpm']['error_pct']:.2f}",
                             f"{c['thrust_n']['change']:+.0f}",
                             f"{c['thrust_n']['error_pct']:.2f}"))
    return ("The linear models against their nonlinear models over the first 2 s after a 1 % "
            "input step at t = 0, at the design fuel flow and at 50 % of it; error: the "
            "largest |linear - nonlinear| change in % of the largest nonlinear change (the "
            "target: under 2 % for the fuel step). The volume modes are faster than a 1 ms "
            "step, which CLM_ImV then integrates with a lag of its own (its Fn in the first "
            "ms):\n\n"
            + table(("trim fuel", "model, nonlinear step", "slow eigenvalues, 1/s",
                     "fastest, 1/s", "step", "nL change at 2 s, rpm", "nL error %",
                     "Fn change at 2 s, N", "Fn error %"), rows))
