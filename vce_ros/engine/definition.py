"""Engine definition: YAML file -> parameters, maps and map scaling at the design point.

The design point (sea level static ISA, double-bypass, design fuel flow) is computed once
from the cycle figures of the YAML file (flows, pressure ratios, efficiencies, losses,
mixer Mach numbers); it fixes the mixer areas, the nozzle area A8, the LPT guide area ALT
(taken as 1 m^2-equivalent reference, i.e. flow capacity scales with ALT / ALT_design) and
the scaling of every map (``PR = s_pr (PR_map - 1) + 1`` etc., as NASA T-MATS does).

Length: the engine file's schema, the one parameter tuple the compiled model takes and the
design cycle that fills it belong together (a YAML in, an ``Engine`` out); the variable
geometry's schema and parameters are ``components.geometry``'s, only listed here.
"""
import hashlib
import math
import os
from typing import NamedTuple

import numpy as np

from vce_ros.engine import design_memo
from vce_ros.engine.components.bleed import BLEED_SCHEMA, bleed_params, cooled
from vce_ros.engine.components.geometry import GEOMETRY_LIMITS, GEOMETRY_SCHEMA, geometry_params
from vce_ros.engine.inputs import (InputError, Num, Range, Text, check_tree, clip, read_yaml,
                                    shown)
from vce_ros.engine.thermo import gas
from vce_ros.engine.thermo.atmosphere import (ALTITUDE_M, ISA_DEVIATION_K, MACH, flight_condition,
                                             ram_recovery)
from vce_ros.engine.components.combustor import burner_exit
from vce_ros.engine.health import health_from_doc, health_scales
from vce_ros.engine.thermo.gasdyn import flow_constant, lam_from_pi, pi_lam, q_lam
from vce_ros.engine.maps.tables import (CompressorMap, TurbineMap, compressor_lookup, pack_map,
                                        pack_maps, read_map, turbine_lookup)
from vce_ros.engine.components.mixer import mix_forward
from vce_ros.engine.components.nozzle import convergent_nozzle
from vce_ros.engine.vocabulary import COMPONENTS, P_STD_PA, T_STD_K, VOLUME_NAMES
from vce_ros.engine.resources import PACKAGE_ROOT, config_path

DEFAULT_ENGINE = config_path("engine", "vce_generic.yaml")
# the duct of the engine YAML's ``geometry`` that holds each volume
VOLUME_DUCTS = {"I_s": "fan_cdfs_duct", "I_d": "first_bypass", "II": "combustor_rear",
                "III": "hpt_lpt_duct", "IV": "lpt_mixer_duct", "V": "afterburner_rear"}
# fuel flow an engine file may name (design point, command limits) and a plant may command
# the engine document's groups the design cycle is computed from, in ``_cycle``'s order
DESIGN_GROUPS = ("design", "losses", "combustor", "shafts", "nozzle", "bleeds")
FUEL_FLOW_KG_S = Num(0.0, 20.0, "kg/s")
_RECOVERY = Num(0.5, 1.0)
_EFFICIENCY = Num(0.3, 1.0)
# what an engine YAML must hold (SI), checked by ``load_engine`` before any use
ENGINE_SCHEMA = {
    "design": {
        "altitude_m": ALTITUDE_M, "mach": MACH, "isa_deviation_k": ISA_DEVIATION_K,
        "fuel_flow_kg_s": Num(0.01, FUEL_FLOW_KG_S.high, "kg/s"),
        "fan_inlet_flow_kg_s": Num(1.0, 1000.0, "kg/s"),
        "second_bypass_fraction": Num(0.01, 0.9), "first_bypass_fraction": Num(0.01, 0.9),
        "pressure_ratio": {c: Num(1.01, 40.0) for c in ("fan", "cdfs", "hpc")},
        "efficiency": {c: _EFFICIENCY for c in COMPONENTS},
        "speed_rpm": {s: Num(100.0, 100000.0, "rpm") for s in ("low", "high")},
        "mixer_outer_mach": {m: Num(0.05, 0.95) for m in ("front_13", "rear_163")}},
    "losses": {k: _RECOVERY for k in (
        "inlet", "fan_cdfs_duct", "second_bypass", "first_bypass", "cdfs_hpc_duct",
        "combustor", "hpt_lpt_duct", "lpt_mixer_duct", "rear_bypass", "afterburner")},
    "combustor": {"efficiency": _EFFICIENCY, "fuel_temperature_k": Num(200.0, 600.0, "K")},
    "shafts": {"inertia_low_kg_m2": Num(0.001, 10000.0, "kg m^2"),
               "inertia_high_kg_m2": Num(0.001, 10000.0, "kg m^2"),
               "mech_efficiency_low": _RECOVERY, "mech_efficiency_high": _RECOVERY,
               "power_offtake_w": Num(0.0, 1e7, "W")},
    "bleeds": BLEED_SCHEMA,
    "nozzle": {"discharge_coefficient": _RECOVERY, "velocity_coefficient": _RECOVERY},
    "limits": {"fuel_flow_kg_s": Range(*FUEL_FLOW_KG_S),
               "nozzle_area_of_design": Range(0.1, 10.0),
               "lpt_guide_area_of_design": Range(0.1, 10.0), **GEOMETRY_LIMITS},
    "msv": {"rate_per_s": Num(0.001, 100.0, "1/s")},
    "variable_geometry": GEOMETRY_SCHEMA,
    "maps": {c: Text() for c in COMPONENTS},
    "geometry": {d: {"area_m2": Num(1e-4, 100.0, "m^2"), "length_m": Num(1e-3, 100.0, "m")}
                 for d in VOLUME_DUCTS.values()},
    "conventional_volumes_m3": {n: Num(1e-6, 1000.0, "m^3") for n in VOLUME_NAMES},
}


