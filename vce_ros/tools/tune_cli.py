"""``vce_sim tune``: PSO tuning of the virtual volumes for one step (engine.tuning.adaptive)."""
from vce_ros.engine.inputs import InputError
from vce_ros.engine.tuning import adaptive


def add_tune_arguments(t):
    """Add the arguments of ``vce_sim tune`` to its parser ``t``."""
    t.add_argument("--step", type=float, required=True, help="s")
    t.add_argument("--particles", type=int, default=adaptive.DEFAULT_PARTICLES)
    t.add_argument("--iterations", type=int, default=adaptive.DEFAULT_ITERATIONS)
    t.add_argument("--seed", type=int, default=adaptive.DEFAULT_SEED)
    t.add_argument("--workers", type=int, default=adaptive.DEFAULT_WORKERS,
                   help="processes evaluating the swarm (1: in this process)")
    t.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="evaluate the swarm on this Dask scheduler (tcp://host:port) instead "
                   "(default: --workers local processes)")
    t.add_argument("--scenario", default=None, help="scenario YAML (default: E4)")
    t.add_argument("--lag-weight", type=float, default=adaptive.DEFAULT_LAG_WEIGHT,
                   help="J per ms of nL+nH lag subtracted in the objective (0: J alone)")
    t.add_argument("--nr-weight", type=float, default=adaptive.DEFAULT_NR_WEIGHT,
                   help="J per %% of nL+nH RMSE against CLM_NR at 1 ms subtracted (0: none)")
    t.add_argument("--no-progress", action="store_true", help="no progress bar")


def run_tune(args):
    """Run the tuning for the parsed arguments; returns the JSON-ready result."""
    if args.particles < 1 or args.iterations < 0 or args.workers < 1:
        raise InputError("--particles >= 1, --iterations >= 0 and --workers >= 1 are required")
    return adaptive.tune(args.step, args.particles, args.iterations, args.seed,
                         scenario=args.scenario, engine_path=args.engine,
                         workers=args.workers, progress=False if args.no_progress else None,
                         lag_weight=args.lag_weight, nr_weight=args.nr_weight,
                         scheduler=args.scheduler)
