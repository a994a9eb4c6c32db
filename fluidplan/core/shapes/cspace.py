"""The configuration space of a shape on a grid: where it fits, per lattice pose.

For every position of the shape's lattice (:class:`~.footprint.Lattice`) and
every heading, a pose is *free* when the grown footprint there meets no
blocked cell.  Computed once per (map, shape), as a stage of the solve, and
kept with the solution:

* The distance from each cell centre to the nearest blocked cell centre ``e``
  bounds its clearance (the distance to the nearest blocked *square*) within
  ``[e - √2/2, e - 1/2]``; that decides most positions at once: where the
  clearance certainly exceeds the circumscribed radius of the grown
  footprint, the pose is free at every heading (*open*); where it is
  certainly below the footprint's inscribed radius about its origin, free at
  none.  Only the band in between is tested heading by heading.
* In the band, the number of blocked cells under the footprint's raster is
  summed row by row from prefix sums of the blocked mask (two gathers per
  raster row), exactly, in integers.  A centrally symmetric footprint (a
  rectangle) reuses heading ``k`` for ``k + K/2``: turned half round about its
  origin it covers the same points.

A cell is in ``cfree`` when some position based in it fits at some heading;
that is the space the shape's potential is solved on (DESIGN-NOTES §5), so the
flow never leads the robot into a gap it cannot pass in any orientation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from .footprint import Footprint, Lattice, inscribed_radius
from .shape import Shape

__all__ = ["ConfigurationSpace", "CspaceTables", "centre_distance", "lattice_cell"]

_BLOCKED = -1
_OPEN = -2


def centre_distance(free: np.ndarray) -> np.ndarray:
    """Distance from every cell centre to the nearest blocked cell centre (outside blocked).

    The clearance of the centre, its distance to the nearest blocked closed
    square, lies within ``[d - √2/2, d - 1/2]`` of it.
    """
    blocked = np.pad(~np.asarray(free, dtype=bool), 1, constant_values=True)
    return ndimage.distance_transform_edt(~blocked)[1:-1, 1:-1]


@dataclass(frozen=True, eq=False)
class CspaceTables:
    """Which lattice poses of a shape are free on a map.

    ``open[p]`` marks the cells where the pose at phase ``p`` (``p = py * sub
    + px``) is free at every heading; ``band`` lists, as flat indices
    ``p * H * W + cell``, the positions tested heading by heading, and
    ``bits[i]`` packs their free headings (bit ``k`` of byte ``k // 8``, little
    endian).  Every other position is free at no heading.
    """

    sub: int
    headings: int
    margin: float
    open: np.ndarray
    band: np.ndarray
    bits: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return self.open.shape[1:]  # type: ignore[return-value]

    def cfree(self) -> np.ndarray:
        """Cells where some position based in them fits at some heading."""
        h, w = self.shape
        out = self.open.any(axis=0).ravel()
        fits = self.bits.any(axis=1)
        out[self.band[fits] % (h * w)] = True
        return out.reshape(h, w)


class ConfigurationSpace:
    """Configuration space and pose checks of one shape on one map.

    ``tables`` may be given when they were computed before (a saved
    solution); they are computed on first use otherwise.
    """

    def __init__(self, free: np.ndarray, shape: Shape, tables: CspaceTables | None = None,
                 cfree: np.ndarray | None = None) -> None:
        self.free = np.asarray(free, dtype=bool)
        self.h, self.w = self.free.shape
        self.shape = shape
        # wider in every direction than the map is long: it fits nowhere
        self.too_big = not shape.min_width <= max(self.h, self.w)
        lattice = None if tables is None else Lattice(tables.sub, tables.headings, tables.margin)
        self.fp = None if self.too_big else Footprint(shape, lattice)
        self._tables = tables
        self._cfree = None if cfree is None else np.asarray(cfree, dtype=bool)
        self._state: list[np.ndarray] | None = None
        self._memo: dict[tuple[int, int, int], bool] = {}
        if self.fp is not None:
            self.pad = int(math.ceil(self.fp.radius + self.fp.margin)) + 3
            self.blocked_p = np.pad(~self.free, self.pad, constant_values=True)

    @property
    def lattice(self) -> Lattice | None:
        return None if self.fp is None else self.fp.lattice

    @property
    def tables(self) -> CspaceTables:
        if self._tables is None:
            if self.fp is None:
                raise ValueError("the shape fits nowhere on this map: it has no lattice")
            self._tables = _compute_tables(self.free, self.fp)
        return self._tables

    @property
    def cfree(self) -> np.ndarray:
        """Cells where the robot fits in some heading and sub-cell offset."""
        if self._cfree is None:
            self._cfree = (np.zeros_like(self.free) if self.fp is None
                           else self.tables.cfree())
        return self._cfree

    # -- pose checks ------------------------------------------------------------------
    def _states(self) -> list[np.ndarray]:
        if self._state is None:
            t = self.tables
            n = self.h * self.w
            states = []
            for p in range(t.sub * t.sub):
                st = np.full(n, _BLOCKED, dtype=np.int64)
                st[t.open[p].ravel()] = _OPEN
                lo, hi = np.searchsorted(t.band, [p * n, (p + 1) * n])
                st[t.band[lo:hi] - p * n] = np.arange(lo, hi)
                states.append(st)
            self._state = states
        return self._state

    def lattice_free(self, ix: int, iy: int, k: int) -> bool:
        """Is the grown footprint at lattice pose ``(ix / sub, iy / sub, θ_k)`` free?"""
        fp = self.fp
        k %= fp.K
        key = (ix, iy, k)
        got = self._memo.get(key)
        if got is not None:
            return got
        cx, px = divmod(ix, fp.sub)
        cy, py = divmod(iy, fp.sub)
        if not (0 <= cx < self.w and 0 <= cy < self.h):
            ok = False
        else:
            s = int(self._states()[py * fp.sub + px][cy * self.w + cx])
            ok = s == _OPEN or (s >= 0 and bool(self.tables.bits[s, k >> 3] >> (k & 7) & 1))
        self._memo[key] = ok
        return ok

    def position_open(self, ix: int, iy: int) -> bool:
        """Is the lattice position free at every heading?"""
        sub = self.fp.sub
        cx, px = divmod(ix, sub)
        cy, py = divmod(iy, sub)
        if not (0 <= cx < self.w and 0 <= cy < self.h):
            return False
        return int(self._states()[py * sub + px][cy * self.w + cx]) == _OPEN

    def free_headings(self, ix: int, iy: int) -> list[int]:
        """The headings at which the lattice position is free."""
        sub = self.fp.sub
        cx, px = divmod(ix, sub)
        cy, py = divmod(iy, sub)
        if not (0 <= cx < self.w and 0 <= cy < self.h):
            return []
        s = int(self._states()[py * sub + px][cy * self.w + cx])
        if s == _OPEN:
            return list(range(self.fp.K))
        if s < 0:
            return []
        bits = np.unpackbits(self.tables.bits[s], bitorder="little")[:self.fp.K]
        return np.flatnonzero(bits).tolist()

    def pose_free(self, x: float, y: float, theta_deg: float) -> bool:
        """Is the grown footprint at an arbitrary pose free?"""
        off, cy, cx = self.fp.offsets_at(x, y, theta_deg)
        r = cy + self.pad + off[:, 0]
        c = cx + self.pad + off[:, 1]
        if (r.min() < 0 or c.min() < 0 or r.max() >= self.blocked_p.shape[0]
                or c.max() >= self.blocked_p.shape[1]):
            return False
        return not self.blocked_p[r, c].any()


def lattice_cell(ix: int, iy: int, sub: int) -> tuple[int, int]:
    """The cell ``(row, col)`` of the lattice position ``(ix / sub, iy / sub)`` (SPEC's rule:
    the square ``[c - ½, c + ½)`` holds it)."""
    return (2 * iy + sub) // (2 * sub), (2 * ix + sub) // (2 * sub)


def _intervals(cells: np.ndarray) -> list[tuple[int, int, int]]:
    """The raster ``(drow, dcol)`` as runs ``(drow, first dcol, last dcol)``."""
    order = np.lexsort((cells[:, 1], cells[:, 0]))
    dr, dc = cells[order, 0], cells[order, 1]
    brk = np.flatnonzero((np.diff(dr) != 0) | (np.diff(dc) != 1)) + 1
    starts = np.concatenate([[0], brk])
    ends = np.concatenate([brk, [dr.size]]) - 1
    return [(int(dr[a]), int(dc[a]), int(dc[b])) for a, b in zip(starts, ends, strict=True)]


def _boxes(cells: np.ndarray) -> tuple[tuple[int, int, int, int], tuple[int, int, int, int]]:
    """The bounding box of a raster ``(drow, dcol)`` and a large box inside it, as
    ``(first row, first col, last row, last col)``."""
    r0, c0 = cells.min(axis=0)
    r1, c1 = cells.max(axis=0)
    mask = np.zeros((r1 - r0 + 1, c1 - c0 + 1), dtype=bool)
    mask[cells[:, 0] - r0, cells[:, 1] - c0] = True
    # a large box inside: the centre row's run (or the centre column's), grown across the
    # rows (columns) that hold all of it
    best = (0, (int(r0), int(c0), int(r0) - 1, int(c0) - 1))
    for m, flip in ((mask, False), (mask.T, True)):
        mid = m.shape[0] // 2
        run = np.flatnonzero(m[mid])
        if run.size == 0:
            continue
        lo, hi = int(run[0]), int(run[-1])
        if not m[mid, lo:hi + 1].all():
            continue
        full = m[:, lo:hi + 1].all(axis=1)
        top, bot = mid, mid
        while top > 0 and full[top - 1]:
            top -= 1
        while bot < m.shape[0] - 1 and full[bot + 1]:
            bot += 1
        area = (bot - top + 1) * (hi - lo + 1)
        if area > best[0]:
            box = (top, lo, bot, hi) if not flip else (lo, top, hi, bot)
            best = (area, (int(r0 + box[0]), int(c0 + box[1]), int(r0 + box[2]),
                           int(c0 + box[3])))
    return (int(r0), int(c0), int(r1), int(c1)), best[1]


def _box_count(sat: np.ndarray, stride: int, base: np.ndarray, r0: int, c0: int, r1: int,
               c1: int) -> np.ndarray:
    """Blocked cells in the box ``[r0, r1] x [c0, c1]`` about each position (summed-area table)."""
    if r1 < r0 or c1 < c0:
        return np.zeros(base.size, dtype=np.int32)
    out = np.take(sat, base + ((r1 + 1) * stride + c1 + 1))
    out -= np.take(sat, base + (r0 * stride + c1 + 1))
    out -= np.take(sat, base + ((r1 + 1) * stride + c0))
    out += np.take(sat, base + (r0 * stride + c0))
    return out


def _centrally_symmetric(outline: np.ndarray) -> bool:
    pts = {tuple(np.round(p, 9)) for p in outline}
    return all(tuple(np.round(-np.asarray(p), 9)) in pts for p in pts)


def _compute_tables(free: np.ndarray, fp: Footprint) -> CspaceTables:
    h, w = free.shape
    n = h * w
    sub, k_count, margin = fp.sub, fp.K, fp.margin
    dist = centre_distance(free)
    lower, upper = dist - math.sqrt(0.5), dist - 0.5        # bounds of the clearance
    reach = fp.radius + math.sqrt(2.0) * margin      # the grown footprint lies in this disc
    r_in = inscribed_radius(fp.outline)
    pad = int(math.ceil(reach)) + 3
    blocked = np.pad(~free, pad, constant_values=True)
    # prefix[r, c] = blocked cells in row r left of column c
    prefix = np.zeros((blocked.shape[0], blocked.shape[1] + 1), dtype=np.int32)
    np.cumsum(blocked, axis=1, out=prefix[:, 1:])
    stride = prefix.shape[1]
    flat = prefix.ravel()
    # sat[r, c] = blocked cells above row r and left of column c (a summed-area table)
    sat = np.zeros((blocked.shape[0] + 1, blocked.shape[1] + 1), dtype=np.int32)
    np.cumsum(prefix[:, 1:], axis=0, out=sat[1:, 1:])
    sat_stride = sat.shape[1]
    sat_flat = sat.ravel()
    # a centrally symmetric footprint covers the same cells turned half round, at any phase
    symmetric = k_count % 2 == 0 and _centrally_symmetric(fp.outline)
    opens, bands, bits = [], [], []
    for py in range(sub):
        for px in range(sub):
            off = math.hypot(px, py) / sub
            is_open = free & (lower - off > reach + 1e-9)
            none = ~free | (upper + off < r_in - 1e-9) if r_in > 0 else np.zeros_like(free)
            band = np.flatnonzero(~is_open & ~none)
            rows, cols = np.divmod(band, w)
            base = (rows + pad) * stride + cols + pad       # flat index into ``prefix``
            base_sat = (rows + pad) * sat_stride + cols + pad   # flat index into ``sat``
            fits = np.zeros((band.size, k_count), dtype=bool)
            todo = range(k_count // 2) if symmetric else range(k_count)
            for k in todo:
                hit = fp.cells_hit(px, py, k)
                # the raster's bounding box free: the pose is free; a box inside the raster
                # blocked: it is not; only the rest is summed row by row
                (r0, c0, r1, c1), (i0, j0, i1, j1) = _boxes(hit)
                outer = _box_count(sat_flat, sat_stride, base_sat, r0, c0, r1, c1)
                inner = _box_count(sat_flat, sat_stride, base_sat, i0, j0, i1, j1)
                fits[:, k] = outer == 0
                rest = np.flatnonzero((outer > 0) & (inner == 0))
                if rest.size == 0:
                    continue
                b_rest = base[rest]
                count = np.zeros(rest.size, dtype=np.int32)
                for dr, a, b in _intervals(hit):
                    count += np.take(flat, b_rest + (dr * stride + b + 1))
                    count -= np.take(flat, b_rest + (dr * stride + a))
                fits[rest, k] = count == 0
            if symmetric:
                fits[:, k_count // 2:] = fits[:, :k_count // 2]
            opens.append(is_open)
            bands.append(band + (py * sub + px) * n)
            bits.append(np.packbits(fits, axis=1, bitorder="little"))
    return CspaceTables(sub=sub, headings=k_count, margin=margin, open=np.stack(opens),
                        band=np.concatenate(bands).astype(np.int64),
                        bits=np.concatenate(bits, axis=0))