class EngineParams(NamedTuple):
    """Scalar engine constants (SI); passed as one tuple into the compiled model."""

    sigma_inlet: float
    sigma_fc: float
    sigma_sb: float
    sigma_1: float
    sigma_cs: float
    sigma_2: float
    sigma_3: float
    sigma_4: float
    sigma_rb: float
    sigma_5: float
    eta_c: float
    t_fuel: float
    j_low: float
    j_high: float
    eta_m_low: float
    eta_m_high: float
    offtake_w: float  # shaft power offtake from the high shaft (accessories, generator), W
    cd8: float
    cv8: float
    a13: float
    a224: float
    a15: float
    a6: float
    a163: float
    a65: float
    a8_design: float
    alt_design: float
    msv_rate: float
    n_low_design: float
    n_high_design: float
    # variable geometry (``components.geometry``): guide vane rad, 1/rad, 1/rad^2; areas m^2
    igv_design: float
    igv_single: float
    igv_per_speed: float
    igv_flow: float
    igv_pr: float
    igv_eta: float
    igv_low: float
    igv_high: float
    a224_single: float
    a163_single: float
    fvabi_per_speed: float
    # bleed and cooling flows (``components.bleed``): shares of the HPC exit flow W3
    f_bleed: float
    f_ngv: float
    f_rotor: float
    f_lpt_cool: float


class Design(NamedTuple):
    """Design-point operating state used as a starting guess and for normalisation."""

    pr: np.ndarray          # fan, cdfs, hpc, hpt, lpt total pressure ratios
    n_rpm: np.ndarray       # low, high
    w2: float               # kg/s
    w_core: float           # kg/s, HPC flow
    w_hpt: float            # kg/s
    w_nozzle: float         # kg/s
    p_low: float            # W, fan power
    p_high: float           # W, CDFS + HPC power
    thrust: float           # N
    fuel_flow: float        # kg/s
    stations: dict          # label -> (pt Pa, tt K, w kg/s)


class Engine(NamedTuple):
    """Everything the solvers need: parameters, maps, map scaling, design state."""

    name: str
    path: str
    sha256: str
    prm: EngineParams
    maps: tuple            # (fan, cdfs, hpc) CompressorMap, (hpt, lpt) TurbineMap
    packed_maps: np.ndarray  # the same, as the kernels read them (``tables.pack_maps``)
    scales: np.ndarray     # (5, 5): per component [s_wc, s_pr, s_eta, nc_design, speed_d]
    volumes: np.ndarray    # (6,) reference volumes (duct area x length), m^3, VOLUME_NAMES
    conventional_volumes: np.ndarray  # (6,) CLM_V's virtual volumes, m^3, VOLUME_NAMES
    limits: dict           # accepted command ranges (the YAML's ``limits``)
    design: Design
    new_scales: np.ndarray  # (5, 5) ``scales`` of the new engine (health 0)
    health: np.ndarray      # (5, 2) health deltas in ``scales`` (``health.HEALTH_KEYS``)

    @property
    def design_fuel_flow(self):
        """Design fuel flow, kg/s."""
        return self.design.fuel_flow


