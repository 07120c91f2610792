"""The package's shape: no module imports another in a circle (ensemble and sweep both sit on
execution), and a scene's room is reached through scene.py."""

from __future__ import annotations

import ast
from pathlib import Path

from pycal.declarations import SCENE_KEYS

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
    for module in ("run", "sweep", "calibrate", "ensemble", "execution", "joint", "render"):
        assert not graph[module] & SCENE_NAMES, module


# a scene's room: its module (deck, laws, reading, validity, words) and scene.py, which holds
# every room behind the Scene interface; a scene's declarations (what a study of it may say)
# are declarations.SCENE_KEYS, read by the validation without branching on a name
# (read off the registry, so a new scene's name is caught the day it is declared)
SCENE_NAMES = set(SCENE_KEYS)
ROOMS = {*SCENE_NAMES, "scene"}


def _names(node) -> set:
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return {node.value}
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        return set().union(set(), *(_names(e) for e in node.elts))
    return set()


def scene_branches(source: str) -> list[int]:
    """The lines that compare anything with a scene's name (`scene == "bending"`,
    `t.scene in ("tension", "bending")`): a branch on a scene outside its room."""
    return [node.lineno for node in ast.walk(ast.parse(source))
            if isinstance(node, ast.Compare)
            and any(_names(side) & SCENE_NAMES for side in (node.left, *node.comparators))]


def test_no_module_outside_a_scene_s_room_branches_on_a_scene_s_name():
    found = {path.stem: scene_branches(path.read_text()) for path in PACKAGE.glob("*.py")
             if path.stem not in ROOMS}
    assert {m: lines for m, lines in found.items() if lines} == {}


def test_the_branch_finder_finds_constructed_branches():
    source = ('if study.scene == "bending":\n    pass\n'
              'ok = scene in ("tension", "bending")\n'
              'name = "brazilian"\nother = kind == "flat"\n')
    assert scene_branches(source) == [1, 3]
