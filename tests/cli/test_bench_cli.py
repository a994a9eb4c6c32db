"""fluidplan bench: what its outputs may not overwrite, and what it may not read."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from tests.cli.failures import assert_same, fifo, one_line_error, snapshot

BUNDLED = Path(__file__).resolve().parents[2] / "benchmarks" / "movingai"


@pytest.fixture()
def arena(tmp_path):
    """A copy of a bundled MovingAI problem set: its .scen and its map."""
    for name in ("arena.map", "arena.map.scen"):
        shutil.copy(BUNDLED / name, tmp_path / name)
    return tmp_path / "arena.map.scen", tmp_path / "arena.map"


def test_markdown_never_overwrites_a_scen_file_or_its_map(cli, arena, tmp_path, monkeypatch):
    scen, mp = arena
    (tmp_path / "hard.md").hardlink_to(scen)
    before = snapshot([scen, mp])
    for target in (scen, mp, tmp_path / "hard.md"):
        r = cli("bench", "quality", "--scen", scen, "--longest", "1", "--stratified", "0",
                "--methods", "shortest", "--markdown", target)
        one_line_error(r, 2, target.name, "output would overwrite an input file")
    # `bench all` reads the bundled files: they are inputs of its --markdown too
    import fluidplan.bench.quality as quality

    monkeypatch.setattr(quality, "bundled_scen_files", lambda: [scen])
    one_line_error(cli("bench", "all", "--quick", "--markdown", mp), 2, "arena.map",
                   "output would overwrite an input file")
    assert_same(before)


def test_a_scen_file_that_is_not_a_regular_file(cli, tmp_path):
    pipe = fifo(tmp_path / "x.map.scen")
    r = cli("bench", "quality", "--scen", pipe, "--longest", "1", "--stratified", "0",
            "--methods", "shortest", "--quick")
    one_line_error(r, 2, "x.map.scen", "FIFO", "not a regular file")
