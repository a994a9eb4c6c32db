"""Radius and clearance of point robots (issue 12 §3), checked by a brute-force distance.

Every clearance here is measured by :func:`tests.helpers.path_clearance` (a
plain loop over the blocked squares), never by the planner's own
``core.clearance``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fluidplan import gallery
from fluidplan.api import plan
from fluidplan.core.path import Status
from fluidplan.core.problem import PlannerOptions
from tests.builders import robots_at, solved_on
from tests.helpers import check_path, path_clearance, path_length

# a path is written with col/row to 3 decimals: what it keeps holds to that
WRITTEN = 1e-3
# a disc keeps its radius closed (it may touch both walls of a passage exactly twice as
# wide), to the float tolerance of the clearance queries
TOUCH = 1e-9


def _room_with_pillar():
    """A 40 x 60 room, a 10 x 10 pillar in the middle."""
    free = np.ones((40, 60), bool)
    free[15:25, 25:35] = False
    return free


def test_a_disc_path_keeps_its_radius_all_along_and_reports_what_it_keeps():
    free = _room_with_pillar()
    radius = 3.0
    sol = solved_on(free, (20, 55), robot_radius=radius)
    (p,) = plan(sol, robots_at([(4.0, 20.0)]), planner=PlannerOptions(clearance=0.0))
    assert p.status is Status.REACHED
    exact = path_clearance(free, p.x, p.y)
    assert exact > radius - WRITTEN
    # min_clearance is what the disc keeps: the polyline's clearance less the radius
    assert p.min_clearance == pytest.approx(exact - radius, abs=1e-6)
    # pulled taut round the pillar at the radius: no longer than the way round the inflated
    # pillar by its corner arcs, the straight line's 51 cells plus a little
    assert path_length(p.x, p.y) < 56.0


def test_a_start_closer_than_the_radius_to_a_wall_is_blocked_with_its_reason():
    free = _room_with_pillar()
    sol = solved_on(free, (20, 55), robot_radius=3.0)
    (p,) = plan(sol, robots_at([(1.0, 20.0)]))          # 1.5 cells from the left wall
    assert p.status is Status.START_BLOCKED
    assert "radius" in p.reason


def test_a_gap_narrower_than_the_disc_is_never_taken():
    # two rooms, a 3-wide gap and a 9-wide door far round: a disc of radius 2 must use the door
    free = np.zeros((40, 60), bool)
    free[1:39, 1:29] = True
    free[1:39, 31:59] = True
    free[5:8, 29:31] = True            # 3 wide
    free[28:37, 29:31] = True          # 9 wide
    sol = solved_on(free, (6, 50), robot_radius=2.0)
    (p,) = plan(sol, robots_at([(10.0, 6.0)]))
    assert p.status is Status.REACHED
    assert path_clearance(free, p.x, p.y) > 2.0 - WRITTEN
    assert p.y.max() > 28                                  # through the door


def test_clearance_is_kept_where_the_space_allows():
    free = _room_with_pillar()
    sol = solved_on(free, (20, 53))
    (near,) = plan(sol, robots_at([(6.0, 20.0)]), planner=PlannerOptions(clearance=0.0))
    (far,) = plan(sol, robots_at([(6.0, 20.0)]), planner=PlannerOptions(clearance=5.0))
    assert near.status is far.status is Status.REACHED
    assert path_clearance(free, near.x, near.y) < 0.1      # taut: grazes the pillar
    # the room is 40 high, the pillar 10: 15 either side; start and goal 6.5 from the walls:
    # 5 all along is possible
    assert path_clearance(free, far.x, far.y) > 5.0 - 0.3
    assert far.min_clearance == pytest.approx(path_clearance(free, far.x, far.y), abs=1e-6)
    # a detour of the preferred margin, not a long way round
    assert path_length(far.x, far.y) < 1.10 * path_length(near.x, near.y)


def test_a_passage_narrower_than_the_clearance_is_taken_along_its_middle():
    # two rooms joined by a corridor 4 cells wide and 20 long; the preferred clearance is 6
    free = np.zeros((41, 71), bool)
    free[1:40, 1:26] = True
    free[1:40, 46:70] = True
    free[19:23, 26:46] = True
    sol = solved_on(free, (20, 60))
    (p,) = plan(sol, robots_at([(10.0, 20.0)]), planner=PlannerOptions(clearance=6.0))
    assert p.status is Status.REACHED                     # never a failure because of C
    assert check_path(free, p.x, p.y) == []
    # the middle of a 4-wide corridor is 2 from both walls
    inside = (p.x > 28) & (p.x < 44)
    assert inside.any() or (p.x.min() < 28 and p.x.max() > 44)
    assert path_clearance(free, p.x, p.y) > 2.0 - 0.3


def test_the_default_clearance_is_nav2s_inflation_radius_from_the_centre():
    from fluidplan.core.grid import Frame
    from fluidplan.core.problem import DEFAULT_WORLD_CLEARANCE, default_clearance

    world, grid = Frame("world", 10, 0.05), Frame("grid", 10)
    assert DEFAULT_WORLD_CLEARANCE == pytest.approx(0.55)      # nav2_bringup's params
    assert default_clearance(world) == pytest.approx(11.0)
    assert default_clearance(world, 2.1) == pytest.approx(11.0 - 2.1)   # beyond the body
    assert default_clearance(world, 20.0) == 0.0
    assert default_clearance(grid, 2.0) == 0.0
    assert PlannerOptions().for_radius(world, 2.0).clearance == pytest.approx(9.0)
    assert PlannerOptions(clearance=1.5).for_radius(world, 2.0).clearance == 1.5


def _hall_with_pillar():
    """80 x 140 cells walled, a 30 x 30 pillar leaving 24-cell aisles above and below it."""
    free = np.ones((80, 140), bool)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    free[25:55, 55:85] = False
    return free


def test_without_a_clearance_a_world_frame_disc_keeps_055_m_from_its_centre():
    from fluidplan.core.grid import Frame

    free = _hall_with_pillar()
    frame = Frame("world", free.shape[0], 0.05)           # 5 cm cells: 0.55 m = 11 cells
    sol = solved_on(free, (40, 125), robot_radius=2.0, frame=frame)
    # the paths in cells (the API gives a world-frame solution's paths in metres)
    (p,) = plan(sol, robots_at([(15.0, 40.0)]), frame="grid")
    (q,) = plan(sol, robots_at([(15.0, 40.0)]), planner=PlannerOptions(clearance=0.0),
                frame="grid")
    assert p.reached and q.reached
    # round the pillar in aisles that allow 12 cells: the default keeps 11 from the centre
    # (a soft preference: within 0.1 cell, 5 mm, at the corner), an explicit 0 hugs the
    # pillar at the radius (brute-force clearance of both)
    assert path_clearance(free, p.x, p.y) > 11.0 - 0.1
    assert path_clearance(free, q.x, q.y) < 2.0 + 0.5
    assert p.min_clearance == pytest.approx(path_clearance(free, p.x, p.y) - 2.0, abs=1e-6)
    # the grid frame has no scale, so no preference: the same disc hugs the pillar
    g = solved_on(free, (40, 125), robot_radius=2.0)
    (r,) = plan(g, robots_at([(15.0, 40.0)]))
    assert path_clearance(free, r.x, r.y) < 2.0 + 0.5


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), family=st.sampled_from(["rooms", "forest", "caves"]),
       radius=st.sampled_from([0.0, 0.8, 1.5]), clearance=st.sampled_from([0.0, 2.0]))
def test_every_reached_path_keeps_the_radius_as_written(seed, family, radius, clearance):
    free = gallery.FAMILIES[family](48, 48, seed)
    rng = np.random.default_rng(seed)
    cells = np.argwhere(free)
    goal = tuple(int(v) for v in cells[rng.integers(cells.size // 2)])
    starts = [(float(c), float(r)) for r, c in cells[rng.integers(0, len(cells), 6)]]
    try:
        sol = solved_on(free, goal, robot_radius=radius)
    except Exception as err:                              # the goal itself too near a wall
        assert "radius" in str(err)
        return
    for p in plan(sol, robots_at(starts), planner=PlannerOptions(clearance=clearance)):
        if p.status is not Status.REACHED:
            assert p.status in (Status.START_BLOCKED, Status.UNREACHABLE) and p.reason
            continue
        xs, ys = np.round(p.x, 3), np.round(p.y, 3)      # as paths.csv writes them
        assert check_path(free, xs, ys) == []
        exact = path_clearance(free, xs, ys)
        assert exact >= radius - TOUCH if radius else exact > 0.0
        assert p.min_clearance == pytest.approx(path_clearance(free, p.x, p.y) - radius,
                                                abs=1e-6)


def _diagonal_door():
    """Two rooms, top and bottom, whose only way through is a door between two square
    corners offset by (2, 3) cells: the wall L (rows 18-19, columns 0-29) has its corner at
    (29.5, 19.5), the wall R (rows 23-24, columns 32-59) its corner at (31.5, 22.5).  The
    door is sqrt(13) = 3.606 wide, its middle (30.5, 21) a cell edge's midpoint."""
    free = np.ones((50, 60), bool)
    free[18:20, 0:30] = False
    free[23:25, 32:60] = False
    return free


