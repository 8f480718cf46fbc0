"""The launch files, read without running them (``launch`` has no wheel): their AST.

Every ``Node`` action names a console script of setup.py, only parameters its executable
declares (the plant's: its ParamSpec table; every node's: ``CLI.names`` and rclpy's own), and
files that the package ships; every ``LaunchConfiguration`` is declared; setup.py installs
each launch file to ``share/vce_ros/launch``.
"""
from __future__ import annotations

import ast
import importlib
import runpy
from pathlib import Path
from unittest import mock

import pytest
import yaml

from vce_ros.docgen.common import executable_module
from vce_ros.plant.node_cli import ROS_PARAMETERS

ROOT = Path(__file__).resolve().parents[1]
LAUNCH_FILES = sorted((ROOT / "launch").glob("*.launch.py"))


def _console_scripts():
    """{executable: module} of setup.py's console_scripts."""
    tree = ast.parse((ROOT / "setup.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == "console_scripts":
                    rows = [ast.literal_eval(e) for e in value.elts]
                    return {n.strip(): t.split(":")[0].strip()
                            for n, t in (r.split("=") for r in rows)}
    raise AssertionError("setup.py has no console_scripts")


SCRIPTS = _console_scripts()


def _declared_names(executable):
    """Parameter names the executable's node declares."""
    cli = importlib.import_module(executable_module(executable)).CLI
    return set(cli.names) | {row.name for row in ROS_PARAMETERS}


class LaunchFile:
    """One launch file's AST: its assignments, Node calls and launch arguments."""

    def __init__(self, path):
        self.path = path
        self.tree = ast.parse(path.read_text())
        self.names = {n.targets[0].id: n.value for n in ast.walk(self.tree)
                      if isinstance(n, ast.Assign) and isinstance(n.targets[0], ast.Name)}
        self.defaults = {}
        for call in self.calls("DeclareLaunchArgument"):
            kw = {k.arg: k.value for k in call.keywords}
            self.defaults[call.args[0].value] = ast.literal_eval(kw["default_value"])

    def calls(self, func):
        """Every call of ``func`` (a plain name) in the file."""
        return [n for n in ast.walk(self.tree) if isinstance(n, ast.Call)
                and isinstance(n.func, ast.Name) and n.func.id == func]

    def resolve(self, node):
        """A Name replaced by what it was assigned (recursively)."""
        while isinstance(node, ast.Name) and node.id in self.names:
            node = self.names[node.id]
        return node

    def elements(self, node):
        """The elements of a list expression, Names resolved and ``*starred`` spliced."""
        out = []
        for e in self.resolve(node).elts:
            if isinstance(e, ast.Starred):
                out += self.elements(e.value)
            else:
                out.append(self.resolve(e))
        return out

    def path_of(self, call):
        """The share path of a ``PathJoinSubstitution([FindPackageShare(...), ...])``."""
        parts = self.elements(call.args[0])
        head = parts[0]
        assert isinstance(head, ast.Call) and head.func.id == "FindPackageShare", ast.dump(head)
        assert head.args[0].value == "vce_ros"
        out = []
        for p in parts[1:]:
            if isinstance(p, ast.Call) and p.func.id == "LaunchConfiguration":
                out.append(self.defaults[p.args[0].value])
            else:
                out.append(ast.literal_eval(p))
        return ROOT.joinpath(*out)


@pytest.fixture(params=LAUNCH_FILES, ids=lambda p: p.name)
def launch_file(request):
    return LaunchFile(request.param)


def test_the_four_launch_descriptions_are_there():
    names = {p.name for p in LAUNCH_FILES}
    assert names == {"plant_scenario.launch.py", "plant_lockstep_controller.launch.py",
                     "two_engines.launch.py", "nr_beside_improved.launch.py"}
    for p in LAUNCH_FILES:
        tree = ast.parse(p.read_text())
        assert any(isinstance(n, ast.FunctionDef) and n.name == "generate_launch_description"
                   for n in tree.body), p.name


def test_every_node_names_a_console_script_and_only_its_parameters(launch_file):
    nodes = launch_file.calls("Node")
    assert nodes, launch_file.path.name
    for call in nodes:
        kw = {k.arg: k.value for k in call.keywords}
        assert ast.literal_eval(kw["package"]) == "vce_ros"
        executable = ast.literal_eval(kw["executable"])
        assert executable in SCRIPTS, f"{launch_file.path.name}: no console script {executable}"
        declared = _declared_names(executable)
        for item in launch_file.elements(kw.get("parameters", ast.List(elts=[]))):
            if isinstance(item, ast.Dict):
                names = {ast.literal_eval(k) for k in item.keys}
            else:  # a params file of the package
                path = launch_file.path_of(item)
                assert path.is_file(), f"{launch_file.path.name}: {path} is not shipped"
                names = set(yaml.safe_load(path.read_text())["/**"]["ros__parameters"])
            unknown = names - declared
            assert not unknown, f"{launch_file.path.name}: {executable} has no {unknown}"
        for item in launch_file.elements(kw.get("arguments", ast.List(elts=[]))):
            assert launch_file.path_of(item).is_file(), launch_file.path.name


def test_every_launch_configuration_is_declared_with_a_default(launch_file):
    used = {c.args[0].value for c in launch_file.calls("LaunchConfiguration")}
    assert used <= set(launch_file.defaults), used - set(launch_file.defaults)
    for path_call in launch_file.calls("PathJoinSubstitution"):
        assert launch_file.path_of(path_call).exists(), ast.dump(path_call)


def test_setup_installs_every_launch_file_to_the_share_directory(monkeypatch):
    monkeypatch.chdir(ROOT)
    with mock.patch("setuptools.setup") as setup:
        runpy.run_path(str(ROOT / "setup.py"))
    installed = {f for folder, files in setup.call_args.kwargs["data_files"]
                 if folder == "share/vce_ros/launch" for f in files}
    assert installed == {f"launch/{p.name}" for p in LAUNCH_FILES}
