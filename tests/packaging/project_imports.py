"""The project's Python packages and every import of their modules, read with ``ast`` (nothing is imported).

The packages and their directories come from ``pyproject.toml`` (``[tool.setuptools.package-dir]``);
each Python package is the one of the ROS package whose ``package.xml`` sits in the parent
directory.  Every import statement counts: at module level, inside a function, under
``if TYPE_CHECKING:`` or inside ``try``; each is recorded with where it sits, so a test can
choose which to count.
"""

from __future__ import annotations

import ast
import importlib.metadata
import sys
import tomllib
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path

__all__ = [
    "REPO",
    "ImportRef",
    "Module",
    "file_imports",
    "find_cycles",
    "import_graph",
    "is_ros",
    "is_stdlib",
    "package_dirs",
    "private_uses",
    "project_modules",
]

REPO = Path(__file__).resolve().parents[2]


@dataclass(frozen=True)
class ImportRef:
    """One imported module (or name from a module), as written in one file.

    Attributes:
        target: The module imported, dotted; for ``from a import b`` it is ``a.b`` when that is a
            module of the project, else ``a``.
        names: For ``from ... import``: the names imported; empty for ``import``.
        path: The importing file.
        line: Line of the statement.
        in_function: The statement is inside a function or method.
        type_checking: The statement is under ``if TYPE_CHECKING:``.
        optional: The statement is inside a ``try`` that catches ImportError.
    """

    target: str
    names: tuple[str, ...]
    path: Path
    line: int
    in_function: bool
    type_checking: bool
    optional: bool

    @property
    def top(self) -> str:
        """The top-level module (the distribution or ROS package it comes from)."""
        return self.target.split(".")[0]

    def where(self) -> str:
        return f"{self.path.relative_to(REPO)}:{self.line}"


@dataclass(frozen=True)
class Module:
    """A module of a project package."""

    name: str
    package: str
    path: Path
    imports: tuple[ImportRef, ...]


@cache
def package_dirs() -> dict[str, Path]:
    """Python package name -> its directory, as pyproject.toml installs them."""
    config = tomllib.loads((REPO / "pyproject.toml").read_text())
    return {name: REPO / path for name, path in config["tool"]["setuptools"]["package-dir"].items()}


def _module_names() -> dict[str, Path]:
    out = {}
    for package, directory in package_dirs().items():
        for path in sorted(directory.rglob("*.py")):
            parts = [package, *path.relative_to(directory).with_suffix("").parts]
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


@cache
def project_modules() -> dict[str, Module]:
    """Every module of every project package, with its imports."""
    names = _module_names()
    modules = {}
    for name, path in names.items():
        package = name.split(".")[0]
        imports = file_imports(path, name if path.name != "__init__.py" else f"{name}.__init__", set(names))
        modules[name] = Module(name=name, package=package, path=path, imports=tuple(imports))
    return modules


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _catches_import_error(node: ast.Try) -> bool:
    for handler in node.handlers:
        kinds = handler.type.elts if isinstance(handler.type, ast.Tuple) else [handler.type]
        if any(isinstance(k, ast.Name) and k.id in ("ImportError", "ModuleNotFoundError") for k in kinds):
            return True
    return False


class _Collector(ast.NodeVisitor):
    def __init__(self, path: Path, module: str, known: set[str]) -> None:
        self.path, self.module, self.known = path, module, known
        self.function, self.type_checking, self.optional = 0, 0, 0
        self.found: list[ImportRef] = []

    def _add(self, node: ast.stmt, target: str, names: tuple[str, ...] = ()) -> None:
        self.found.append(ImportRef(target, names, self.path, node.lineno, self.function > 0,
                                    self.type_checking > 0, self.optional > 0))

    def visit_Import(self, node: ast.Import) -> None:
        for alias in node.names:
            self._add(node, alias.name)

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        base = node.module or ""
        if node.level:
            parent = self.module.split(".")[: -node.level]
            base = ".".join([*parent, *([base] if base else [])])
        submodules = [a.name for a in node.names if f"{base}.{a.name}" in self.known]
        for name in submodules:
            self._add(node, f"{base}.{name}", (name,))
        rest = tuple(a.name for a in node.names if a.name not in submodules)
        if rest:
            self._add(node, base, rest)

    def _nested(self, node: ast.AST, attribute: str) -> None:
        setattr(self, attribute, getattr(self, attribute) + 1)
        self.generic_visit(node)
        setattr(self, attribute, getattr(self, attribute) - 1)

    def visit_FunctionDef(self, node: ast.FunctionDef) -> None:
        self._nested(node, "function")

    def visit_AsyncFunctionDef(self, node: ast.AsyncFunctionDef) -> None:
        self._nested(node, "function")

    def visit_If(self, node: ast.If) -> None:
        if not _is_type_checking(node.test):
            self.generic_visit(node)
            return
        self.type_checking += 1
        for child in node.body:
            self.visit(child)
        self.type_checking -= 1
        for child in node.orelse:
            self.visit(child)

    def visit_Try(self, node: ast.Try) -> None:
        if not _catches_import_error(node):
            self.generic_visit(node)
            return
        self.optional += 1
        for child in node.body:
            self.visit(child)
        self.optional -= 1
        for child in [*node.handlers, *node.orelse, *node.finalbody]:
            self.visit(child)


