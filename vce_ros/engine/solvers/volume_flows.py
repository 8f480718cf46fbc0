"""The flows of CLM_ImV's volumes II, III and V at a state whose loop is solved.

``volume_flows`` runs the flow path from the loop's stations on: the HPT between volumes II
and III, the mixed stream into V and the nozzle out of it, and gives each volume's state
rates (``components.volume``) with the fuel-air ratio of its gas. ``improved`` steps the
volumes with them.
"""
from vce_ros.engine.components.bleed import burner_air, core_fars
from vce_ros.engine.components.combustor import heat_release
from vce_ros.engine.components.volume import relaxation_rates, volume_rates
from vce_ros.engine.jit import njit
from vce_ros.engine.solvers.collaborative import X
from vce_ros.engine.solvers.flowpath import (A_WNGV, FAR, S15, S25, S3, S43, S44, S49, S6,
                                             S65, TT, U_WF, U_WFAB, W, hpt_from_volume,
                                             mixer_statics, nozzle_and_performance,
                                             reheat_pt65, reheat_volume, set_station)
from vce_ros.engine.thermo import gas


@njit(cache=True, error_model="numpy")
def _mixed_exit(prm, u, x, st, ax):
    """Station 65 (Pt65 from Pt7, ``reheat_pt65``; the mixed stream), each inlet's static.

    Returns the specific enthalpy (J/kg) of the mixed stream entering volume V.
    """
    w15, w6, far6 = st[S15, W], st[S6, W], st[S6, FAR]
    h65 = (w15 * gas.h(st[S15, TT], 0.0) + w6 * gas.h(st[S6, TT], far6)) / (w15 + w6)
    far65 = gas.far_of_mixture(w15, 0.0, w6, far6)
    tt65 = gas.t_from_h(h65, far65, st[S6, TT])
    pt65 = reheat_pt65(prm, u, x[X.P_V], x[X.T_V], w15, st[S15, TT], w6, st[S6, TT], far6)
    set_station(st, S65, pt65, tt65, w15 + w6, far65)
    mixer_statics(prm, x[X.MSV], st, ax)
    return h65


@njit(cache=True, error_model="numpy", inline="always")
def _one_volume(x, i_p, far, vol, m_in, h_in, m_f, q_add, m_out):
    """(dP/dt Pa/s, dT/dt K/s, pressure and temperature relaxation rates 1/s, far)."""
    p, t = x[i_p], x[i_p + 1]
    dp_dt, dt_dt = volume_rates(p, t, far, vol, m_in, h_in, m_f, q_add, m_out)
    k_p, k_t = relaxation_rates(p, t, far, vol, m_in + m_f, m_out)
    return dp_dt, dt_dt, k_p, k_t, far


@njit(cache=True, error_model="numpy")
def volume_flows(model, amb, u, vols, x, st, ax):
    """Flows of volumes II, III and V with the loop solved (stations set to x's loop).

    HPT between II and III, the mixed stream into V, the nozzle out of V (performance into
    ax). Returns, for II, III and V, ``_one_volume``'s rates.
    """
    prm = model.prm
    burned, far41, far43, _ = core_fars(prm, u[U_WF], st[S25, W])
    w_hpt = hpt_from_volume(model, u[U_WF], x[X.NH], x[X.P_II], x[X.T_II], far41,
                            x[X.P_II] / (x[X.P_III] / prm.sigma_3), st, ax)
    set_station(st, S44, x[X.P_III], x[X.T_III], st[S49, W], far43)
    h65 = _mixed_exit(prm, u, x, st, ax)
    q_ab, far7 = reheat_volume(prm, u, x[X.P_V], x[X.T_V], st, ax)
    w_noz = nozzle_and_performance(prm, amb, u, x[X.P_V], x[X.T_V], far7, st, ax)
    q_fuel = heat_release(burned, prm.eta_c, prm.t_fuel)  # burned fuel's heat
    return (_one_volume(x, X.P_II, far41, vols[0], burner_air(prm, st[S25, W]) + ax[A_WNGV],
                        gas.h(st[S3, TT], 0.0), u[U_WF], q_fuel, w_hpt),
            _one_volume(x, X.P_III, far43, vols[1], st[S43, W], gas.h(st[S43, TT], st[S43, FAR]),
                        0.0, 0.0, st[S44, W]),
            _one_volume(x, X.P_V, far7, vols[2], st[S65, W], h65, u[U_WFAB], q_ab, w_noz))