def _corrected(w, pt, tt):
    return w * math.sqrt(tt / T_STD_K) / (pt / P_STD_PA)


def _compressor_exit(tt_in, pr, eta):
    h_in = gas.h(tt_in, 0.0)
    h_out = h_in + (gas.h(gas.t_isentropic(tt_in, 0.0, pr), 0.0) - h_in) / eta
    return gas.t_from_h(h_out, 0.0, tt_in), h_out - h_in


def _turbine_for_power(tt_in, far, w, power, eta):
    """Expansion ratio and exit temperature that deliver ``power`` (W) at efficiency eta."""
    h_in = gas.h(tt_in, far)
    dh = power / w
    tt_out = gas.t_from_h(h_in - dh, far, tt_in)
    t_is = gas.t_from_h(h_in - dh / eta, far, tt_in)
    pr = math.exp((gas.phi(tt_in, far) - gas.phi(t_is, far)) / gas.gas_constant(far))
    return pr, tt_out


def _area_for_mach(w, pt, tt, far, mach):
    k, r = gas.gamma(tt, far), gas.gas_constant(far)
    lam = math.sqrt((k + 1.0) / 2.0 * mach * mach / (1.0 + (k - 1.0) / 2.0 * mach * mach))
    return w * math.sqrt(tt) / (flow_constant(k, r) * pt * q_lam(lam, k)), pt * pi_lam(lam, k)


def _area_for_static(w, pt, tt, far, ps):
    k, r = gas.gamma(tt, far), gas.gas_constant(far)
    if ps >= pt:
        raise InputError(f"design infeasible: mixer static pressure {ps:.0f} Pa is above the "
                         f"other stream's total pressure {pt:.0f} Pa; change the mixer Mach "
                         "numbers or the pressure ratios")
    lam = lam_from_pi(ps / pt, k)
    return w * math.sqrt(tt) / (flow_constant(k, r) * pt * q_lam(lam, k))


def _scale_compressor(cmap, w, pt, tt, pr, eta, n_rpm):
    wc_m, pr_m, eta_m, _ = compressor_lookup(pack_map(cmap), *cmap.design)
    nc = n_rpm / math.sqrt(tt / T_STD_K)
    return [_corrected(w, pt, tt) / wc_m, (pr - 1.0) / (pr_m - 1.0), eta / eta_m, nc,
            cmap.design[0]]


def _scale_turbine(tmap, w, pt, tt, pr, eta, n_rpm):
    wc_m, eta_m, _ = turbine_lookup(pack_map(tmap), *tmap.design)
    nc = n_rpm / math.sqrt(tt / T_STD_K)
    return [_corrected(w, pt, tt) / wc_m, (pr - 1.0) / (tmap.design[1] - 1.0), eta / eta_m,
            nc, tmap.design[0]]


