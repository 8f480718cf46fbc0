"""Operating points: inputs validation, NR steady solve with continuation, result records."""

import math

import numpy as np

from vce_ros.engine.inputs import InputError, check_choice, check_number
from vce_ros.engine.jit import njit
from vce_ros.engine.solvers import nr
from vce_ros.engine.flight import ambient_array, fuel_range_factor, reynolds_factors
from vce_ros.engine.thermo.atmosphere import AMBIENT
from vce_ros.engine.components.afterburner import (AREA_RATIO_RANGE, TT7_LIMIT_K,
                                                   WF_AB_MAX_KG_S)
from vce_ros.engine.components.combustor import FAR_LEAN, FAR_RICH
from vce_ros.engine.components.geometry import IN_EFFECT_KEYS
from vce_ros.engine.components.nozzle import ideal_velocity
from vce_ros.engine.vocabulary import (COMPONENT_INLETS, COMPONENTS, LOW_SPOOL, MODES, P_STD_PA,
                                      T_STD_K)
from vce_ros.engine.solvers.flowpath import (A_FVABI, A_IGV, A_NH, A_NL, A_RVABI, AUX, FAR,
                                             N_U, PS, PT, STATIONS, TT, U_A8, U_A9R, U_ALT,
                                             U_FVABI, U_IGV, U_MSV, U_RVABI, U_WF, U_WFAB, W,
                                             Model, new_tables)

MIXER_INLETS = ("13", "224", "6", "163")
STATIC_STATIONS = frozenset(MIXER_INLETS + ("8",))  # stations whose record has ps_pa
COMMAND_INDEX = {"fuel_flow": U_WF, "nozzle_area": U_A8, "lpt_guide_area": U_ALT}
REHEAT_INDEX = {"afterburner_fuel_flow": U_WFAB, "nozzle_exit_ratio": U_A9R}
FUEL_COMMANDS = ("fuel_flow", "afterburner_fuel_flow")  # ranges widen with the condition
# the variable geometry (``vocabulary.GEOMETRY_COMMANDS``): each follows its default schedule
# (NaN in ``u``, ``components.geometry``) until commanded, and again when set to None
GEOMETRY_INDEX = {"cdfs_igv_angle": U_IGV, "fvabi_area": U_FVABI, "rvabi_area": U_RVABI}
INPUT_INDEX = {**COMMAND_INDEX, **REHEAT_INDEX, **GEOMETRY_INDEX}
OVERSPEED_OF_DESIGN = 1.05  # rotor speed limit, fraction of design speed


def check_mode(mode):
    """Return the MSV target opening for a mode name, else raise InputError."""
    return MODES[check_choice("mode", mode, tuple(MODES))]


def command_limits(engine):
    """Allowed ranges of the commands (the engine YAML's ``limits``): name -> (lo, hi, unit)."""
    lim, prm = engine.limits, engine.prm
    a8, alt = lim["nozzle_area_of_design"], lim["lpt_guide_area_of_design"]
    return {"fuel_flow": (float(lim["fuel_flow_kg_s"][0]), float(lim["fuel_flow_kg_s"][1]),
                          "kg/s"),
            "nozzle_area": (a8[0] * prm.a8_design, a8[1] * prm.a8_design, "m^2"),
            "lpt_guide_area": (alt[0] * prm.alt_design, alt[1] * prm.alt_design, "m^2"),
            "afterburner_fuel_flow": (0.0, WF_AB_MAX_KG_S, "kg/s"),
            "nozzle_exit_ratio": (*AREA_RATIO_RANGE, ""),
            "cdfs_igv_angle": (prm.igv_low, prm.igv_high, "rad"),
            "fvabi_area": _of_design(lim["fvabi_area_of_design"], prm.a224),
            "rvabi_area": _of_design(lim["rvabi_area_of_design"], prm.a163)}


def _of_design(fractions, design_m2):
    """An area range (low, high, "m^2") from fractions of a design area (m^2)."""
    return (fractions[0] * design_m2, fractions[1] * design_m2, "m^2")


COMMAND_LABELS = {"fuel_flow": "fuel flow", "nozzle_area": "nozzle area A8",
                  "lpt_guide_area": "LPT guide area ALT",
                  "afterburner_fuel_flow": "afterburner fuel flow",
                  "nozzle_exit_ratio": "nozzle area ratio A9/A8",
                  "cdfs_igv_angle": "CDFS guide vane angle", "fvabi_area": "FVABI area",
                  "rvabi_area": "RVABI area"}


AMBIENT_LABELS = {"altitude_m": "altitude", "mach": "Mach", "isa_deviation_k": "ISA deviation"}


