"""The package's import graph (module-level and function-level imports alike) has no circle between its
parts: e.g. rendering depends on the env, never the env on rendering."""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parent.parent / "uav_torchrl"


def part(module: str) -> str | None:
    """uav_torchrl.<part>[.rest] -> <part> (a sub-package or a top-level module)."""
    bits = module.split(".")
    return bits[1] if bits[0] == "uav_torchrl" and len(bits) > 1 else None


def graph() -> dict[str, set[str]]:
    edges: dict[str, set[str]] = {}
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(PKG.parent).with_suffix("")
        here = part(".".join(rel.parts))
        if here is None:  # uav_torchrl/__init__.py
            continue
        here = here if here != "__init__" else None
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            for name in names:
                other = part(name)
                if here and other and other != here:
                    edges.setdefault(here, set()).add(other)
    return edges


def test_no_import_circle_between_parts():
    edges = graph()
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                raise AssertionError("import circle: " + " -> ".join(stack[stack.index(nxt) :] + [nxt]))
            if nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(edges):
        if node not in state:
            visit(node)
    assert "viz" not in edges.get("envs", set()) and "envs" in edges.get("viz", set())
