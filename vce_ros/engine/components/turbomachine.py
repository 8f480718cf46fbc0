"""Compressor and turbine stages: map look-up, scaling to the engine, exit state and power.

A component's scaling array ``sc`` holds ``[s_wc, s_pr, s_eta, nc_design, map_speed_design]``:
``PR = s_pr (PR_map - 1) + 1``, ``Wc = s_wc Wc_map``, ``eta = s_eta eta_map``, and the map
speed is ``map_speed_design * nc / nc_design`` with ``nc = n / sqrt(tt_in / T_STD_K)`` (rpm).
Corrected flow is ``w sqrt(tt/T_STD_K) / (pt/P_STD_PA)`` (kg/s). ``cmap`` / ``tmap``: the
component's map packed into one array (``maps.tables.pack_map``).
"""
import math
from enum import IntEnum

from vce_ros.engine.jit import njit
from vce_ros.engine.thermo import gas
from vce_ros.engine.maps.tables import (compressor_lookup, compressor_on_line, surge_margin,
                                        turbine_lookup)
from vce_ros.engine.vocabulary import P_STD_PA, T_STD_K



class Scale(IntEnum):
    """Columns of a component's map scaling ``sc`` (its row of ``Engine.scales``)."""

    WC = 0                # s_wc
    PR = 1                # s_pr
    ETA = 2               # s_eta
    NC_DESIGN = 3         # corrected speed at design, rpm
    MAP_SPEED_DESIGN = 4  # the map speed scaled onto the design point


END_SLOPE_DBETA = 0.02  # beta span over which the end slopes of a speed line are taken


@njit(cache=True, error_model="numpy")
def map_speed(sc, n_rpm, tt_in):
    """Relative corrected speed in map coordinates."""
    return sc[Scale.MAP_SPEED_DESIGN] * n_rpm / math.sqrt(tt_in / T_STD_K) / sc[Scale.NC_DESIGN]


@njit(cache=True, error_model="numpy")
def past_surge_flow(cmap, nc, wc_surge, pr_surge, pr_map):
    """Map corrected flow beyond the surge end of a speed line, at map ratio pr_map.

    The speed line is continued with its slope at the surge end, bent exponentially so
    that the flow stays positive (the unstable branch a steady map cannot show): flow keeps
    falling as the ratio rises, so the matching stays well posed even deep in surge; the
    point is flagged off-map and its surge margin is negative, so the record reports surge.
    """
    wc_b, pr_b, _, _ = compressor_lookup(cmap, nc, 1.0 - END_SLOPE_DBETA)
    slope = (wc_surge - wc_b) / (pr_surge - pr_b) if pr_surge > pr_b else 0.0
    return wc_surge * math.exp(min(slope, -0.05 * wc_surge) * (pr_map - pr_surge) / wc_surge)


@njit(cache=True, error_model="numpy")
def past_choke_flow(cmap, nc, wc_choke, pr_choke, pr_map):
    """Map corrected flow below the choke end of a speed line, at map ratio pr_map.

    A stage driven past choke (the CDFS when the HP spool slows faster than the fan in a
    fuel cut) throttles the flow: its total-pressure ratio falls below the map's lowest,
    down to and below 1, while the flow hardly rises. The speed line is continued with its
    slope at the choke end (nearly vertical there), linearly; the point is flagged off-map.
    """
    wc_b, pr_b, _, _ = compressor_lookup(cmap, nc, END_SLOPE_DBETA)
    slope = (wc_b - wc_choke) / (pr_b - pr_choke) if pr_b > pr_choke else 0.0
    return wc_choke + min(slope, 0.0) * (pr_map - pr_choke)


@njit(cache=True, error_model="numpy")
def compressor(cmap, sc, pt_in, tt_in, far, n_rpm, pr, t_is_guess, igv):
    """Compressor at total pressure ratio ``pr`` and shaft speed ``n_rpm``.

    ``igv``: factors (corrected flow, pressure rise PR - 1, efficiency) of an inlet guide vane
    on the scaled map (``geometry.igv_factors``; ``geometry.NO_IGV`` for none).

    Past the surge end of a speed line the flow follows ``past_surge_flow``; below its choke
    end, ``past_choke_flow``, with the work per unit flow of the choke end (the rotor still
    absorbs work while the total pressure falls, as a throttle).
    ``t_is_guess``: where the isentropic exit temperature's iteration starts (K; the last
    result, or 0). Returns (w kg/s, tt_out K, power W absorbed, surge margin, offmap flag,
    beta, isentropic exit temperature K).
    """
    nc = map_speed(sc, n_rpm, tt_in)
    s_pr = sc[Scale.PR] * igv[1]
    pr_map = (pr - 1.0) / s_pr + 1.0
    beta, wc_map, pr_end, eta_map, wc_surge, pr_surge, off = compressor_on_line(cmap, nc,
                                                                                pr_map)
    pr_work = pr
    if beta >= 1.0 and pr_map > pr_end:
        wc_map = past_surge_flow(cmap, nc, wc_map, pr_end, pr_map)
    elif beta <= 0.0 and pr_map < pr_end:
        wc_map = past_choke_flow(cmap, nc, wc_map, pr_end, pr_map)
        pr_work = s_pr * (pr_end - 1.0) + 1.0
    sm = surge_margin(wc_surge, pr_surge, wc_map, pr_map)
    w = sc[Scale.WC] * igv[0] * wc_map * (pt_in / P_STD_PA) / math.sqrt(tt_in / T_STD_K)
    eta = sc[Scale.ETA] * igv[2] * eta_map
    h_in = gas.h(tt_in, far)
    t_is = gas.t_isentropic_near(tt_in, far, pr_work, t_is_guess)
    h_is = gas.h(t_is, far)
    h_out = h_in + (h_is - h_in) / eta
    tt_out = gas.t_from_h(h_out, far, t_is + (t_is - tt_in) * (1.0 / eta - 1.0))
    return w, tt_out, w * (h_out - h_in), sm, off, beta, t_is


@njit(cache=True, error_model="numpy")
def turbine(tmap, sc, pt_in, tt_in, far, n_rpm, pr, area_factor, t_is_guess):
    """Turbine at expansion ratio ``pr`` = pt_in/pt_out > 1; flow capacity x ``area_factor``.

    ``t_is_guess`` as for ``compressor``. Returns (w kg/s, tt_out K, power W delivered,
    offmap flag, isentropic exit temperature K).
    """
    nc = map_speed(sc, n_rpm, tt_in)
    pr_map = (pr - 1.0) / sc[Scale.PR] + 1.0
    wc_map, eta_map, off = turbine_lookup(tmap, nc, pr_map)
    w = sc[Scale.WC] * area_factor * wc_map * (pt_in / P_STD_PA) / math.sqrt(tt_in / T_STD_K)
    eta = sc[Scale.ETA] * eta_map
    h_in = gas.h(tt_in, far)
    t_is = gas.t_isentropic_near(tt_in, far, 1.0 / pr, t_is_guess)
    h_out = h_in - eta * (h_in - gas.h(t_is, far))
    tt_out = gas.t_from_h(h_out, far, tt_in - eta * (tt_in - t_is))
    return w, tt_out, w * (h_in - h_out), off, t_is
