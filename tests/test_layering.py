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


def _fluidplan_imports(path: Path) -> set[str]:
    """Every fluidplan module ``path`` imports, at any level (function bodies included)."""
    package = ".".join(path.relative_to(PKG.parent).parts[:-1])  # what "." means there
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")
            base = base[:len(base) - node.level + 1] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            names.add(module)
            names |= {f"{module}.{a.name}" for a in node.names}  # "from . import colour"
    return {n for n in names if n == "fluidplan" or n.startswith("fluidplan.")}


def _reaches(importer: str, forbidden: tuple[str, ...]) -> list[str]:
    bad = []
    for path in (PKG / importer).rglob("*.py"):
        for name in sorted(_fluidplan_imports(path)):
            if any(name == f or name.startswith(f + ".") for f in forbidden):
                bad.append(f"{path.relative_to(PKG)} imports {name}")
    return bad


def test_io_never_imports_the_overlay_or_the_cli():
    assert _reaches("io", ("fluidplan.overlay", "fluidplan.cli")) == []


def test_the_overlay_never_imports_the_cli():
    assert _reaches("overlay", ("fluidplan.cli",)) == []


def test_the_import_resolver_sees_relative_and_function_level_imports():
    assert "fluidplan.io.images" in _fluidplan_imports(PKG / "cli" / "outputs.py")  # in a def
    assert "fluidplan.overlay.colour" in _fluidplan_imports(PKG / "overlay" / "__init__.py")
    assert "fluidplan.core.flow" in _fluidplan_imports(PKG / "overlay" / "layers.py")
