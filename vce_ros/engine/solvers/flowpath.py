"""The flow path shared by the three solvers: stations, sections and engine performance.

Station table ``st`` (rows by label, see ``STATIONS``; columns ``PT`` Pa, ``TT`` K, ``W``
kg/s, ``FAR`` fuel-air ratio, ``PS`` Pa static where computed) and auxiliary array ``ax``
(powers, surge margins, off-map flags, thrust, ... indexed by the ``A_*`` constants) are
filled in place by the compiled sections below. The solvers (``nr``, ``volumetric``) only
differ in where the pressure ratios and the turbine/nozzle inlet states come from.
"""
import math
from typing import NamedTuple

import numpy as np

from vce_ros.engine.components.afterburner import (afterburner_exit, hot_recovery,
                                                   reheat_heat, throat_schedule)
from vce_ros.engine.components.bleed import burner_air, cooled, offtake_flows
from vce_ros.engine.components.combustor import burner_exit
from vce_ros.engine.components.geometry import (NO_IGV, fvabi_area, igv_angle, igv_factors,
                                                 rvabi_area)
from vce_ros.engine.components.mixer import mixed_stagnation, stream_static
from vce_ros.engine.components.nozzle import cd_nozzle
from vce_ros.engine.components.turbomachine import Scale, compressor, turbine
from vce_ros.engine.jit import njit
from vce_ros.engine.solvers.status import NON_FINITE, OK
from vce_ros.engine.vocabulary import P_STD_PA, T_STD_K, Component

# rows of maps and scales, as plain ints: a tuple of maps (mixed types) takes literal indices
FAN, CDFS, HPC, HPT, LPT = (int(c) for c in Component)

# the last three: where the turbine cooling air re-enters (``components.bleed``): 41 HPT rotor
# inlet (combustor gas and NGV cooling), 43 behind the HPT rotor with its cooling, 49 the LPT
# rotor exit (5: with the LPT cooling)
STATIONS = ("0", "2", "21", "22", "24", "25", "27", "13", "224", "3", "4", "42", "44", "5",
            "6", "15", "163", "65", "7", "8", "41", "43", "49")
(S0, S2, S21, S22, S24, S25, S27, S13, S224, S3, S4, S42, S44, S5, S6, S15, S163, S65, S7,
 S8, S41, S43, S49) = range(len(STATIONS))
PT, TT, W, FAR, PS = range(5)
N_COLS = 5

AUX = ("p_fan", "p_cdfs", "p_hpc", "p_hpt", "p_lpt", "sm_fan", "sm_cdfs", "sm_hpc",
       "off_fan", "off_cdfs", "off_hpc", "off_hpt", "off_lpt", "thrust_gross", "thrust_net",
       "choked", "w_nozzle", "beta_fan", "beta_cdfs", "beta_hpc", "pr_fan", "pr_cdfs",
       "pr_hpc", "pr_hpt", "pr_lpt", "fuel_flow", "sfc", "nl", "nh", "dnl_dt", "dnh_dt",
       "msv", "mixer_ok", "v0", "p0", "t_is_fan", "t_is_cdfs", "t_is_hpc", "t_is_hpt",
       "t_is_lpt", "fuel_flow_ab", "nozzle_throat", "flame", "igv_cdfs", "a_fvabi", "a_rvabi",
       "w_bleed", "w_ngv_cooling", "w_rotor_cooling", "w_lpt_cooling")
(A_PFAN, A_PCDFS, A_PHPC, A_PHPT, A_PLPT, A_SMFAN, A_SMCDFS, A_SMHPC, A_OFFFAN, A_OFFCDFS,
 A_OFFHPC, A_OFFHPT, A_OFFLPT, A_FG, A_FN, A_CHOKED, A_WNOZ, A_BFAN, A_BCDFS, A_BHPC,
 A_PRFAN, A_PRCDFS, A_PRHPC, A_PRHPT, A_PRLPT, A_WF, A_SFC, A_NL, A_NH, A_DNL, A_DNH, A_MSV,
 A_MIXOK, A_V0, A_P0, A_TISFAN, A_TISCDFS, A_TISHPC, A_TISHPT, A_TISLPT, A_WFAB, A_A8,
 A_FLAME, A_IGV, A_FVABI, A_RVABI, A_WBLEED, A_WNGV, A_WROTOR, A_WLPTC) = range(len(AUX))