def test_a_disc_passes_a_door_with_less_than_a_cell_to_spare():
    # radius 1.6: the door is 2R + 0.41 wide.  No cell centre near the door keeps 1.6 (the
    # best ones are sqrt(2.5) = 1.58 from a corner), so a disc planned on centres alone is
    # told the goal is unreachable; the exact disc passes it straight.  From (38, 16) to the
    # goal (23, 26) the segment runs through the door's middle perpendicular to it, keeping
    # sqrt(13)/2 = 1.80 from both corners and more from every side: 5 sqrt(13) = 18.03 long.
    free = _diagonal_door()
    radius = 1.6
    sol = solved_on(free, (26, 23), robot_radius=radius)
    (p,) = plan(sol, robots_at([(38.0, 16.0)]), planner=PlannerOptions(clearance=0.0))
    assert p.status is Status.REACHED, p.reason
    xs, ys = np.round(p.x, 3), np.round(p.y, 3)          # as paths.csv writes them
    assert check_path(free, xs, ys) == []
    assert path_clearance(free, xs, ys) > radius
    assert p.min_clearance == pytest.approx(path_clearance(free, p.x, p.y) - radius, abs=1e-6)
    optimum = 5.0 * np.sqrt(13.0)
    assert optimum - 1e-6 <= path_length(p.x, p.y) < 1.01 * optimum


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(shift=st.integers(0, 3), width=st.floats(0.05, 0.95))
def test_a_disc_passes_every_diagonal_door_wider_than_it(shift, width):
    # the door above at corner offsets (2, 3 + shift): a disc whose diameter is the door's
    # width less ``width`` (0.05 to 0.95 cells to spare) reaches the goal below, keeping
    # its radius as written; a disc wider than the door by 2e-6 does not.  A disc exactly as
    # wide touches both corners: it passes only crossing the door exactly perpendicular to
    # it, which the route does along the gate lattice's 32 directions: at offsets (2, 3),
    # (2, 4) and (2, 6), whose perpendiculars are the half-cell moves (3, -2), (2, -1) and
    # (3, -1); at (2, 5) it may say it is unreachable.
    free = np.ones((50, 60), bool)
    free[18:20, 0:30] = False
    free[23 + shift:25 + shift, 32:60] = False
    door = float(np.hypot(2.0, 3.0 + shift))
    goal, start = (40, 20), (40.0, 8.0)
    radius = 0.5 * (door - width)
    sol = solved_on(free, goal, robot_radius=radius)
    (p,) = plan(sol, robots_at([start]), planner=PlannerOptions(clearance=0.0))
    assert p.status is Status.REACHED, p.reason
    xs, ys = np.round(p.x, 3), np.round(p.y, 3)
    assert check_path(free, xs, ys) == []
    assert path_clearance(free, xs, ys) > radius
    (q,) = plan(solved_on(free, goal, robot_radius=0.5 * door), robots_at([start]),
                planner=PlannerOptions(clearance=0.0))
    if shift != 2 or q.status is Status.REACHED:
        assert q.status is Status.REACHED, q.reason
        assert path_clearance(free, np.round(q.x, 3), np.round(q.y, 3)) >= 0.5 * door - TOUCH
    else:
        assert q.status is Status.UNREACHABLE
    (u,) = plan(solved_on(free, goal, robot_radius=0.5 * door + 1e-6), robots_at([start]),
                planner=PlannerOptions(clearance=0.0))
    assert u.status is Status.UNREACHABLE


