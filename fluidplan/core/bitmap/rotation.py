"""How far a line robot may turn on the planner's grid: :func:`rotation_bounds`.

The planner's entry point to the bitmap technique.  It keeps the paper's steps
(:mod:`.paper`: the bitmap of Eq. 28, the regions of Eq. 29-31, the critical
angles of Eq. 37-38 inside the robot's region, the entry rules and the tangent
and cosine methods of §7.4 into the next one) but measures them on the cells'
squares instead of on node points, since the planner's obstacles are cells: a
spine passing between two occupied node points would still cross their
squares.  The result is conservative, never a touching rotation; with
``entry="critical"`` it is the true free arc.  ``docs/bitmap.md`` ("Nodes
versus cells") says how each step changes; "module note N" refers to the
numbered reading notes of :mod:`.paper`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ...errors import InputError
from .paper import (
    ANTICLOCKWISE,
    CLOCKWISE,
    Bitmap,
    bit_arrays,
    can_enter,
    cosine_method,
    count_m1,
    count_m2,
    critical_angles,
    critical_points,
    extract_bitmap,
    is_free,
    m1_array,
    region_quadrant,
    robot_radius,
    tangent_method,
)

__all__ = ["RotationBounds", "rotation_bounds"]

# Half the side of a cell, and the distance from a cell's centre to its corner:
# a cell whose centre is farther than reach + _CELL_REACH cannot touch the spine.
_CELL_HALF = 0.5
_CELL_REACH = math.sqrt(0.5)


class RotationBounds(NamedTuple):
    """Largest rotations from the current heading, in degrees (>= 0; inf = unbounded)."""

    clockwise: float
    anticlockwise: float


@dataclass(frozen=True)
class _Region:
    """One region seen by the spine, in screen headings modulo 180."""

    index: int          # 0 for R0, 1 for R1
    low: float          # the region's clockwise boundary heading (0 for R0, 90 for R1)
    row_bits: np.ndarray
    col_bits: np.ndarray
    lows: np.ndarray    # blocked heading intervals [lows[n], highs[n]]
    highs: np.ndarray

    @property
    def free(self) -> bool:
        return is_free(self.row_bits, self.col_bits)


def _region(bitmap: Bitmap, region: int) -> _Region:
    """Bit arrays and the cells' blocked heading intervals of one region."""
    q0 = region_quadrant(bitmap, region)
    row_bits, col_bits = bit_arrays(q0)
    points = critical_points(q0)
    # Each run of a row of Q0 is a rectangle of squares; the part of it within
    # the spine's reach spans from its end's angle to its start's angle.
    hi = critical_angles(points[0::2], cell_half=_CELL_HALF, reach=bitmap.radius, sort=False)
    lo = critical_angles(points[1::2], cell_half=_CELL_HALF, reach=bitmap.radius, sort=False)
    if region == 1:  # Q0 of R1 is laid like QII: Q0 angle psi is heading 180 - psi
        lo, hi = 180.0 - hi, 180.0 - lo
    return _Region(region, 90.0 * region, row_bits, col_bits, lo, hi)


def _entry_rotation(target: _Region, direction: str, reach: float) -> float:
    """§7.4 on cells: a lower bound of the rotation into a region from its boundary.

    Table II tells which array to count with m1 (across the entry axis) and
    which with m2 (along it).  Measured on squares the nearest obstacle is
    m1 - 1/2 from the entry axis and the farthest m2 - 1/2 along it, which
    makes the tangent method (Eq. 32) a true bound; the cosine method (Eq.
    36) is one too for obstacles within the robot's reach, and the larger
    bound is kept (module note 7 of :mod:`.paper`).
    """
    region = target.index
    if not can_enter(target.row_bits, target.col_bits, region, direction):
        return 0.0
    arrays = {"row": target.row_bits, "col": target.col_bits}
    across_name = m1_array(region, direction)
    along_name = "col" if across_name == "row" else "row"
    across = count_m1(arrays[across_name]) - _CELL_HALF
    along = count_m2(arrays[along_name]) - _CELL_HALF
    tangent = tangent_method(across, along)  # angle from the entry axis, Eq. (32)
    cosine = 90.0 - cosine_method(across, reach)  # arcsin(c / d), Eq. (36)
    return max(tangent, cosine)


def _anticlockwise(phi: float, regions: tuple[_Region, _Region], reach: float,
                   entry: str) -> float:
    """Largest anti-clockwise rotation from heading phi in [0, 180)."""
    here = regions[0] if phi < 90.0 else regions[1]
    ahead = regions[1] if here is regions[0] else regions[0]
    next_lows = here.lows[here.lows >= phi]
    if next_lows.size:  # Eq. (38): ang[l] - theta inside the current region
        return float(next_lows.min() - phi)
    to_boundary = here.low + 90.0 - phi
    if not ahead.free and entry == "critical":  # Eq. (37-38) on the next region
        return float(to_boundary + ahead.lows.min() - ahead.low)
    if not ahead.free:  # §7.4: rotation into the next region
        return to_boundary + _entry_rotation(ahead, ANTICLOCKWISE, reach)
    # Next region free: half a turn on, the spine is back in this region.
    return float(here.lows.min() + 180.0 - phi)