N_AUX = len(AUX)

# ambient array (engine.flight.ambient_array): p0 Pa, t0 K, pt0 Pa (free-stream total after
# the inlet shocks), tt0 K, v0 m/s
AMB_P0, AMB_T0, AMB_PT0, AMB_TT0, AMB_V0 = range(5)
# input array: fuel flow kg/s, A8 m^2 (the dry throat, ``throat_schedule`` opens it with
# reheat), ALT m^2, MSV target opening (1 open, 0 closed), afterburner fuel flow kg/s, nozzle
# exit-to-throat area ratio A9/A8 (1: convergent)
U_WF, U_A8, U_ALT, U_MSV, U_WFAB, U_A9R = range(6)
# variable geometry (NaN: its default schedule, ``components.geometry``): CDFS guide vane
# angle rad, FVABI (first-bypass) and RVABI (rear-mixer bypass) inlet areas m^2
U_IGV, U_FVABI, U_RVABI = range(U_A9R + 1, U_A9R + 4)
N_U = U_RVABI + 1



class Model(NamedTuple):
    """The fixed inputs of the compiled kernels: the engine at its flight condition."""

    prm: tuple         # scalar parameters (``definition.Engine.prm``; SI)
    maps: np.ndarray   # the component maps packed (``tables.pack_maps``), rows ``Component``
    sc: np.ndarray     # the maps' scaling onto the engine, rows ``Component``, ``Scale``
    nrm: np.ndarray    # design flows (kg/s) and shaft powers (W) that scale NR residuals


def new_tables():
    """Fresh station table and auxiliary array."""
    return np.zeros((len(STATIONS), N_COLS)), np.zeros(N_AUX)


@njit(cache=True, error_model="numpy")
def set_station(st, i, pt, tt, w, far):
    """Write one station's total pressure, total temperature, flow and fuel-air ratio."""
    st[i, PT] = pt
    st[i, TT] = tt
    st[i, W] = w
    st[i, FAR] = far


@njit(cache=True, error_model="numpy")
def variable_geometry(prm, sc, u, msv, nl, tt2, nh, tt22, ax):
    """The CDFS guide vane angle (rad), FVABI and RVABI areas (m^2) into ``ax``.

    Commanded in ``u`` or scheduled on the MSV opening and the corrected speeds of the fan
    (nL rpm, inlet tt2 K) and the CDFS (nH, tt22); returns the CDFS map's guide vane factors.
    """
    nc_cdfs = nh / math.sqrt(tt22 / T_STD_K) / sc[CDFS, Scale.NC_DESIGN]
    nc_fan = nl / math.sqrt(tt2 / T_STD_K) / sc[FAN, Scale.NC_DESIGN]
    ax[A_IGV] = igv_angle(prm, msv, u[U_IGV], nc_cdfs)
    ax[A_FVABI] = fvabi_area(prm, msv, msv * prm.a13, u[U_FVABI], nc_fan)
    ax[A_RVABI] = rvabi_area(prm, msv, u[U_RVABI])
    return igv_factors(prm, ax[A_IGV])


