"""The seed paper's bitmap technique, literally (§7, Eq. 28-38, Table II).

Li & Bui decide how far a rigid robot centred on a grid node may rotate by
looking only at the small circular *bitmap* of nodes around its centre.  This
module is that technique as pure functions on numpy arrays, in the paper's
order: the bitmap (§7.1, Eq. 28), quadrants and bit arrays (§7.2), the union
of diagonal quadrants (§7.3, Eq. 29-31), the entry rotation by Table II and
the tangent and cosine methods (§7.4, Eq. 32-36), and the critical points and
angles inside a region (§7.5, Eq. 37-38).  It is the reproduction; the
planner's entry point, built from these steps and measured on cells, is
:func:`fluidplan.core.bitmap.rotation.rotation_bounds`.

The conventions are written out in ``docs/bitmap.md``.  In short:
``occupied[row, col]`` is True on an obstacle and row 0 is the top of the
screen; angles are degrees, counter-clockwise as seen on the screen
(``theta = 90`` points toward row 0); quadrants are closed and every quadrant
``q[i, j]`` is ordered from the centre outward (``q[0, 0]`` is the centre), so
the half turn of Eq. (30) is the identity; bit 0 of a bit array is the row or
column the centre is on (the entry bit of §7.4); ``length[k]`` is 0-based and
counts the axis node; region 0 is R0 = QI u QIII, region 1 is R1 = QII u QIV.

Reading of the paper, and where the text is ambiguous or wrong
--------------------------------------------------------------
The docstrings here and in :mod:`.rotation` cite these as "module note N".

1. Eq. (28) is printed ``sqrt((x'-x)^2 + (y'-x)^2) <= r``; ``y' - x`` is a
   typo for ``y' - y``.  With ``<=`` a disc of r = 5 has 6 nodes on each
   half-axis, so the bit arrays would have 6 bits and ``length[4]`` would be
   4; the paper's 5-bit arrays and ``length[4] = 3`` need the strict ``<``.
   :func:`extract_bitmap` therefore uses ``<`` by default and ``<=`` on
   request (``inclusive=True``).  The two differ only at nodes exactly at
   distance r, where the tip of the spine would touch a node point.
2. "The maximum number of bits in both row and column is floor(r)" holds
   with ``<`` for integer r only; for a non-integer r a quadrant has
   ``floor(r) + 1`` rows.  We store the rows that exist.
3. Table II lost its layout in the text.  Read as four columns (clockwise
   R0, clockwise R1, anti-clockwise R0, anti-clockwise R1), each with an
   (array, method) pair for the row u and the row v, it becomes
   :data:`TABLE_II`.  Two checks confirm the reading: the array counted by m1
   is always the one whose first bit is the entry bit of §7.4 step 2, and the
   Fig. 17a text (anti-clockwise, v by m1 on the column, u by m2 on the row)
   matches the anti-clockwise R1 entry, so Fig. 17a must show R1.
4. In every case m1 measures the obstacle nearest to the entry axis across
   it ("perp-near") and m2 the farthest one along it ("along-far").  The
   tangent alpha = arctan(u/v) (Eq. 32) is then the allowed rotation itself
   for a clockwise entry and its complement for an anti-clockwise one
   ("beta can be easily calculated according to what quadrant is under
   concern"): beta = alpha clockwise, beta = 90 - alpha anti-clockwise.
5. m2 "reports the length from the entry bit to that 1 bit", i.e. index + 1
   (``00100`` gives 3, as Eq. (33) needs), while m1 gives the index (the
   count of zeros before the first 1, ``00110`` gives 2).  On nodes the +1 is
   a safety margin of one node.
6. Eq. (34) reads ``arccos(cs / ct)``; with cs = r (Eq. 35) that exceeds 1.
   Eq. (36) shows the intended adjacent-over-hypotenuse ``arccos(c / d)``,
   d = r / h, c the m1 count.  That alpha is the complement of the rotation
   for *both* directions (the circle point at distance c from the entry axis
   makes arcsin(c/d) with it), so beta = 90 - alpha always.  The paper only
   shows an anti-clockwise example, where this agrees with item 4; taking
   beta = alpha for a clockwise entry would allow up to 90 - 2 arcsin(c/d)
   degrees too much.
7. The switch "use the cosine method when the value n obtained by m2 is
   equal to or greater than length[n]" is implemented literally
   (:func:`use_cosine_method`), but it is not derived from the geometry:
   tangent and cosine are *both* lower bounds of the entry rotation and the
   larger is the better one.  In Fig. 17b the rule picks cosine
   (beta = 23.6 deg) where tangent gives 26.6 deg.  The planner's
   :func:`~.rotation.rotation_bounds` takes the larger of the two.
8. §7.5 stores the end of a run of 1s "in row - 1 and column" for a scan by
   rows; that is the form for a scan by columns.  We store the run's last 1
   (same row, column before the 0).  The text also skips the end when the
   run reaches the end of the array; that leaves the low-angle side of such a
   run unbounded, so we keep it unless ``skip_boundary_ends=True``.
9. Eq. (37) measures ang from Q0's horizontal axis.  For R0 (laid like QI)
   that angle grows anti-clockwise and Eq. (38) reads as printed (Fig. 18).
   For R1 (laid like QII) it grows clockwise on the screen, so there the
   roles of ang[k] and ang[l] swap; :func:`~.rotation.rotation_bounds`
   works in screen headings and needs no such swap.
10. Eq. (38) presumes theta is free; if theta is inside one obstacle's
    angular span the bracket is meaningless.  :func:`~.rotation.rotation_bounds`
    checks.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np

from ...errors import InputError

__all__ = [
    "ANTICLOCKWISE", "CLOCKWISE", "QUADRANTS", "REGION_QUADRANTS", "TABLE_II", "bit_arrays",
    "bit_lengths", "Bitmap", "bracket_angle", "can_enter", "cosine_method", "count_m1",
    "count_m2", "count_uv", "critical_angles", "critical_points", "CriticalPoint",
    "entry_angle", "entry_bits", "EntryAngle", "extract_bitmap", "format_bits", "is_free",
    "m1_array", "parse_bits", "quadrant", "quadrant_bit_arrays", "region_bit_arrays",
    "region_quadrant", "robot_radius", "tangent_method", "union_bit_arrays", "union_quadrants",
    "use_cosine_method",
]

Direction = Literal["clockwise", "anticlockwise"]
CLOCKWISE: Direction = "clockwise"
ANTICLOCKWISE: Direction = "anticlockwise"

#: Quadrant names in the paper's "ascending order" (Fig. 12).
QUADRANTS = ("I", "II", "III", "IV")

#: The diagonal quadrants that make up each region (§7.3, Fig. 15).
REGION_QUADRANTS = {0: ("I", "III"), 1: ("II", "IV")}

# Screen step (d_row, d_col) that moves outward in each quadrant.  QI is
# right-up: up is toward row 0, hence d_row = -1.
_QUADRANT_STEPS = {"I": (-1, 1), "II": (-1, -1), "III": (1, -1), "IV": (1, 1)}

#: Table II: for (region, direction), ((array, method) for u, (array, method) for v).
TABLE_II: dict[tuple[int, str], tuple[tuple[str, str], tuple[str, str]]] = {
    (0, CLOCKWISE): (("col", "m1"), ("row", "m2")),
    (1, CLOCKWISE): (("row", "m1"), ("col", "m2")),
    (0, ANTICLOCKWISE): (("col", "m2"), ("row", "m1")),
    (1, ANTICLOCKWISE): (("row", "m2"), ("col", "m1")),
}


# --------------------------------------------------------------------------
# Validation helpers
# --------------------------------------------------------------------------


def _as_occupied(occupied) -> np.ndarray:
    occ = np.asarray(occupied)
    if occ.ndim != 2 or occ.shape[0] < 1 or occ.shape[1] < 1:
        raise InputError("occupied must be a non-empty 2D array", value=occ.shape)
    if occ.dtype != np.bool_:
        raise InputError("occupied must be a bool array (True = obstacle)", value=str(occ.dtype))
    return occ


def _as_node(center, shape: tuple[int, int]) -> tuple[int, int]:
    try:
        row, col = (operator.index(v) for v in center)
    except (TypeError, ValueError):
        raise InputError("center must be two integers (row, col)", value=center) from None
    if not (0 <= row < shape[0] and 0 <= col < shape[1]):
        raise InputError(f"center is off the {shape[0]}x{shape[1]} map", value=(row, col))
    return row, col


def _as_positive(value, what: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a number", value=value) from None
    if not (math.isfinite(number) and number > 0):
        raise InputError(f"{what} must be a positive finite number", value=value)
    return number


def _as_region(region) -> int:
    if region not in (0, 1):
        raise InputError("region must be 0 (R0 = QI u QIII) or 1 (R1 = QII u QIV)", value=region)
    return int(region)


def _as_direction(direction) -> str:
    if direction not in (CLOCKWISE, ANTICLOCKWISE):
        raise InputError("direction must be 'clockwise' or 'anticlockwise'", value=direction)
    return direction


def _as_bits(bits) -> np.ndarray:
    array = np.asarray(bits, dtype=bool)
    if array.ndim != 1 or array.size < 1:
        raise InputError("a bit array must be a non-empty 1D array", value=array.shape)
    return array


# --------------------------------------------------------------------------
# §7.1 Extraction of the bitmap
# --------------------------------------------------------------------------


def robot_radius(half_width: float, half_length: float, h: float = 1.0) -> float:
    """Radius r of the circle a 2a x 2b rectangle sweeps about its centre.

    Parameters
    ----------
    half_width, half_length:
        a and b of the paper, in nodes (the robot is 2ah wide, 2bh long).
        ``half_width = 0`` is the line robot of §7.3.
    h:
        Node spacing.

    Returns
    -------
    float
        ``r = sqrt((a h)^2 + (b h)^2)`` (§7.1, Eq. 35).
    """
    a, b, step = float(half_width), float(half_length), float(h)
    if not all(math.isfinite(v) for v in (a, b, step)) or a < 0 or b < 0 or step <= 0:
        raise InputError("half_width, half_length must be >= 0 and h > 0",
                         value=(half_width, half_length, h))
    r = math.hypot(a * step, b * step)
    if r <= 0:
        raise InputError("the robot must have a positive size", value=(half_width, half_length))
    return r


def _extent(radius: float, inclusive: bool) -> int:
    """Largest node offset k on an axis that Eq. (28) keeps."""
    k = math.floor(radius)
    if not inclusive and k * k >= radius * radius:
        k -= 1  # strict inequality: the node at exactly r is out
    return k


@dataclass(frozen=True, eq=False)
class Bitmap:
    """The circular bitmap M of §7.1.

    Attributes
    ----------
    bits:
        ``(2K+1) x (2K+1)`` bool array in screen orientation (``[row, col]``,
        row 0 up), centre node at ``[K, K]``; True where a node inside the
        disc is occupied.  Nodes off the map count as occupied.
    inside:
        Same shape; True for the nodes Eq. (28) keeps.
    radius:
        r, in nodes.
    center:
        ``(row, col)`` of the centre node in the map.
    """

    bits: np.ndarray
    inside: np.ndarray
    radius: float
    center: tuple[int, int]

    @property
    def extent(self) -> int:
        """K, the largest offset from the centre held in the bitmap."""
        return (self.bits.shape[0] - 1) // 2


def extract_bitmap(occupied, center, radius: float, *, inclusive: bool = False) -> Bitmap:
    """Extract the bitmap of the nodes within r of the centre (§7.1, Eq. 28).

    Parameters
    ----------
    occupied:
        Bool ``H x W`` map, True = obstacle.
    center:
        ``(row, col)`` of the centre node c; must be on the map.
    radius:
        r in nodes (see :func:`robot_radius`).
    inclusive:
        Keep nodes at distance exactly r (``<=``, as Eq. (28) is printed).
        The default ``<`` is what the paper's numbers need (module notes 1-2).

    Returns
    -------
    Bitmap
        Bits are 1 for occupied nodes in the disc; nodes off the map are
        occupied, so a robot is never allowed to swing over the map's edge.
    """
    occ = _as_occupied(occupied)
    row, col = _as_node(center, occ.shape)
    r = _as_positive(radius, "radius")
    k = _extent(r, inclusive)
    offsets = np.arange(-k, k + 1)
    dist2 = offsets[:, None] ** 2 + offsets[None, :] ** 2
    inside = dist2 <= r * r if inclusive else dist2 < r * r  # Eq. (28)
    window = np.ones((2 * k + 1, 2 * k + 1), dtype=bool)  # off the map = occupied
    r_lo, r_hi = max(row - k, 0), min(row + k + 1, occ.shape[0])
    c_lo, c_hi = max(col - k, 0), min(col + k + 1, occ.shape[1])
    window[r_lo - (row - k):r_hi - (row - k), c_lo - (col - k):c_hi - (col - k)] = \
        occ[r_lo:r_hi, c_lo:c_hi]
    return Bitmap(bits=window & inside, inside=inside, radius=r, center=(row, col))


def bit_lengths(radius: float, *, inclusive: bool = False) -> np.ndarray:
    """The ``length[]`` array: number of bits in each row (or column) of a quadrant.

    Parameters
    ----------
    radius:
        r in nodes.
    inclusive:
        As in :func:`extract_bitmap`.

    Returns
    -------
    numpy.ndarray
        Integer array; ``length[k]`` counts the nodes ``j >= 0`` of quadrant
        row ``k`` kept by Eq. (28), the axis node included.  By symmetry the
        same array serves rows and columns.  For r = 5: ``[5, 5, 5, 4, 3]``.
    """
    r = _as_positive(radius, "radius")
    k = _extent(r, inclusive)
    idx = np.arange(k + 1)
    dist2 = idx[:, None] ** 2 + idx[None, :] ** 2
    kept = dist2 <= r * r if inclusive else dist2 < r * r  # Eq. (28)
    return kept.sum(axis=1)


# --------------------------------------------------------------------------
# §7.2 Quadrants and bit arrays
# --------------------------------------------------------------------------


def _orient(array: np.ndarray, name: str) -> np.ndarray:
    """View one quadrant of a centred square array, centre-outward."""
    if name not in _QUADRANT_STEPS:
        raise InputError("quadrant must be one of 'I', 'II', 'III', 'IV'", value=name)
    k = (array.shape[0] - 1) // 2
    d_row, d_col = _QUADRANT_STEPS[name]
    rows = slice(k, None) if d_row > 0 else slice(k, None, -1)
    cols = slice(k, None) if d_col > 0 else slice(k, None, -1)
    return array[rows, cols]


def quadrant(bitmap: Bitmap, name: str) -> np.ndarray:
    """One closed quadrant of the bitmap, ordered from the centre outward.

    Parameters
    ----------
    bitmap:
        From :func:`extract_bitmap`.
    name:
        ``"I"`` (right-up), ``"II"`` (left-up), ``"III"`` (left-down) or
        ``"IV"`` (right-down), as seen on the screen.

    Returns
    -------
    numpy.ndarray
        ``(K+1) x (K+1)`` bool copy ``q[i, j]``: ``i`` rows from the centre
        row, ``j`` columns from the centre column.
    """
    return _orient(bitmap.bits, name).copy()


def bit_arrays(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Row and column bit arrays of a quadrant (§7.2).

    Parameters
    ----------
    q:
        A quadrant ``q[i, j]`` ordered from the centre outward.

    Returns
    -------
    row_bits, col_bits:
        ``row_bits[i]`` is the OR of row ``i``, ``col_bits[j]`` the OR of
        column ``j``; bit 0 is the row / column the centre is on.
    """
    q = np.asarray(q, dtype=bool)
    return q.any(axis=1), q.any(axis=0)


