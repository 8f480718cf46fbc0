"""The ``--volumes`` argument of ``vce_sim run`` and the ``volumes`` factor of a batch study."""
from vce_ros.engine.inputs import InputError, shown
from vce_ros.engine.solvers.simulation import DEFAULT_STEP, solver_volume_labels
from vce_ros.engine.tuning.adaptive import adaptive_lookup, load_table


def resolve_volumes(spec, solver, step, table=None):
    """Volumes (m^3) from a --volumes argument: None, 'reference', 'adaptive' or six numbers.

    'adaptive' reads the tuned volumes table ``table`` (None: the packaged one); a table
    given is read (and refused if bad) whether the volumes are adaptive or not.
    """
    given = load_table(table) if table else None
    if not spec or spec == ["reference"] or solver == "nr":
        return None
    if spec == ["adaptive"]:
        return adaptive_lookup(DEFAULT_STEP[solver] if step is None else step,
                               given or load_table())[0]
    try:
        return [float(v) for v in spec]
    except ValueError:
        raise InputError(f"volumes {shown(' '.join(spec))}: give the sizes in m^3 ("
                         f"{' '.join(solver_volume_labels(solver))}), 'adaptive' or "
                         "'reference'") from None
