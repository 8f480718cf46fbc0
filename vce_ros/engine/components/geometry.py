"""Variable geometry of the double-bypass VCE: CDFS inlet guide vane, FVABI and RVABI areas.

Each is a command (NaN: not commanded) or, when not commanded, follows its default schedule,
a function of the MSV opening ``msv`` (1 double-bypass, 0 single-bypass) and of a relative
corrected speed (the CDFS's for the guide vane, the fan's for the VABIs; 1 at design). Every
schedule is its design value plus ``(1 - msv)`` times its single-bypass departure, so with
the MSV open (double-bypass) the geometry is exactly the design geometry and every
double-bypass figure is unchanged.

- **CDFS inlet guide vane** (IGV, angle rad, positive closing). A closing vane turns the
  flow with the rotor and unloads it: relative to the design angle ``d`` the map's corrected
  flow is scaled by ``1 - k_w d``, its pressure rise ``PR - 1`` by ``1 - k_pr d`` and its
  efficiency by ``1 - k_eta d^2`` (the common linear-flow, quadratic-loss IGV model, e.g.
  Kurzke's GasTurb variable-geometry scaling). In single-bypass mode the whole fan flow
  enters the CDFS, so the schedule opens the vane (to ``igv_single`` at the design corrected
  speed, closing by ``igv_per_speed`` per unit fall of relative corrected speed: negative in
  the packaged engine, it opens further at part power, where the opening FVABI passes the
  CDFS more flow), which with the throttled FVABI keeps the CDFS on its map, near its design
  margin, instead of in its choke region.
- **FVABI** (front VABI): the first-bypass inlet area at the front mixer (m^2), at most what
  the open second bypass leaves of the mixer area ``a15``. Design: ``a15 - msv a13``;
  single-bypass schedule ``a224_single`` at the design fan corrected speed, a throttled first
  bypass (the rest of ``a15`` a base) that holds more of the CDFS flow in the core, opening
  by ``fvabi_per_speed`` (m^2 per unit fall of the fan's relative corrected speed) so that
  the fan keeps its surge margin at part power.
- **RVABI** (rear VABI): the splitter of the rear mixer, its bypass inlet area (m^2); the
  core inlet has the rest, ``a6 + a163 - area`` (the exit ``a65`` is fixed). Single-bypass
  schedule ``a163_single``, opened: the LPT exit then meets a lower core-inlet area, its
  back pressure rises and the low spool (and the fan's operating line) comes down, which
  the throttled first bypass would otherwise push into surge and overspeed.
"""
import math

from vce_ros.engine.inputs import Num, Range
from vce_ros.engine.jit import njit

NO_IGV = (1.0, 1.0, 1.0)  # flow, pressure-rise and efficiency factors of a stage without IGV
# the engine YAML's ``variable_geometry`` (schedules, guide vane factors) and ``limits`` keys
GEOMETRY_SCHEMA = {
    "igv_design_angle_rad": Num(-1.0, 1.0, "rad"),
    "igv_single_bypass_angle_rad": Num(-1.0, 1.0, "rad"),
    "igv_closing_per_speed_rad": Num(-10.0, 10.0, "rad"),
    "igv_flow_per_rad": Num(0.0, 1.0, "1/rad"),
    "igv_pressure_rise_per_rad": Num(0.0, 1.0, "1/rad"),
    "igv_efficiency_per_rad2": Num(0.0, 1.0, "1/rad^2"),
    "fvabi_single_bypass_of_design": Num(0.05, 10.0),
    "fvabi_opening_per_speed_of_design": Num(0.0, 100.0),
    "rvabi_single_bypass_of_design": Num(0.05, 10.0)}
GEOMETRY_LIMITS = {"cdfs_igv_angle_rad": Range(-1.0, 1.0, "rad"),
                   "fvabi_area_of_design": Range(0.05, 10.0),
                   "rvabi_area_of_design": Range(0.05, 10.0)}


