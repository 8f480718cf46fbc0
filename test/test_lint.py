"""Lint: ruff with the flake8 (E, F, W) and pep257 (D) rules of the ros2 package template."""
import shutil
import subprocess
import sys


def test_ruff_clean():
    ruff = shutil.which("ruff") or [sys.executable, "-m", "ruff"]
    cmd = ([ruff] if isinstance(ruff, str) else ruff) + ["check", "vce_ros", "test", "launch", "setup.py"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