@njit(cache=True, error_model="numpy")
def compression(model, amb, u, msv, nl, nh, pr_fan, pr_cdfs, pr_hpc, tt22, st, ax):
    """Inlet, fan, fan-CDFS duct, CDFS, first-bypass split and HPC at the given ratios.

    ``tt22`` is the CDFS inlet total temperature (K) when a volume sits in the fan-CDFS
    duct; 0 means the fan exit temperature. The variable geometry (``variable_geometry``)
    goes into ``ax`` first.
    Fills stations 0, 2, 21, 22, 24, 25, 27 (first bypass entry), 3; W of 13 is the flow
    the fan delivers beyond the CDFS (second bypass or, with the MSV shut, the imbalance);
    the bleed and cooling flows taken from W3 go into ``ax``.
    """
    prm, maps, sc = model.prm, model.maps, model.sc
    st[S0, PT] = amb[AMB_P0]
    st[S0, TT] = amb[AMB_T0]
    pt2, tt2 = amb[AMB_PT0] * prm.sigma_inlet, amb[AMB_TT0]
    w2, tt21, p_fan, sm, off, beta, ax[A_TISFAN] = compressor(maps[FAN], sc[FAN], pt2, tt2, 0.0,
                                                              nl, pr_fan, ax[A_TISFAN], NO_IGV)
    set_station(st, S2, pt2, tt2, w2, 0.0)
    set_station(st, S21, pt2 * pr_fan, tt21, w2, 0.0)
    ax[A_PFAN], ax[A_SMFAN], ax[A_OFFFAN], ax[A_BFAN] = p_fan, sm, off, beta
    pt22 = st[S21, PT] * prm.sigma_fc
    if tt22 <= 0.0:
        tt22 = tt21
    igv = variable_geometry(prm, sc, u, msv, nl, tt2, nh, tt22, ax)
    w24, tt24, p_cdfs, sm, off, beta, ax[A_TISCDFS] = compressor(
        maps[CDFS], sc[CDFS], pt22, tt22, 0.0, nh, pr_cdfs, ax[A_TISCDFS], igv)
    set_station(st, S22, pt22, tt22, w24, 0.0)
    set_station(st, S24, pt22 * pr_cdfs, tt24, w24, 0.0)
    ax[A_PCDFS], ax[A_SMCDFS], ax[A_OFFCDFS], ax[A_BCDFS] = p_cdfs, sm, off, beta
    pt25 = st[S24, PT] * prm.sigma_cs
    w25, tt3, p_hpc, sm, off, beta, ax[A_TISHPC] = compressor(maps[HPC], sc[HPC], pt25, tt24, 0.0,
                                                               nh, pr_hpc, ax[A_TISHPC], NO_IGV)
    set_station(st, S25, pt25, tt24, w25, 0.0)
    set_station(st, S3, pt25 * pr_hpc, tt3, w25, 0.0)
    set_station(st, S27, st[S24, PT], tt24, w24 - w25, 0.0)
    st[S13, W] = w2 - w24
    ax[A_WBLEED], ax[A_WNGV], ax[A_WROTOR], ax[A_WLPTC] = offtake_flows(prm, w25)
    ax[A_PHPC], ax[A_SMHPC], ax[A_OFFHPC], ax[A_BHPC] = p_hpc, sm, off, beta
    ax[A_PRFAN], ax[A_PRCDFS], ax[A_PRHPC] = pr_fan, pr_cdfs, pr_hpc
    ax[A_NL], ax[A_NH] = nl, nh


@njit(cache=True, error_model="numpy")
def burner(prm, wf, st):
    """Main combustor: station 4 from station 3 and fuel flow wf (kg/s).

    It burns wf in W3's burner air (``bleed.burner_air``) at ``Pt3 sigma2``; the volumetric
    models take this as the quasi-steady burner exit at volume II's pressure.
    """
    w_air = burner_air(prm, st[S3, W])
    tt4, far4 = burner_exit(w_air, st[S3, TT], wf, prm.eta_c, prm.t_fuel)
    set_station(st, S4, st[S3, PT] * prm.sigma_2, tt4, w_air + wf, far4)


@njit(cache=True, error_model="numpy")
def combustion(prm, wf, st):
    """NR and steady form: the combustor (``burner``), then the NGV cooling mixed in (41)."""
    burner(prm, wf, st)
    w41, tt41, far41 = cooled(st[S4, W], st[S4, TT], st[S4, FAR], prm.f_ngv * st[S3, W],
                              st[S3, TT])
    set_station(st, S41, st[S4, PT], tt41, w41, far41)