def _skew_door(dr: int, dc: int) -> tuple[np.ndarray, float]:
    """Two 2-thick walls whose facing corners are ``(dr, dc)`` cells apart (rows, columns):
    the only way from the top of the 50 x 70 room to its bottom, ``hypot(dr, dc)`` wide."""
    free = np.ones((50, 70), bool)
    free[18:20, 0:30] = False                   # corner at (row 19.5, col 29.5)
    free[20 + dr:22 + dr, 30 + dc:70] = False   # corner at (19.5 + dr, 29.5 + dc)
    return free, float(np.hypot(dr, dc))


_SKEW_DOORS = [(2, 3), (3, 2), (2, 6), (6, 2), (4, 6), (6, 4)]


@pytest.mark.parametrize("dr, dc, spare", [(dr, dc, spare) for dr, dc in _SKEW_DOORS
                                           for spare in (0.02, 0.0)]
                         + [(1, 3, 0.02), (3, 1, 0.02)])
def test_a_disc_crosses_a_skew_door_along_its_perpendicular_with_nothing_to_spare(dr, dc,
                                                                                spare):
    # a door whose perpendicular is one of the gate lattice's 32 moves: a disc as wide as
    # the door less ``spare`` reaches the goal, touching both corners at ``spare = 0``.  With
    # only the 16 moves of the cell lattice from the gate points, each of these said
    # "unreachable" with 0.02 cells to spare, some with 0.1 (a crossing a few degrees off the
    # perpendicular needs about ``radius * tan^2`` of that angle to spare).  Where both
    # offsets are odd the door's midpoint is a cell centre, whose gate has no move along
    # the perpendicular: touching there is not guaranteed, 0.02 cells to spare is.
    free, door = _skew_door(dr, dc)
    radius = 0.5 * (door - spare)
    sol = solved_on(free, (40, 20), robot_radius=radius)
    (p,) = plan(sol, robots_at([(40.0, 8.0)]), planner=PlannerOptions(clearance=0.0))
    assert p.status is Status.REACHED, p.reason
    xs, ys = np.round(p.x, 3), np.round(p.y, 3)
    assert check_path(free, xs, ys) == []
    assert path_clearance(free, xs, ys) >= radius - TOUCH
    (u,) = plan(solved_on(free, (40, 20), robot_radius=0.5 * door + 1e-6),
                robots_at([(40.0, 8.0)]), planner=PlannerOptions(clearance=0.0))
    assert u.status is Status.UNREACHABLE


