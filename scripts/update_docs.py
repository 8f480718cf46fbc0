#!/usr/bin/env python3
"""Rewrite the generated blocks of README.md and docs/*.md; --check: exit 1 naming stale ones.

The generator is ``vce_ros.docgen`` (``render.main``).
"""
import importlib.util
import sys
from pathlib import Path

if importlib.util.find_spec("vce_ros") is None:  # a checkout without vce_ros installed
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from vce_ros.docgen.render import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
