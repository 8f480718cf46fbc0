"""``vce_sim warmup``: compile the numba kernels of every executable ahead, in processes.

Set-up runs it (``scripts/setup.sh``); an installed package's first run compiles otherwise.
"""
from vce_ros.engine.inputs import InputError
from vce_ros.engine.resources import config_path
from vce_ros.engine.vocabulary import SOLVERS


def _warm(engine_path, solver):
    """One solver's kernels compiled (or loaded); wall s.

    An offline E2 run file with modelled devices in a scratch folder, and a few steps at held
    commands with the finite check of the point after them (the live plant's loop and its
    recovery's check).
    """
    import os
    import tempfile
    import time

    from vce_ros.engine.definition import load_engine
    from vce_ros.engine.scenario import Scenario
    from vce_ros.engine.solvers.simulation import Simulation
    from vce_ros.runs.runfile import run_to_file

    t0 = time.perf_counter()
    engine = load_engine(engine_path)
    scen = Scenario.load(config_path("scenarios", "e2_fuel_cut.yaml"), engine)
    with tempfile.TemporaryDirectory() as tmp:
        run_to_file(engine, scen, os.path.join(tmp, "warmup.mcap"), solver, devices="modelled")
    sim = Simulation(engine, solver, None, scen.start_conditions(engine))
    sim.advance(3)
    _ = sim.point().finite  # compiles the recovery's check of every sample
    return time.perf_counter() - t0


def cmd_warmup(args):
    """Compile every cold solver's numba kernels: an offline E2 run file with devices each.

    What the executables run first (NR trim, the solver's loops, the devices, the sample
    frame), so that the first ``vce_plant`` after set-up starts as fast as the second; the
    solvers in ``--jobs`` processes at once. A solver whose kernels are cached is skipped
    (``--force``: run it anyway).
    """
    from concurrent.futures import ProcessPoolExecutor

    from vce_ros.engine.kernel_cache import COMPILE_S, cold_solvers

    if args.jobs < 1:
        raise InputError(f"--jobs {args.jobs}: at least 1 is required")
    cold = cold_solvers(args.solvers)
    out = {"solvers": {s: {"compiled": s in cold, "wall_s": 0.0} for s in args.solvers}}
    todo = args.solvers if args.force else cold
    jobs = min(args.jobs, len(todo) or 1)
    if todo and not args.json:
        what = (f"compiling the numba kernels of {', '.join(s for s in todo if s in cold)}"
                f" (about {COMPILE_S} s)" if cold else f"running {', '.join(todo)}")
        print(f"warmup: {what} in {jobs} process{'es' if jobs > 1 else ''} ...", flush=True)
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        walls = pool.map(_warm, [args.engine] * len(todo), todo)
        for solver, wall in zip(todo, walls):
            out["solvers"][solver]["wall_s"] = wall
    return out


def add_warmup_arguments(w):
    """Add the arguments of ``vce_sim warmup`` to its parser ``w``."""
    w.add_argument("--solvers", nargs="+", default=list(SOLVERS), choices=SOLVERS,
                   metavar="SOLVER", help=f"solvers to compile ({', '.join(SOLVERS)})")
    w.add_argument("--force", action="store_true", help="run the cached solvers too")
    w.add_argument("--jobs", type=int, default=2, help="processes compiling at once")
