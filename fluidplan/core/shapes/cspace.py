"""The configuration space of a shape on a grid: where the robot fits.

A cell is free for the flow when the robot fits there in *some* heading and
sub-cell offset; obstacles are thereby grown by what the robot cannot pass in
any orientation (DESIGN-NOTES §5), so the potential never leads it into a gap
it cannot fit.  Single lattice poses are checked against the grown footprint
(:mod:`.footprint`), which proves every lattice motion collision free.
"""

from __future__ import annotations

import math

import numpy as np

from .footprint import SUB, Footprint
from .shape import Shape

__all__ = ["ConfigurationSpace"]


class ConfigurationSpace:
    """Configuration space and pose checks of one shape on one map.

    ``cfree`` may be given when it was computed before (a saved solution); it
    is computed on first use otherwise.
    """

    def __init__(self, free: np.ndarray, shape: Shape, cfree: np.ndarray | None = None) -> None:
        self.free = np.asarray(free, dtype=bool)
        self.h, self.w = self.free.shape
        # wider in every direction than the map is long: it fits nowhere
        self.too_big = not shape.min_width <= max(self.h, self.w)
        if self.too_big:
            # larger than the whole map: it fits nowhere; skip the footprint tables
            self._cfree = np.zeros_like(self.free)
            self.fp = None
            return
        self.fp = Footprint(shape)
        self.pad = int(math.ceil(self.fp.radius + self.fp.margin)) + 3
        self.blocked_p = np.pad(~self.free, self.pad, constant_values=True)
        self._flat = self.blocked_p.ravel()
        self._pw = self.blocked_p.shape[1]
        self._deltas: dict[tuple[int, int, int], np.ndarray] = {}
        self._memo: dict[tuple[int, int, int], bool] = {}
        self._cfree = None if cfree is None else np.asarray(cfree, dtype=bool)

    # -- pose checks ------------------------------------------------------------------
    def lattice_free(self, ix: int, iy: int, k: int) -> bool:
        """Is the grown footprint at lattice pose ``(ix/SUB, iy/SUB, θ_k)`` free?"""
        k %= self.fp.K
        key = (ix, iy, k)
        got = self._memo.get(key)
        if got is not None:
            return got
        cx, px = divmod(ix, SUB)
        cy, py = divmod(iy, SUB)
        if not (0 <= cx < self.w and 0 <= cy < self.h):
            self._memo[key] = False
            return False
        dk = (px, py, k)
        deltas = self._deltas.get(dk)
        if deltas is None:
            off = self.fp.cells_hit(px, py, k)
            deltas = off[:, 0] * self._pw + off[:, 1]
            self._deltas[dk] = deltas
        base = (cy + self.pad) * self._pw + cx + self.pad
        ok = not self._flat[base + deltas].any()
        self._memo[key] = ok
        return ok

    def pose_free(self, x: float, y: float, theta_deg: float) -> bool:
        """Is the grown footprint at an arbitrary pose free?"""
        off, cy, cx = self.fp.offsets_at(x, y, theta_deg)
        r = cy + self.pad + off[:, 0]
        c = cx + self.pad + off[:, 1]
        if (r.min() < 0 or c.min() < 0 or r.max() >= self.blocked_p.shape[0]
                or c.max() >= self.blocked_p.shape[1]):
            return False
        return not self.blocked_p[r, c].any()

    # -- configuration space ------------------------------------------------------------------
    def _fits(self, px: int, py: int, k: int) -> np.ndarray:
        """Cells where the robot fits at phase ``(px, py)`` and heading ``k`` (vectorised)."""
        off = self.fp.cells_hit(px, py, k)
        hit = np.zeros((self.h, self.w), dtype=bool)
        b = self.blocked_p
        p = self.pad
        for dr, dc in off:
            hit |= b[p + dr:p + dr + self.h, p + dc:p + dc + self.w]
        return ~hit & self.free

    @property
    def cfree(self) -> np.ndarray:
        """Cells where the robot fits in some heading and sub-cell offset."""
        if self._cfree is None:
            fits = np.zeros((self.h, self.w), dtype=bool)
            for k in range(self.fp.K):
                fits |= self._fits(0, 0, k)
            # refine at the frontier: other sub-cell offsets, cell by cell, until stable
            checked = fits.copy()
            while True:
                grown = fits.copy()
                grown[1:] |= fits[:-1]
                grown[:-1] |= fits[1:]
                grown[:, 1:] |= fits[:, :-1]
                grown[:, :-1] |= fits[:, 1:]
                frontier = np.argwhere(grown & self.free & ~checked)
                if frontier.size == 0:
                    break
                checked[frontier[:, 0], frontier[:, 1]] = True
                ok = self._cells_fit(frontier)
                if not ok.any():
                    break
                fits[frontier[ok, 0], frontier[ok, 1]] = True
            self._cfree = fits
        return self._cfree

    def _cells_fit(self, cells: np.ndarray) -> np.ndarray:
        """For each cell ``(r, c)``: does the robot fit at some sub-cell offset and heading?"""
        base = (cells[:, 0] + self.pad) * self._pw + cells[:, 1] + self.pad
        ok = np.zeros(len(cells), dtype=bool)
        for py in range(SUB):
            for px in range(SUB):
                deltas = [self.fp.cells_hit(px, py, k) for k in range(self.fp.K)]
                width = max(len(d) for d in deltas)
                table = np.zeros((self.fp.K, width), dtype=np.int64)  # pad with the centre
                for k, d in enumerate(deltas):
                    table[k, :len(d)] = d[:, 0] * self._pw + d[:, 1]
                todo = np.flatnonzero(~ok)
                if todo.size == 0:
                    return ok
                for lo in range(0, todo.size, 256):
                    sel = todo[lo:lo + 256]
                    hit = self._flat[base[sel, None, None] + table[None, :, :]].any(axis=2)
                    ok[sel] |= ~hit.all(axis=1)
        return ok
