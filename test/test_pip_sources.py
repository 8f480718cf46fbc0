"""``scripts/pip_sources.py``: pip's package sources handed to uv by ``scripts/setup.sh``.

pip's settings as ``pip config list`` prints them become uv's arguments: the index of the
scope that wins in pip (a ``PIP_*`` variable over the files), every extra index, find-links
and constraints file, each item of a value of several; other settings are left out. The
script is run as ``setup.sh`` runs it, on its standard input.
"""
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "pip_sources.py"


def _arguments(listing: str) -> list[str]:
    out = subprocess.run([sys.executable, str(SCRIPT)], input=listing, capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    return out.stdout.splitlines()


def test_the_winning_index_and_every_other_source():
    listing = ("global.index-url='https://global.example/simple'\n"
               ":env:.index-url='https://variable.example/simple'\n"
               "user.index-url='https://user.example/simple'\n"
               "global.extra-index-url='file:///a/simple file:///b/simple'\n"
               ":env:.find-links='/wheels'\n"
               "global.constraint='/etc/pip/constraints.txt'\n"
               "global.timeout='180'\n"
               "global.cert='/etc/ssl/cert.pem'\n")
    assert _arguments(listing) == [
        "--index-url", "https://variable.example/simple",
        "--extra-index-url", "file:///a/simple", "--extra-index-url", "file:///b/simple",
        "--find-links", "/wheels", "--constraint", "/etc/pip/constraints.txt"]


def test_the_site_file_wins_over_the_users_and_the_machines():
    listing = ("global.index-url='https://global.example/simple'\n"
               "site.index-url='https://site.example/simple'\n"
               "user.index-url='https://user.example/simple'\n")
    assert _arguments(listing) == ["--index-url", "https://site.example/simple"]


def test_no_source_set_gives_no_argument():
    assert _arguments("global.timeout='60'\n") == []
    assert _arguments("") == []
