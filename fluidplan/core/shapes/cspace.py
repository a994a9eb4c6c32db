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
* In the band, one phase and heading at a time for the whole map at once: the
  footprint's raster is a run of columns per row, and for each run (first and
  last column offset) the map is tabulated once, bit-packed 64 cells a word,
  with which cells have a blocked cell in such a run beside them (from prefix
  sums of the blocked mask, exactly); the cells where the raster meets a wall
  are the OR of the raster's runs, each shifted by its row.  A centrally
  symmetric footprint (a rectangle) reuses heading ``k`` for ``k + K/2``:
  turned half round about its origin it covers the same points.

A cell is in ``cfree`` when some position based in it fits at some heading;
that is the space the shape's potential is solved on (DESIGN-NOTES §5), so the
flow never leads the robot into a gap it cannot pass in any orientation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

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
    from scipy import ndimage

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


class _RowRuns:
    """Which cells have a blocked cell in a run of columns beside them, bit-packed.

    ``get(a, b)[R]`` packs, for each map column ``c`` (bit ``c % 8`` of byte
    ``c // 8``, as 64-bit words), whether the padded blocked mask holds a blocked
    cell in row ``R`` between columns ``c + pad + a`` and ``c + pad + b``.  A
    footprint's raster is a few such runs, one per row, so the cells where it
    meets a wall at one phase and heading are the OR of a few rows of these
    (64 cells a word), shifted by the runs' rows.
    """

    def __init__(self, blocked: np.ndarray, pad: int, w: int) -> None:
        self.prefix = np.zeros((blocked.shape[0], blocked.shape[1] + 1), dtype=np.int32)
        np.cumsum(blocked, axis=1, out=self.prefix[:, 1:])
        self.pad, self.w = pad, w
        self.words = -(-w // 64)
        self._runs: dict[tuple[int, int], np.ndarray] = {}

    def get(self, a: int, b: int) -> np.ndarray:
        got = self._runs.get((a, b))
        if got is None:
            p, w = self.pad, self.w
            hit = (self.prefix[:, p + b + 1:p + b + 1 + w] - self.prefix[:, p + a:p + a + w]) > 0
            packed = np.zeros((hit.shape[0], self.words * 8), dtype=np.uint8)
            packed[:, :-(-w // 8)] = np.packbits(hit, axis=1, bitorder="little")
            got = self._runs[(a, b)] = packed.view(np.uint64)
        return got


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
    runs = _RowRuns(np.pad(~free, pad, constant_values=True), pad, w)
    # a centrally symmetric footprint covers the same cells turned half round, at any phase
    symmetric = k_count % 2 == 0 and _centrally_symmetric(fp.outline)
    todo = k_count // 2 if symmetric else k_count
    opens, bands, bits = [], [], []
    for py in range(sub):
        for px in range(sub):
            off = math.hypot(px, py) / sub
            is_open = free & (lower - off > reach + 1e-9)
            none = ~free | (upper + off < r_in - 1e-9) if r_in > 0 else np.zeros_like(free)
            band = np.flatnonzero(~is_open & ~none)
            rows, cols = np.divmod(band, w)
            # where each band cell's bit lies in a packed row of ``runs``
            at = rows * (runs.words * 8) + (cols >> 3)
            shift = (cols & 7).astype(np.uint8)
            hits = np.zeros((k_count, band.size), dtype=np.uint8)
            for k, hit in enumerate(fp.cells_hit_all(px, py, todo)):
                # the cells where the raster at (phase, k) meets a blocked cell: the OR,
                # over its row runs (drow, first dcol, last dcol), of the rows drow below
                acc = np.zeros((h, runs.words), dtype=np.uint64)
                for dr, a, b in _intervals(hit):
                    acc |= runs.get(a, b)[pad + dr:pad + dr + h]
                hits[k] = np.take(acc.view(np.uint8).ravel(), at) >> shift
            if symmetric:
                hits[todo:] = hits[:todo]
            fits = (hits & 1) ^ 1
            opens.append(is_open)
            bands.append(band + (py * sub + px) * n)
            bits.append(np.packbits(fits, axis=0, bitorder="little").T)
    return CspaceTables(sub=sub, headings=k_count, margin=margin, open=np.stack(opens),
                        band=np.concatenate(bands).astype(np.int64),
                        bits=np.ascontiguousarray(np.concatenate(bits, axis=0)))