class Conditions:
    """Ambient state and commanded inputs of one operating point (validated, SI).

    The flight condition (``altitude_m``, ``mach``, ``isa_deviation_k``) is a command like
    the others (``set``): it rewrites ``amb`` and ``rni`` (the Reynolds-index multipliers of
    the map scaling, ``engine.flight``) in place, and widens the fuel range to the corrected
    range there (``fuel_range``).
    """

    def __init__(self, engine, fuel_flow, nozzle_area=None, lpt_guide_area=None,
                 mode="double_bypass", altitude_m=0.0, mach=0.0, isa_deviation_k=0.0,
                 afterburner_fuel_flow=0.0, nozzle_exit_ratio=1.0, **geometry):
        prm = engine.prm
        self.engine = engine
        self.limits = command_limits(engine)
        self.ambient = {"altitude_m": 0.0, "mach": 0.0, "isa_deviation_k": 0.0}
        self.amb = ambient_array(0.0, 0.0)
        self.rni = np.ones_like(engine.new_scales)
        self.set_ambient(altitude_m, mach, isa_deviation_k)
        self.u = np.full(N_U, np.nan)
        self.u[:U_A9R + 1] = (0.0, prm.a8_design, prm.alt_design, check_mode(mode), 0.0, 1.0)
        self.mode = mode
        self.set("fuel_flow", fuel_flow)
        self.set("afterburner_fuel_flow", afterburner_fuel_flow)
        self.set("nozzle_exit_ratio", nozzle_exit_ratio)
        if nozzle_area is not None:
            self.set("nozzle_area", nozzle_area)
        if lpt_guide_area is not None:
            self.set("lpt_guide_area", lpt_guide_area)
        for name, value in geometry.items():  # variable geometry: cdfs_igv_angle, ... (SI)
            self.set(name, value)

    def held_text(self):
        """The commands held, as text: each name with its value and unit, then the mode.

        The variable geometry appears once commanded (on its schedule it is left out).
        """
        values = [f"{name} {self.u[i]:.6g} {self.limits[name][2]}"
                  for name, i in {**COMMAND_INDEX, **GEOMETRY_INDEX}.items()
                  if not np.isnan(self.u[i])]
        if self.u[U_WFAB] > 0.0 or self.u[U_A9R] != 1.0:  # reheat or a C-D nozzle
            values += [f"{name} {self.u[i]:.6g} {self.limits[name][2]}".rstrip()
                       for name, i in REHEAT_INDEX.items()]
        return ", ".join(values + [f"mode {self.mode}"])

    def set_ambient(self, altitude_m, mach, isa_deviation_k):
        """Move to a flight condition (checked against the atmosphere's ranges; InputError)."""
        values = {"altitude_m": altitude_m, "mach": mach, "isa_deviation_k": isa_deviation_k}
        checked = {k: check_number(AMBIENT_LABELS[k], v, *AMBIENT[k]) for k, v in values.items()}
        old = fuel_range_factor(**self.ambient)
        self.amb[:] = ambient_array(**checked)
        self.rni[:] = reynolds_factors(self.engine, self.amb)
        self.ambient = checked
        for name in FUEL_COMMANDS:
            low, high, unit = self.limits[name]
            base = (low / min(1.0, old), high / max(1.0, old))  # the range at sea-level static
            self.limits[name] = fuel_range(base, fuel_range_factor(**checked), unit)

    def set(self, name, value):
        """Set one command after checking it against its allowed range (InputError if not).

        ``name``: a command of ``vocabulary.COMMANDS`` or a flight-condition key of
        ``thermo.atmosphere.AMBIENT``.
        """
        if name in AMBIENT:
            self.set_ambient(**dict(self.ambient, **{name: value}))
            return
        if name == "mode":
            self.u[U_MSV] = check_mode(value)
            self.mode = value
            return
        if name not in self.limits:
            raise InputError(f"command {name!r} unknown; allowed: "
                             f"{', '.join(list(self.limits) + ['mode'])}")
        low, high, unit = self.limits[name]
        if name in GEOMETRY_INDEX and value is None:  # back to the default schedule
            self.u[GEOMETRY_INDEX[name]] = np.nan
            return
        self.u[INPUT_INDEX[name]] = check_number(COMMAND_LABELS[name], value, low, high, unit)


def fuel_range(base, factor, unit="kg/s"):
    """Accepted fuel range (low, high, unit) at a condition of corrected-flow scale ``factor``.

    The engine file's ``base`` (sea-level static) widened, never narrowed: the idle end
    falls with the factor at altitude, the top rises with it in ram.
    """
    return (base[0] * min(1.0, factor), base[1] * max(1.0, factor), unit)


def flight_scales(engine, cond):
    """The map scaling at ``cond``'s flight condition: ``engine.scales`` x ``cond.rni``."""
    return engine.scales * cond.rni


