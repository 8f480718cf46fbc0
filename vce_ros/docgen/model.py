"""The engine sections: design point, modes, component maps, volumes, tuned volumes.

Kinds ``design-point``, ``modes``, ``maps``, ``volumes``, ``tuned-volumes``,
``conservation``.
"""
import math
import os

import yaml

from vce_ros.docgen.common import design_record, engine, g, table
from vce_ros.engine.definition import VOLUME_DUCTS
from vce_ros.engine.maps.tables import CompressorMap
from vce_ros.engine.modes import mode_switch
from vce_ros.engine.solvers.simulation import Simulation
from vce_ros.engine.vocabulary import COMPONENTS
from vce_ros.engine.tuning.settings import SETTINGS


def _engine_doc():
    with open(engine().path, encoding="utf-8") as fh:
        return yaml.safe_load(fh)


DESIGN_WHY = {
    "W2": "about 70 kN at a dry SFC near 0.08 kg/(N h)",
    "bypass": "total bypass ratio near 0.5 in double-bypass mode",
    "PR": "fan 3.5-4, CDFS low enough that the FVABI streams mix at moderate Mach",
    "eta": "current technology",
    "sigma1": "includes the FVABI inner-stream throttling",
    "mach": "the inner-stream areas follow from static-pressure balance",
    "speeds": "F110 class",
    "bleeds": "a fighter's cabin bleed; cooling of a 1800 K class HPT (Walsh & Fletcher ch. 5, 7)",
}


def design_point(_):
    """The engine's design point: chosen figures (YAML) and results (design cycle, NR)."""
    e, rec, doc = engine(), design_record(), _engine_doc()["design"]
    st, pr, eff = rec["stations"], e.design.pr, doc["efficiency"]
    mach = doc["mixer_outer_mach"]
    rows = [
        ("fan inlet flow W2", f"{g(e.design.w2)} kg/s", DESIGN_WHY["W2"]),
        ("second / first bypass", f"{g(100 * st['13']['w_kg_s'] / st['2']['w_kg_s'], 3)} % "
         f"of W2 / {g(100 * st['224']['w_kg_s'] / st['24']['w_kg_s'], 3)} % of CDFS flow",
         DESIGN_WHY["bypass"]),
        ("PR fan / CDFS / HPC (OPR)", f"{pr[0]:g} / {pr[1]:g} / {pr[2]:g} "
         f"({g(pr[0] * pr[1] * pr[2], 3)})", DESIGN_WHY["PR"]),
        ("efficiency fan / CDFS / HPC / HPT / LPT",
         " / ".join(f"{eff[k]:g}" for k in COMPONENTS),
         DESIGN_WHY["eta"]),
        ("first-bypass recovery sigma1", f"{e.prm.sigma_1:g}", DESIGN_WHY["sigma1"]),
        ("mixer outer-stream Mach 13 / 163", f"{mach['front_13']:g} / {mach['rear_163']:g}",
         DESIGN_WHY["mach"]),
        ("nL / nH", f"{e.design.n_rpm[0]:g} / {e.design.n_rpm[1]:g} rpm", DESIGN_WHY["speeds"]),
        ("inertia low / high shaft", f"{e.prm.j_low:g} / {e.prm.j_high:g} kg m^2", ""),
        ("fuel flow", f"{e.design_fuel_flow:g} kg/s", "the paper's only design figure"),
        ("customer bleed / NGV / HPT rotor / LPT cooling", " / ".join(
            f"{100 * f:g} %" for f in (e.prm.f_bleed, e.prm.f_ngv, e.prm.f_rotor,
                                       e.prm.f_lpt_cool)) + " of W3", DESIGN_WHY["bleeds"]),
        ("Tt3 / Tt4 / Tt41 (result)", f"{st['3']['tt_k']:.0f} K / {st['4']['tt_k']:.0f} K / "
         f"{st['41']['tt_k']:.0f} K", "Tt41: the HPT rotor inlet, NGV cooling mixed in"),
        ("HPT / LPT expansion ratio (result)", f"{pr[3]:.3g} / {pr[4]:.3g}",
         "the shaft power balances"),
        ("net thrust / SFC (result)", f"{rec['thrust_n'] / 1e3:.2f} kN / "
         f"{rec['sfc_kg_per_n_h']:.4f} kg/(N h)", ""),
        ("A8 (result)", f"{e.prm.a8_design:.4f} m^2" + (", choked" if rec["nozzle_choked"]
                                                        else ""), "nozzle flow at design"),
        ("surge margin fan / CDFS / HPC", " / ".join(
            f"{100 * v:.0f} %" for v in rec["surge_margins"].values()), "map design points"),
    ]
    return table(("quantity", "value", "why"), rows)