def quadrant_bit_arrays(bitmap: Bitmap) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The eight bit arrays of §7.2: ``{name: (row_bits, col_bits)}`` for QI..QIV."""
    return {name: bit_arrays(_orient(bitmap.bits, name)) for name in QUADRANTS}


def format_bits(bits) -> str:
    """Print a bit array first (most significant) bit first, e.g. ``"10000"``."""
    return "".join("1" if b else "0" for b in _as_bits(bits))


def parse_bits(text: str) -> np.ndarray:
    """Inverse of :func:`format_bits`: ``"00110"`` -> bool array."""
    if not text or set(text) - {"0", "1"}:
        raise InputError("a bit string is made of 0 and 1", value=text)
    return np.array([c == "1" for c in text], dtype=bool)


# --------------------------------------------------------------------------
# §7.3 Union of diagonal quadrants (Eq. 29-31)
# --------------------------------------------------------------------------


def union_quadrants(q_a: np.ndarray, q_b: np.ndarray) -> np.ndarray:
    """Unionise two diagonal quadrants into Q0, "as if one had turned 180 degrees".

    Both quadrants are ordered centre-outward, in which form the half turn is
    the identity, so Q0 is the element-wise OR (Eq. 30 applied to every row).
    """
    q_a, q_b = np.asarray(q_a, dtype=bool), np.asarray(q_b, dtype=bool)
    if q_a.shape != q_b.shape:
        raise InputError("quadrants to unionise must have the same shape",
                         value=(q_a.shape, q_b.shape))
    return q_a | q_b


def union_bit_arrays(bits_a, bits_b) -> np.ndarray:
    """Bitwise union of two bit arrays in the same centre-outward order (Eq. 30-31)."""
    a, b = _as_bits(bits_a), _as_bits(bits_b)
    if a.shape != b.shape:
        raise InputError("bit arrays to unionise must have the same length", value=(a.size, b.size))
    return a | b  # Eq. (30): r1k u r3k, bit by bit, from the centre out


def region_quadrant(bitmap: Bitmap, region: int) -> np.ndarray:
    """Q0, the unionised quadrant of region R0 (QI u QIII) or R1 (QII u QIV)."""
    name_a, name_b = REGION_QUADRANTS[_as_region(region)]
    return union_quadrants(_orient(bitmap.bits, name_a), _orient(bitmap.bits, name_b))


def region_bit_arrays(bitmap: Bitmap, region: int) -> tuple[np.ndarray, np.ndarray]:
    """Row and column bit arrays of a region, by Eq. (30) on the quadrants' arrays.

    Equal to :func:`bit_arrays` of :func:`region_quadrant` (the paper's check
    after Eq. (31)), because OR commutes with OR.
    """
    name_a, name_b = REGION_QUADRANTS[_as_region(region)]
    row_a, col_a = bit_arrays(_orient(bitmap.bits, name_a))
    row_b, col_b = bit_arrays(_orient(bitmap.bits, name_b))
    return union_bit_arrays(row_a, row_b), union_bit_arrays(col_a, col_b)


# --------------------------------------------------------------------------
# §7.4 Maximum allowable rotation into a region
# --------------------------------------------------------------------------


def is_free(row_bits, col_bits) -> bool:
    """§7.4 step 1: a region whose row or column array is all zero is totally free."""
    return not (_as_bits(row_bits).any() and _as_bits(col_bits).any())


def entry_bits(row_bits, col_bits) -> tuple[bool, bool]:
    """The entry bits of §7.4 step 2: the first bit of the row and column arrays."""
    return bool(_as_bits(row_bits)[0]), bool(_as_bits(col_bits)[0])


def m1_array(region: int, direction: str) -> str:
    """The array counted by m1 for this entry: the one across the entry axis."""
    (u_array, u_method), (v_array, _) = TABLE_II[(region, direction)]
    return u_array if u_method == "m1" else v_array


def can_enter(row_bits, col_bits, region: int, direction: str) -> bool:
    """§7.4 step 2: may the robot rotate into the region at all?

    R0 cannot be entered anti-clockwise if its row entry bit is 1 (an
    obstacle on the centre row, which the spine crosses first) nor clockwise
    if its column entry bit is 1; R1 the reverse.  The blocking array is the
    one Table II counts with m1.
    """
    region, direction = _as_region(region), _as_direction(direction)
    row_entry, col_entry = entry_bits(row_bits, col_bits)
    blocking = row_entry if m1_array(region, direction) == "row" else col_entry
    return not blocking


def count_m1(bits) -> int | None:
    """Counting method m1: zeros from the entry bit up to the first 1.

    Returns the 0-based index of the first 1 (``00110`` -> 2), or None if
    the array has no 1.
    """
    ones = np.flatnonzero(_as_bits(bits))
    return int(ones[0]) if ones.size else None


def count_m2(bits) -> int | None:
    """Counting method m2: from the last bit back to a 1, the length from the entry bit to it.

    Returns the number of bits from the entry bit to the last 1, inclusive
    (``00100`` -> 3, as Eq. (33) needs), or None if the array has no 1.
    """
    ones = np.flatnonzero(_as_bits(bits))
    return int(ones[-1]) + 1 if ones.size else None


_COUNTERS = {"m1": count_m1, "m2": count_m2}


def count_uv(row_bits, col_bits, region: int, direction: str) -> tuple[int, int] | None:
    """u and v of Table II for an entry into a region.

    Returns
    -------
    (u, v) or None
        None when the region is totally free (nothing to count).
    """
    region, direction = _as_region(region), _as_direction(direction)
    arrays = {"row": _as_bits(row_bits), "col": _as_bits(col_bits)}
    if is_free(arrays["row"], arrays["col"]):
        return None
    (u_array, u_method), (v_array, v_method) = TABLE_II[(region, direction)]
    return _COUNTERS[u_method](arrays[u_array]), _COUNTERS[v_method](arrays[v_array])


def tangent_method(u: float, v: float) -> float:
    """Tangent method, Eq. (32): ``alpha = arctan(st / ct) = arctan(u / v)``, in degrees."""
    if not (u >= 0 and v >= 0 and (u > 0 or v > 0)):
        raise InputError("tangent method needs u, v >= 0, not both 0", value=(u, v))
    return math.degrees(math.atan2(u, v))


def cosine_method(c: float, d: float) -> float:
    """Cosine method, Eq. (34)-(36): ``alpha = arccos(c / d)``, in degrees.

    Parameters
    ----------
    c:
        The count obtained by m1 (u or v), i.e. ct / h.
    d:
        r / h; cs = r (Eq. 35), so for the line robot d = b.

    Notes
    -----
    Eq. (34) is printed ``arccos(cs / ct)``, which exceeds 1 with cs = r;
    Eq. (36) is the adjacent-over-hypotenuse form used here.  ``c >= d``
    (the obstacle is beyond the robot's reach) gives 0.
    """
    if not (c >= 0 and d > 0):
        raise InputError("cosine method needs c >= 0 and d > 0", value=(c, d))
    return math.degrees(math.acos(min(c / d, 1.0)))


def use_cosine_method(n: int, lengths: Sequence[int]) -> bool:
    """The paper's switch: cosine method when n (by m2) is >= ``length[n]``.

    A row or column beyond the quadrant (``n >= len(lengths)``) has no bits,
    so the rule holds there.  Module note 7: the rule is literal, not
    geometric.
    """
    if n < 0:
        raise InputError("n must be >= 0", value=n)
    return n >= len(lengths) or n >= int(lengths[n])


class EntryAngle(NamedTuple):
    """How far the robot may rotate into a region from its boundary (§7.4).

    Attributes
    ----------
    method:
        ``"free"`` (step 1), ``"blocked"`` (step 2), ``"tangent"`` or ``"cosine"`` (step 3).
    rotation:
        beta, the allowed rotation into the region in degrees (90 if free).
    alpha:
        The paper's alpha (Eq. 32 or 34), or None for free / blocked.
    u, v:
        Table II counts, or None for a free region.
    """

    method: str
    rotation: float
    alpha: float | None
    u: int | None
    v: int | None


def entry_angle(row_bits, col_bits, region: int, direction: str, radius: float,
                lengths: Sequence[int] | None = None) -> EntryAngle:
    """§7.4 in full: entry check, then Table II counts and the tangent or cosine method.

    Parameters
    ----------
    row_bits, col_bits:
        The unionised bit arrays of the region to enter.
    region:
        0 for R0, 1 for R1.
    direction:
        ``"clockwise"`` or ``"anticlockwise"``.
    radius:
        r in nodes; d = r / h of Eq. (36).
    lengths:
        The ``length[]`` array; by default :func:`bit_lengths` of ``radius``.

    Returns
    -------
    EntryAngle
        With beta = alpha (tangent, clockwise) or 90 - alpha (tangent,
        anti-clockwise; cosine, both), module notes 4 and 6.
    """
    region, direction = _as_region(region), _as_direction(direction)
    if is_free(row_bits, col_bits):
        return EntryAngle("free", 90.0, None, None, None)  # step 1
    u, v = count_uv(row_bits, col_bits, region, direction)
    if not can_enter(row_bits, col_bits, region, direction):
        return EntryAngle("blocked", 0.0, None, u, v)  # step 2
    lengths = bit_lengths(radius) if lengths is None else lengths
    (_, u_method), _ = TABLE_II[(region, direction)]
    n, c = (u, v) if u_method == "m2" else (v, u)  # n by m2, c by m1
    if use_cosine_method(n, lengths):
        alpha = cosine_method(c, radius)  # Eq. (36)
        return EntryAngle("cosine", 90.0 - alpha, alpha, u, v)
    alpha = tangent_method(u, v)  # Eq. (32)
    beta = alpha if direction == CLOCKWISE else 90.0 - alpha
    return EntryAngle("tangent", beta, alpha, u, v)


# --------------------------------------------------------------------------
# §7.5 Maximum allowable rotation inside a region (Eq. 37-38)
# --------------------------------------------------------------------------


class CriticalPoint(NamedTuple):
    """A point where a row of Q0 changes from 0 to 1 (``"start"``) or 1 to 0 (``"end"``)."""

    row: int
    col: int
    kind: str


def critical_points(q0: np.ndarray, lengths: Sequence[int] | None = None, *,
                    skip_boundary_ends: bool = False) -> list[CriticalPoint]:
    """§7.5 step 1: critical points of Q0, scanned by rows.

    Rows are taken from the centre out; each row is scanned from the Y axis
    (column 0) outward.  The first 1 of every run is a ``"start"``, its last
    1 an ``"end"``.

    Parameters
    ----------
    q0:
        A (unionised) quadrant ``q0[i, j]``, centre-outward.
    lengths:
        Bits in each row (``length[]``); needed only to tell where a row's
        bit array ends.  Default: the full width of ``q0``.
    skip_boundary_ends:
        Follow the text literally and store no end for a run that reaches the
        end of its row's bit array (module note 8).

    Returns
    -------
    list of CriticalPoint
        In scan order; without ``skip_boundary_ends`` starts and ends
        alternate.
    """
    q0 = np.asarray(q0, dtype=bool)
    points: list[CriticalPoint] = []
    for i in range(q0.shape[0]):
        n = q0.shape[1] if lengths is None else min(int(lengths[i]), q0.shape[1])
        steps = np.diff(np.concatenate(([0], q0[i, :n].astype(np.int8), [0])))
        starts, stops = np.flatnonzero(steps == 1), np.flatnonzero(steps == -1)
        for start, stop in zip(starts, stops, strict=True):
            points.append(CriticalPoint(i, int(start), "start"))
            if skip_boundary_ends and stop == n:
                continue  # the text stores an end only "if 0 is met and not the end"
            points.append(CriticalPoint(i, int(stop) - 1, "end"))
    return points


def critical_angles(points: Sequence[CriticalPoint], *, cell_half: float = 0.0,
                    reach: float | None = None, sort: bool = True) -> np.ndarray:
    """Eq. (37): ``ang[i] = arctan(CritP[i].row / CritP[i].column)``, in degrees.

    Parameters
    ----------
    points:
        From :func:`critical_points`.
    cell_half:
        0 for the paper's node angles.  With 0.5 every point stands for its
        cell's square (clipped to the quadrant): a start is taken at the
        square's corner nearest the Y axis and farthest from the X axis (its
        largest angle), an end at the opposite corner (its smallest angle), so
        the angles of a run's start and end bound the run's squares.
    reach:
        If given, only the part of the squares within this distance of the
        centre counts (the spine is no longer): a corner beyond it is pulled
        back along the square's edge to the circle, as the cosine method
        (Eq. 34-36) does for the entry angle.
    sort:
        Sort ascending, as Eq. (38) needs.

    Returns
    -------
    numpy.ndarray
        Angles in [0, 90] measured in Q0 from its horizontal axis.
    """
    rows = np.array([p.row for p in points], dtype=float)
    cols = np.array([p.col for p in points], dtype=float)
    if cell_half:
        is_start = np.array([p.kind == "start" for p in points], dtype=bool)
        rows = np.where(is_start, rows + cell_half, np.maximum(rows - cell_half, 0.0))
        cols = np.where(is_start, np.maximum(cols - cell_half, 0.0), cols + cell_half)
        if reach is not None:
            # A start keeps its column (the edge nearest the Y axis) and an end its
            # row (the edge nearest the X axis); the other coordinate stops at the circle.
            room_rows = np.sqrt(np.maximum(reach * reach - cols * cols, 0.0))
            room_cols = np.sqrt(np.maximum(reach * reach - rows * rows, 0.0))
            rows = np.where(is_start, np.minimum(rows, room_rows), rows)
            cols = np.where(is_start, cols, np.minimum(cols, room_cols))
    angles = np.degrees(np.arctan2(rows, cols))  # Eq. (37); column 0 gives 90
    return np.sort(angles) if sort else angles


def bracket_angle(angles, theta: float) -> tuple[float, float]:
    """Eq. (38): the ang[k], ang[l] adjacent to theta with ang[k] < theta < ang[l].

    Parameters
    ----------
    angles:
        ang[] of Q0 (Eq. 37), any order.
    theta:
        The robot's angle in the same frame (Q0's, degrees in [0, 90]).

    Returns
    -------
    (ang_k, ang_l):
        The maximum anti-clockwise rotation is ``ang_l - theta`` and the
        maximum clockwise one ``ang_k - theta`` (<= 0), in R0's frame (module
        note 9).  When theta is below or above every element, that bound is
        the X (0) or Y (90) axis of Q0.  If theta equals an element, both
        bounds are theta: the spine is on an obstacle.
    """
    ang = np.sort(np.asarray(angles, dtype=float))
    if np.any(ang == theta):
        return float(theta), float(theta)
    below, above = ang[ang < theta], ang[ang > theta]
    ang_k = float(below[-1]) if below.size else 0.0
    ang_l = float(above[0]) if above.size else 90.0
    return ang_k, ang_l
