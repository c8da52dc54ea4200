"""The Python package's structure: no import cycle, no oversized file, and every module's
docstring examples run and print what they show.

The import graph is built with :mod:`ast` over ``python/clothfold``: an edge for every import of a
``clothfold`` module, at module level and inside functions alike (a lazy import that closes a
cycle is still a cycle, only hidden until the function runs). Imports under ``if TYPE_CHECKING:``
are left out: they never run. ``from clothfold.pkg import name`` is an edge to the submodule
``clothfold.pkg.name`` when there is one, else to the package itself. The implicit import of a
module's parent packages is not an edge: every package imports its own submodules, so counting
it would make each of them a cycle; an explicit import of a package's ``__init__`` still is one.
"""

from __future__ import annotations

import ast
import doctest
import importlib
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "python" / "clothfold"

#: The most lines a file of the package may have.
MAX_LINES = 500


def module_name(path: Path, root: Path) -> str:
    """Dotted name of ``path`` inside the package rooted at ``root`` (``root.name`` first)."""
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.AST, name: str, is_package: bool) -> list[tuple[str, str | None]]:
    """``(module, imported name or None)`` of every import that can run, at any depth."""
    found: list[tuple[str, str | None]] = []

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.extend((alias.name, None) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = name.split(".") if is_package else name.split(".")[:-1]
                anchor = anchor[: len(anchor) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            found.extend((base, alias.name) for alias in node.names)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found


def import_graph(root: Path) -> dict[str, set[str]]:
    """Module -> the package's modules it imports (see the module docs)."""
    files = {module_name(p, root): p for p in sorted(root.rglob("*.py"))}
    # compiled modules (known by their stubs) import nothing of the package
    native = {module_name(p, root) for p in root.rglob("*.pyi")} - set(files)
    top = root.name
    graph: dict[str, set[str]] = {}
    for name, path in files.items():
        edges: set[str] = set()
        tree = ast.parse(path.read_text(), filename=str(path))
        for module, imported in _imports(tree, name, path.name == "__init__.py"):
            if module != top and not module.startswith(top + "."):
                continue
            sub = f"{module}.{imported}"
            target = sub if imported and (sub in files or sub in native) else module
            if target in files and target != name:
                edges.add(target)
        graph[name] = edges
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as ``[a, b, ..., a]``, or ``None`` when it is acyclic."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*path[path.index(nxt) :], nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for start in sorted(graph):
        if start not in state and (cycle := visit(start)):
            return cycle
    return None


def test_the_package_has_no_import_cycle() -> None:
    graph = import_graph(PACKAGE)
    assert len(graph) > 50 and sum(map(len, graph.values())) > 100  # the graph was really built
    assert find_cycle(graph) is None, " -> ".join(find_cycle(graph) or [])


def _write(root: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    return root / "pkg"


def test_the_cycle_check_finds_lazy_relative_and_package_cycles(tmp_path: Path) -> None:
    base = {"pkg/__init__.py": "", "pkg/sub/__init__.py": "from pkg.sub.b import B\n"}
    lazy = _write(
        tmp_path / "lazy",
        {**base, "pkg/a.py": "import pkg.c\n", "pkg/c.py": "def f():\n    from pkg.a import x\n"},
    )
    assert find_cycle(import_graph(lazy)) == ["pkg.a", "pkg.c", "pkg.a"]
    relative = _write(
        tmp_path / "rel", {**base, "pkg/sub/b.py": "from . import c\n", "pkg/sub/c.py": "from .b import B\n"}
    )
    assert find_cycle(import_graph(relative)) == ["pkg.sub.b", "pkg.sub.c", "pkg.sub.b"]
    package = _write(tmp_path / "pkg", {**base, "pkg/sub/b.py": "from pkg.sub import B\n"})
    assert find_cycle(import_graph(package)) == ["pkg.sub", "pkg.sub.b", "pkg.sub"]
    typed = _write(
        tmp_path / "typed",
        {
            **base,
            "pkg/sub/b.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg.sub import B\n",
        },
    )
    assert find_cycle(import_graph(typed)) is None


def test_no_file_is_over_the_line_limit() -> None:
    sizes = {p.relative_to(PACKAGE).as_posix(): len(p.read_text().splitlines()) for p in PACKAGE.rglob("*.py")}
    assert {name: n for name, n in sizes.items() if n > MAX_LINES} == {}


MODULES = sorted(n for n in import_graph(PACKAGE) if n != "clothfold.__main__")


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name: str) -> None:
    """Every module's docstring examples run and print what they show (``__main__`` would run
    the command)."""
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0
    source = Path(module.__file__ or "").read_text()
    assert (result.attempted > 0) == (">>> " in source)
