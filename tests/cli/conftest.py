"""Fixtures of the CLI tests: the room of tests/conftest.py on disk, and its potential."""

from __future__ import annotations

import pytest


@pytest.fixture()
def room(room_map):
    """The 40 x 30 room of conftest: a door at column 20, a closed pocket (rows 3-4)."""
    path, free = room_map
    return path.parent, path, free


@pytest.fixture()
def room_potential(cli, room):
    folder, path, free = room
    pot = folder / "pot.npz"
    r = cli("solve", path, "--goal", "35,20", "-o", pot, "-q")
    assert r.code == 0, r.err
    return pot