@njit(cache=True, error_model="numpy")
def hp_turbine(model, nh, pt41, tt41, far41, pr_hpt, st, ax):
    """HPT at expansion ratio pr_hpt from the given rotor inlet state (41).

    Fills 42 (rotor exit) and 43 (with the rotor cooling from station 3); returns the flow.
    """
    w, tt42, p, off, ax[A_TISHPT] = turbine(model.maps[HPT], model.sc[HPT], pt41, tt41, far41,
                                            nh, pr_hpt, 1.0, ax[A_TISHPT])
    set_station(st, S42, pt41 / pr_hpt, tt42, w, far41)
    w43, tt43, far43 = cooled(w, tt42, far41, ax[A_WROTOR], st[S3, TT])
    set_station(st, S43, st[S42, PT], tt43, w43, far43)
    ax[A_PHPT], ax[A_OFFHPT], ax[A_PRHPT] = p, off, pr_hpt
    return w


@njit(cache=True, error_model="numpy")
def hpt_from_volume(model, wf, nh, p41, tt41, far41, pr_hpt, st, ax):
    """Volumetric form: HPT from volume II's state (41, combustor gas and NGV cooling).

    Station 4 is the quasi-steady burner exit at that pressure (``burner``); 41 gets the
    volume's state and the HPT's flow, which the function returns (kg/s).
    """
    burner(model.prm, wf, st)
    w = hp_turbine(model, nh, p41, tt41, far41, pr_hpt, st, ax)
    set_station(st, S41, p41, tt41, w, far41)
    return w


@njit(cache=True, error_model="numpy")
def lp_turbine(model, nl, pt44, tt44, far, pr_lpt, alt, st, ax):
    """LPT at expansion ratio pr_lpt, flow capacity scaled by ALT; returns the flow.

    Fills 49 (rotor exit) and 5 (with the LPT cooling from station 3).
    """
    w, tt49, p, off, ax[A_TISLPT] = turbine(model.maps[LPT], model.sc[LPT], pt44, tt44, far, nl,
                                            pr_lpt, alt / model.prm.alt_design, ax[A_TISLPT])
    set_station(st, S49, pt44 / pr_lpt, tt49, w, far)
    w5, tt5, far5 = cooled(w, tt49, far, ax[A_WLPTC], st[S3, TT])
    set_station(st, S5, st[S49, PT], tt5, w5, far5)
    ax[A_PLPT], ax[A_OFFLPT], ax[A_PRLPT] = p, off, pr_lpt
    return w


@njit(cache=True, error_model="numpy")
def afterburner(prm, u, st, ax):
    """Station 7 from station 65 and the afterburner fuel (NR and steady form)."""
    pt7, tt7, w7, far7, ax[A_FLAME] = afterburner_exit(u[U_WFAB], prm.sigma_5, prm.t_fuel,
                                                       st[S65, PT], st[S65, TT], st[S65, W],
                                                       st[S65, FAR])
    set_station(st, S7, pt7, tt7, w7, far7)


@njit(cache=True, error_model="numpy")
def reheat_volume(prm, u, pt7, tt7, st, ax):
    """Station 7 at volume V's state (Pa, K); returns the afterburner heat (W) and far7.

    The volumetric form: the afterburner fuel's heat and mass go into volume V (67 -> 7),
    fed by stream 65 (st).
    """
    q, far7 = 0.0, st[S65, FAR]
    ax[A_FLAME] = 0.0
    if u[U_WFAB] > 0.0:
        q, far7, ax[A_FLAME] = reheat_heat(u[U_WFAB], st[S65, W], st[S65, FAR], st[S65, PT],
                                           prm.t_fuel)
    set_station(st, S7, pt7, tt7, st[S65, W] + u[U_WFAB], far7)
    return q, far7


