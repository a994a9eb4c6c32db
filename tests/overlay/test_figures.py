"""The figure builder docs/figures/build.py (``make figures``): inputs and deterministic output.

It is a documentation program, not a module of the package, so it is loaded
from its path.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from fluidplan.io.maps import load_map
from fluidplan.io.scenario import load_scenario

BUILD = Path(__file__).resolve().parents[2] / "docs" / "figures" / "build.py"


@pytest.fixture(scope="module")
def figures():
    name = "docs_figures_build"
    spec = importlib.util.spec_from_file_location(name, BUILD)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up while the file runs
    try:
        spec.loader.exec_module(module)
        yield module
    finally:
        del sys.modules[name]


def test_bundled_figure_maps_are_the_generators_output(figures):
    assert figures.ROOT == BUILD.parents[2]
    for name, make in figures.MAPS.items():
        loaded = load_map(figures.MAP_DIR / name)
        assert np.array_equal(loaded.grid.free, make()), name
    configs = sorted(figures.CONFIG_DIR.glob("*.yaml"))
    assert configs
    for cfg in configs:
        load_scenario(cfg)  # every bundled scenario is valid


def test_figures_build_deterministically(figures, tmp_path):
    for out in ("a", "b"):
        done = figures.build(tmp_path / out, only=["fig08_sfm_vs_fdc", "fig03_surface"],
                             echo=lambda *_: None)
        assert [d["file"] for d in done] == ["fig03_surface.png", "fig08_sfm_vs_fdc.png"]
    for name in ("fig03_surface.png", "fig08_sfm_vs_fdc.png"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_the_builder_runs_as_a_program(tmp_path):
    """What ``make figures`` runs: the script by its path, from any folder."""
    proc = subprocess.run([sys.executable, str(BUILD), str(tmp_path), "--only", "fig03_surface"],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == f"wrote {tmp_path / 'fig03_surface.png'} (" + "{} x {})\n".format(
        *Image.open(tmp_path / "fig03_surface.png").size)
    with Image.open(BUILD.parent / "fig03_surface.png") as committed, \
            Image.open(tmp_path / "fig03_surface.png") as made:
        assert made.format == "PNG" and made.size == committed.size
