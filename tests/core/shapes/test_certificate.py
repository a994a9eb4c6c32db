"""The circumscribed-disc certificate (issue 12 §2): where that disc travels, the robot does.

Checked by code that shares nothing with the planner: the brute-force
segment-to-square distance of tests/helpers.py and the triangle/SAT motion
checker of tests/shape_checker.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fluidplan import gallery
from fluidplan.core.clearance import ClearanceMap
from fluidplan.core.path import Status
from fluidplan.core.planner import plan
from fluidplan.core.problem import Endpoint, Robot
from fluidplan.core.shapes import Shape
from fluidplan.core.shapes.certificate import DiscCertificate
from fluidplan.core.shapes.motion import Motion, ShapeMotionPlanner
from tests.builders import solved_on
from tests.helpers import path_clearance
from tests.shape_checker import check_motion

RECT = Shape("rectangle", length=6, width=4)          # circumscribed radius sqrt(13) = 3.61


def _two_rooms(gap: int) -> np.ndarray:
    """Two 30 x 30 rooms side by side, joined by a 3-long gap ``gap`` cells high."""
    free = np.zeros((32, 65), bool)
    free[1:31, 1:31] = True
    free[1:31, 34:64] = True
    top = 16 - gap // 2
    free[top:top + gap, 31:34] = True
    return free


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 5000), family=st.sampled_from(["rooms", "forest", "caves"]))
def test_a_certified_path_keeps_the_circumradius_and_the_robot_never_collides(seed, family):
    free = gallery.FAMILIES[family](56, 56, seed)
    rc = RECT.circumradius
    cmap = ClearanceMap(free)
    roomy = np.argwhere(cmap.field > rc + 0.5)
    if len(roomy) < 2:
        return
    rng = np.random.default_rng(seed)
    gr, gc = roomy[rng.integers(len(roomy))]
    cert = DiscCertificate(cmap, Endpoint(float(gc), float(gr), -1.0), rc, clearance=1.0)
    for r, c in roomy[rng.integers(0, len(roomy), 4)]:
        got = cert.poses(float(c), float(r), None, spacing=1.0)
        if got is None:
            continue
        x, y, th = got
        moved = np.hypot(np.diff(x), np.diff(y)) > 0
        assert path_clearance(free, x, y) > rc                 # the disc's path, exactly
        assert check_motion(~free, RECT.outline(), x, y, th) == []
        assert (x[0], y[0]) == (float(c), float(r)) and (x[-1], y[-1]) == (gc, gr)
        # spaced: no step, and no point of the robot on a turn, farther than 1 cell
        turn = np.radians(np.abs((np.diff(th) + 180) % 360 - 180)) * rc
        assert np.maximum(np.hypot(np.diff(x), np.diff(y)), turn).max(initial=0) <= 1 + 1e-9
        # a turn on the spot happens standing still, a move keeps its heading
        assert np.all(np.diff(th)[moved] == 0)


def test_no_certificate_through_a_gap_narrower_than_the_disc():
    rc = RECT.circumradius
    goal = Endpoint(50.0, 16.0, -1.0)
    narrow = DiscCertificate(ClearanceMap(_two_rooms(7)), goal, rc)   # 7 < 2 rc = 7.2
    wide = DiscCertificate(ClearanceMap(_two_rooms(9)), goal, rc)
    assert narrow.path(12.0, 16.0) is None
    got = wide.path(12.0, 16.0)
    assert got is not None
    assert path_clearance(_two_rooms(9), *got) > rc


def test_the_planner_falls_back_on_the_certificate_where_the_lattice_fails(monkeypatch):
    """Wherever the disc connects start and goal, the shaped robot is reached, whatever the
    lattice search said; check says the same."""
    free = _two_rooms(9)
    sol = solved_on(free, (16, 50), shapes=[RECT])

    def lattice_gives_up(self, start, cells, goal_xy, follow=True, complete=True):
        return Motion(Status.UNREACHABLE, np.array([start[0]]), np.array([start[1]]),
                      np.array([0.0]), reason="lattice gave up (test)")

    monkeypatch.setattr(ShapeMotionPlanner, "plan", lattice_gives_up)
    (p,) = plan(sol, [Robot("cart", 12.0, 16.0, 0.0, RECT)])
    assert p.status is Status.REACHED
    assert p.info["how"] == "circumscribed disc"
    assert check_motion(~free, RECT.outline(), p.x, p.y, p.theta) == []
    assert p.min_clearance > 0


def test_the_certificate_is_tried_before_the_complete_lattice_search(monkeypatch):
    """Where the follow fails but the disc connects start and goal, the complete search
    (minutes on a building map) is never run."""
    free = _two_rooms(9)
    sol = solved_on(free, (16, 50), shapes=[RECT])
    calls = []

    def follow_fails(self, start, cells, goal_xy, follow=True, complete=True):
        calls.append((follow, complete))
        return Motion(Status.STUCK if not complete else Status.UNREACHABLE,
                      np.array([start[0]]), np.array([start[1]]), np.array([0.0]),
                      reason="follow failed (test)")

    monkeypatch.setattr(ShapeMotionPlanner, "plan", follow_fails)
    (p,) = plan(sol, [Robot("cart", 12.0, 16.0, 0.0, RECT)])
    assert p.status is Status.REACHED and p.info["how"] == "circumscribed disc"
    assert calls == [(True, False)]
    # where the disc cannot pass (a gap narrower than it), the complete search decides
    calls.clear()
    narrow = solved_on(_two_rooms(7), (16, 50), shapes=[RECT])
    (q,) = plan(narrow, [Robot("cart", 12.0, 16.0, 0.0, RECT)])
    # ... without following the global path a second time
    assert calls == [(True, False), (False, True)] and q.status is Status.UNREACHABLE


@pytest.mark.parametrize("gap, expect", [(7, Status.UNREACHABLE), (9, Status.REACHED)])
def test_check_agrees_with_the_certificate(monkeypatch, gap, expect):
    from fluidplan.api import _shape_verdict

    free = _two_rooms(gap)
    monkeypatch.setattr(ShapeMotionPlanner, "decide",
                        lambda self, start, goal_cell: (Status.UNREACHABLE, "no"))
    status, _, how = _shape_verdict(free, Robot("cart", 12.0, 16.0, 0.0, RECT),
                                    Endpoint(50.0, 16.0, -1.0), {})
    assert status is expect
    assert ("circumscribed disc" in how) == (expect is Status.REACHED)


def test_where_the_potential_does_not_join_start_and_goal_the_lattice_search_still_may(
        monkeypatch):
    """The shape's potential lives on 4-connected cells; the lattice's diagonal moves may
    cross a corner between two of its regions.  So a start the potential does not reach,
    which the disc cannot certify, goes to the complete search before it is unreachable."""
    from fluidplan.core.planner import Planner

    free = _two_rooms(9)
    sol = solved_on(free, (16, 50), shapes=[RECT])
    space = sol.space(RECT)
    space.potential.phi[:, :31] = np.inf  # as if the left room were another region of it
    monkeypatch.setattr(Planner, "_disc_certificate", lambda self, rb, fp, seconds: None)
    (p,) = Planner(sol).plan([Robot("cart", 12.0, 16.0, 0.0, RECT)])
    assert p.status is Status.REACHED and p.info["how"] == "search"
    assert check_motion(~free, RECT.outline(), p.x, p.y, p.theta) == []
    # where not even corners join them, it is unreachable without a search
    walled = free.copy()
    walled[:, 31:34] = False
    sol = solved_on(walled, (16, 50), shapes=[RECT])
    (q,) = Planner(sol).plan([Robot("cart", 12.0, 16.0, 0.0, RECT)])
    assert q.status is Status.UNREACHABLE and q.info.get("how") != "search"