@njit(cache=True, error_model="numpy")
def reheat_pt65(prm, u, pt7, tt7, w15, tt15, w6, tt6, far6):
    """Pt65 (Pa) behind volume V's pressure pt7 through the afterburner's losses.

    ``pt7 / sigma5`` dry; lit, also the fundamental heat-addition loss at Tt7 / Tt65 with
    Tt65 the mixed temperature of the rear mixer's inflows (w15 at tt15, w6 at tt6, far6).
    """
    if u[U_WFAB] <= 0.0:
        return pt7 / prm.sigma_5
    tt65, _ = mixed_stagnation(w15, tt15, 0.0, w6, tt6, far6)
    return pt7 / (prm.sigma_5 * hot_recovery(tt7, tt65))


@njit(cache=True, error_model="numpy")
def nozzle_and_performance(prm, amb, u, pt7, tt7, far7, st, ax):
    """Nozzle flow and thrust at the given station-7 state; net thrust and SFC.

    The throat is the commanded A8 opened by ``throat_schedule`` with reheat (station 65
    in st); SFC is on the total fuel (main and afterburner).
    """
    wf_ab = u[U_WFAB]
    a8 = u[U_A8] * throat_schedule(wf_ab, st[S65, TT], st[S65, W], st[S65, FAR], tt7, far7)
    w, fg, p8, choked = cd_nozzle(pt7, tt7, far7, a8, u[U_A9R], amb[AMB_P0], prm.cd8,
                                  prm.cv8)
    set_station(st, S8, pt7, tt7, w, far7)
    st[S8, PS] = p8
    fn = fg - st[S2, W] * amb[AMB_V0]
    ax[A_FG], ax[A_FN], ax[A_CHOKED], ax[A_WNOZ] = fg, fn, choked, w
    ax[A_WF], ax[A_WFAB], ax[A_A8] = u[U_WF], wf_ab, a8
    ax[A_SFC] = 3600.0 * (u[U_WF] + wf_ab) / fn if fn > 1.0 else 0.0
    ax[A_V0], ax[A_P0] = amb[AMB_V0], amb[AMB_P0]
    return w


@njit(cache=True, error_model="numpy")
def fvabi_areas(prm, msv, ax):
    """Front mixer inlet areas (m^2) of the second-bypass and first-bypass streams.

    The MSV opening ``msv`` scales the second-bypass inlet; the forward VABI's area is the
    one ``variable_geometry`` put in ``ax`` (with the MSV open and not commanded, the area
    the second bypass leaves of ``a15``); the rest of ``a15`` is a base (``mixer``).
    """
    return msv * prm.a13, ax[A_FVABI]


@njit(cache=True, error_model="numpy")
def rear_mixer_areas(prm, ax):
    """Rear mixer inlet areas (m^2) of the bypass (163) and core (6) streams.

    The RVABI is the splitter: the bypass has its area (in ``ax``), the core the rest of
    the design pair (the exit area ``a65`` is fixed).
    """
    return ax[A_RVABI], prm.a6 + (prm.a163 - ax[A_RVABI])


@njit(cache=True, error_model="numpy")
def mixer_statics(prm, msv, st, ax):
    """Static pressures of the four mixer inlets 13, 224, 6, 163 (Pa) from their states."""
    a13, a224 = fvabi_areas(prm, msv, ax)
    st[S13, PS] = stream_static(st[S13, W], st[S13, PT], st[S13, TT], 0.0, a13)
    st[S224, PS] = stream_static(st[S224, W], st[S224, PT], st[S224, TT], 0.0, a224)
    a163, a6 = rear_mixer_areas(prm, ax)
    st[S6, PS] = stream_static(st[S6, W], st[S6, PT], st[S6, TT], st[S6, FAR], a6)
    st[S163, PS] = stream_static(st[S163, W], st[S163, PT], st[S163, TT], 0.0, a163)
    if st[S13, W] <= 0.0 or msv <= 0.0:
        st[S13, PS] = st[S224, PS]