def _cycle(d, loss, cmb, shafts, noz, blds):
    """Design-point cycle: station states, powers, areas (double-bypass, MSV open).

    The bleed and cooling flows (``blds``, the ``bleeds`` group) leave station 3 and the
    cooling air re-enters at 41, 43 and 5 (``components.bleed``).
    """
    p0, t0, pt0, tt0, v0 = flight_condition(d["altitude_m"], d["mach"], d["isa_deviation_k"])
    eff, prs = d["efficiency"], d["pressure_ratio"]
    st = {"0": (p0, t0, 0.0)}
    w2 = d["fan_inlet_flow_kg_s"]
    pt2, tt2 = pt0 * ram_recovery(d["mach"]) * loss["inlet"], tt0
    st["2"] = (pt2, tt2, w2)
    tt21, dh_fan = _compressor_exit(tt2, prs["fan"], eff["fan"])
    pt21 = pt2 * prs["fan"]
    w13 = d["second_bypass_fraction"] * w2
    w24 = w2 - w13
    st["21"] = (pt21, tt21, w2)
    pt22 = pt21 * loss["fan_cdfs_duct"]
    st["22"] = (pt22, tt21, w24)
    tt24, dh_cdfs = _compressor_exit(tt21, prs["cdfs"], eff["cdfs"])
    pt24 = pt22 * prs["cdfs"]
    st["24"] = (pt24, tt24, w24)
    w27 = d["first_bypass_fraction"] * w24
    w25 = w24 - w27
    pt25 = pt24 * loss["cdfs_hpc_duct"]
    st["25"] = (pt25, tt24, w25)
    tt3, dh_hpc = _compressor_exit(tt24, prs["hpc"], eff["hpc"])
    pt3 = pt25 * prs["hpc"]
    st["3"] = (pt3, tt3, w25)
    wf = d["fuel_flow_kg_s"]
    bleed = bleed_params({"bleeds": blds})
    w_air = w25 * (1.0 - sum(bleed.values()))
    tt4, far4 = burner_exit(w_air, tt3, wf, cmb["efficiency"], cmb["fuel_temperature_k"])
    pt4 = pt3 * loss["combustor"]
    st["4"] = (pt4, tt4, w_air + wf)
    w41, tt41, far41 = cooled(w_air + wf, tt4, far4, bleed["f_ngv"] * w25, tt3)
    st["41"] = (pt4, tt41, w41)
    p_fan, p_cdfs, p_hpc = w2 * dh_fan, w24 * dh_cdfs, w25 * dh_hpc
    pr_hpt, tt42 = _turbine_for_power(tt41, far41, w41, (p_cdfs + p_hpc
                                                         + shafts["power_offtake_w"])
                                      / shafts["mech_efficiency_high"], eff["hpt"])
    pt42 = pt4 / pr_hpt
    st["42"] = (pt42, tt42, w41)
    w43, tt43, far43 = cooled(w41, tt42, far41, bleed["f_rotor"] * w25, tt3)
    st["43"] = (pt42, tt43, w43)
    pt44 = pt42 * loss["hpt_lpt_duct"]
    st["44"] = (pt44, tt43, w43)
    pr_lpt, tt49 = _turbine_for_power(tt43, far43, w43, p_fan / shafts["mech_efficiency_low"],
                                      eff["lpt"])
    pt5 = pt44 / pr_lpt
    st["49"] = (pt5, tt49, w43)
    w5, tt5, far5 = cooled(w43, tt49, far43, bleed["f_lpt_cool"] * w25, tt3)
    st["5"] = (pt5, tt5, w5)
    pt6 = pt5 * loss["lpt_mixer_duct"]
    st["6"] = (pt6, tt5, w5)
    # front mixer: outer stream 13 at its design Mach, inner 224 at the same static pressure
    pt13, pt224 = pt21 * loss["second_bypass"], pt24 * loss["first_bypass"]
    st["13"], st["27"] = (pt13, tt21, w13), (pt24, tt24, w27)
    st["224"] = (pt224, tt24, w27)
    a13, ps_front = _area_for_mach(w13, pt13, tt21, 0.0, d["mixer_outer_mach"]["front_13"])
    a224 = _area_for_static(w27, pt224, tt24, 0.0, ps_front)
    a15 = a13 + a224
    pt15, tt15, _ = mix_forward(w13, pt13, tt21, 0.0, a13, w27, pt224, tt24, 0.0, a224, a15)
    w15 = w13 + w27
    st["15"] = (pt15, tt15, w15)
    pt163 = pt15 * loss["rear_bypass"]
    st["16"], st["163"] = (pt15, tt15, w15), (pt163, tt15, w15)
    a163, ps_rear = _area_for_mach(w15, pt163, tt15, 0.0, d["mixer_outer_mach"]["rear_163"])
    a6 = _area_for_static(w5, pt6, tt5, far5, ps_rear)
    a65 = a6 + a163
    pt65, tt65, far65 = mix_forward(w15, pt163, tt15, 0.0, a163, w5, pt6, tt5, far5, a6, a65)
    w7 = w15 + w5
    st["65"] = (pt65, tt65, w7)
    pt7 = pt65 * loss["afterburner"]
    st["7"] = (pt7, tt65, w7)
    w_unit, _, _, _ = convergent_nozzle(pt7, tt65, far65, 1.0, p0, noz["discharge_coefficient"],
                                        noz["velocity_coefficient"])
    a8 = w7 / w_unit
    _, fg, p8, _ = convergent_nozzle(pt7, tt65, far65, a8, p0, noz["discharge_coefficient"],
                                     noz["velocity_coefficient"])
    st["8"] = (pt7, tt65, w7)
    areas = dict(a13=a13, a224=a224, a15=a15, a6=a6, a163=a163, a65=a65, a8=a8)
    return dict(st=st, areas=areas, pr=[prs["fan"], prs["cdfs"], prs["hpc"], pr_hpt, pr_lpt],
                powers=(p_fan, p_cdfs + p_hpc), thrust=fg - w2 * v0, w41=w41, w25=w25)


