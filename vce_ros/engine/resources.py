"""Where the package's data files are: config, engine, maps, scenarios, the tuned volumes.

The ``config`` tree is looked for, first found wins:

1. beside the modules, ``vce_ros/config`` (package data: ``pip install .``, a wheel, a
   colcon install; ``setup.py`` maps the source tree's ``config/`` there);
2. the share directory of the same install, ``<prefix>/share/vce_ros/config`` (the ament
   share directory that colcon installs, and where pip puts the data files), the prefix
   being the one whose ``lib/pythonX.Y/site-packages`` holds the modules;
3. the source tree, ``config/`` beside the ``vce_ros`` folder (a source or editable
   checkout: the files are used where they are edited).
"""
import os

PACKAGE = "vce_ros"
_MODULES = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # .../vce_ros


def _candidates(modules=_MODULES):
    """The places of the config tree, in the order they are tried."""
    yield os.path.join(modules, "config")
    site = os.path.dirname(modules)
    if os.path.basename(site) in ("site-packages", "dist-packages"):
        prefix = os.path.dirname(os.path.dirname(os.path.dirname(site)))
        yield os.path.join(prefix, "share", PACKAGE, "config")
    yield os.path.join(site, "config")


def find_config_dir(modules=_MODULES):
    """The config directory for the package modules in ``modules`` (first that exists).

    When none exists, the package-data place, so that a missing file is named where an
    installed package should have it.
    """
    places = list(_candidates(modules))
    return next((p for p in places if os.path.isdir(p)), places[0])


CONFIG_DIR = find_config_dir()
# the package's root for relative paths in run files: the folder that holds ``config``
PACKAGE_ROOT = os.path.dirname(CONFIG_DIR)
SCENARIO_DIR = os.path.join(CONFIG_DIR, "scenarios")


def config_path(*parts):
    """A file of the config tree: ``config_path("scenarios", "e2_fuel_cut.yaml")``."""
    return os.path.join(CONFIG_DIR, *parts)


def packaged_scenarios():
    """Names (file stems) of the packaged scenarios, sorted."""
    return sorted(f[:-5] for f in os.listdir(SCENARIO_DIR) if f.endswith(".yaml"))


def scenario_file(name):
    """A scenario argument as a file: a path as given, else a packaged scenario's name.

    ``e2_fuel_cut`` or ``e2_fuel_cut.yaml`` names ``config/scenarios/e2_fuel_cut.yaml`` of
    the installed package when no such file is in the working directory.
    """
    name = os.fspath(name)
    if os.path.exists(name) or os.path.dirname(name):
        return name
    stem = name[:-5] if name.endswith(".yaml") else name
    packaged = os.path.join(SCENARIO_DIR, stem + ".yaml")
    return packaged if os.path.isfile(packaged) else name
