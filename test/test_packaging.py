"""package.xml as rosdep and colcon read it: real keys, each used, each import declared.

The keys are ROS packages and ros/rosdistro keys (``ROSDISTRO_KEYS``, as rosdistro's
rosdep/python.yaml and jazzy/distribution.yaml name them), or this package's own pip keys
(rosdep/vce_ros.yaml). Every third-party top-level import of ``vce_ros`` and ``launch/``
maps to an exec_depend, of ``test/`` to a test_depend or an exec_depend; no key is declared
that nothing imports or runs. The run requirements (``requirements.txt`` and what its
distributions require, as installed) provide every third-party import of ``vce_ros``: an
installed package needs nothing of the test requirements.
"""
from __future__ import annotations

import ast
import re
import sys
import xml.etree.ElementTree as ET
from importlib import metadata
from pathlib import Path

import yaml
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]
# import name -> rosdep key
IMPORT_KEYS = {
    "rclpy": "rclpy", "rcl_interfaces": "rcl_interfaces", "lifecycle_msgs": "lifecycle_msgs",
    "std_msgs": "std_msgs", "sensor_msgs": "sensor_msgs", "geometry_msgs": "geometry_msgs",
    "diagnostic_msgs": "diagnostic_msgs", "rosgraph_msgs": "rosgraph_msgs",
    "std_srvs": "std_srvs", "builtin_interfaces": "builtin_interfaces",
    "ament_index_python": "ament_index_python", "launch": "launch", "launch_ros": "launch_ros",
    "numpy": "python3-numpy", "yaml": "python3-yaml", "matplotlib": "python3-matplotlib",
    "tqdm": "python3-tqdm", "numba": "python3-numba-pip", "mcap": "python3-mcap-pip",
    "zstandard": "python3-mcap-pip",  # a requirement of mcap
    "llvmlite": "python3-numba-pip",  # a requirement of numba (the version it was built with)
    "control": "python3-control-pip", "dask": "python3-dask-distributed-pip",
    "distributed": "python3-dask-distributed-pip", "pythonfmu": "python3-pythonfmu-pip",
    "fmpy": "python3-fmpy-pip",
    "pyarrow": "python3-pyarrow-pip", "foxglove": "python3-foxglove-sdk-pip",
    "pytest": "python3-pytest", "hypothesis": "python3-hypothesis",
    "rosbags": "python3-rosbags-pip", "scipy": "python3-scipy", "packaging": "python3-packaging",
    "websockets": "python3-websockets"}
# keys of ros/rosdistro (jazzy packages; rosdep/python.yaml keys), looked up there
ROSDISTRO_KEYS = {
    "rclpy", "rcl_interfaces", "lifecycle_msgs", "std_msgs", "sensor_msgs", "geometry_msgs",
    "diagnostic_msgs", "rosgraph_msgs", "std_srvs", "builtin_interfaces",
    "ament_index_python", "launch", "launch_ros", "python3-numpy", "python3-yaml",
    "python3-matplotlib", "python3-tqdm", "python3-pytest", "python3-pytest-timeout",
    "python3-pytest-xdist", "python3-hypothesis", "python3-scipy", "python3-rosbags-pip",
    "python3-packaging",
    "python3-ruff-pip", "python3-websockets"}
# test dependencies that no test imports, and where they are used
TEST_TOOLS = {"python3-pytest-timeout": ("test", "pytest.mark.timeout("),
              "python3-pytest-xdist": ("scripts/test.sh", "--dist loadfile"),
              "python3-ruff-pip": ("test/test_lint.py", '"ruff"')}
# a module whose import needs a package of its own (rclpy's lifecycle: its services' types)
IMPLIED = {"rclpy.lifecycle": "lifecycle_msgs"}
LOCAL_TEST_MODULES = {p.stem for p in (ROOT / "test").glob("*.py")}


def _depends():
    """{tag: [keys]} of package.xml's exec_depend and test_depend."""
    root = ET.parse(ROOT / "package.xml").getroot()
    return {tag: [e.text for e in root.iter(tag)] for tag in ("exec_depend", "test_depend")}


def _own_keys():
    return yaml.safe_load((ROOT / "rosdep" / "vce_ros.yaml").read_text())


def _imports(*folders):
    """Third-party top-level module names imported anywhere in the folders' .py files.

    A module of ``IMPLIED`` adds the name of the package it needs.
    """
    dotted = set()
    for folder in folders:
        for path in (ROOT / folder).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.Import):
                    dotted |= {a.name for a in node.names}
                elif isinstance(node, ast.ImportFrom) and node.level == 0:
                    dotted.add(node.module)
    names = {n.split(".")[0] for n in dotted} | {IMPLIED[n] for n in dotted & set(IMPLIED)}
    return {n for n in names if n not in sys.stdlib_module_names
            and n != "vce_ros" and n not in LOCAL_TEST_MODULES}


