"""No module of vce_ros uses another vce_ros module's private (underscore) names.

Read with ``ast``, nothing imported: ``from vce_ros.x import _name`` and ``x._name`` (``x``
an imported vce_ros module) fail unless the name is the module's own; dunder names
(``__version__``) are public. ``ALLOWED`` names the reach-ins left for the solvers'
owner: they are inside ``vce_ros/engine/solvers/``, which this test does not ask to change
(none today).
"""
import ast
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
# (module, "imported.module._name") pairs still allowed, each inside engine/solvers
ALLOWED = frozenset()


def _modules(package):
    out = {}
    for path in sorted(package.rglob("*.py")):
        parts = list(path.relative_to(package.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _private(name):
    return name.startswith("_") and not name.startswith("__")


def reach_ins(package):
    """Every (module, "other.module._name") of a private name used across modules."""
    modules = _modules(package)
    found = set()
    for name, path in modules.items():
        tree = ast.parse(path.read_text(), str(path))
        aliases = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module and not node.level and \
                    node.module.split(".")[0] == package.name:
                for alias in node.names:
                    full = f"{node.module}.{alias.name}"
                    if full in modules:
                        aliases[alias.asname or alias.name] = full
                    elif _private(alias.name) and node.module != name:
                        found.add((name, full))
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name in modules and alias.asname:
                        aliases[alias.asname] = alias.name
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and _private(node.attr):
                target = aliases.get(node.value.id) if isinstance(node.value, ast.Name) else None
                if target is None and isinstance(node.value, ast.Attribute):
                    target = ast.unparse(node.value)
                    target = target if target in modules else None
                if target and target != name:
                    found.add((name, f"{target}.{node.attr}"))
    return found


def test_no_module_uses_another_modules_private_names():
    found = reach_ins(ROOT / "vce_ros")
    bad = sorted(found - ALLOWED)
    assert not bad, "private names used across modules:\n" + "\n".join(
        f"{m} uses {n}" for m, n in bad)
    assert all(m.startswith("vce_ros.engine.solvers") for m, _ in ALLOWED)
    stale = sorted(ALLOWED - found)
    assert not stale, f"allowed reach-ins that are gone (drop them from ALLOWED): {stale}"


def test_the_check_finds_both_forms(tmp_path):
    pkg = tmp_path / "vce_ros"
    (pkg / "a").mkdir(parents=True)
    (pkg / "__init__.py").write_text('__version__ = "0"\n')
    (pkg / "a" / "__init__.py").write_text("")
    (pkg / "a" / "core.py").write_text("def _helper():\n    pass\n\n\n_TABLE = 1\n")
    (pkg / "a" / "user.py").write_text(
        "from vce_ros import __version__\nfrom vce_ros.a import core\n"
        "from vce_ros.a.core import _TABLE\nimport vce_ros.a.core\n\n"
        "core._helper()\nvce_ros.a.core._helper()\n")
    assert reach_ins(pkg) == {("vce_ros.a.user", "vce_ros.a.core._TABLE"),
                              ("vce_ros.a.user", "vce_ros.a.core._helper")}
