"""Run scipy's own ``spatial.transform`` test suite against kinemath's classes.

The test modules that ship inside the installed scipy wheel
(``scipy/spatial/transform/tests/test_*.py``) are read as source, rewritten, and
executed in the namespace of a small stub module in this folder, where pytest
collects them like any other test file. The rewriting is deliberately small:

* ``from scipy.spatial.transform import Rotation, ...`` imports kinemath's classes
  instead (the only public names the suite uses).
* Imports of scipy's private modules (``_rotation_cy``, ``_rotation_xp``,
  ``_rigid_transform``, ``_rotation_spline``) bind placeholders, and every test whose
  body reaches into those modules, or into a private attribute of scipy's objects
  (``._backend``, ``._matrix``), is skipped with that reason. They test scipy's
  internals, not the public API.
* ``make_xp_test_case`` / ``make_xp_pytest_marks`` are replaced by equivalents that
  add no marks: scipy's versions look the functions up in scipy's capability tables,
  where kinemath's methods are (rightly) not registered. Only the numpy backend runs,
  through the ``xp`` fixture in ``conftest.py``.

Everything else, in particular scipy's assertion helpers (``xp_assert_close``,
``assert_allclose``, ``eager_warns``, ...), is scipy's own and runs unchanged.
Expected failures are listed, each with its reason, in ``expected_failures.py``.
"""

from __future__ import annotations

import ast
import importlib.util
import sys
from pathlib import Path

import pytest

#: Modules of scipy that the suite imports but kinemath does not replace.
PRIVATE_MODULES = (
    "scipy.spatial.transform._rotation_cy",
    "scipy.spatial.transform._rotation_xp",
    "scipy.spatial.transform._rigid_transform",
    "scipy.spatial.transform._rotation_spline",
)
#: Attributes of scipy's objects that are implementation details.
PRIVATE_ATTRIBUTES = frozenset({"_backend", "_matrix"})
#: The scipy helpers that consult scipy's capability tables.
XP_MARK_HELPERS = frozenset({"make_xp_test_case", "make_xp_pytest_marks"})


def scipy_tests_dir() -> Path:
    """The folder of the installed scipy's ``spatial.transform`` tests."""
    spec = importlib.util.find_spec("scipy.spatial.transform.tests")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("scipy with its test suite is required (pip install scipy)")
    return Path(next(iter(spec.submodule_search_locations)))


class _PrivatePlaceholder:
    """Stands for a private scipy module or function: any use skips the test."""

    def __init__(self, name: str):
        self._name = name

    def _skip(self):
        pytest.skip(f"uses scipy's private {self._name}")

    def __getattr__(self, attr):
        if attr.startswith("__"):
            raise AttributeError(attr)
        self._skip()

    def __call__(self, *args, **kwargs):
        self._skip()


def _no_marks(*funcs, capabilities_table=None):
    """``make_xp_test_case`` without scipy's capability tables: a no-op decorator."""
    return lambda test: test


def _no_mark_list(*funcs, capabilities_table=None):
    """``make_xp_pytest_marks`` without scipy's capability tables: no marks."""
    return []


class _Rewriter(ast.NodeTransformer):
    """Rewrites the imports and marks the tests that use scipy's internals."""

    def __init__(self):
        self.private_names: set[str] = set()

    def visit_ImportFrom(self, node: ast.ImportFrom):
        module = node.module or ""
        if module == "scipy.spatial.transform":
            node.module = "kinemath"
            return node
        if module in PRIVATE_MODULES:
            return [self._placeholder(a.asname or a.name, f"{module}.{a.name}") for a in node.names]
        if module == "scipy._lib._array_api":
            kept = [a for a in node.names if a.name not in XP_MARK_HELPERS]
            helpers = [a for a in node.names if a.name in XP_MARK_HELPERS]
            out: list[ast.stmt] = [ast.ImportFrom(module=module, names=kept, level=0)] if kept else []
            for a in helpers:
                target = "_no_marks" if a.name == "make_xp_test_case" else "_no_mark_list"
                out.append(ast.parse(f"{a.asname or a.name} = __harness__.{target}").body[0])
            return out
        return node

    def visit_Import(self, node: ast.Import):
        out: list[ast.stmt] = []
        for alias in node.names:
            if alias.name in PRIVATE_MODULES:
                out.append(self._placeholder(alias.asname or alias.name, alias.name))
            else:
                out.append(ast.Import(names=[alias]))
        return out

    def _placeholder(self, name: str, what: str) -> ast.stmt:
        self.private_names.add(name)
        return ast.parse(f"{name} = __harness__._PrivatePlaceholder({what!r})").body[0]

    def mark_private_tests(self, tree: ast.Module) -> None:
        for node in tree.body:
            if isinstance(node, ast.FunctionDef) and node.name.startswith("test"):
                reason = self._private_use(node)
                if reason:
                    mark = ast.parse(f"pytest.mark.skip(reason={reason!r})", mode="eval").body
                    node.decorator_list.insert(0, mark)

    def _private_use(self, func: ast.FunctionDef) -> str | None:
        for sub in ast.walk(func):
            if isinstance(sub, ast.Name) and sub.id in self.private_names:
                return f"reaches into scipy's private module ({sub.id})"
            if isinstance(sub, ast.Attribute) and sub.attr in PRIVATE_ATTRIBUTES:
                return f"reaches into scipy's private attribute {sub.attr}"
        return None


def load_scipy_tests(filename: str, namespace: dict) -> None:
    """Execute scipy's test module ``filename``, rewritten, in ``namespace``."""
    path = scipy_tests_dir() / filename
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    rewriter = _Rewriter()
    tree = rewriter.visit(tree)
    rewriter.mark_private_tests(tree)
    ast.fix_missing_locations(tree)
    namespace["__harness__"] = sys.modules[__name__]
    exec(compile(tree, str(path), "exec"), namespace)