def _requirements(name):
    """The requirement lines of a requirements file (``Requirement``; no options, comments)."""
    lines = (line.split("#")[0].strip() for line in (ROOT / name).read_text().splitlines())
    return [Requirement(line) for line in lines if line and not line.startswith("-")]


def _needed(requirement, extras=()):
    """Whether an installed distribution's requirement applies here (markers, our extras)."""
    marker = requirement.marker
    return marker is None or any(marker.evaluate({"extra": e}) for e in (*extras, ""))


def _run_closure():
    """Canonical names of the installed distributions the run requirements pull in.

    ``requirements.txt``'s distributions with their extras, and what each requires in turn
    (installed metadata, markers evaluated here).
    """
    todo = [(canonicalize_name(r.name), tuple(r.extras)) for r in _requirements("requirements.txt")]
    seen = set()
    while todo:
        name, extras = todo.pop()
        if (name, extras) in seen:
            continue
        seen.add((name, extras))
        try:
            requires = metadata.distribution(name).requires or []
        except metadata.PackageNotFoundError:
            continue
        todo += [(canonicalize_name(r.name), tuple(r.extras)) for r in map(Requirement, requires)
                 if _needed(r, extras)]
    return {name for name, _ in seen}


def test_the_run_requirements_provide_every_import_of_the_package():
    """Each third-party import of vce_ros comes from a distribution requirements.txt pulls in.

    What an installed vce_ros has (pip install -r requirements.txt, then the wheel):
    ``test_install`` runs the installed package with the suite's packages on its path, so
    this is where a run dependency missing from requirements.txt is caught.
    """
    closure = _run_closure()
    test_only = {canonicalize_name(r.name) for r in _requirements("requirements-test.txt")}
    assert test_only - closure, "every test requirement is a run requirement too"
    providers = metadata.packages_distributions()
    missing = {name: providers.get(name) for name in _imports("vce_ros")
               if not {canonicalize_name(d) for d in providers.get(name, ())} & closure}
    assert not missing, f"imports of vce_ros no run requirement provides: {missing}"


def _requirement_names():
    names = set()
    for name in ("requirements.txt", "requirements-test.txt"):
        for line in (ROOT / name).read_text().splitlines():
            match = re.match(r"([A-Za-z0-9_.-]+)(\[[a-z,]+\])?", line.strip())
            if match and not line.startswith(("#", "-r")):
                names.add(match.group(1).lower())
                names |= set((match.group(2) or "[]")[1:-1].split(",")) - {""}
    return names


def test_every_key_is_a_rosdistro_key_or_one_of_the_shipped_yaml():
    own = _own_keys()
    for tag, keys in _depends().items():
        assert len(keys) == len(set(keys)), f"{tag} lists a key twice"
        for key in keys:
            assert key in ROSDISTRO_KEYS or key in own, f"{tag} {key} is no rosdep key"
    assert not ROSDISTRO_KEYS & set(own), "a shipped key shadows a rosdistro key"


def test_the_shipped_keys_install_the_requirements_by_pip():
    requirements = _requirement_names()
    for key, rules in _own_keys().items():
        assert key.endswith("-pip")
        assert set(rules) == {"debian", "ubuntu"}
        packages = {tuple(rule["pip"]["packages"]) for rule in rules.values()}
        assert len(packages) == 1, key
        for package in packages.pop():
            assert package.lower() in requirements, f"{key}: {package} not in requirements"


def test_every_import_of_the_package_is_an_exec_depend_and_every_exec_depend_is_used():
    declared = set(_depends()["exec_depend"])
    imported = _imports("vce_ros", "launch")
    unmapped = imported - set(IMPORT_KEYS)
    assert not unmapped, f"imports with no rosdep key in IMPORT_KEYS: {unmapped}"
    needed = {IMPORT_KEYS[n] for n in imported}
    assert needed - declared == set(), f"not in package.xml: {needed - declared}"
    assert declared - needed == set(), f"declared, imported nowhere: {declared - needed}"


def test_every_test_import_is_declared_and_every_test_depend_has_its_tests():
    depends = _depends()
    imported = _imports("test")
    assert not imported - set(IMPORT_KEYS), imported - set(IMPORT_KEYS)
    needed = {IMPORT_KEYS[n] for n in imported}
    missing = needed - set(depends["exec_depend"]) - set(depends["test_depend"])
    assert not missing, f"test imports not in package.xml: {missing}"
    for key in set(depends["test_depend"]) - needed:
        assert key in TEST_TOOLS, f"test_depend {key}: no test imports or runs it"
        where, text = TEST_TOOLS[key]
        files = [ROOT / where] if (ROOT / where).is_file() else (ROOT / where).rglob("*.py")
        assert any(text in f.read_text() for f in files), f"{key}: {text!r} not in {where}"