def modes(_):
    """Both modes at design fuel and at equal thrust (``engine.modes.mode_switch``)."""
    sw = mode_switch(engine())
    rows = []
    for label, key, mode in (("design fuel", "design_fuel", "double_bypass"),
                             ("design fuel", "design_fuel", "single_bypass"),
                             ("single-bypass thrust", "equal_thrust", "double_bypass")):
        p = sw[key][mode]
        sm = p["surge_margins"]
        rows.append((f"{mode}, {label}", f"{p['fuel_flow_kg_s']:.4g}",
                     f"{p['thrust_n'] / 1e3:.2f}", f"{p['sfc_kg_per_n_h']:.4f}",
                     f"{p['bypass_ratio']:.3f}", f"{p['w2_kg_s']:.1f}",
                     f"{p['specific_thrust_n_s_per_kg']:.0f}",
                     f"{math.degrees(p['cdfs_igv_angle_rad']):.1f} / {p['fvabi_area_m2']:.4f}"
                     f" / {p['rvabi_area_m2']:.4f}",
                     f"{100 * sm['fan']:.0f} / {100 * sm['cdfs']:.0f} %"))
    text = table(("mode, point", "fuel kg/s", "Fn kN", "SFC kg/(N h)", "bypass ratio",
                  "W2 kg/s", "Fn/W2 N s/kg", "IGV deg / FVABI / RVABI m^2",
                  "surge margin fan / CDFS"), rows)
    return text + (f"\n\nBypass ratio {100 * sw['bypass_ratio_change']:.0f} % lower in "
                   "single-bypass mode at design fuel.")


def maps(_):
    """The packaged component maps: file, kind, grid, design point in map coordinates."""
    files = _engine_doc()["maps"]
    rows = []
    for name, m in zip(COMPONENTS, engine().maps):
        compressor = isinstance(m, CompressorMap)
        axis = m.beta if compressor else m.pr
        rows.append((name, f"`config/maps/{os.path.basename(files[name])}`",
                     "compressor" if compressor else "turbine",
                     f"{len(m.speed)} ({m.speed[0]:g}..{m.speed[-1]:g})",
                     f"{len(axis)} {'beta' if compressor else 'PR'} "
                     f"({axis[0]:g}..{axis[-1]:.3g})",
                     f"N {m.design[0]:g}, {'beta' if compressor else 'PR'} {m.design[1]:.4g}"))
    return table(("map", "file", "kind", "speed lines", "points per line", "design point"),
                 rows)


def volumes(solver):
    """The volumes a volumetric solver integrates: duct, its geometry, the reference size."""
    sim = Simulation(engine(), solver)
    geometry = _engine_doc().get("geometry", {})
    rows = []
    for label, size in zip(sim.volume_labels, sim.volumes):
        duct = VOLUME_DUCTS.get(label, "")
        shape = geometry.get(duct)
        rows.append((f"`{label}`", f"`{duct}`", f"{shape['area_m2']:g} m^2 x "
                     f"{shape['length_m']:g} m" if shape else "", f"{size:g}"))
    return table(("volume", "duct (engine YAML `geometry`)", "area x length",
                  f"reference size used by {solver} (m^3)"), rows)


