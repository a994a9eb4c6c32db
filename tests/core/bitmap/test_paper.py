"""The paper's bitmap technique (seed §7, :mod:`fluidplan.core.bitmap.paper`): its worked examples.

The paper's figures are lost, so each worked example is rebuilt as a small map
whose bitmap gives exactly the numbers the text states.  Pictures are drawn
as on the screen: row 0 on top, ``#`` an obstacle, ``c`` the (free) centre.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fluidplan.core.bitmap import paper as bm
from fluidplan.errors import InputError

# --------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------


def picture(text: str) -> tuple[np.ndarray, tuple[int, int]]:
    """A map and its centre from an ASCII picture."""
    lines = [line.strip() for line in text.strip().splitlines()]
    occupied = np.array([[ch == "#" for ch in line] for line in lines], dtype=bool)
    (row,), (col,) = np.nonzero(np.array([[ch == "c" for ch in line] for line in lines]))
    return occupied, (int(row), int(col))


def bits(text: str) -> np.ndarray:
    return np.array([ch == "1" for ch in text], dtype=bool)




# --------------------------------------------------------------------------
# §7.1 Extraction (Eq. 28) and the radius
# --------------------------------------------------------------------------


def test_robot_radius_is_eq_35():
    assert bm.robot_radius(0, 5) == 5.0  # a = 0, b = 5: r = bh = 5h
    assert bm.robot_radius(3, 4, h=0.5) == pytest.approx(2.5)
    with pytest.raises(InputError):
        bm.robot_radius(-1, 5)
    with pytest.raises(InputError):
        bm.robot_radius(0, 0)


def test_extract_bitmap_keeps_the_nodes_of_eq_28():
    occupied = np.zeros((21, 21), dtype=bool)
    for radius in (1.0, 2.5, 5.0, 5.39):
        for inclusive in (False, True):
            got = bm.extract_bitmap(occupied, (10, 10), radius, inclusive=inclusive)
            k = got.extent
            expected = {
                (dr, dc)
                for dr in range(-10, 11)
                for dc in range(-10, 11)
                if (dr * dr + dc * dc <= radius * radius if inclusive
                    else dr * dr + dc * dc < radius * radius)
            }
            kept = {(int(r) - k, int(c) - k) for r, c in zip(*np.nonzero(got.inside), strict=True)}
            assert kept == expected
            assert not got.bits.any()
    # r = 5: the strict disc has 5 nodes per half axis, "<=" adds the 12 nodes at distance 5.
    strict = bm.extract_bitmap(occupied, (10, 10), 5.0)
    closed = bm.extract_bitmap(occupied, (10, 10), 5.0, inclusive=True)
    assert strict.extent == 4 and closed.extent == 5
    assert closed.inside.sum() - strict.inside.sum() == 12


def test_extract_bitmap_reads_the_map_and_treats_off_map_as_occupied():
    occupied = np.zeros((5, 5), dtype=bool)
    occupied[1, 2] = True
    got = bm.extract_bitmap(occupied, (0, 0), 1.2)  # k = 1, corners out (2 > 1.44)
    # window rows -1..1, cols -1..1; off-map row -1 and col -1 count as occupied
    assert got.bits.tolist() == [[False, True, False],
                                 [True, False, False],
                                 [False, False, False]]
    got = bm.extract_bitmap(occupied, (2, 2), 1.2)
    assert got.bits[0, 1] and got.bits.sum() == 1  # (1, 2) is straight up


def test_bit_lengths_give_length_4_equal_3_for_r_5():
    assert bm.bit_lengths(5).tolist() == [5, 5, 5, 4, 3]
    assert bm.bit_lengths(5)[4] == 3  # Fig. 17b: "length[4] = 3"
    # The printed "<=" would give 6 bits and length[4] = 4, contradicting the text.
    assert bm.bit_lengths(5, inclusive=True).tolist() == [6, 5, 5, 5, 4, 1]
    # length[] counts the bits of each row and column of every quadrant.
    bitmap = bm.extract_bitmap(np.ones((21, 21), dtype=bool), (10, 10), 5.39)
    assert bm.bit_lengths(5.39).tolist() == [6, 6, 6, 5, 4, 3]  # floor(r) + 1 rows
    for name in bm.QUADRANTS:
        q = bm.quadrant(bitmap, name)
        assert q.sum(axis=1).tolist() == bm.bit_lengths(5.39).tolist()
        assert q.sum(axis=0).tolist() == bm.bit_lengths(5.39).tolist()


# --------------------------------------------------------------------------
# §7.2 Fig. 12: the eight bit arrays; §7.4 its entry rules
# --------------------------------------------------------------------------

FIG_12 = """
...........
...........
..##.......
..##.......
...........
.....c.###.
.......###.
...........
...........
...........
...........
"""


def eight_arrays(bitmap) -> str:
    arrays = bm.quadrant_bit_arrays(bitmap)
    shown = [bm.format_bits(a) for name in bm.QUADRANTS for a in arrays[name]]
    return " ".join(shown[:4]) + ", " + " ".join(shown[4:])


def test_fig_12_eight_bit_arrays():
    occupied, center = picture(FIG_12)
    bitmap = bm.extract_bitmap(occupied, center, bm.robot_radius(0, 5))
    assert eight_arrays(bitmap) == "10000 00111 00110 00110, 00000 00000 11000 00111"
    # The obstacle on the centre row shows in the first row bit of QI and of QIV.
    q1, q4 = bm.quadrant(bitmap, "I"), bm.quadrant(bitmap, "IV")
    assert q1[0, 2:5].all() and q4[0, 2:5].all()


def test_fig_12_with_the_printed_inequality_has_6_bit_arrays():
    occupied, center = picture(FIG_12)
    bitmap = bm.extract_bitmap(occupied, center, 5.0, inclusive=True)
    assert eight_arrays(bitmap) == "100000 001110 001100 001100, 000000 000000 110000 001110"


def test_fig_12_r0_cannot_be_entered_anticlockwise_but_can_clockwise():
    occupied, center = picture(FIG_12)
    bitmap = bm.extract_bitmap(occupied, center, 5.0)
    row, col = bm.region_bit_arrays(bitmap, 0)
    assert (bm.format_bits(row), bm.format_bits(col)) == ("10000", "00111")
    assert bm.entry_bits(row, col) == (True, False)
    assert not bm.is_free(row, col)
    assert not bm.can_enter(row, col, 0, bm.ANTICLOCKWISE)
    assert bm.can_enter(row, col, 0, bm.CLOCKWISE)
    assert bm.entry_angle(row, col, 0, bm.ANTICLOCKWISE, 5.0).method == "blocked"
    # R1 (QII u QIV) is the reverse: its row entry bit is 1, so clockwise is blocked.
    row1, col1 = bm.region_bit_arrays(bitmap, 1)
    assert (bm.format_bits(row1), bm.format_bits(col1)) == ("11110", "00111")
    assert bm.can_enter(row1, col1, 1, bm.ANTICLOCKWISE)
    assert not bm.can_enter(row1, col1, 1, bm.CLOCKWISE)


def test_free_region_needs_no_further_detection():
    zero = bits("00000")
    assert bm.is_free(zero, zero)
    assert bm.is_free(zero, bits("00100"))  # "either row or column ... is zero"
    assert bm.count_uv(zero, zero, 0, bm.CLOCKWISE) is None
    assert bm.entry_angle(zero, zero, 1, bm.CLOCKWISE, 5.0) == ("free", 90.0, None, None, None)


# --------------------------------------------------------------------------
# §7.3 Fig. 16 / Eq. (31): union of diagonal quadrants
# --------------------------------------------------------------------------

FIG_16 = """
...........
.....#.....
.....#.....
.....#.....
...........
.....c.....
...........
....##.....
...........
...........
...........
"""


def test_fig_16_union_of_qi_and_qiii_is_eq_31():
    occupied, center = picture(FIG_16)
    bitmap = bm.extract_bitmap(occupied, center, 5.0)
    arrays = bm.quadrant_bit_arrays(bitmap)
    assert [bm.format_bits(a) for a in arrays["I"]] == ["00111", "10000"]
    assert [bm.format_bits(a) for a in arrays["III"]] == ["00100", "11000"]
    row = bm.union_bit_arrays(arrays["I"][0], arrays["III"][0])
    col = bm.union_bit_arrays(arrays["I"][1], arrays["III"][1])
    assert (bm.format_bits(row), bm.format_bits(col)) == ("00111", "11000")
    # "the result is the same as the row and column bit arrays for Q0" (Fig. 16b)
    q0 = bm.region_quadrant(bitmap, 0)
    assert [bm.format_bits(a) for a in bm.bit_arrays(q0)] == ["00111", "11000"]
    assert [bm.format_bits(a) for a in bm.region_bit_arrays(bitmap, 0)] == ["00111", "11000"]


def test_fig_16_one_angle_gamma_on_q0_equals_the_smaller_of_alpha_and_beta():
    occupied, center = picture(FIG_16)
    bitmap = bm.extract_bitmap(occupied, center, 5.0)
    first = {name: bm.critical_angles(bm.critical_points(bm.quadrant(bitmap, name)))[0]
             for name in ("I", "III")}
    gamma = bm.critical_angles(bm.critical_points(bm.region_quadrant(bitmap, 0)))[0]
    assert first["I"] == pytest.approx(90.0)  # alpha: the column on the Y axis
    assert first["III"] == pytest.approx(math.degrees(math.atan2(2, 1)))  # beta
    assert gamma == first["III"] == min(first.values())  # gamma = beta
    # The bit-array entry bound (tangent, Table II) stays below gamma.
    row, col = bm.region_bit_arrays(bitmap, 0)
    entry = bm.entry_angle(row, col, 0, bm.ANTICLOCKWISE, 5.0)
    assert entry.method == "tangent" and (entry.u, entry.v) == (2, 2)
    assert entry.rotation == pytest.approx(45.0) and entry.rotation <= gamma


@settings(max_examples=200, deadline=None)
@given(st.lists(st.booleans(), min_size=50, max_size=50))
def test_union_of_bit_arrays_equals_bit_arrays_of_the_union(cells):
    q_a = np.array(cells[:25]).reshape(5, 5)
    q_b = np.array(cells[25:]).reshape(5, 5)
    row_a, col_a = bm.bit_arrays(q_a)
    row_b, col_b = bm.bit_arrays(q_b)
    row, col = bm.bit_arrays(bm.union_quadrants(q_a, q_b))
    assert np.array_equal(row, bm.union_bit_arrays(row_a, row_b))
    assert np.array_equal(col, bm.union_bit_arrays(col_a, col_b))


def test_union_turns_the_diagonal_quadrant_by_180_degrees():
    occupied = np.zeros((11, 11), dtype=bool)
    occupied[5 + 2, 5 - 3] = True  # QIII: 2 rows down, 3 columns left
    q0 = bm.region_quadrant(bm.extract_bitmap(occupied, (5, 5), 5.0), 0)
    assert np.argwhere(q0).tolist() == [[2, 3]]  # lands 2 up, 3 right, in QI


# --------------------------------------------------------------------------
# §7.4 counting, Table II, tangent and cosine methods
# --------------------------------------------------------------------------


def test_counting_methods_m1_and_m2():
    assert bm.count_m1(bits("00110")) == 2
    assert bm.count_m2(bits("00110")) == 4
    assert bm.count_m1(bits("00100")) == 2
    assert bm.count_m2(bits("00100")) == 3
    assert bm.count_m1(bits("10000")) == 0
    assert bm.count_m2(bits("10000")) == 1
    assert bm.count_m1(bits("00000")) is None and bm.count_m2(bits("00000")) is None


def test_table_ii():
    assert bm.TABLE_II == {
        (0, "clockwise"): (("col", "m1"), ("row", "m2")),
        (1, "clockwise"): (("row", "m1"), ("col", "m2")),
        (0, "anticlockwise"): (("col", "m2"), ("row", "m1")),
        (1, "anticlockwise"): (("row", "m2"), ("col", "m1")),
    }


FIG_17A = """
...........
...........
...........
..##.......
...........
.....c.....
...........
...........
...........
...........
...........
"""


def test_fig_17a_tangent_method_eq_33():
    occupied, center = picture(FIG_17A)
    bitmap = bm.extract_bitmap(occupied, center, 5.0)
    row, col = bm.region_bit_arrays(bitmap, 1)
    assert (bm.format_bits(col), bm.format_bits(row)) == ("00110", "00100")
    assert bm.entry_bits(row, col) == (False, False)  # "allowed to enter from both sides"
    assert bm.count_m1(col) == 2  # v
    assert bm.count_m2(row) == 3  # u
    # Table II: anti-clockwise with v by m1 on the column, u by m2 on the row is R1 ...
    assert bm.count_uv(row, col, 1, bm.ANTICLOCKWISE) == (3, 2)
    # ... for R0 the same arrays would be counted the other way round.
    assert bm.count_uv(row, col, 0, bm.ANTICLOCKWISE) == (4, 2)
    assert not bm.use_cosine_method(3, bm.bit_lengths(5))  # length[3] = 4 > 3
    entry = bm.entry_angle(row, col, 1, bm.ANTICLOCKWISE, 5.0)
    assert entry.method == "tangent"
    assert entry.alpha == pytest.approx(math.degrees(math.atan(3 / 2)))
    assert round(entry.alpha, 1) == 56.3
    assert entry.rotation == pytest.approx(90.0 - entry.alpha)  # beta, anti-clockwise
    # beta is a true bound on nodes: the nearest node (2 up, 2 left) is 45 deg from the Y axis.
    assert entry.rotation <= 45.0


FIG_17B = """
...........
...........
...#.......
...........
...........
.....c.....
........#..
...........
...........
...........
...........
"""


def test_fig_17b_cosine_method_eq_36():
    occupied, center = picture(FIG_17B)
    bitmap = bm.extract_bitmap(occupied, center, bm.robot_radius(0, 5))
    row, col = bm.region_bit_arrays(bitmap, 1)  # QII (3 up, 3 left) u QIV (1 down, 3 right)
    assert (bm.format_bits(row), bm.format_bits(col)) == ("01010", "00110")
    u, v = bm.count_uv(row, col, 1, bm.ANTICLOCKWISE)
    assert u == 4  # by m2
    lengths = bm.bit_lengths(5)
    assert lengths[4] == 3
    assert bm.use_cosine_method(u, lengths)  # 4 >= length[4] = 3
    c = v  # by m1
    assert c == 2
    assert bm.cosine_method(c, 5.0) == pytest.approx(math.degrees(math.acos(2 / 5)))
    entry = bm.entry_angle(row, col, 1, bm.ANTICLOCKWISE, 5.0)
    assert entry.method == "cosine"
    assert round(entry.alpha, 1) == 66.4
    assert entry.rotation == pytest.approx(90.0 - 66.42182152179817)
    # The tangent method would have allowed more (module note 7 of paper.py).
    assert 90.0 - bm.tangent_method(u, v) > entry.rotation


def test_use_cosine_method_beyond_the_array():
    lengths = bm.bit_lengths(5)
    assert bm.use_cosine_method(5, lengths)
    assert not bm.use_cosine_method(0, lengths)


# Angle of a node from the axis crossed first, for each (region, direction), in Q0's
# (i = rows from the X axis, j = columns from the Y axis): independent of Table II.
FROM_ENTRY_AXIS = {
    (0, "anticlockwise"): lambda i, j: math.atan2(i, j),  # QI, entered over +X
    (0, "clockwise"): lambda i, j: math.atan2(j, i),  # QI, entered over +Y
    (1, "anticlockwise"): lambda i, j: math.atan2(j, i),  # QII, entered over +Y
    (1, "clockwise"): lambda i, j: math.atan2(i, j),  # QII, entered over -X
}


@settings(max_examples=400, deadline=None)
@given(cells=st.lists(st.booleans(), min_size=25, max_size=25),
       region=st.sampled_from([0, 1]),
       direction=st.sampled_from(["clockwise", "anticlockwise"]))
def test_entry_angle_is_a_lower_bound_on_nodes(cells, region, direction):
    lengths = bm.bit_lengths(5)
    q0 = np.array(cells).reshape(5, 5)
    q0 &= np.arange(5)[None, :] < lengths[:, None]  # keep nodes inside r = 5
    row, col = bm.bit_arrays(q0)
    entry = bm.entry_angle(row, col, region, direction, 5.0)
    nodes = np.argwhere(q0)
    if nodes.size == 0:
        assert entry.method == "free" and entry.rotation == 90.0
        return
    exact = min(math.degrees(FROM_ENTRY_AXIS[(region, direction)](i, j)) for i, j in nodes)
    assert 0.0 <= entry.rotation <= exact + 1e-9
    assert (entry.method == "blocked") == (exact == 0.0)


def test_bad_arguments_are_input_errors():
    with pytest.raises(InputError):
        bm.can_enter(bits("00100"), bits("00100"), 2, bm.CLOCKWISE)
    with pytest.raises(InputError):
        bm.can_enter(bits("00100"), bits("00100"), 0, "ccw")
    with pytest.raises(InputError):
        bm.tangent_method(0, 0)
    with pytest.raises(InputError):
        bm.cosine_method(1, 0)
    with pytest.raises(InputError):
        bm.parse_bits("0120")
    with pytest.raises(InputError):
        bm.extract_bitmap(np.zeros((5, 5), dtype=np.uint8), (2, 2), 2.0)
    with pytest.raises(InputError):
        bm.extract_bitmap(np.zeros((5, 5), dtype=bool), (5, 2), 2.0)
    with pytest.raises(InputError):
        bm.extract_bitmap(np.zeros((5, 5), dtype=bool), (2.5, 2), 2.0)


def test_format_and_parse_bits_round_trip():
    assert bm.format_bits(bm.parse_bits("0011010")) == "0011010"


# --------------------------------------------------------------------------
# §7.5 critical points and rotation bounds (Eq. 37-38)
# --------------------------------------------------------------------------

# Q0 of R0 (laid like QI, row i from the X axis, column j from the Y axis), r = 5.
HAND_Q0 = np.array([
    [0, 0, 0, 0, 0],
    [0, 0, 0, 1, 1],
    [0, 1, 1, 0, 0],
    [0, 0, 0, 0, 0],
    [1, 0, 0, 0, 0],
], dtype=bool)


def test_critical_points_of_a_hand_made_q0():
    points = bm.critical_points(HAND_Q0, bm.bit_lengths(5))
    assert [tuple(p) for p in points] == [
        (1, 3, "start"), (1, 4, "end"),
        (2, 1, "start"), (2, 2, "end"),
        (4, 0, "start"), (4, 0, "end"),
    ]
    # Literally, "if 0 is met and not the end of the array": row 1 runs to its last bit.
    literal = bm.critical_points(HAND_Q0, bm.bit_lengths(5), skip_boundary_ends=True)
    assert (1, 4, "end") not in [tuple(p) for p in literal] and len(literal) == 5


def test_eq_37_angles_and_eq_38_bracket():
    ang = bm.critical_angles(bm.critical_points(HAND_Q0))
    expected = sorted(math.degrees(math.atan2(r, c))
                      for r, c in [(1, 3), (1, 4), (2, 1), (2, 2), (4, 0), (4, 0)])
    assert ang == pytest.approx(expected)
    assert ang[0] == pytest.approx(14.036, abs=1e-3)
    ang_k, ang_l = bm.bracket_angle(ang, 30.0)
    assert ang_k == pytest.approx(math.degrees(math.atan2(1, 3)))  # 18.43
    assert ang_l == pytest.approx(45.0)
    assert ang_l - 30.0 == pytest.approx(15.0)  # max anti-clockwise rotation
    assert ang_k - 30.0 == pytest.approx(-11.565, abs=1e-3)  # max clockwise rotation
    assert bm.bracket_angle(ang, 10.0) == (0.0, pytest.approx(14.036, abs=1e-3))  # X axis
    assert bm.bracket_angle(ang[:-2], 80.0)[1] == 90.0  # Y axis
    assert bm.bracket_angle(ang, 45.0) == (45.0, 45.0)  # on an obstacle


def test_critical_angles_of_squares_bound_the_squares():
    points = bm.critical_points(HAND_Q0)
    nodes = bm.critical_angles(points, sort=False)
    squares = bm.critical_angles(points, cell_half=0.5, sort=False)
    starts = np.array([p.kind == "start" for p in points])
    assert np.all(squares[starts] >= nodes[starts])  # a start widens upward
    assert np.all(squares[~starts] <= nodes[~starts])  # an end widens downward
    # Run (1, 3..4): the squares span from corner (4.5, 0.5) up to corner (2.5, 1.5).
    assert squares[1] == pytest.approx(math.degrees(math.atan2(0.5, 4.5)))
    assert squares[0] == pytest.approx(math.degrees(math.atan2(1.5, 2.5)))