def normalisation(engine):
    """Design values that scale the NR residuals (flows kg/s, powers W)."""
    d = engine.design
    return np.array([d.w2, d.w_hpt, d.w_nozzle, d.p_low, d.p_high])


def kernel_model(engine, cond=None):
    """The compiled kernels' fixed inputs (``flowpath.Model``) of ``engine``.

    With ``cond``, its map scaling at cond's flight condition (a copy, ``flight_scales``);
    without, ``engine.scales`` itself (as the engine's holder updates it in place).
    """
    sc = engine.scales if cond is None else flight_scales(engine, cond)
    return Model(engine.prm, engine.packed_maps, sc, normalisation(engine))


def design_guess(engine):
    """NR unknowns at the design point: five PRs, two speeds (rpm), Pt15 / Pt2."""
    d = engine.design
    return np.concatenate([d.pr, d.n_rpm, [d.stations["15"][0] / d.stations["2"][0]]])


GEOMETRY_AUX = {"cdfs_igv_angle": A_IGV, "fvabi_area": A_FVABI, "rvabi_area": A_RVABI}


def geometry_in_effect(ax):
    """The variable geometry an operating point ran with, from its aux array ``ax``.

    CDFS guide vane angle rad, FVABI and RVABI areas m^2 (``geometry.IN_EFFECT_KEYS``).
    """
    return {key: float(ax[GEOMETRY_AUX[cmd]]) for cmd, key in IN_EFFECT_KEYS.items()}


def solve_nr_steady(engine, cond, guess=None, max_iter=60):
    """Steady operating point by Newton-Raphson (eight unknowns), with fuel continuation.

    Returns (status, residual, x, stations, aux). A direct solve from the guess is tried
    first; if it fails, fuel flow is stepped from the design value in up to 16 stages.
    """
    st, ax = new_tables()
    x = design_guess(engine) if guess is None else np.array(guess, dtype=float)
    jac = np.zeros((nr.N_UNKNOWNS, nr.N_UNKNOWNS))
    model = kernel_model(engine, cond)
    status, err, _ = nr.solve(model, cond.amb, cond.u, cond.u[U_MSV], x, nr.N_STEADY, jac,
                              max_iter, st, ax)
    if status == nr.OK:
        return status, err, x, st, ax
    x = design_guess(engine)
    u = cond.u.copy()
    wf_target = cond.u[U_WF]
    wf_design = engine.design_fuel_flow
    for frac in np.linspace(0.0, 1.0, 17)[1:]:
        u[U_WF] = wf_design + frac * (wf_target - wf_design)
        start = (wf_design, engine.prm.a8_design, engine.prm.alt_design, 1.0, 0.0, 1.0)
        for j in range(1, len(start)):  # the geometry stays as commanded (or scheduled)
            u[j] = start[j] + frac * (cond.u[j] - start[j])
        jac[0, 0] = 0.0
        status, err, _ = nr.solve(model, cond.amb, u, u[U_MSV], x, nr.N_STEADY, jac, max_iter,
                                  st, ax)
        if status != nr.OK:
            break
    return status, err, x, st, ax


