"""The planner's :func:`fluidplan.core.bitmap.rotation_bounds` against brute-force geometry.

Every bound is checked against an independent segment-square test of the
spine (no quadrants, no corner angles): conservative everywhere, exact for
one cell and with ``entry="critical"``, and symmetric under half turns and
mirrors.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fluidplan.core.bitmap import rotation_bounds
from fluidplan.errors import InputError

# --------------------------------------------------------------------------
# Brute force
# --------------------------------------------------------------------------


def spine_hits(occupied, center, headings_deg, b):
    """Brute force: does the segment of half-length b at each heading touch an occupied square?

    Separating-axis test of the segment [-b e, b e] against each closed unit
    square, in screen coordinates with y up (x = col - c_col, y = c_row - row).
    Written independently of the module: no quadrants, no angles of corners.
    """
    rows, cols = np.nonzero(occupied)
    near = np.hypot(rows - center[0], cols - center[1]) <= b + 1.0  # the rest cannot touch
    x = (cols[near] - center[1]).astype(float)[None, :]
    y = (center[0] - rows[near]).astype(float)[None, :]
    t = np.radians(np.atleast_1d(np.asarray(headings_deg, dtype=float)))[:, None]
    ex, ey = np.cos(t), np.sin(t)
    apart_x = np.abs(x) > 0.5 + b * np.abs(ex)
    apart_y = np.abs(y) > 0.5 + b * np.abs(ey)
    apart_n = np.abs(-ey * x + ex * y) > 0.5 * (np.abs(ex) + np.abs(ey))
    return (~(apart_x | apart_y | apart_n)).any(axis=1)


# Where the spine's tip grazes a square, the brute force sees contact up to ~1e-8 rad
# early (the tip moves by b * d^2 / 2, below float resolution): the comparison slack.
TOUCH = 1e-5


def true_rotation(occupied, center, theta, b, sign, step=0.01):
    """Brute force: sup of d such that no heading in (0, d) from theta touches (step, bisect).

    The open interval: a spine that touches a corner at theta itself may still
    turn away from it.
    """
    deltas = np.arange(step, 180.0 + step, step)
    hits = spine_hits(occupied, center, theta + sign * deltas, b)
    if not hits.any():
        return math.inf
    first = int(np.argmax(hits))
    lo, hi = (deltas[first - 1] if first else 0.0), deltas[first]
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if spine_hits(occupied, center, theta + sign * mid, b)[0]:
            hi = mid
        else:
            lo = mid
    return lo


# --------------------------------------------------------------------------
# rotation_bounds: the planner's entry point
# --------------------------------------------------------------------------


def test_bad_theta_is_an_input_error():
    with pytest.raises(InputError):
        rotation_bounds(np.zeros((5, 5), dtype=bool), (2, 2), math.nan, 2.0)


def test_rotation_bounds_of_an_empty_disc_is_unbounded():
    occupied = np.zeros((15, 15), dtype=bool)
    occupied[0, 0] = True  # far outside the disc
    assert rotation_bounds(occupied, (7, 7), 33.0, 5) == (math.inf, math.inf)


def test_rotation_bounds_blocked_cases():
    occupied = np.zeros((15, 15), dtype=bool)
    occupied[7, 7] = True
    assert rotation_bounds(occupied, (7, 7), 10.0, 3) == (0.0, 0.0)  # centre occupied
    occupied[:] = False
    occupied[7, 10] = True  # on the spine at theta = 0 and 180
    assert rotation_bounds(occupied, (7, 7), 0.0, 5) == (0.0, 0.0)
    assert rotation_bounds(occupied, (7, 7), 180.0, 5) == (0.0, 0.0)
    assert rotation_bounds(occupied, (7, 7), 5.0, 5) == (0.0, 0.0)  # inside its span


def test_rotation_bounds_single_cell_worked_by_hand():
    occupied = np.zeros((15, 15), dtype=bool)
    occupied[7, 10] = True  # 3 cells right: its square is seen from -11.3 to +11.3 deg
    edge = math.degrees(math.atan2(0.5, 2.5))
    cw, acw = rotation_bounds(occupied, (7, 7), 45.0, 5)
    assert cw == pytest.approx(45.0 - edge)  # down to the top corner (in R0)
    assert acw == pytest.approx(180.0 - edge - 45.0)  # round through R1 (an entry)
    # Too short to reach it: free all the way round.
    assert rotation_bounds(occupied, (7, 7), 45.0, 2.4) == (math.inf, math.inf)


def test_rotation_bounds_is_exact_for_one_cell():
    """With one obstacle the paper's bounds lose nothing (its tangent box is the cell)."""
    center, b = (8, 8), 4.5
    checked = 0
    for row in range(17):
        for col in range(17):
            if (row, col) == center:
                continue
            occupied = np.zeros((17, 17), dtype=bool)
            occupied[row, col] = True
            for theta in (0.0, 30.0, 90.0, 137.0, 250.0):
                cw, acw = rotation_bounds(occupied, center, theta, b)
                true_cw = true_rotation(occupied, center, theta, b, -1, step=0.2)
                true_acw = true_rotation(occupied, center, theta, b, +1, step=0.2)
                if spine_hits(occupied, center, theta, b)[0]:  # in contact at theta:
                    assert cw <= true_cw + TOUCH and acw <= true_acw + TOUCH
                    assert min(cw, acw) == 0.0  # no turn toward the cell (or either way)
                    continue
                assert cw == pytest.approx(true_cw, abs=TOUCH), (row, col, theta)
                assert acw == pytest.approx(true_acw, abs=TOUCH), (row, col, theta)
                checked += not math.isinf(cw)
    assert checked > 300


