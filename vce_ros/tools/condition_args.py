"""Command-line arguments of an operating point beside the fuel flow (steady, linearize).

Mode, A8, ALT, reheat (afterburner fuel, A9/A8), the variable geometry (CDFS guide vane,
FVABI and RVABI areas; on their schedules unless given) and the ambient (altitude, Mach, ISA
deviation): the options and the ``Conditions`` they give, shared so that every subcommand
names and checks them alike; ``--health KEY=DELTA`` (``health_engine``) the engine's health
deltas; ``report_capped`` says on stderr when a geometry option could not be held.
"""
import sys

from vce_ros.engine.components.geometry import FVABI_CAP, capped
from vce_ros.engine.health import DELTA, HEALTH_KEYS, with_health
from vce_ros.engine.inputs import InputError, check_number, shown
from vce_ros.engine.solvers.steady import GEOMETRY_INDEX, Conditions
from vce_ros.engine.vocabulary import GEOMETRY_COMMANDS, MODES


GEOMETRY_HELP = {"cdfs_igv_angle": "CDFS inlet guide vane angle, rad",
                 "fvabi_area": "front VABI (first-bypass mixer inlet) area, m^2",
                 "rvabi_area": "rear VABI (rear-mixer bypass inlet) area, m^2"}


def add_condition_arguments(parser):
    """Add --mode, --nozzle-area, --lpt-guide-area, reheat, geometry and the flight condition."""
    parser.add_argument("--mode", default="double_bypass", choices=tuple(MODES),
                        help="bypass mode")
    parser.add_argument("--nozzle-area", type=float, default=None,
                        help="A8, m^2 (default: the engine's design A8)")
    parser.add_argument("--lpt-guide-area", type=float, default=None,
                        help="ALT, m^2 (default: the engine's design ALT)")
    parser.add_argument("--afterburner-fuel-flow", type=float, default=0.0,
                        help="afterburner fuel flow, kg/s (default 0: dry)")
    parser.add_argument("--nozzle-exit-ratio", type=float, default=1.0,
                        help="nozzle exit-to-throat area ratio A9/A8 (default 1: convergent)")
    for name in GEOMETRY_COMMANDS:
        parser.add_argument("--" + name.replace("_", "-"), type=float, default=None,
                            help=GEOMETRY_HELP[name] + " (default: its schedule of mode and "
                            "corrected speed)")
    parser.add_argument("--altitude", type=float, default=0.0, help="flight altitude, m")
    parser.add_argument("--mach", type=float, default=0.0, help="flight Mach number")
    parser.add_argument("--isa-deviation", type=float, default=0.0,
                        help="ambient temperature deviation from ISA, K")


def conditions_from(engine, args, fuel_flow):
    """``Conditions`` of the parsed arguments at ``fuel_flow`` (kg/s); InputError if bad."""
    geometry = {name: getattr(args, name) for name in GEOMETRY_COMMANDS
                if getattr(args, name) is not None}
    return Conditions(engine, fuel_flow, args.nozzle_area, args.lpt_guide_area, args.mode,
                      args.altitude, args.mach, args.isa_deviation, args.afterburner_fuel_flow,
                      args.nozzle_exit_ratio, **geometry)


def report_capped(prog, cond, geometry):
    """One stderr line for each geometry command ``cond`` holds but the point does not.

    ``geometry``: the operating point record's geometry in effect (the FVABI is capped at
    what the open second bypass leaves of the front mixer, ``components.geometry.capped``).
    """
    commanded = {name: cond.u[i] for name, i in GEOMETRY_INDEX.items()}
    for name, (value, used) in capped(commanded, geometry).items():
        unit = cond.limits[name][2]
        print(f"{prog}: --{name.replace('_', '-')} {value:g} {unit} is more than {FVABI_CAP} "
              f"here; {used:.6g} {unit} in effect", file=sys.stderr)


def add_health_argument(parser):
    """Add --health KEY=DELTA (repeatable)."""
    parser.add_argument("--health", action="append", default=[], metavar="KEY=DELTA",
                        help="a health delta over the engine file's, relative change from "
                        f"the new engine ({DELTA.low:g}..{DELTA.high:g}; e.g. "
                        "fan.efficiency=-0.02; repeatable); KEY one of "
                        + ", ".join(HEALTH_KEYS))


def health_engine(engine, items):
    """``engine`` with the ``--health`` deltas ``items`` ("KEY=DELTA"); InputError if bad."""
    if not items:
        return engine
    health = engine.health.copy()
    for item in items:
        key, eq, value = item.partition("=")
        if not eq or key not in HEALTH_KEYS:
            raise InputError(f"--health {shown(item)}: allowed KEY=DELTA with KEY one of "
                             + ", ".join(HEALTH_KEYS))
        health.flat[HEALTH_KEYS.index(key)] = check_number(f"--health {key}", value, *DELTA)
    return with_health(engine, health)