def _clockwise(phi: float, regions: tuple[_Region, _Region], reach: float,
               entry: str) -> float:
    """Largest clockwise rotation from heading phi in [0, 180)."""
    if phi == 0.0:
        phi = 180.0  # heading 0 seen from R1, whose closure holds 180
    here = regions[0] if phi <= 90.0 else regions[1]
    ahead = regions[1] if here is regions[0] else regions[0]
    behind_highs = here.highs[here.highs <= phi]
    if behind_highs.size:  # Eq. (38): theta - ang[k] inside the current region
        return float(phi - behind_highs.max())
    to_boundary = phi - here.low
    if not ahead.free and entry == "critical":
        return float(to_boundary + ahead.low + 90.0 - ahead.highs.max())
    if not ahead.free:
        return to_boundary + _entry_rotation(ahead, CLOCKWISE, reach)
    return float(phi - here.highs.max() + 180.0)


def _cell_bitmap(occupied, center, reach: float) -> Bitmap:
    """The bitmap of the cells whose square reaches into the disc of radius ``reach``.

    Eq. (28) on a disc grown by half a cell's diagonal holds every such cell;
    the cells whose squares stay outside the disc are then dropped, as the
    spine cannot touch them in any heading.
    """
    bitmap = extract_bitmap(occupied, center, reach + _CELL_REACH, inclusive=True)
    k = bitmap.extent
    gap = np.maximum(np.abs(np.arange(-k, k + 1)) - _CELL_HALF, 0.0)  # square to centre, per axis
    reaches = gap[:, None] ** 2 + gap[None, :] ** 2 <= reach * reach
    # radius is the spine's reach here, which the critical angles clip to.
    return Bitmap(bits=bitmap.bits & reaches, inside=bitmap.inside & reaches,
                  radius=reach, center=bitmap.center)


def _blocked(phi: float, regions: tuple[_Region, _Region]) -> bool:
    """Is the spine at heading phi inside some obstacle's angular span?"""
    return any(bool(np.any((reg.lows < phi) & (phi < reg.highs))) for reg in regions)


def rotation_bounds(occupied, center, theta_deg: float, half_length: float,
                    half_width: float = 0.0, *, entry: str = "paper") -> RotationBounds:
    """Largest clockwise and anti-clockwise rotation of a line robot about its centre.

    Built from the paper's steps: extract the bitmap (Eq. 28), unionise the
    diagonal quadrants into R0 and R1 (Eq. 29-31), bound the rotation inside
    the robot's own region by the critical angles (Eq. 37-38), and into the
    next region by the entry rules and the tangent / cosine methods (§7.4,
    Table II).  Everything is measured on the cells' squares, not on node
    points (``docs/bitmap.md``), so the result is conservative: turning by
    any angle strictly inside the bounds the spine touches no occupied cell.

    Parameters
    ----------
    occupied:
        Bool ``H x W`` map, True = obstacle; cells off the map are obstacles.
    center:
        ``(row, col)`` of the robot's centre cell.
    theta_deg:
        Heading in degrees, counter-clockwise on the screen (90 = toward row 0).
    half_length:
        b, half the spine's length, in cells.
    half_width:
        a, half the robot's width.  As in §7.3 the robot is reduced to a line
        (a = 0); a only lengthens the line to the bitmap radius
        r = sqrt(a^2 + b^2), which is never less safe.  The width itself is
        not modelled: grow the obstacles by a (the planner does) and verify
        every rotation independently.
    entry:
        How the rotation into the other region is bounded.  ``"paper"``: by
        the entry rules and the tangent / cosine methods on its bit arrays
        (§7.4), as the paper does; a lower bound, looser when the region holds
        several obstacles.  ``"critical"``: by that region's critical angles
        (Eq. 37-38), which is exact for the spine up to the cells' squares.

    Returns
    -------
    RotationBounds
        ``(clockwise, anticlockwise)`` magnitudes in degrees.  ``(0, 0)`` if
        the centre cell is occupied or the spine lies across an obstacle; 0
        toward an obstacle the spine already touches at theta;
        ``(inf, inf)`` if no occupied cell can touch the spine in any heading
        (a line robot that can turn half a turn can turn for ever).
    """
    reach = robot_radius(half_width, half_length)
    if entry not in ("paper", "critical"):
        raise InputError("entry must be 'paper' or 'critical'", value=entry)
    try:
        theta = float(theta_deg)
    except (TypeError, ValueError):
        raise InputError("theta must be a number of degrees", value=theta_deg) from None
    if not math.isfinite(theta):
        raise InputError("theta must be finite", value=theta_deg)
    bitmap = _cell_bitmap(occupied, center, reach)
    k = bitmap.extent
    if bitmap.bits[k, k]:
        return RotationBounds(0.0, 0.0)
    if not bitmap.bits.any():
        return RotationBounds(math.inf, math.inf)
    regions = (_region(bitmap, 0), _region(bitmap, 1))
    phi = theta % 180.0  # the spine is symmetric under a half turn
    if phi >= 180.0:  # float rounding of a tiny negative theta
        phi = 0.0
    if _blocked(phi, regions):
        return RotationBounds(0.0, 0.0)
    return RotationBounds(_clockwise(phi, regions, reach, entry),
                          _anticlockwise(phi, regions, reach, entry))
