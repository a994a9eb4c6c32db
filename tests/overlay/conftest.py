"""The room and its three planned paths, solved once for the overlay tests."""

from __future__ import annotations

import pytest

from fluidplan.core.planner import plan
from fluidplan.core.problem import Robot
from fluidplan.core.solution import Solution
from tests.overlay.helpers import room_with_a_block


@pytest.fixture(scope="package")
def room():
    return room_with_a_block()


@pytest.fixture(scope="package")
def room_paths(room):
    starts = [Robot("a", 3.0, 3.0), Robot("b", 4.0, 26.0), Robot("c", 30.0, 4.0)]
    paths = plan(Solution(room), starts)
    assert all(p.reached for p in paths)
    return paths