def tuned_volumes(setting):
    """A setting's adaptive-volume table (``tuned-volumes:paper``; default the project's)."""
    with open(SETTINGS[setting or "project"].table, encoding="utf-8") as fh:
        doc = yaml.safe_load(fh)
    labels = doc["labels"]
    rows = []
    for r in doc["rows"]:
        tuned = "lag_nl_ms_tuned" in r
        lags = [f"{r[f'lag_{n}_ms_untuned']:+.2f} / {r[f'lag_{n}_ms_tuned']:+.2f}" if tuned
                else "benchmark" for n in ("nl", "nh")]
        score = (f"{r['objective_untuned']:.4f} / {r['objective_tuned']:.4f}"
                 if "objective_tuned" in r else "benchmark")
        rows.append((f"{r['step_s'] * 1e3:g} ms", score,
                     f"{r['J_untuned']:.6f} / {r['J_tuned']:.6f}", *lags,
                     " ".join(f"{r['volumes_m3'][k]:.3g}" for k in labels),
                     f"{r['run_wall_s'] * 1e3:.1f}"))
    objective = doc.get("objective")
    head = (f"Objective tuned (PSO maximises it): {objective['maximised']}, lag_weight_per_ms "
            f"{objective['lag_weight_per_ms']:g}, nr_weight_per_pct "
            f"{objective['nr_weight_per_pct']:g}; J alone beside it.\n\n"
            if objective else "")
    return head + table(("step", "objective untuned / tuned", "J untuned / tuned",
                         "nL lag untuned / tuned (ms)", "nH lag untuned / tuned (ms)",
                         "volumes " + " ".join(labels)
                         + " (m^3)", "10 s run (ms wall, as tuned)"), rows)


# (solver, step s, CLM_ImV's volumes by backward Euler)
CONSERVATION_RUNS = (("nr", 0.025, False), ("nr", 0.001, False), ("improved", 0.001, False),
                     ("improved", 0.01, False), ("improved", 0.001, True),
                     ("improved", 0.01, True), ("conventional", 0.001, False),
                     ("conventional", 0.002, False))

SHOWN_BELOW = 1e-10  # relative errors below this are shown as a bound: their digits are
# summation order and solver tolerance, which another CPU may round differently


def _bounded(x):
    """A relative error to two digits, or ``< 1e-10``."""
    return f"< {SHOWN_BELOW:g}" if abs(x) < SHOWN_BELOW else f"{x:.2g}"


def conservation(_):
    """The volumes' mass and energy balance over E2 (``tools.conservation.audit``)."""
    from vce_ros.engine.scenario import Scenario
    from vce_ros.tools.conservation import E2, audit
    eng = engine()
    scen = Scenario.load(E2, eng)
    rows = []
    for solver, step, conservative in CONSERVATION_RUNS:
        r = audit(eng, scen, solver, step, conservative)
        ends = [r.get(f"{what}_end_state", {}).get("relative") for what in ("mass", "energy")]
        rows.append((f"`{solver}`" + (" backward Euler" if conservative else ""),
                     f"{step * 1e3:g} ms",
                     *(_bounded(r[f"{what}_flows_at_end"]["relative"])
                       for what in ("mass", "energy")),
                     *("-" if e is None else _bounded(e) for e in ends),
                     _bounded(r["composition_mass_of_through_flow"]),
                     _bounded(r["composition_energy_of_fuel_heat"]),
                     f"{r['stored_change_kg']:.3g}"))
    return ("E2 (`scripts/conservation.py`, which also gives the errors against each step's "
            "start flows): the cumulative error of what the volumes store against what flowed "
            "in and out at each step's end, relative to the through-flow (mass) and to the "
            "fuel heat (energy): with the flows the next step starts from, and (CLM_ImV) "
            "with those of the flow path evaluated afresh at the step's end state and its "
            "own commands, which backward Euler balances; what the quasi-steady composition "
            "moved besides (the gas revalued at its inflow's fuel-air ratio); the volumes' "
            "stored change.\n\n"
            + table(("solver", "step", "mass error", "energy error", "mass, end state",
                     "energy, end state", "composition, mass",
                     "composition, energy", "stored change kg"), rows))
