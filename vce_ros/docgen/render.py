"""Rewrite the generated blocks of README.md and docs/*.md from the code.

A generated block is the text between ``<!-- BEGIN generated:NAME -->`` and
``<!-- END generated:NAME -->``; NAME (``kind`` or ``kind:argument``) picks the function of
``KINDS`` that writes it. ``scripts/update_docs.py`` (``main``) rewrites every block in place;
``--check`` writes nothing and exits 1 naming the stale blocks (``test/test_docs.py`` runs it).

Where the figures come from: the node parameter tables (``vce_ros.nodes.plant_node``,
``vce_ros.nodes.speed_controller``), the outputs module, the engine and its design point,
argparse and the nodes' ``--help``, runs made here (NR steady states, an offline run file, the
speed controller offline, linear models against 1 % steps, one short ``vce_sim`` call per JSON
table), and files the code wrote (``docs/paper/report.json`` by ``vce_sim paper``,
``config/volumes_tuned.yaml`` by ``vce_sim tune``/``scripts/e4_adaptive.py``). Nothing here
times anything: figures that are wall times come from those files. Run it after changing the
engine, a solver, a parameter, a topic or a command line (a few seconds; longer while numba
compiles after a change).
"""
import argparse
import contextlib
import os
import re

from vce_ros.docgen import interface, json_fields, limits, model, paper, studies
from vce_ros.docgen.common import root

FILES = ("README.md", "docs/INTERFACE.md", "docs/MODEL.md")
BLOCK = re.compile(r"(<!-- BEGIN generated:(?P<name>[^>]+?) -->\n)(?P<body>.*?)"
                   r"(<!-- END generated:(?P=name) -->)", re.S)
HELP_COLUMNS = "100"  # argparse wraps help to the terminal width: the usage blocks fix it
KINDS = {"executables": interface.executables, "usage": interface.usage,
         "parameters": interface.parameters, "topics": interface.topics,
         "stations": interface.stations, "design-point": model.design_point, "maps": model.maps,
         "volumes": model.volumes, "tuned-volumes": model.tuned_volumes,
         "conservation": model.conservation,
         "scenarios": studies.scenarios, "e1": paper.e1, "paper": paper.paper,
         "imv-fidelity": paper.imv_fidelity, "controller": paper.controller,
         "mcap-size": interface.mcap_size, "json": json_fields.json_fields,
         "metadata": json_fields.metadata, "linear": paper.linear_models,
         "health": studies.health, "dataset": studies.dataset, "studies": studies.studies,
         "envelope": studies.envelope_figures, "envelope-reheat": studies.envelope_reheat,
         "reheat": studies.reheat_figures, "modes": model.modes,
         "batch-columns": studies.batch_columns, "fault-ranges": studies.fault_ranges,
         "limits": limits.limits}


def render(name):
    """Body of block ``name`` (``kind`` or ``kind:argument``)."""
    kind, _, arg = name.partition(":")
    if kind not in KINDS:
        raise KeyError(f"unknown generated block {name!r}; kinds: {', '.join(KINDS)}")
    return KINDS[kind](arg).rstrip() + "\n"


def rewrite(text):
    """(new text, names of the blocks that changed)."""
    changed = []

    def one(m):
        body = render(m["name"])
        if body != m["body"]:
            changed.append(m["name"])
        return m.group(1) + body + m.group(4)
    return BLOCK.sub(one, text), changed


@contextlib.contextmanager
def _in_checkout(folder):
    """In ``folder`` (the vce_sim examples' paths are relative to it), help ``HELP_COLUMNS`` wide.

    The working folder and ``COLUMNS`` are restored after.
    """
    cwd, columns = os.getcwd(), os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = HELP_COLUMNS
    os.chdir(folder)
    try:
        yield
    finally:
        os.chdir(cwd)
        if columns is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = columns


def main(argv=None):
    """Rewrite (or with --check only compare) the generated blocks; exit code."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 if a block is stale")
    stale = []
    with _in_checkout(root()):
        args = p.parse_args(argv)
        for rel in FILES:
            path = root() / rel
            new, changed = rewrite(path.read_text())
            stale += [f"{rel}: {name}" for name in changed]
            if changed and not args.check:
                path.write_text(new)
    for line in stale:
        print(("stale " if args.check else "updated ") + line)
    return 1 if stale and args.check else 0