def padded(occupied, center, width=8):
    """The map inside a ring of obstacles, as the module sees it (off the map = occupied)."""
    ring = np.pad(occupied, width, constant_values=True)
    return ring, (center[0] + width, center[1] + width)


def random_case(rng):
    """A random map, free centre, half-length, and (mostly) a heading where the spine is free."""
    size = int(rng.integers(9, 20))
    occupied = rng.random((size, size)) < rng.uniform(0.0, 0.12)
    half_length = float(rng.uniform(1.0, 6.5))
    margin = min(int(half_length), (size - 1) // 2) if rng.random() < 0.7 else 0
    center = tuple(int(v) for v in rng.integers(margin, size - margin, size=2))
    occupied[center] = False
    theta = float(rng.uniform(-360.0, 360.0))
    if rng.random() < 0.2:
        theta = float(rng.choice([0.0, 45.0, 90.0, 135.0, 180.0, -90.0]))
    elif rng.random() < 0.8:  # a pose the planner would ask about: spine free
        headings = theta + np.arange(0.0, 180.0, 0.5)
        free = headings[~spine_hits(*padded(occupied, center), headings, half_length)]
        if free.size:
            theta = float(rng.choice(free))
    return occupied, center, theta, half_length


def test_rotation_bounds_are_conservative_on_random_maps():
    """No heading strictly inside the bounds lets the spine touch an occupied square."""
    rng = np.random.default_rng(20240613)
    ratios = []
    for _ in range(400):
        occupied, center, theta, b = random_case(rng)
        cw, acw = rotation_bounds(occupied, center, theta, b)
        exact = rotation_bounds(occupied, center, theta, b, entry="critical")
        assert cw >= 0.0 and acw >= 0.0
        if math.isinf(cw) or math.isinf(acw):
            assert math.isinf(cw) and math.isinf(acw) and exact == (cw, acw)
            everywhere = theta + np.linspace(0.0, 180.0, 18001)
            assert not spine_hits(*padded(occupied, center), everywhere, b).any()
            continue
        assert cw + acw < 180.0
        # Sample finely strictly inside (-cw, acw), including next to both ends.
        if cw + acw > 0:
            inside = np.concatenate([np.linspace(-cw, acw, 4001)[1:-1],
                                     [-cw + 1e-7, acw - 1e-7]])
            assert not spine_hits(occupied, center, theta + inside, b).any(), (center, theta, b)
        # Against the map ringed by obstacles, as the module treats the outside.
        true_cw = true_rotation(*padded(occupied, center), theta, b, -1)
        true_acw = true_rotation(*padded(occupied, center), theta, b, +1)
        assert cw <= true_cw + TOUCH and acw <= true_acw + TOUCH
        # With the critical angles for the entry too, the bound is the true free arc.
        assert exact.clockwise == pytest.approx(true_cw, abs=TOUCH)
        assert exact.anticlockwise == pytest.approx(true_acw, abs=TOUCH)
        if true_cw + true_acw > 0:
            ratios.append((cw + acw) / (true_cw + true_acw))
    # Not trivially safe: the paper's entry methods lose little on most poses.
    ratios = np.array(ratios)
    assert ratios.size > 150
    assert np.mean(ratios > 0.99) > 0.8
    assert np.min(ratios) > 0.3


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_rotation_bounds_symmetries(seed):
    rng = np.random.default_rng(seed)
    occupied, center, theta, b = random_case(rng)
    height, width = occupied.shape
    base = rotation_bounds(occupied, center, theta, b)
    # A line robot is the same after half a turn.
    assert rotation_bounds(occupied, center, theta + 180.0, b) == pytest.approx(base)
    # Mirror left-right: headings reflect about the Y axis, clockwise <-> anti-clockwise.
    mirrored = rotation_bounds(occupied[:, ::-1], (center[0], width - 1 - center[1]),
                                  180.0 - theta, b)
    assert mirrored == pytest.approx(base[::-1], abs=1e-9)
    # Mirror top-bottom: headings reflect about the X axis.
    flipped = rotation_bounds(occupied[::-1, :], (height - 1 - center[0], center[1]),
                                 -theta, b)
    assert flipped == pytest.approx(base[::-1], abs=1e-9)


def test_rotation_bounds_half_width_lengthens_the_line_to_r():
    rng = np.random.default_rng(7)
    for _ in range(50):
        occupied, center, theta, b = random_case(rng)
        wide = rotation_bounds(occupied, center, theta, b, half_width=2.0)
        line = rotation_bounds(occupied, center, theta, b)
        assert wide == rotation_bounds(occupied, center, theta, math.hypot(2.0, b))
        assert wide.clockwise <= line.clockwise and wide.anticlockwise <= line.anticlockwise
