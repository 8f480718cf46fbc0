"""``vce_sim tune``: PSO tuning of the virtual volumes for one step (engine.tuning.adaptive)."""
from vce_ros.engine.executor import MAX_WORKERS
from vce_ros.engine.inputs import InputError, check_number
from vce_ros.engine.tuning import adaptive
from vce_ros.engine.tuning.settings import SETTINGS
from vce_ros.tools.cluster_args import add_scheduler_arguments, cluster_security

PARTICLES = (1, 1000)  # --particles: the swarm evaluated each iteration
ITERATIONS = (0, 10000)  # --iterations (the work is particles x (iterations + 1) runs)
POLISH_ROUNDS = (0, 1000)  # --polish-rounds (each evaluates 2 x 3 volumes' points)
WORKERS = (1, MAX_WORKERS)  # --workers: local processes
WEIGHT_MAX = 1e3  # --lag-weight, --nr-weight: J is at most 5, a weight above this is no trade


def add_tune_arguments(t):
    """Add the arguments of ``vce_sim tune`` to its parser ``t``."""
    t.add_argument("--step", type=float, required=True, help="s")
    t.add_argument("--particles", type=int, default=adaptive.DEFAULT_PARTICLES)
    t.add_argument("--iterations", type=int, default=adaptive.DEFAULT_ITERATIONS)
    t.add_argument("--polish-rounds", type=int, default=adaptive.DEFAULT_POLISH_ROUNDS,
                   help="rounds of the compass search that polishes the swarm's best point "
                   "(0: none, the swarm's best as it is)")
    t.add_argument("--seed", type=int, default=adaptive.DEFAULT_SEED)
    t.add_argument("--workers", type=int, default=adaptive.DEFAULT_WORKERS,
                   help="processes evaluating the swarm (1: in this process)")
    add_scheduler_arguments(t, "evaluate the swarm on this Dask scheduler instead "
                            "(default: --workers local processes)")
    t.add_argument("--scenario", default=None, help="scenario YAML (default: E4)")
    t.add_argument("--setting", choices=sorted(SETTINGS), default="project",
                   help="project: linearly implicit volumes from the duct geometry, J less lag "
                   "and NR-error terms; paper: explicit Euler, the paper's 1 ms volumes free "
                   "to grow or shrink, J alone (MODEL.md, adaptive virtual volumes)")
    t.add_argument("--lag-weight", type=float, default=None,
                   help="J per ms of nL+nH lag subtracted in the objective (0: J alone; "
                   "default: the setting's, project "
                   f"{SETTINGS['project'].lag_weight:g})")
    t.add_argument("--nr-weight", type=float, default=None,
                   help="J per %% of nL+nH RMSE against CLM_NR at 1 ms subtracted (0: none; "
                   f"default: the setting's, project {SETTINGS['project'].nr_weight:g})")
    t.add_argument("--no-progress", action="store_true", help="no progress bar")


def run_tune(args):
    """Run the tuning for the parsed arguments; returns the JSON-ready result."""
    for name, value, (low, high) in (("--particles", args.particles, PARTICLES),
                                     ("--iterations", args.iterations, ITERATIONS),
                                     ("--polish-rounds", args.polish_rounds, POLISH_ROUNDS),
                                     ("--workers", args.workers, WORKERS)):
        if not low <= value <= high:
            raise InputError(f"{name} {value}: allowed {low}..{high}")
    for name, value in (("--lag-weight", args.lag_weight), ("--nr-weight", args.nr_weight)):
        if value is not None:
            check_number(name, value, 0.0, WEIGHT_MAX, "")
    security = cluster_security(args)
    return adaptive.tune(args.step, args.particles, args.iterations, args.seed,
                         scenario=args.scenario, engine_path=args.engine,
                         workers=args.workers, progress=False if args.no_progress else None,
                         lag_weight=args.lag_weight, nr_weight=args.nr_weight,
                         scheduler=args.scheduler, security=security,
                         setting=SETTINGS[args.setting], polish_rounds=args.polish_rounds)
