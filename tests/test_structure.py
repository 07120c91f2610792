"""The package's shape: no module imports another in a circle (ensemble and sweep both sit on
execution), and a scene's room is reached through scene.py."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "pycal"


def imports() -> dict:
    """module -> the pycal modules it imports (relative imports, at any depth in the file)."""
    names = {p.stem for p in PACKAGE.glob("*.py")}
    graph = {}
    for path in PACKAGE.glob("*.py"):
        deps = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                deps.update([node.module.split(".")[0]] if node.module else
                            [a.name for a in node.names])
        graph[path.stem] = deps & names - {"__init__"}
    return graph


def cycles(graph: dict) -> list:
    found, state = [], {}

    def visit(node, path):
        state[node] = "open"
        for dep in sorted(graph.get(node, ())):
            if state.get(dep) == "open":
                found.append(path[path.index(dep):] + [dep])
            elif dep not in state:
                visit(dep, path + [dep])
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    return found


def test_no_module_imports_another_in_a_circle():
    assert cycles(imports()) == []


def test_the_cycle_finder_finds_a_constructed_circle():
    assert cycles({"ensemble": {"sweep"}, "sweep": {"ensemble"}}) == [["ensemble", "sweep",
                                                                       "ensemble"]]


def test_run_sweep_and_calibrate_reach_a_scene_only_through_scene_py():
    graph = imports()
    for module in ("run", "sweep", "calibrate", "ensemble", "execution", "joint"):
        assert "compression" not in graph[module], module
