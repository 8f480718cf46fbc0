"""Package layout: the import graph of vce_ros modules (read with ``ast``, nothing imported).

Folder ranks, lowest first: engine (0) < devices, control (1) < plant (2) < runs (3) <
nodes (4) < tools (5) < docgen (6). A module imports only from its own folder or a lower rank;
the package root ``vce_ros`` (``__version__``) is open to all but engine. rclpy is imported in
``nodes`` alone, but for its two graph-free modules (message bytes, QoS values) in ``runs``;
ROS message packages in ``runs``, ``nodes`` and above.
"""
import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "vce_ros"
RANKS = {"engine": 0, "devices": 1, "control": 1, "plant": 2, "runs": 3, "nodes": 4, "tools": 5,
         "docgen": 6}
ROS_ROOTS = {"rclpy", "rosidl_runtime_py", "rosbag2_py", "ament_index_python", "launch",
             "launch_ros", "rcl_interfaces", "rosgraph_msgs", "builtin_interfaces"}
ROS_LAYER = "nodes"  # the one folder that may use a ROS graph (rclpy)
# what of ROS each folder below may import: the run-file format encodes messages (rclpy's
# serialization), records QoS values and reads message definitions, with no ROS graph
GRAPH_FREE_ROS = {"runs": ("rclpy.serialization", "rclpy.qos", "ament_index_python")}
MESSAGES_FROM = ("runs", "nodes", "tools", "docgen")  # folders that may import ROS messages
MAX_LINES = 400


def _module_name(path, root):
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules(package=PACKAGE):
    """Module name -> (path, parsed tree) of every .py file under ``package``."""
    return {_module_name(p, package.parent): (p, ast.parse(p.read_text(), str(p)))
            for p in sorted(package.rglob("*.py"))}


def _imports(name, path, tree):
    """Every absolute module name the module imports (``from a import b`` gives a and a.b)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(parent + ([node.module] if node.module else []))
            out.add(base)
            out.update(f"{base}.{alias.name}" for alias in node.names)
    return out


def _graph(modules):
    """vce_ros module -> the vce_ros modules it imports (names resolved to real modules)."""
    graph = {}
    for name, (path, tree) in modules.items():
        graph[name] = {m for m in _imports(name, path, tree) if m in modules and m != name}
    return graph


def _is_ros(module):
    root = module.split(".")[0]
    return root in ROS_ROOTS or root.endswith(("_msgs", "_srvs", "_interfaces"))


def _folder(module):
    """Top folder of a vce_ros module ("engine", ...), None for the package root."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def _cycle(graph):
    """One import cycle as a list of modules, or None."""
    state, stack = {}, []

    def visit(node):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def _rank_violations(graph):
    bad = []
    for module, targets in graph.items():
        folder = _folder(module)
        if folder is None:  # vce_ros/__init__.py
            continue
        if folder not in RANKS:
            bad.append(f"{module}: in no known folder ({', '.join(RANKS)})")
            continue
        for target in sorted(targets):
            tfolder = _folder(target)
            if tfolder is None:
                if folder == "engine":
                    bad.append(f"{module} -> {target}")
            elif tfolder != folder and RANKS.get(tfolder, 99) >= RANKS[folder]:
                bad.append(f"{module} -> {target}")
    return bad


@pytest.fixture(scope="module")
def modules():
    """The package's modules, parsed once for this module's tests (not at collection)."""
    return _modules()


@pytest.fixture(scope="module")
def graph(modules):
    return _graph(modules)


def test_graph_is_read(graph):
    assert "vce_ros.engine.solvers.simulation" in graph["vce_ros.tools.cli"]


def test_no_import_cycle(graph):
    assert _cycle(graph) is None, " -> ".join(_cycle(graph))


def test_no_folder_cycle(graph):
    folders = {}
    for module, targets in graph.items():
        if _folder(module):
            folders.setdefault(_folder(module), set()).update(
                _folder(t) for t in targets if _folder(t) not in (None, _folder(module)))
    assert _cycle(folders) is None, " -> ".join(_cycle(folders))


def test_engine_is_ros_free_and_self_contained(modules):
    bad = []
    for name, (path, tree) in modules.items():
        if not name.startswith("vce_ros.engine"):
            continue
        for m in sorted(_imports(name, path, tree)):
            if _is_ros(m) or (m.split(".")[0] == "vce_ros" and not m.startswith("vce_ros.engine")):
                bad.append(f"{name} -> {m}")
    assert not bad, "\n".join(bad)


def _is_message_package(module):
    root = module.split(".")[0]
    return root.endswith(("_msgs", "_srvs", "_interfaces")) and root != "rcl_interfaces"


def _ros_violations(modules):
    """Imports of ROS outside what a module's folder may import (rclpy: ``nodes`` only)."""
    bad = []
    for name, (path, tree) in modules.items():
        folder = _folder(name)
        if folder == ROS_LAYER:
            continue
        for m in sorted(_imports(name, path, tree)):
            if not _is_ros(m):
                continue
            allowed = any(m == a or m.startswith(a + ".")
                          for a in GRAPH_FREE_ROS.get(folder, ()))
            if allowed or (_is_message_package(m) and folder in MESSAGES_FROM):
                continue
            bad.append((name, m))
    # ``from a import b`` reads as a and a.b: name the module alone
    return [f"{name} -> {m}" for name, m in bad
            if (name, m.rpartition(".")[0]) not in bad]


