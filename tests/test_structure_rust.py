"""The Rust core's module structure: no import cycle among the crate's top modules or among the
cloth simulator's groups (model, integrators, collision, simulation, ...), and no source file
over 500 lines outside tests.

The graph comes from the sources themselves: every ``crate::...`` path (in ``use`` trees,
braces expanded, or inline) and every ``super::...`` path of a ``use`` names the module it
depends on.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parent.parent / "rust" / "clothfold-core" / "src"
SOURCES = [SRC.parent.parent / "clothfold-core" / "src", SRC.parent.parent / "clothfold-py" / "src"]

_USE = re.compile(r"^(?P<indent>[ \t]*)(?:pub(?:\([^)]*\))?\s+)?use\s+(?P<tree>[^;]+);", re.MULTILINE)
_INLINE = re.compile(r"\bcrate((?:::[A-Za-z_][A-Za-z0-9_]*)+)")
_COMMENT = re.compile(r"//[^\n]*")


def module_of(path: Path, root: Path) -> tuple[str, ...]:
    """The module path of a source file: ``cloth/model/mesh.rs`` is ``("cloth", "model", "mesh")``."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] in ("mod", "lib"):
        parts.pop()
    return tuple(parts)


def expand(tree: str) -> list[str]:
    """The paths of a ``use`` tree, braces expanded: ``a::{b, c::d}`` gives ``a::b``, ``a::c::d``."""
    tree = re.sub(r"\s+", "", re.sub(r"\s+as\s+", "@", tree))
    depth, start = 0, tree.find("{")
    if start < 0:
        return [tree.split("@")[0]]
    prefix, inner = tree[:start], tree[start + 1 : tree.rindex("}")]
    items, current = [], ""
    for ch in inner:
        depth += ch == "{"
        depth -= ch == "}"
        if ch == "," and depth == 0:
            items.append(current)
            current = ""
        else:
            current += ch
    items.append(current)
    out = []
    for item in filter(None, items):
        for path in expand(item):
            out.append(prefix.rstrip(":") if path == "self" else prefix + path)
    return out


def dependencies(text: str, module: tuple[str, ...]) -> set[tuple[str, ...]]:
    """The module paths a file of module ``module`` refers to (items included; trim them later)."""
    text = _COMMENT.sub("", text)
    found: set[tuple[str, ...]] = set()
    for m in _USE.finditer(text):
        # A `use super::` inside an inline module (indented) refers to the file's own module.
        base = module if m.group("indent") else module[:-1]
        for path in expand(m.group("tree")):
            parts = path.split("::")
            if parts[0] == "crate":
                found.add(tuple(parts[1:]))
            elif parts[0] == "super":
                parts.pop(0)
                up = base
                while parts and parts[0] == "super":
                    parts.pop(0)
                    up = up[:-1]
                found.add(up + tuple(parts))
    for m in _INLINE.finditer(text):
        found.add(tuple(m.group(1).strip(":").split("::")))
    return found


def graph(root: Path, level: tuple[str, ...]) -> dict[str, set[str]]:
    """Edges among the children of module ``level`` (``()`` for the crate's top modules)."""
    edges: dict[str, set[str]] = {}
    depth = len(level)
    for path in sorted(root.rglob("*.rs")):
        module = module_of(path, root)
        if module[:depth] != level or len(module) <= depth:
            continue
        source = module[depth]
        edges.setdefault(source, set())
        for target in dependencies(path.read_text(), module):
            if target[:depth] == level and len(target) > depth and target[depth] != source:
                edges[source].add(target[depth])
    return edges


def find_cycle(edges: Mapping[str, Iterable[str]]) -> list[str] | None:
    """A cycle of ``edges`` as a list of nodes (first repeated last), or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt) :] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(edges):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def test_the_parser_sees_grouped_and_relative_paths() -> None:
    text = "use crate::cloth::{model::mesh::Mesh as M, collision::{contact, stage::X}};\nuse super::y::Z;\n"
    deps = dependencies(text, ("cloth", "integrators", "xpbd"))
    assert ("cloth", "model", "mesh", "Mesh") in deps
    assert ("cloth", "collision", "contact") in deps
    assert ("cloth", "collision", "stage", "X") in deps
    assert ("cloth", "integrators", "y", "Z") in deps
    inline = dependencies("fn f() { crate::validate::finite(x) }", ("cloth",))
    assert ("validate", "finite") in inline


def test_the_cycle_finder_finds_a_cycle_and_accepts_a_tree() -> None:
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_the_real_graph_is_found() -> None:
    cloth = graph(SRC, ("cloth",))
    assert {"model", "integrators", "collision", "simulation"} <= set(cloth)
    assert "model" in cloth["integrators"] and "integrators" in cloth["simulation"]
    assert "cloth" in graph(SRC, ())


@pytest.mark.parametrize("level", [(), ("cloth",), ("cloth", "integrators"), ("cloth", "collision"), ("mocap",)])
def test_no_import_cycle(level: tuple[str, ...]) -> None:
    edges = graph(SRC, level)
    assert edges, f"no modules under {level}"
    assert find_cycle(edges) is None, f"import cycle under crate::{'::'.join(level)}: {find_cycle(edges)}"


def test_the_cloth_groups_point_one_way() -> None:
    cloth = graph(SRC, ("cloth",))
    shared = {"simd", "test_rng"}
    assert cloth["model"] <= shared
    assert cloth["collision"] <= shared | {"model"}
    assert cloth["integrators"] <= shared | {"model"}


def test_no_source_file_over_500_lines_outside_tests() -> None:
    long = []
    for root in SOURCES:
        for path in root.rglob("*.rs"):
            if path.name == "tests.rs":
                continue
            lines = len(path.read_text().splitlines())
            if lines > 500:
                long.append(f"{path.relative_to(root.parent.parent)}: {lines}")
    assert not long, long
