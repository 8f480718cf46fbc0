"""The limits section: every bound on an input that scales work or memory, from its constant.

Kind ``limits``: one row per limit, its value read from the module that checks it.
"""
from vce_ros.docgen.common import table
from vce_ros.engine import executor, inputs, scenario
from vce_ros.engine.solvers import simulation, steppers
from vce_ros.runs import command_table, playlist
from vce_ros.tools import cli, compare, linear_cli, study, tune_cli


def _n(x):
    """A whole number with thousands separators (1,000,000)."""
    return f"{int(x):,}"


def _size(chars):
    """A character count in KiB or MiB."""
    return f"{chars // 2**20} MiB" if chars >= 2**20 else f"{chars // 2**10} KiB"


def limits(_):
    """The table of limits: input, limit, what refuses beyond it."""
    low, high = steppers.VOLUME_RANGE_M3
    rows = [
        ("a YAML file (engine, scenario, study, devices, volumes table, params file)",
         f"{_size(inputs.MAX_YAML_TEXT)} of text", "its loader (`read_yaml`)"),
        ("any other text input (a map file)", f"{_size(inputs.MAX_TEXT)} of text",
         "its loader (`read_text`)"),
        ("points of one scenario table (commands, ambient, health, mode)",
         _n(scenario.MAX_TABLE_POINTS), "`Scenario.load`"),
        ("a scenario's duration", f"{scenario.MAX_DURATION_S:g} s", "`Scenario.load`"),
        ("model steps of one offline run (duration / step: `vce_sim run`, `bench`, `tune`, "
         "a study's case)", _n(simulation.MAX_RUN_STEPS), "the run, before it starts"),
        ("commands of a table (`~/play`, a run file's commands for `commands_from` and "
         "`vce_replay`, a scenario sampled by `vce_scenario` at `--rate-hz`)",
         _n(command_table.MAX_EVENTS), "the table's reader"),
        ("messages `vce_replay` holds (`--topics all`: every message)",
         _n(playlist.MAX_MESSAGES), "`vce_replay`"),
        ("signal values of one run file `vce_sim compare` holds",
         _n(compare.MAX_SIGNAL_VALUES), "`vce_sim compare`"),
        ("cases of a study (grid x sample)", _n(study.MAX_CASES), "`Study.load`"),
        ("fuel flows of `vce_sim linearize --sweep`", _n(linear_cli.MAX_SWEEP),
         "`vce_sim linearize`"),
        ("`vce_sim tune --particles`, `--iterations`",
         f"{tune_cli.PARTICLES[1]:,}, {tune_cli.ITERATIONS[1]:,}", "`vce_sim tune`"),
        ("`vce_sim bench --repeats`", _n(cli.MAX_REPEATS), "`vce_sim bench`"),
        ("local worker processes (`--workers`)", _n(executor.MAX_WORKERS), "the executor"),
        ("a virtual volume (`volumes`, `--volumes`, a volumes table, a study)",
         f"{low:g}..{high:g} m^3", "the solver"),
    ]
    return table(("input", "at most", "refused by"), rows)
