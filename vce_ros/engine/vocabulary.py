"""The names every layer shares, each stated once: solvers, steps, modes, components, commands.

The engine, the plant node, the CLI and the tools import these; nothing else defines them.
Ranges that the physics limits stay beside the model that limits them (the flight envelope in
``thermo.atmosphere``, fuel flow in ``definition``); limits of the plant's diagnostics are in
``plant.limits``.
"""
from enum import IntEnum

SOLVERS = ("improved", "conventional", "nr")
DEFAULT_STEP = {"improved": 0.001, "conventional": 0.001, "nr": 0.025}  # s
STEP_RANGE_S = (1e-4, 0.1)
# CLM_V integrates the paper's virtual volumes by explicit Euler: at 5 ms, with the nozzle at
# its minimum, it rings and fails in deep surge (the robustness grid's four failures), at
# 2 ms it runs through every grid case; so it takes steps up to 2 ms
MAX_STEP_S = {"improved": STEP_RANGE_S[1], "conventional": 0.002, "nr": STEP_RANGE_S[1]}

MODES = {"double_bypass": 1.0, "single_bypass": 0.0}  # mode -> MSV target opening
OK, WARN, ERROR = 0, 1, 2  # status levels (diagnostic_msgs/DiagnosticStatus levels)
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR"}



class Component(IntEnum):
    """The rotating components, front to back: each one's row in ``maps`` and ``scales``."""

    FAN = 0
    CDFS = 1
    HPC = 2
    HPT = 3
    LPT = 4


COMPONENTS = tuple(c.name.lower() for c in Component)
# each rotating component's inlet station (flowpath.STATIONS labels), COMPONENTS order
COMPONENT_INLETS = dict(zip(COMPONENTS, ("2", "22", "25", "41", "44")))
LOW_SPOOL = ("fan", "lpt")  # the components on the low-pressure shaft (nL); the rest on nH
VOLUME_NAMES = ("I_s", "I_d", "II", "III", "IV", "V")  # the paper's volumes (MODEL.md)

NUMERIC_COMMANDS = ("fuel_flow", "nozzle_area", "lpt_guide_area")
# reheat and the C-D nozzle: afterburner fuel flow kg/s, nozzle exit-to-throat area ratio
# A9/A8 (1: convergent); after the MSV target in the input vector (flowpath.U_WFAB, U_A9R)
REHEAT_COMMANDS = ("afterburner_fuel_flow", "nozzle_exit_ratio")
# the flight condition, commanded during a run (ranges: thermo.atmosphere.AMBIENT)
AMBIENT_COMMANDS = ("altitude_m", "mach", "isa_deviation_k")
# the variable geometry (engine.components.geometry): CDFS guide vane angle rad, FVABI and
# RVABI areas m^2; each follows its default schedule of mode and corrected speed until commanded
GEOMETRY_COMMANDS = ("cdfs_igv_angle", "fvabi_area", "rvabi_area")
COMMANDS = (NUMERIC_COMMANDS + ("mode",) + AMBIENT_COMMANDS + REHEAT_COMMANDS
            + GEOMETRY_COMMANDS)

T_STD_K = 288.15      # reference temperature of corrected flow and speed
P_STD_PA = 101325.0   # reference pressure of corrected flow


def station_token(label: str) -> str:
    """Topic name token of a station: ROS names may not start a token with a digit (s13)."""
    return "s" + label