def file_imports(path: Path, module: str, known: set[str] | None = None) -> list[ImportRef]:
    """Every import in one file; ``module`` is its dotted name (for relative imports), ``known`` the project's."""
    collector = _Collector(path, module, set(_module_names()) if known is None else known)
    collector.visit(ast.parse(path.read_text(encoding="utf-8"), filename=str(path)))
    return collector.found


def _owner(target: str, modules: Iterable[str]) -> str | None:
    """The project module a dotted import target lives in (itself, or its nearest parent), if any."""
    known = set(modules)
    parts = target.split(".")
    while parts:
        if ".".join(parts) in known:
            return ".".join(parts)
        parts.pop()
    return None


def import_graph(modules: Mapping[str, Module]) -> dict[str, dict[str, list[ImportRef]]]:
    """Project module -> {project module it imports: the import statements}, over every kind of import."""
    graph: dict[str, dict[str, list[ImportRef]]] = {name: {} for name in modules}
    for name, module in modules.items():
        for ref in module.imports:
            owner = _owner(ref.target, modules)
            if owner is not None and owner != name:
                graph[name].setdefault(owner, []).append(ref)
    return graph


def find_cycles(graph: Mapping[str, Iterable[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for succ in graph.get(node, ()):
            if succ not in index:
                visit(succ)
                low[node] = min(low[node], low[succ])
            elif succ in on_stack:
                low[node] = min(low[node], index[succ])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return sorted(out)


def is_stdlib(top: str) -> bool:
    """True for the standard library (and ``__future__``)."""
    return top in sys.stdlib_module_names or top == "__future__"


@cache
def _distributions() -> Mapping[str, list[str]]:
    return importlib.metadata.packages_distributions()


def is_ros(target: str) -> bool:
    """True for ROS 2: rclpy, an interface package (``<pkg>.msg/srv/action``) or anything from a ``ros-*`` wheel."""
    parts = target.split(".")
    if parts[0] == "rclpy" or (len(parts) > 1 and parts[1] in ("msg", "srv", "action")):
        return True
    return any(d.startswith("ros-") for d in _distributions().get(parts[0], []))


def private_uses(path: Path, module: str) -> Iterator[tuple[int, str]]:
    """(line, what) for every ``_private`` name this file takes from another project module.

    Counted: ``from m import _x``; ``m._x`` where ``m`` is bound to a project module (``import m``,
    ``import a.m as m``, ``from a import m``); and importing a private module (``a._m``) from
    outside its parent package.  Dunder names (``__version__``) are public.
    """

    def private(name: str) -> bool:
        return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))

    def foreign_private_module(target: str) -> bool:
        """A project module with a private component, imported from outside the package that holds it."""
        parts = target.split(".")
        first = next((i for i, p in enumerate(parts) if private(p)), None)
        if first is None or _owner(target, known) is None:
            return False
        parent = ".".join(parts[:first])
        return not (module == parent or module.startswith(parent + "."))

    known = set(_module_names())
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    bound: dict[str, str] = {}  # local name -> the project module it stands for
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if _owner(alias.name, known):
                    top = alias.name.split(".")[0]
                    bound[alias.asname or top] = alias.name if alias.asname else top
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            for alias in node.names:
                if f"{node.module}.{alias.name}" in known:
                    bound[alias.asname or alias.name] = f"{node.module}.{alias.name}"
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0 and node.module != module:
            if foreign_private_module(node.module):
                yield node.lineno, f"private module {node.module}"
            for alias in node.names:
                if private(alias.name):
                    yield node.lineno, f"{node.module}.{alias.name}"
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if foreign_private_module(alias.name):
                    yield node.lineno, f"private module {alias.name}"
        elif isinstance(node, ast.Attribute) and private(node.attr):
            chain, value = [], node.value
            while isinstance(value, ast.Attribute):
                chain.append(value.attr)
                value = value.value
            if isinstance(value, ast.Name) and value.id in bound:
                target = ".".join([bound[value.id], *reversed(chain)])
                if target in known and target != module:
                    yield node.lineno, f"{target}.{node.attr}"