def portable_path(path):
    """A path fit for a run file: no absolute path of the recording machine.

    Relative to the package's root when inside it, else the bare file name (the sha256
    beside it identifies the file).
    """
    path = os.path.abspath(path)
    if os.path.commonpath([PACKAGE_ROOT, path]) == PACKAGE_ROOT:
        return os.path.relpath(path, PACKAGE_ROOT)
    return os.path.basename(path)


def duct_volume(duct):
    """Gas volume (m^3) of a duct given as ``{area_m2: flow area, length_m: length}``."""
    return float(duct["area_m2"]) * float(duct["length_m"])


def reference_volumes(engine, labels, conventional=False):
    """The engine's reference volumes (m^3) for the given labels, in that order.

    Geometric (duct area x length) unless ``conventional``: then CLM_V's virtual volumes.
    """
    table = engine.conventional_volumes if conventional else engine.volumes
    return np.array([table[VOLUME_NAMES.index(n)] for n in labels])


def _file_sha256(path):
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


def _read_map(path, name, map_path):
    """``read_map`` of component ``name``'s map; its InputError names the engine file too."""
    try:
        return read_map(map_path)
    except InputError as exc:
        raise InputError(f"{path}: maps.{name}: {exc}") from None


def _design_cycle(path, doc):
    """``_cycle`` of a checked document; InputError if its figures have no design point."""
    try:
        cyc = _cycle(*(doc[group] for group in DESIGN_GROUPS))
    except (ArithmeticError, ValueError) as exc:  # a figure outside what the cycle can take
        raise InputError(f"{path}: no design point at these figures ({exc})") from None
    numbers = [v for st in cyc["st"].values() for v in st] + list(cyc["areas"].values()) \
        + list(cyc["pr"]) + list(cyc["powers"]) + [cyc["thrust"]]
    if not all(math.isfinite(v) for v in numbers) or min(cyc["areas"].values()) <= 0.0:
        raise InputError(f"{path}: no design point at these figures (a station state or "
                         "area is not finite and positive)")
    return cyc


def _map_scales(path, maps, cyc, d):
    """(5, 5) map scaling at the design point; InputError if a map cannot be scaled there."""
    st, eff = cyc["st"], d["efficiency"]
    n_l, n_h = d["speed_rpm"]["low"], d["speed_rpm"]["high"]
    try:
        scales = np.array([
            _scale_compressor(maps[0], st["2"][2], st["2"][0], st["2"][1], cyc["pr"][0],
                              eff["fan"], n_l),
            _scale_compressor(maps[1], st["22"][2], st["22"][0], st["22"][1], cyc["pr"][1],
                              eff["cdfs"], n_h),
            _scale_compressor(maps[2], st["25"][2], st["25"][0], st["25"][1], cyc["pr"][2],
                              eff["hpc"], n_h),
            _scale_turbine(maps[3], st["41"][2], st["41"][0], st["41"][1], cyc["pr"][3],
                           eff["hpt"], n_h),
            _scale_turbine(maps[4], st["44"][2], st["44"][0], st["44"][1], cyc["pr"][4],
                           eff["lpt"], n_l),
        ], dtype=np.float64)
    except ArithmeticError as exc:
        raise InputError(f"{path}: the maps cannot be scaled to the design point ({exc})") \
            from None
    if not np.all(np.isfinite(scales)) or not np.all(scales > 0.0):
        raise InputError(f"{path}: the maps cannot be scaled to the design point (a scale "
                         "is not finite and positive)")
    return scales