@pytest.mark.parametrize("method", ["sfm", "fdc", "descent", "streamline"])
def test_the_descents_from_centre_to_centre_keep_to_centres_that_keep_the_radius(method):
    # the disc's potential holds the door's gate cells, whose centres are nearer a wall than
    # the radius; a descent walking cell centres never goes through them
    free = _diagonal_door()
    radius = 1.6
    sol = solved_on(free, (26, 23), robot_radius=radius)
    starts = [(38.0, 16.0), (45.0, 10.0), (10.0, 40.0)]
    for p in plan(sol, robots_at(starts), planner=PlannerOptions(method=method, clearance=0.0)):
        if p.status is Status.REACHED:
            assert path_clearance(free, np.round(p.x, 3), np.round(p.y, 3)) > radius
        else:
            assert p.status is Status.UNREACHABLE and p.reason
    (far,) = plan(sol, robots_at([(38.0, 16.0)]),
                  planner=PlannerOptions(method=method, clearance=0.0))
    assert far.status is Status.UNREACHABLE         # the far side: only through the door


def _slot(gap: int, lo: int = 9, side: int = 21, thick: int = 1):
    """A ``side`` square room cut in two by a wall ``thick`` cells thick across row 10 on,
    with a slot ``gap`` cells wide (columns ``lo`` to ``lo + gap - 1``) through it."""
    free = np.ones((side, side), bool)
    free[10:10 + thick, :] = False
    free[10:10 + thick, lo:lo + gap] = True
    return free


def _written(p):
    """The path's col, row as paths.csv writes them, read back."""
    from fluidplan.core.grid import Frame, OccupancyGrid
    from fluidplan.io.paths_csv import paths_csv_bytes

    frame = Frame.for_grid(OccupancyGrid.from_free(np.ones((2, 2), bool)))
    lines = paths_csv_bytes([p], frame).decode().splitlines()
    head = lines[0].split(",")
    rows = [dict(zip(head, line.split(","), strict=True)) for line in lines[1:]]
    return (np.array([float(r["col"]) for r in rows]), np.array([float(r["row"]) for r in rows]))


def test_a_disc_passes_a_slot_exactly_twice_its_radius_wide_on_the_straight_line():
    # a slot 3 cells wide (x in [8.5, 11.5]) through a wall 2 thick, a disc of radius 1.5:
    # it touches both sides of the slot all through it.  Start and goal are on the slot's
    # middle line x = 10, so the optimum is the straight segment, 16 cells long.
    free = _slot(3, lo=9, thick=2)
    radius = 1.5
    sol = solved_on(free, (18, 10), robot_radius=radius)
    (p,) = plan(sol, robots_at([(10.0, 2.0)]), planner=PlannerOptions(clearance=0.0))
    assert p.status is Status.REACHED, p.reason
    xs, ys = _written(p)
    assert check_path(free, xs, ys) == []
    assert np.all(xs == 10.0)                               # on the middle line
    assert path_clearance(free, xs, ys) >= radius - TOUCH   # it touches, never enters
    assert path_length(xs, ys) == pytest.approx(16.0, abs=1e-9)
    assert p.min_clearance == pytest.approx(0.0, abs=TOUCH)
    # a disc wider than the slot by a hair is told there is no way
    (q,) = plan(solved_on(free, (18, 10), robot_radius=radius + 1e-6),
                robots_at([(10.0, 2.0)]), planner=PlannerOptions(clearance=0.0))
    assert q.status is Status.UNREACHABLE