@njit(cache=True, error_model="numpy")
def shaft_powers(prm, ax):
    """Net shaft powers (W): eta_m P_turbine - sum P_compressors, low and high shaft.

    The high shaft also drives the power offtake ``prm.offtake_w`` (W).
    """
    net_low = prm.eta_m_low * ax[A_PLPT] - ax[A_PFAN]
    net_high = prm.eta_m_high * ax[A_PHPT] - ax[A_PCDFS] - ax[A_PHPC] - prm.offtake_w
    return net_low, net_high


TRACE = ("t_s", "fuel_flow_kg_s", "nozzle_area_m2", "lpt_guide_area_m2", "msv_opening",
         "nl_rpm", "nh_rpm", "w2_kg_s", "pt3_pa", "tt4_k", "pt6_pa", "thrust_n",
         "sfc_kg_per_n_h", "ps13_pa", "ps224_pa", "ps163_pa", "ps6_pa", "wc_fan_kg_s", "pr_fan",
         "wc_cdfs_kg_s", "pr_cdfs", "wc_hpc_kg_s", "pr_hpc", "wc_hpt_kg_s", "pr_hpt",
         "wc_lpt_kg_s", "pr_lpt", "sm_fan", "sm_cdfs", "sm_hpc", "status", "residual",
         "afterburner_fuel_kg_s", "tt7_k", "nozzle_throat_m2", "nozzle_exit_ratio")
N_TRACE = len(TRACE)
TRACE_COLUMN = {name: j for j, name in enumerate(TRACE)}  # a signal's column
I_STATUS = TRACE.index("status")  # the outputs are the columns before it (and the reheat
# columns after the residual, appended)
_INLETS = (S2, S22, S25, S41, S44)


@njit(cache=True, error_model="numpy")
def corrected_flow(st, i):
    """Corrected flow w sqrt(tt/T_STD_K)/(pt/P_STD_PA) at station i, kg/s."""
    return st[i, W] * np.sqrt(st[i, TT] / T_STD_K) / (st[i, PT] / P_STD_PA)


@njit(cache=True, error_model="numpy", inline="always")
def _finite(row, n):
    """True when row[:n] is all finite (no allocation)."""
    for j in range(n):
        if not math.isfinite(row[j]):
            return False
    return True


@njit(cache=True, error_model="numpy")
def trace_into(t, u, st, ax, status, residual, row):
    """Fill one row of the TRACE signals (SI) from the station table and aux array.

    Returns the step's status as traced: a step that went through but left an output
    non-finite (a station the state does not hold) is ``NON_FINITE``, so no row marked
    good carries a NaN.
    """
    row[0], row[1], row[2], row[3], row[4] = t, u[U_WF], u[U_A8], u[U_ALT], ax[A_MSV]
    row[5], row[6], row[7], row[8] = ax[A_NL], ax[A_NH], st[S2, W], st[S3, PT]
    row[9], row[10], row[11], row[12] = st[S4, TT], st[S6, PT], ax[A_FN], ax[A_SFC]
    row[13], row[14], row[15], row[16] = st[S13, PS], st[S224, PS], st[S163, PS], st[S6, PS]
    for j in range(5):
        row[17 + 2 * j] = corrected_flow(st, _INLETS[j])
        row[18 + 2 * j] = ax[A_PRFAN + j]
    row[27], row[28], row[29] = ax[A_SMFAN], ax[A_SMCDFS], ax[A_SMHPC]
    if status == OK and not _finite(row, I_STATUS):
        status = NON_FINITE
    row[I_STATUS], row[I_STATUS + 1] = status, residual
    row[I_STATUS + 2], row[I_STATUS + 3] = u[U_WFAB], st[S7, TT]
    row[I_STATUS + 4], row[I_STATUS + 5] = ax[A_A8], u[U_A9R]
    return status
