"""``vce_sim fmu OUT.fmu``: the engine as an FMI 2.0 co-simulation FMU (``pythonfmu``).

The FMU holds a slave module that subclasses ``tools.fmu_slave.EngineSlave`` with this
build's defaults (solver, model step, engine file, its health deltas and design commands as
the start values), ``pythonfmu``'s own Python files and its prebuilt FMI library for Linux
x86-64 and Windows x86-64. It is tool-coupled: the host process must run a Python in which
``vce_ros`` imports (README, section FMU). Before writing, the build trims the engine once at
the start values with the solver and step asked for, so a bad combination fails here (exit 2)
and not in the importing tool.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

from vce_ros.engine.definition import load_engine
from vce_ros.engine.health import HEALTH_KEYS
from vce_ros.engine.inputs import InputError, shown
from vce_ros.engine.vocabulary import DEFAULT_STEP, SOLVERS
from vce_ros.plant.cosim import INPUTS, OUTPUTS, PARAMETERS, CoSimulation, input_starts

MODEL = "VceEngine"  # the FMU's model identifier (its binaries are VceEngine.so / .dll)
SLAVE_MODULE = "vce_engine_fmu"
COMMUNICATION_STEP_S = 0.01  # the model description's default experiment step
SLAVE_TEXT = '''"""The FMU's slave module (vce_sim fmu): the engine with its defaults."""
from pythonfmu import DefaultExperiment

from vce_ros.tools import fmu_slave

fmu_slave.hold_namespace(globals())


class {model}(fmu_slave.EngineSlave):
    """The engine slave with the start values of this FMU."""

    build = {build!r}
    default_experiment = DefaultExperiment(start_time=0.0, step_size={step!r})
'''


def add_fmu_arguments(q):
    """Add the arguments of ``vce_sim fmu`` to its parser ``q``."""
    q.add_argument("out", help="FMU file to write (.fmu)")
    q.add_argument("--solver", default="improved", choices=SOLVERS,
                   help="engine model (the FMU's parameter solver)")
    q.add_argument("--step", type=float, default=None,
                   help="model step, s (the FMU's parameter step_s; default: the solver's)")


def build_defaults(engine, engine_file: str, solver: str, step_s: float) -> dict:
    """The FMU's start values: parameters, then the engine's design commands as inputs."""
    out = {"solver": solver, "step_s": float(step_s),
           "engine_file": os.path.abspath(engine_file) if engine_file else ""}
    out.update({f"health.{k}": float(v) for k, v in zip(HEALTH_KEYS, engine.health.ravel())})
    out.update(input_starts(engine))
    return out


def build_fmu(out, engine_file: str = "", solver: str = "improved", step_s=None) -> Path:
    """Write the FMU ``out`` for an engine file ("" the packaged one); returns its path.

    InputError (nothing written) when the engine cannot start with this solver and step.
    """
    from pythonfmu import FmuBuilder

    out = Path(out)
    if out.suffix != ".fmu":
        raise InputError(f"FMU file {shown(str(out))}: the name must end in .fmu")
    step_s = DEFAULT_STEP.get(solver, 0.0) if step_s is None else step_s
    engine = load_engine(engine_file or None)
    defaults = build_defaults(engine, engine_file, solver, step_s)
    CoSimulation(engine, solver, step_s, defaults, engine.health)  # refused here if it cannot
    with tempfile.TemporaryDirectory(prefix="vce_fmu_") as folder:
        script = Path(folder) / f"{SLAVE_MODULE}.py"
        script.write_text(SLAVE_TEXT.format(model=MODEL, build=defaults,
                                            step=COMMUNICATION_STEP_S))
        try:
            path = FmuBuilder.build_FMU(script, dest=out)
        finally:  # the builder imported the module from this folder: forget both
            sys.modules.pop(SLAVE_MODULE, None)
            while folder in sys.path:
                sys.path.remove(folder)
    return Path(path)


def run_fmu(args):
    """``vce_sim fmu``: build the FMU; returns the JSON-ready summary."""
    path = build_fmu(args.out, args.engine or "", args.solver, args.step)
    return {"fmu": str(path), "bytes": path.stat().st_size, "model": MODEL, "fmi": "2.0",
            "kind": "co-simulation", "solver": args.solver,
            "step_s": DEFAULT_STEP[args.solver] if args.step is None else args.step,
            "parameters": [v.name for v in PARAMETERS], "inputs": [v.name for v in INPUTS],
            "outputs": [v.name for v in OUTPUTS]}


def show_fmu(out):
    """Human summary of ``fmu``."""
    print(f"{out['fmu']}: FMI {out['fmi']} {out['kind']} FMU {out['model']}, "
          f"{out['bytes'] / 1e3:.0f} kB, solver {out['solver']}, step {out['step_s']:g} s")
    print(f"{len(out['parameters'])} parameters, {len(out['inputs'])} inputs, "
          f"{len(out['outputs'])} outputs; the host needs a Python with vce_ros")
