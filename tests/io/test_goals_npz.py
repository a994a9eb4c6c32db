"""One potential.npz holding several goals (SPEC.md, Version 2, "Goals per robot")."""

from __future__ import annotations

import numpy as np
import pytest

from fluidplan.core.problem import Robot
from fluidplan.core.shapes import Shape
from fluidplan.core.solution import solve
from fluidplan.errors import PotentialFileError
from fluidplan.io.potential_npz import load_solution, save_solution
from tests.builders import problem_on, three_rooms
from tests.io.test_potential_npz import _rewrite

RECT = Shape("rectangle", length=10, width=3)


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    robots = [Robot("r", 12.0, 20.0, 90.0, RECT, goal=(20.0, 10.0)),
              Robot("p", 50.0, 10.0, goal=(60.0, 60.0))]
    sol = solve(problem_on(three_rooms(), (60, 60), robots=robots), goals=[(50.0, 20.0)])
    path = tmp_path_factory.mktemp("goals") / "p.npz"
    save_solution(path, sol)
    return sol, path


def test_every_goal_comes_back_with_its_shapes(saved):
    sol, path = saved
    back, meta = load_solution(path)
    # (60, 60) is the problem's goal and robot p's: one solve; r's and the extra one
    assert [s.goal for s in back.by_goal] == [(60.0, 60.0), (20.0, 10.0), (50.0, 20.0)]
    assert [g["goal"] for g in meta["goals"]] == [[60.0, 60.0], [20.0, 10.0], [50.0, 20.0]]
    for a, b in zip(sol.by_goal, back.by_goal, strict=True):
        np.testing.assert_array_equal(a.point.phi, b.point.phi)
        for key, space in a.shapes.items():
            got = b.shapes[key]
            assert got.reason == space.reason
            if space.potential is None:
                assert got.potential is None
            else:
                np.testing.assert_array_equal(space.potential.phi, got.potential.phi)
            # the configuration space is stored once and shared by every goal
            assert got.cfree is back.shapes[key].cfree
    # the rectangle's robot heads to (20, 10): its potential is solved for that goal only
    assert [s.shapes[RECT.key].potential is not None for s in back.by_goal] == [
        False, True, False]
    # each goal's potential is zero at its own goal cell and positive elsewhere
    for s in back.by_goal:
        c, r = (int(v) for v in s.goal)
        assert s.point.phi[r, c] == 0.0
        assert np.nanmin(s.point.phi) == 0.0
    assert back.for_goal((20.2, 9.9)) is back.by_goal[1]         # the same cell
    assert back.for_goal((30.0, 30.0)) is None


@pytest.mark.parametrize("name,change,text", [
    ("phi-edited", lambda a, m: a["goal1_phi"].__setitem__((10, 20), 5.0), "phi_sha256"),
    ("phi-missing", lambda a, m: a.pop("goal2_phi"), "has no array 'goal2_phi'"),
    ("shape-missing", lambda a, m: a.pop("goal1_shape0_phi"), "is missing"),
    ("shape-extra", lambda a, m: a.__setitem__("goal2_shape0_phi", a["goal1_shape0_phi"]),
     "is there"),
    ("stray", lambda a, m: a.__setitem__("goal7_phi", a["goal1_phi"]), "belongs to no goal"),
    ("not-a-list", lambda a, m: m.__setitem__("goals", {}), "meta.goals must be"),
    ("yaw-not-a-number", lambda a, m: m["goals"][1].__setitem__("yaw", "north"),
     r"meta.goals\[1\].yaw must be a finite number"),
])
def test_tampered_goal_members_are_refused(saved, tmp_path, name, change, text):
    _, path = saved
    bad = tmp_path / f"{name}.npz"
    _rewrite(path, bad, change)
    with pytest.raises(PotentialFileError, match=text):
        load_solution(bad)


def test_a_one_goal_file_without_meta_goals_still_loads(saved, tmp_path):
    """A file as written before goals per robot: no meta.goals, no goal<j> members."""
    _, path = saved
    old = tmp_path / "old.npz"

    def strip(arrays, meta):
        for k in [k for k in arrays if k.startswith("goal")]:
            arrays.pop(k)
        meta.pop("goals")
        meta.pop("goal_tolerance")

    _rewrite(path, old, strip)
    back, _ = load_solution(old)
    assert len(back.by_goal) == 1 and back.goal == (60.0, 60.0)
    assert back.for_goal((20.0, 10.0)) is None