def test_ros_only_in_the_ros_layer(modules):
    bad = _ros_violations(modules)
    assert not bad, "ROS imported outside vce_ros.nodes:\n" + "\n".join(bad)


def test_folder_ranks(graph):
    bad = _rank_violations(graph)
    assert not bad, "imports that point up or sideways:\n" + "\n".join(bad)


def test_module_length(modules):
    long = []
    for name, (path, tree) in modules.items():
        n = len(path.read_text().splitlines())
        doc = ast.get_docstring(tree) or ""
        if n > MAX_LINES and not any(line.startswith("Length:") for line in doc.splitlines()):
            long.append(f"{path.relative_to(ROOT)}: {n} lines and no 'Length:' line")
    assert not long, "\n".join(long)


def test_rules_catch_the_old_flat_layout(tmp_path):
    """The checks fail on a flat package like the one before the folders existed."""
    flat = tmp_path / "vce_ros"
    (flat / "engine").mkdir(parents=True)
    (flat / "__init__.py").write_text('"""root."""\n')
    (flat / "engine" / "__init__.py").write_text('"""engine."""\n')
    (flat / "engine" / "gas.py").write_text("import rclpy\nfrom vce_ros import cli\n")
    (flat / "cli.py").write_text("def main():\n    from .paper import run_paper\n")
    (flat / "paper.py").write_text("from .cli import main\n" + "x = 1\n" * (MAX_LINES + 1))
    graph = _graph(_modules(flat))
    assert _cycle(graph)
    assert "vce_ros.cli: in no known folder (" + ", ".join(RANKS) + ")" in _rank_violations(graph)
    assert "vce_ros.engine.gas -> vce_ros" in _rank_violations(graph)
    assert _is_ros("rclpy") and _is_ros("std_msgs.msg")


def test_ros_rule_catches_rclpy_outside_the_ros_layer(tmp_path):
    """An rclpy graph in plant, runs or tools, a message in plant, fail; runs' bytes pass."""
    root = tmp_path / "vce_ros"
    for folder in ("plant", "runs", "nodes", "tools"):
        (root / folder).mkdir(parents=True)
        (root / folder / "__init__.py").write_text('"""x."""\n')
    (root / "__init__.py").write_text('"""root."""\n')
    (root / "plant" / "a.py").write_text("from rclpy.node import Node\nimport std_msgs.msg\n")
    (root / "tools" / "b.py").write_text("import rclpy\n")
    (root / "runs" / "c.py").write_text("from rclpy.serialization import serialize_message\n"
                                        "from rclpy.node import Node\n")
    (root / "nodes" / "d.py").write_text("import rclpy\nfrom rclpy.node import Node\n")
    assert _ros_violations(_modules(root)) == [
        "vce_ros.plant.a -> rclpy.node", "vce_ros.plant.a -> std_msgs.msg",
        "vce_ros.runs.c -> rclpy.node", "vce_ros.tools.b -> rclpy"]


@pytest.mark.parametrize("folder", sorted(RANKS) + ["engine/" + d for d in
                                                    ("thermo", "components", "maps", "solvers",
                                                     "tuning")])
def test_folder_docstring_says_what_it_may_import(folder):
    doc = ast.get_docstring(ast.parse((PACKAGE / folder / "__init__.py").read_text())) or ""
    assert "May import" in doc, f"vce_ros/{folder}/__init__.py"


ENTRY_POINTS = ("run_inputs", "run_steps", "step", "solve", "solve_loop", "state_rates",
                "traced_step", "residuals", "loop_residuals")
MAX_ENTRY_ARGS = 10


def test_solver_kernels_take_the_grouped_model_and_work():
    """The engine's fixed inputs go in as one ``model`` and a run's arrays as one ``work``.

    No function of ``engine/solvers`` takes ``prm``, ``maps`` and ``sc`` apart any more (they
    are ``flowpath.Model``), and no solver entry point takes more than ``MAX_ENTRY_ARGS``
    arguments (``nr.run_inputs`` took 14, ``improved.run_inputs`` 16).
    """
    apart, long = [], []
    for name, (path, tree) in _modules(PACKAGE / "engine").items():
        if ".solvers." not in name:
            continue
        for node in ast.walk(tree):
            if not isinstance(node, ast.FunctionDef):
                continue
            args = [a.arg for a in node.args.args]
            if {"prm", "maps", "sc"} <= set(args):
                apart.append(f"{name}.{node.name}")
            if node.name in ENTRY_POINTS and len(args) > MAX_ENTRY_ARGS:
                long.append(f"{name}.{node.name} ({len(args)})")
    assert not apart, f"take prm, maps, sc apart: {apart}"
    assert not long, f"solver entry points with more than {MAX_ENTRY_ARGS} arguments: {long}"