def geometry_params(doc, areas):
    """The engine parameters of the variable geometry: checked engine YAML, design areas m^2."""
    vg, igv_range = doc["variable_geometry"], doc["limits"]["cdfs_igv_angle_rad"]
    return dict(igv_design=vg["igv_design_angle_rad"],
                igv_single=vg["igv_single_bypass_angle_rad"],
                igv_per_speed=vg["igv_closing_per_speed_rad"], igv_flow=vg["igv_flow_per_rad"],
                igv_pr=vg["igv_pressure_rise_per_rad"], igv_eta=vg["igv_efficiency_per_rad2"],
                igv_low=igv_range[0], igv_high=igv_range[1],
                a224_single=vg["fvabi_single_bypass_of_design"] * areas["a224"],
                a163_single=vg["rvabi_single_bypass_of_design"] * areas["a163"],
                fvabi_per_speed=vg["fvabi_opening_per_speed_of_design"] * areas["a224"])


@njit(cache=True, error_model="numpy")
def igv_angle(prm, msv, cmd, nc_rel):
    """CDFS guide vane angle (rad): ``cmd`` when commanded, else the schedule.

    ``nc_rel``: CDFS corrected speed over its design value.
    """
    if not math.isnan(cmd):
        return cmd
    single = prm.igv_single + prm.igv_per_speed * (1.0 - nc_rel)
    single = min(max(single, prm.igv_low), prm.igv_high)
    return prm.igv_design + (1.0 - msv) * (single - prm.igv_design)


@njit(cache=True, error_model="numpy")
def igv_factors(prm, angle):
    """(corrected flow, pressure rise PR - 1, efficiency) factors of the CDFS map at angle rad."""
    d = angle - prm.igv_design
    return 1.0 - prm.igv_flow * d, 1.0 - prm.igv_pr * d, 1.0 - prm.igv_eta * d * d


@njit(cache=True, error_model="numpy")
def fvabi_area(prm, msv, a13, cmd, nc_fan_rel):
    """First-bypass inlet area at the front mixer (m^2); ``a13``: open second-bypass area.

    ``nc_fan_rel``: the fan's corrected speed over its design value.
    """
    if not math.isnan(cmd):
        return min(cmd, prm.a15 - a13)
    single = min(prm.a224_single + prm.fvabi_per_speed * max(1.0 - nc_fan_rel, 0.0), prm.a15)
    return prm.a15 - a13 + (1.0 - msv) * (single - prm.a15)


@njit(cache=True, error_model="numpy")
def rvabi_area(prm, msv, cmd):
    """Bypass inlet area of the rear mixer (m^2); the core inlet has ``a6 + a163`` less it."""
    if not math.isnan(cmd):
        return cmd
    return prm.a163 + (1.0 - msv) * (prm.a163_single - prm.a163)


# the record's ``geometry`` key (the geometry in effect) of each variable-geometry command
IN_EFFECT_KEYS = {"cdfs_igv_angle": "cdfs_igv_angle_rad", "fvabi_area": "fvabi_area_m2",
                  "rvabi_area": "rvabi_area_m2"}
CAP_TOLERANCE = 1e-9  # relative: a command this close to the value in effect is applied
FVABI_CAP = "what the open second bypass leaves of the front mixer"  # the FVABI's upper bound


def capped(commanded: dict, in_effect: dict) -> dict:
    """The commands the model holds at another value: name -> (commanded, in effect).

    ``commanded``: command name -> value (NaN or None: on its schedule); ``in_effect``: a
    record's ``geometry`` (SI). Only the FVABI can be capped: at most what the open second
    bypass leaves of the front mixer's area (``fvabi_area``), which shrinks as the MSV opens.
    """
    out = {}
    for name, key in IN_EFFECT_KEYS.items():
        value = commanded.get(name)
        if value is None or math.isnan(value):
            continue
        used = in_effect[key]
        if abs(used - value) > CAP_TOLERANCE * max(abs(value), 1.0):
            out[name] = (value, used)
    return out
