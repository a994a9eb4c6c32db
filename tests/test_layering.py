"""The numeric core imports only numpy and scipy; click lives only in the CLI."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "fluidplan"

BLOCKER = r"""
import importlib.abc, sys
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in ('click', 'PIL', 'yaml', 'matplotlib', 'pyamg'):
            raise ImportError('blocked for the layering test: ' + name)
        return None
sys.meta_path.insert(0, Block())
import pkgutil, importlib
import fluidplan.core
mods = ['fluidplan.errors'] + [m.name for m in pkgutil.walk_packages(
    fluidplan.core.__path__, 'fluidplan.core.')]
for m in mods:
    importlib.import_module(m)
bad = sorted(n for n in sys.modules if n.startswith(('fluidplan.io', 'fluidplan.cli')))
assert not bad, bad
print(len(mods))
"""


def test_core_imports_with_click_pil_and_yaml_blocked():
    out = subprocess.run([sys.executable, "-c", BLOCKER], capture_output=True, text=True,
                         cwd=PKG.parent)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout.strip()) >= 8


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_core_modules_import_only_numpy_scipy_and_the_standard_library():
    allowed = {"numpy", "scipy", "__future__"} | set(sys.stdlib_module_names)
    for path in (PKG / "core").rglob("*.py"):
        extra = _imports(path) - allowed
        assert not extra, f"{path.relative_to(PKG)} imports {sorted(extra)}"


def test_only_the_cli_imports_click():
    for path in PKG.rglob("*.py"):
        if "cli" in path.relative_to(PKG).parts:
            continue
        assert "click" not in _imports(path), f"{path.relative_to(PKG)} imports click"


def test_the_core_never_opens_files():
    for path in (PKG / "core").rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
                assert node.func.id != "open", f"{path.relative_to(PKG)} calls open()"


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _internal_imports(path: Path) -> set[str]:
    """The fluidplan modules ``path`` imports anywhere in it, functions included.

    Importing ``a.b.c`` also runs the package ``a.b``, so both count.
    """
    me = _module_name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    known = {_module_name(p) for p in PKG.rglob("*.py")}
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        targets = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
        for t in targets:
            if not t.startswith("fluidplan"):
                continue
            parts = t.split(".")
            for i in range(1, len(parts) + 1):       # every package on the way, and the module
                name = ".".join(parts[:i])
                if name in known and name != me:
                    out.add(name)
    return out


def _graph() -> dict[str, set[str]]:
    return {_module_name(p): _internal_imports(p) for p in PKG.rglob("*.py")}


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle, or None (depth-first search; packages' own submodules excluded)."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for n in sorted(graph.get(m, ())):
            if n.startswith(m + "."):        # a package importing its own submodules
                continue
            if state.get(n) == 1:
                return stack[stack.index(n):] + [n]
            if state.get(n) is None and (found := visit(n)):
                return found
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if state.get(m) is None and (found := visit(m)):
            return found
    return None


def test_no_import_cycle_anywhere_counting_imports_inside_functions():
    assert _cycle(_graph()) is None, " -> ".join(_cycle(_graph()))


def test_the_cycle_finder_finds_a_cycle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_lower_layers_never_import_upper_ones():
    """core < io < overlay < api < cli: the io edge never imports the drawing, the API or
    the CLI; the drawing never imports the API or the CLI."""
    rank = {"fluidplan.core": 0, "fluidplan.io": 1, "fluidplan.overlay": 2, "fluidplan.api": 3,
            "fluidplan.cli": 4}

    def layer(m):
        return next((v for k, v in rank.items() if m == k or m.startswith(k + ".")), None)

    for m, deps in _graph().items():
        lm = layer(m)
        if lm is None:
            continue
        for d in deps:
            ld = layer(d)
            assert ld is None or ld <= lm, f"{m} imports {d}"


def test_the_import_resolver_sees_relative_and_function_level_imports():
    assert "fluidplan.io.images" in _internal_imports(PKG / "cli" / "planning.py")  # in a def
    assert "fluidplan.overlay.colour" in _internal_imports(PKG / "overlay" / "__init__.py")
    assert "fluidplan.core.flow" in _internal_imports(PKG / "overlay" / "layers.py")


SOLVE_ONLY = r"""
import sys
import numpy as np
import fluidplan.cli.solve
from fluidplan.api import solve
from fluidplan.core.grid import Frame, OccupancyGrid
from fluidplan.core.problem import Endpoint, Problem
free = np.ones((12, 12), bool)
free[4:8, 5] = False
grid = OccupancyGrid.from_free(free)
solve(Problem(grid=grid, frame=Frame.for_grid(grid), sinks=(Endpoint(2.0, 2.0, -1.0),)))
print(sorted(n for n in ("scipy.ndimage", "scipy.spatial", "fluidplan.core.planner",
                         "fluidplan.core.tracing", "fluidplan.core.shapes.search")
             if n in sys.modules))
"""


def test_a_point_solve_leaves_the_planner_and_scipy_ndimage_unimported():
    # the start-up is part of every solve `fluidplan solve` times (issue 15's fixed costs):
    # what only planning needs is imported when planning starts
    out = subprocess.run([sys.executable, "-c", SOLVE_ONLY], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"
