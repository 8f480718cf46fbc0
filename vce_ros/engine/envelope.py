"""The documented operating envelope (altitude x Mach, dry) and its steady states.

The envelope: altitudes 0 ... ``ALTITUDE_MAX_M``, flight Mach number up to ``MACH_MAX``,
dynamic pressure ``q = k/2 p0 M^2`` (k = 1.4) at most ``Q_MAX_PA`` (the structural and
inlet limit of a fighter: about Mach 1.2 at sea level) and at least ``Q_MIN_PA`` (the
lowest flying speed: about Mach 0.2 at sea level, 0.76 at 18 km); below ``GROUND_MAX_M`` the
engine also runs static and slow (take-off, ground runs).

Dry power at a Tt4 schedule (``tt4_schedule``): the throttle-ratio law of Mattingly, Heiser
and Pratt, "Aircraft Engine Design" (2nd ed., 2002, sec. 2.3.3) with throttle ratio
``THROTTLE_RATIO``: ``Tt4 = Tt4_design min(1, theta0 / TR)`` with ``theta0 = Tt0 / T_STD_K``,
so the engine runs at its design corrected speed where it is cold (theta0 < TR) and at its
Tt4 limit where it is hot. ``mattingly_lapse`` is their thrust lapse of a low-bypass mixed
turbofan at military (dry) power, eq. (2.54a) over its sea-level static value: ``delta0``
for ``theta0 <= TR``, ``delta0 (1 - 3.8 (theta0 - TR) / theta0)`` above.
"""
import math

from vce_ros.engine.flight import fuel_range_factor
from vce_ros.engine.inputs import InputError
from vce_ros.engine.solvers import nr
from vce_ros.engine.solvers.flowpath import S4, TT, U_WF
from vce_ros.engine.solvers.status import OK
from vce_ros.engine.solvers.steady import (Conditions, command_limits, design_guess,
                                           fuel_range, operating_point_record, solve_nr_steady)
from vce_ros.engine.thermo.atmosphere import flight_condition, isa
from vce_ros.engine.vocabulary import P_STD_PA, T_STD_K

ALTITUDE_MAX_M = 18000.0
MACH_MAX = 2.0
Q_MAX_PA = 100e3
Q_MIN_PA = 3e3
GROUND_MAX_M = 3000.0
THROTTLE_RATIO = 1.0
TT4_TOL = 1e-9  # relative tolerance of the Tt4 trim
_FUEL_EXPONENT = 0.7  # first guess of d ln Tt4 / d ln Wf near the design point


def dynamic_pressure(altitude_m, mach, isa_deviation_k=0.0):
    """Flight dynamic pressure k/2 p0 M^2 (Pa)."""
    return 0.7 * isa(altitude_m, isa_deviation_k)[0] * mach * mach


def inside(altitude_m, mach):
    """True when (altitude m, Mach) is inside the documented envelope (ISA)."""
    if not (0.0 <= altitude_m <= ALTITUDE_MAX_M and 0.0 <= mach <= MACH_MAX):
        return False
    q = dynamic_pressure(altitude_m, mach)
    return q <= Q_MAX_PA and (q >= Q_MIN_PA or altitude_m <= GROUND_MAX_M)


def mach_range(altitude_m):
    """(lowest, highest) Mach number of the envelope at an altitude (m), ISA."""
    p0 = isa(altitude_m)[0]
    low = 0.0 if altitude_m <= GROUND_MAX_M else math.sqrt(Q_MIN_PA / (0.7 * p0))
    return low, min(MACH_MAX, math.sqrt(Q_MAX_PA / (0.7 * p0)))


def grid(altitudes_m, machs):
    """The (altitude, Mach) pairs of a rectangular grid that lie inside the envelope."""
    return [(float(h), float(m)) for h in altitudes_m for m in machs if inside(h, m)]


def theta0(altitude_m, mach, isa_deviation_k=0.0):
    """Free-stream total temperature over T_STD_K."""
    return flight_condition(altitude_m, mach, isa_deviation_k)[3] / T_STD_K


def tt4_schedule(engine, altitude_m, mach, isa_deviation_k=0.0):
    """Dry Tt4 (K) of the throttle-ratio schedule at a flight condition."""
    tt4_design = engine.design.stations["4"][1]
    return tt4_design * min(1.0, theta0(altitude_m, mach, isa_deviation_k) / THROTTLE_RATIO)


def mattingly_lapse(altitude_m, mach, isa_deviation_k=0.0):
    """Thrust lapse F / F_SLS of Mattingly's low-bypass mixed turbofan at military power."""
    _, _, pt0, _, _ = flight_condition(altitude_m, mach, isa_deviation_k)
    delta0, th = pt0 / P_STD_PA, theta0(altitude_m, mach, isa_deviation_k)
    if th <= THROTTLE_RATIO:
        return delta0
    return delta0 * (1.0 - 3.8 * (th - THROTTLE_RATIO) / th)


def _guess(engine, cond):
    """NR unknowns of the design point with the speeds at the condition's theta2."""
    x = design_guess(engine)
    x[nr.XN.NL:nr.XN.NH + 1] *= math.sqrt(cond.amb[3] / engine.design.stations["2"][1])
    return x


def trim_tt4(engine, altitude_m, mach, isa_deviation_k=0.0, mode="double_bypass",
             tt4_k=None, max_iter=30):
    """NR steady state at a Tt4 (K; default the schedule's): (Conditions, record).

    The fuel flow is found by a secant iteration in log fuel on log Tt4 from the design
    point's corrected fuel flow, each iterate an NR solve from the last one. InputError when
    the flight condition is out of range or no fuel flow in range reaches the Tt4.
    """
    target = tt4_schedule(engine, altitude_m, mach, isa_deviation_k) if tt4_k is None \
        else float(tt4_k)
    wf = engine.design_fuel_flow * fuel_range_factor(altitude_m, mach, isa_deviation_k) \
        * min(1.0, target / engine.design.stations["4"][1]) ** (1.0 / _FUEL_EXPONENT)
    low, high, unit = command_limits(engine)["fuel_flow"]
    fuel_limits = fuel_range((low, high), fuel_range_factor(altitude_m, mach, isa_deviation_k))
    cond = Conditions(engine, _clip(wf, fuel_limits), mode=mode, altitude_m=altitude_m,
                      mach=mach, isa_deviation_k=isa_deviation_k)
    x, slope, last = _guess(engine, cond), _FUEL_EXPONENT, None
    for _ in range(max_iter):
        status, err, x_new, st, ax = solve_nr_steady(engine, cond, x)
        if status != OK:
            break
        x, tt4 = x_new, st[S4, TT]
        if abs(tt4 / target - 1.0) <= TT4_TOL:
            return cond, operating_point_record("nr", True, err, st, ax, engine.design.n_rpm)
        if last is not None and abs(math.log(tt4 / last[1])) > 1e-14:
            slope = math.log(tt4 / last[1]) / math.log(cond.u[U_WF] / last[0])
        last = (cond.u[U_WF], tt4)
        cond.set("fuel_flow", _clip(cond.u[U_WF] * (target / tt4) ** (1.0 / slope),
                                    cond.limits["fuel_flow"]))
    raise InputError(f"no dry steady state at Tt4 {target:.1f} K at altitude {altitude_m:g} m, "
                     f"Mach {mach:g}, ISA {isa_deviation_k:+g} K")


def _clip(wf, fuel_limits):
    """A fuel flow (kg/s) within a (low, high, unit) fuel range."""
    return float(min(fuel_limits[1], max(fuel_limits[0], wf)))