def test_a_disc_through_a_gap_exactly_its_width_off_its_line_is_near_the_optimum():
    # the 2-wide slot (x in [8.5, 10.5]) of a 1-thick wall, a disc of radius 1: the path must
    # run along x = 9.5, between cell centres, through the slot, and wrap the slot's
    # corners elsewhere.  Against the exact optimum at that clearance (the visibility
    # oracle of the bench, its lower bound: it shares no code with the planner).
    from fluidplan.bench.oracles.visibility import VisibilityOracle

    free = _slot(2, lo=9)
    radius = 1.0
    oracle = VisibilityOracle(free, radius, arc_segments=24)
    sol = solved_on(free, (18, 9), robot_radius=radius)
    starts = [(9.5, 2.0), (3.0, 3.0), (17.0, 2.0), (1.5, 8.0)]
    for start, p in zip(starts, plan(sol, robots_at(starts),
                                     planner=PlannerOptions(clearance=0.0)), strict=True):
        assert p.status is Status.REACHED, p.reason
        xs, ys = _written(p)
        assert check_path(free, xs, ys) == []
        assert path_clearance(free, xs, ys) >= radius - TOUCH
        best = oracle.query(start, (9.0, 18.0))
        assert best.reachable
        assert best.lower - 1e-9 <= path_length(xs, ys) <= 1.003 * best.lower


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gap=st.integers(1, 6), lo=st.integers(2, 12), thick=st.integers(1, 3),
       spare=st.sampled_from([0.0, 0.0, 1e-3, 0.05, 0.3, -1e-6, -0.01]),
       sx=st.integers(1, 19), gx=st.integers(1, 19))
def test_a_disc_passes_a_slot_as_wide_as_it_or_wider_and_no_narrower(gap, lo, thick, spare,
                                                                       sx, gx):
    # a slot ``gap`` wide and a disc of radius (gap - spare) / 2: it passes (keeping its
    # radius as written, by a brute-force distance) exactly when spare >= 0
    free = _slot(gap, lo=lo, thick=thick)
    radius = 0.5 * (gap - spare)
    start, goal = (float(sx), 4.0), (gx, 17)
    fits = path_clearance(free, [sx], [4.0]) > radius and \
        path_clearance(free, [gx], [17.0]) > radius
    if not fits:
        return
    sol = solved_on(free, (goal[1], goal[0]), robot_radius=radius)
    (p,) = plan(sol, robots_at([start]), planner=PlannerOptions(clearance=0.0))
    if spare < 0:
        assert p.status is Status.UNREACHABLE
        return
    assert p.status is Status.REACHED, p.reason
    xs, ys = _written(p)
    assert check_path(free, xs, ys) == []
    assert path_clearance(free, xs, ys) >= radius - TOUCH


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), radius=st.sampled_from([0.2, 0.25, 0.3]))
def test_a_disc_in_a_one_wide_maze_wraps_every_corner_near_the_optimum(seed, radius):
    # a 1-wide maze leaves a disc of radius r a channel 1 - 2r wide and bends it at every
    # wall corner: the taut path is tangents and arcs of radius r round the corners.  One
    # vertex per corner only circumscribes the arc and fixes the wrong tangents (1.1-1.5%
    # longer, issue 12's maze1 row); against the exact optimum at that clearance (the
    # bench's visibility oracle, its lower bound: no code shared with the planner)
    from fluidplan.bench.oracles.visibility import VisibilityOracle

    free = gallery.FAMILIES["maze1"](21, 21, seed)
    rows, cols = gallery.random_free_cells(free, 4, seed=seed)
    goal = (int(rows[0]), int(cols[0]))
    starts = [(float(c), float(r)) for r, c in zip(rows[1:], cols[1:], strict=True)]
    oracle = VisibilityOracle(free, radius, arc_segments=24)
    sol = solved_on(free, goal, robot_radius=radius)
    for start, p in zip(starts, plan(sol, robots_at(starts),
                                     planner=PlannerOptions(clearance=0.0)), strict=True):
        best = oracle.query(start, (float(goal[1]), float(goal[0])))
        assert best.reachable
        assert p.status is Status.REACHED, p.reason
        xs, ys = _written(p)
        assert check_path(free, xs, ys) == []
        assert path_clearance(free, xs, ys) >= radius
        assert best.lower - 1e-9 <= path_length(xs, ys) <= 1.003 * best.lower
