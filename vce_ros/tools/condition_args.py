"""Command-line arguments of an operating point beside the fuel flow (steady, linearize).

Mode, A8, ALT and the ambient (altitude, Mach, ISA deviation): the options and the
``Conditions`` they give, shared so that every subcommand names and checks them alike.
"""
from vce_ros.engine.solvers.steady import Conditions
from vce_ros.engine.vocabulary import MODES


def add_condition_arguments(parser):
    """Add --mode, --nozzle-area, --lpt-guide-area, --altitude, --mach, --isa-deviation."""
    parser.add_argument("--mode", default="double_bypass", choices=tuple(MODES),
                        help="bypass mode")
    parser.add_argument("--nozzle-area", type=float, default=None,
                        help="A8, m^2 (default: the engine's design A8)")
    parser.add_argument("--lpt-guide-area", type=float, default=None,
                        help="ALT, m^2 (default: the engine's design ALT)")
    parser.add_argument("--altitude", type=float, default=0.0, help="flight altitude, m")
    parser.add_argument("--mach", type=float, default=0.0, help="flight Mach number")
    parser.add_argument("--isa-deviation", type=float, default=0.0,
                        help="ambient temperature deviation from ISA, K")


def conditions_from(engine, args, fuel_flow):
    """``Conditions`` of the parsed arguments at ``fuel_flow`` (kg/s); InputError if bad."""
    return Conditions(engine, fuel_flow, args.nozzle_area, args.lpt_guide_area, args.mode,
                      args.altitude, args.mach, args.isa_deviation)
