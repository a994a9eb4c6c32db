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
