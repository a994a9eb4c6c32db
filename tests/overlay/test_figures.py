"""The figure builder (``make figures``): its bundled inputs, and deterministic output."""

from __future__ import annotations

import numpy as np

from fluidplan.io.maps import load_map
from fluidplan.io.scenario import load_scenario


def test_bundled_figure_maps_are_the_generators_output():
    from fluidplan import figures

    for name, make in figures.MAPS.items():
        loaded = load_map(figures.MAP_DIR / name)
        assert np.array_equal(loaded.grid.free, make()), name
    for cfg in sorted(figures.CONFIG_DIR.glob("*.yaml")):
        load_scenario(cfg)  # every bundled scenario is valid


def test_figures_build_deterministically(tmp_path):
    from fluidplan import figures

    for out in ("a", "b"):
        done = figures.build(tmp_path / out, only=["fig08_sfm_vs_fdc", "fig03_surface"],
                             echo=lambda *_: None)
        assert [d["file"] for d in done] == ["fig03_surface.png", "fig08_sfm_vs_fdc.png"]
    for name in ("fig03_surface.png", "fig08_sfm_vs_fdc.png"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