def _design_point(path, doc, maps, map_paths):
    """(design cycle, map scales) of a checked engine document, through ``design_memo``."""
    memo_key = design_memo.key({g: doc[g] for g in DESIGN_GROUPS}, map_paths)
    known = design_memo.recall(memo_key)
    if known is not None:
        return known
    cyc = _design_cycle(clip(path), doc)
    scales = _map_scales(clip(path), maps, cyc, doc["design"])
    design_memo.keep(memo_key, cyc, scales)
    return cyc, scales


def load_engine(path=None):
    """Read an engine YAML file, compute its design point and scale its maps.

    The shared loader of engine files: InputError (one line) for anything it cannot use.
    """
    path = os.path.abspath(path or DEFAULT_ENGINE)
    doc = check_tree(read_yaml(path, "engine YAML"), ENGINE_SCHEMA, clip(path))
    if not isinstance(doc.get("name", ""), str):
        raise InputError(f"{clip(path)}: name {shown(doc['name'])} is not a text")
    base = os.path.dirname(path)
    map_paths = [os.path.join(base, doc["maps"][n]) for n in COMPONENTS]
    maps = tuple(_read_map(clip(path), n, p) for n, p in zip(COMPONENTS, map_paths))
    for n, m, kind in zip(COMPONENTS, maps, (CompressorMap,) * 3 + (TurbineMap,) * 2):
        if not isinstance(m, kind):
            raise InputError(f"{clip(path)}: maps.{n} {shown(doc['maps'][n])} is not a "
                             f"{'compressor' if kind is CompressorMap else 'turbine'} map")
    d, loss, cmb, shafts, noz = (doc["design"], doc["losses"], doc["combustor"],
                                 doc["shafts"], doc["nozzle"])
    cyc, scales = _design_point(path, doc, maps, map_paths)
    st = cyc["st"]
    n_l, n_h = d["speed_rpm"]["low"], d["speed_rpm"]["high"]
    health = health_from_doc(doc.get("health"), f"{clip(path)}: health")
    a = cyc["areas"]
    prm = EngineParams(
        sigma_inlet=loss["inlet"], sigma_fc=loss["fan_cdfs_duct"], sigma_sb=loss["second_bypass"],
        sigma_1=loss["first_bypass"], sigma_cs=loss["cdfs_hpc_duct"], sigma_2=loss["combustor"],
        sigma_3=loss["hpt_lpt_duct"], sigma_4=loss["lpt_mixer_duct"],
        sigma_rb=loss["rear_bypass"], sigma_5=loss["afterburner"],
        eta_c=cmb["efficiency"], t_fuel=cmb["fuel_temperature_k"],
        j_low=shafts["inertia_low_kg_m2"], j_high=shafts["inertia_high_kg_m2"],
        eta_m_low=shafts["mech_efficiency_low"], eta_m_high=shafts["mech_efficiency_high"],
        offtake_w=shafts["power_offtake_w"],
        cd8=noz["discharge_coefficient"], cv8=noz["velocity_coefficient"],
        a13=a["a13"], a224=a["a224"], a15=a["a15"], a6=a["a6"], a163=a["a163"], a65=a["a65"],
        a8_design=a["a8"], alt_design=1.0, msv_rate=doc["msv"]["rate_per_s"],
        n_low_design=n_l, n_high_design=n_h, **geometry_params(doc, a), **bleed_params(doc))
    prm = EngineParams(*[float(v) for v in prm])
    design = Design(pr=np.array(cyc["pr"], dtype=np.float64),
                    n_rpm=np.array([n_l, n_h], dtype=np.float64), w2=st["2"][2],
                    w_core=cyc["w25"], w_hpt=cyc["w41"], w_nozzle=st["7"][2],
                    p_low=cyc["powers"][0], p_high=cyc["powers"][1], thrust=cyc["thrust"],
                    fuel_flow=d["fuel_flow_kg_s"],
                    stations=st)
    volumes = np.array([duct_volume(doc["geometry"][VOLUME_DUCTS[n]]) for n in VOLUME_NAMES],
                       dtype=np.float64)
    return Engine(name=doc.get("name", os.path.basename(path)), path=path,
                  sha256=_file_sha256(path), prm=prm, maps=maps, packed_maps=pack_maps(maps),
                  scales=health_scales(scales, health),
                  volumes=volumes,
                  conventional_volumes=np.array([doc["conventional_volumes_m3"][n]
                                                 for n in VOLUME_NAMES]),
                  limits=dict(doc["limits"]), design=design, new_scales=scales, health=health)
