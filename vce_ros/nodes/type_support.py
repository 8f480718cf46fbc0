"""Message type supports loaded without ROS's message code generator.

A ROS message class loads its C type support the first time a publisher, subscription or
service uses it, through ``rosidl_generator_py.import_type_support``. Importing that package
also imports its code generator (``generate_py``: the IDL parser, lark and the empy templates),
which a running node never calls: some 60-70 ms of every node's and player's start.
``without_code_generator`` puts the package in ``sys.modules`` holding only
``import_type_support``, read from the package's own ``import_type_support_impl``; where that
module is not there (another rosidl release) or the package is already imported, it changes
nothing and the package imports whole as before.
"""
from __future__ import annotations

import importlib
import importlib.util
import sys

PACKAGE = "rosidl_generator_py"
TYPE_SUPPORT_MODULE = f"{PACKAGE}.import_type_support_impl"


def without_code_generator() -> bool:
    """Make ``rosidl_generator_py`` the type-support import alone; True if it now is."""
    if PACKAGE in sys.modules:
        return False
    spec = importlib.util.find_spec(PACKAGE)
    if spec is None or spec.submodule_search_locations is None:
        return False
    sys.modules[PACKAGE] = package = importlib.util.module_from_spec(spec)  # not executed
    try:
        impl = importlib.import_module(TYPE_SUPPORT_MODULE)
        package.import_type_support = impl.import_type_support
    except (ImportError, AttributeError):
        del sys.modules[PACKAGE]
        sys.modules.pop(TYPE_SUPPORT_MODULE, None)
        return False
    package.__all__ = ["import_type_support"]
    return True


__all__ = ["without_code_generator", "PACKAGE"]