def operating_point_record(solver, status_ok, residual, st, ax, design_rpm, reason=""):
    """The JSON fields of INTERFACE.md for one operating point (SI units in the keys).

    Not ``converged`` past a surge line, off a map or above ``OVERSPEED_OF_DESIGN`` x the
    design speeds ``design_rpm`` (nL, nH): then ``reason`` says which.
    """
    a = dict(zip(AUX, ax.tolist()))
    stations = {}
    for label, row in zip(STATIONS, st.tolist()):  # Python floats in one pass
        rec = {"pt_pa": row[PT], "tt_k": row[TT], "w_kg_s": row[W]}
        if label in STATIC_STATIONS:
            rec["ps_pa"] = row[PS]
        stations[label] = rec
    surge = [n for n in ("fan", "cdfs", "hpc") if a["sm_" + n] < 0.0]
    off_map = [n for n in COMPONENTS if a["off_" + n] > 0.5]
    over = [f"{label} {100 * a[key] / d:.1f} % of design" for key, label, d in
            (("nl", "nL", design_rpm[0]), ("nh", "nH", design_rpm[1]))
            if a[key] > OVERSPEED_OF_DESIGN * d]
    problems = []
    if surge:
        problems.append("past the surge line of " + ", ".join(
            f"{n} (margin {100 * a['sm_' + n]:.1f} %)" for n in surge) + (
            ": map extrapolated, not a stable operating point"))
    if off_map:
        problems.append("off the map of " + ", ".join(off_map) + " (look-up clamped at the "
                        "map edge)")
    if over:
        problems.append("overspeed: " + ", ".join(over) + f", above "
                        f"{100 * OVERSPEED_OF_DESIGN:.0f} %")
    if problems and status_ok:
        reason = "; ".join(problems)
    return {
        "solver": solver, "converged": bool(status_ok) and not problems,
        "residual": float(residual), "reason": reason, "surge": surge,
        "lean_limit": bool(st[STATIONS.index("4"), FAR] < FAR_LEAN),
        "rich_limit": bool(st[STATIONS.index("4"), FAR] >= FAR_RICH * (1.0 - 1e-12)),
        "nl_rpm": a["nl"],
        "nh_rpm": a["nh"], "thrust_n": a["thrust_net"],
        "gross_thrust_n": a["thrust_gross"], "sfc_kg_per_n_h": a["sfc"],
        "w2_kg_s": float(st[STATIONS.index("2"), W]), "fuel_flow_kg_s": a["fuel_flow"],
        "nozzle_flow_kg_s": a["w_nozzle"], "msv_opening": a["msv"],
        "pressure_ratios": {"fan": a["pr_fan"], "cdfs": a["pr_cdfs"], "hpc": a["pr_hpc"],
                            "hpt": a["pr_hpt"], "lpt": a["pr_lpt"]},
        "surge_margins": {"fan": a["sm_fan"], "cdfs": a["sm_cdfs"], "hpc": a["sm_hpc"]},
        "off_map": off_map, "overspeed": over,
        "nozzle_choked": a["choked"] > 0.5,
        "afterburner_fuel_flow_kg_s": a["fuel_flow_ab"], "reheat_lit": a["flame"] > 0.0,
        "flame_factor": a["flame"], "tt7_k": float(st[STATIONS.index("7"), TT]),
        "tt7_limit": bool(st[STATIONS.index("7"), TT] > TT7_LIMIT_K),
        "nozzle_throat_m2": a["nozzle_throat"],
        "bleeds_kg_s": {"customer": a["w_bleed"], "hpt_ngv_cooling": a["w_ngv_cooling"],
                        "hpt_rotor_cooling": a["w_rotor_cooling"],
                        "lpt_cooling": a["w_lpt_cooling"]},
        "gross_thrust_coefficient": gross_thrust_coefficient(st, a),
        "geometry": geometry_in_effect(ax),
        "components": component_points(st, ax),
        "stations": stations,
    }


def gross_thrust_coefficient(st, a):
    """Cfg: gross thrust over nozzle flow x the velocity of full expansion to p0 (0 if none)."""
    s7 = STATIONS.index("7")
    ideal = a["w_nozzle"] * ideal_velocity(st[s7, PT], st[s7, TT], st[s7, FAR], a["p0"])
    return a["thrust_gross"] / ideal if ideal > 0.0 else 0.0


# rotating component -> (inlet station row, aux index of its pressure ratio, of its speed)
COMPONENT_ROWS = {name: (STATIONS.index(label), AUX.index("pr_" + name),
                         A_NL if name in LOW_SPOOL else A_NH)
                  for name, label in COMPONENT_INLETS.items()}
COMPONENT_STATION_ROWS, COMPONENT_PR_AUX, COMPONENT_SPEED_AUX = (
    np.array(column) for column in zip(*COMPONENT_ROWS.values()))


@njit(cache=True)
def component_array(st, ax) -> np.ndarray:
    """(5, 3): corrected flow (kg/s) at its inlet, total pressure ratio, corrected speed (rpm).

    Rows in ``COMPONENT_ROWS`` order; NaN where the inlet temperature is not positive or the
    inlet pressure is zero. ``st``: the station table, ``ax``: the aux array (float64).
    """
    out = np.empty((len(COMPONENT_STATION_ROWS), 3))
    for i, row in enumerate(COMPONENT_STATION_ROWS):
        theta, delta = st[row, TT] / T_STD_K, st[row, PT] / P_STD_PA
        root = math.sqrt(theta) if theta > 0.0 else math.nan
        out[i, 0] = st[row, W] * root / delta if delta != 0.0 else math.nan
        out[i, 1] = ax[COMPONENT_PR_AUX[i]]
        out[i, 2] = ax[COMPONENT_SPEED_AUX[i]] / root
    return out


def component_points(st, ax):
    """``component_array`` as component -> {wc_kg_s, pr, nc_rpm} (Python floats).

    ``st``, ``ax``: arrays or their ``tolist()``.
    """
    values = component_array(np.asarray(st, dtype=float), np.asarray(ax, dtype=float))
    return {name: dict(zip(("wc_kg_s", "pr", "nc_rpm"), row))
            for name, row in zip(COMPONENT_ROWS, values.tolist())}
