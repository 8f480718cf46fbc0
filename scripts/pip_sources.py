#!/usr/bin/env python3
"""pip's package sources as ``uv pip install`` arguments, for ``scripts/setup.sh``.

Reads ``pip config list`` on standard input (lines ``SCOPE.KEY='VALUE'``: the files'
settings and the ``PIP_*`` variables, as ``:env:.KEY``) and prints, an argument a line, the
``--index-url`` pip would use (its scopes' precedence: a variable over the virtual
environment's file, over the user's, over the machine's) and every ``--extra-index-url``,
``--find-links`` and ``--constraint`` of any scope. A value may hold several items separated
by white space, as pip allows. Nothing is printed when none is set.

    .venv/bin/python -m pip config list | .venv/bin/python scripts/pip_sources.py
"""
from __future__ import annotations

import shlex
import sys

FLAGS = {"index-url": "--index-url", "extra-index-url": "--extra-index-url",
         "find-links": "--find-links", "constraint": "--constraint"}
PRECEDENCE = (":env:", "site", "user", "global")  # the first one that sets a value wins


def _rank(scope: str) -> int:
    """Where ``scope`` stands in ``PRECEDENCE`` (an unknown one last)."""
    return PRECEDENCE.index(scope) if scope in PRECEDENCE else len(PRECEDENCE)


def uv_arguments(config_lines) -> list[str]:
    """The uv arguments of ``pip config list``'s lines."""
    indexes, more = {}, []
    for line in config_lines:
        name, _, value = line.strip().partition("=")
        scope, _, key = name.rpartition(".")
        flag = FLAGS.get(key)
        items = " ".join(shlex.split(value)).split() if flag else []
        if not items:
            continue
        if flag == "--index-url":
            indexes[scope] = items[-1]
        else:
            more += [word for item in items for word in (flag, item)]
    index = ["--index-url", indexes[min(indexes, key=_rank)]] if indexes else []
    return index + more


if __name__ == "__main__":
    sys.stdout.write("".join(f"{word}\n" for word in uv_arguments(sys.stdin)))
