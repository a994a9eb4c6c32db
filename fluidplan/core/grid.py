"""The occupancy grid, its free regions, and grid <-> world conversion.

Inside the core, arrays are indexed ``[row, col]``; points are ``(x, y)`` in
the *grid frame* (``x`` = column, ``y`` = row, cell centres at integers,
origin at the top-left pixel), exactly as in ``SPEC.md``.  The *world frame*
is ROS map_server's: metres, ``x`` right, ``y`` up, ``origin`` the world pose
of the lower-left corner of the lower-left pixel.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..errors import InputError, MapError
from .indexing import index_dtype

__all__ = ["FREE", "OCCUPIED", "UNKNOWN", "OccupancyGrid", "Frame", "FOUR_CONNECTED",
           "label_regions", "is_union_of_regions", "cell_of", "cells_of", "wrap_degrees"]

FREE = np.uint8(0)
OCCUPIED = np.uint8(1)
UNKNOWN = np.uint8(2)

#: 4-connectivity: the free-cell graph of the 5-point Laplacian (DESIGN-NOTES §1).
FOUR_CONNECTED = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """An occupancy map: each cell free, occupied or unknown.

    Parameters
    ----------
    state:
        ``uint8`` array ``H x W`` of :data:`FREE`, :data:`OCCUPIED`, :data:`UNKNOWN`.
    unknown_is_free:
        How unknown cells count for planning (``occupancy.unknown`` in the
        scenario): ``False`` (the default) makes them obstacles.
    resolution:
        Metres per cell, or ``None`` when the map carries no scale.
    origin:
        ``(x, y, yaw)`` world pose of the lower-left corner of the lower-left
        cell, as ROS map_server defines it; yaw in radians.
    """

    state: np.ndarray
    unknown_is_free: bool = False
    resolution: float | None = None
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    source: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        state = np.asarray(self.state)
        if state.ndim != 2 or state.shape[0] < 1 or state.shape[1] < 1:
            raise MapError(f"a map must be a non-empty 2D grid, got shape {state.shape}",
                           path=self.source)
        if state.dtype != np.uint8:
            state = state.astype(np.uint8)
        if state.size and int(state.max()) > 2:
            raise MapError("cell states must be 0 (free), 1 (occupied) or 2 (unknown)",
                           path=self.source)
        state = np.ascontiguousarray(state)
        state.setflags(write=False)
        object.__setattr__(self, "state", state)
        if self.resolution is not None:
            res = float(self.resolution)
            if not (math.isfinite(res) and res > 0):
                raise MapError("resolution must be a positive number", key="resolution",
                               value=self.resolution, path=self.source)
            object.__setattr__(self, "resolution", res)
        origin = tuple(float(v) for v in self.origin)
        if len(origin) != 3 or not all(math.isfinite(v) for v in origin):
            raise MapError("origin must be three finite numbers [x, y, yaw]", key="origin",
                           value=self.origin, path=self.source)
        object.__setattr__(self, "origin", origin)

    @classmethod
    def from_free(cls, free: np.ndarray, **kwargs) -> OccupancyGrid:
        """Build a grid from a boolean mask of free cells (``True`` = free)."""
        free = np.asarray(free, dtype=bool)
        return cls(np.where(free, FREE, OCCUPIED).astype(np.uint8), **kwargs)

    # -- basic shape ---------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        return self.state.shape  # type: ignore[return-value]

    @property
    def height(self) -> int:
        return self.state.shape[0]

    @property
    def width(self) -> int:
        return self.state.shape[1]

    @cached_property
    def free(self) -> np.ndarray:
        """Boolean ``H x W``: the cells fluid may occupy (the seed's F, Eq. (9))."""
        free = self.state == FREE
        if self.unknown_is_free:
            free |= self.state == UNKNOWN
        free.setflags(write=False)
        return free

    @property
    def free_fraction(self) -> float:
        return float(self.free.mean())

    @cached_property
    def graph(self):
        """The 4-connected graph of the free cells (a ``laplacian.GridGraph``)."""
        from .laplacian import grid_graph

        return grid_graph(self.free)

    @cached_property
    def _regions(self) -> tuple[np.ndarray, int]:
        labels, count = label_regions(self.free)
        labels.setflags(write=False)
        return labels, int(count)

    @property
    def regions(self) -> np.ndarray:
        """``int32`` labels of the 4-connected free regions: 0 = blocked, 1..n."""
        return self._regions[0]

    @property
    def region_count(self) -> int:
        return self._regions[1]

    def region_of(self, cell: tuple[int, int]) -> int:
        """Region label of ``cell = (row, col)``; 0 if blocked or off the map."""
        r, c = cell
        if not (0 <= r < self.height and 0 <= c < self.width):
            return 0
        return int(self.regions[r, c])

    @cached_property
    def sha256(self) -> str:
        """SHA-256 of the map *as loaded*: its shape and which cells are free.

        Two files that load to the same free mask (a PNG and its PGM, say) hash
        the same; a change of threshold that changes a single cell does not.
        """
        h = hashlib.sha256()
        h.update(b"fluidplan-free-mask-v1:")
        h.update(f"{self.height}x{self.width}:".encode())
        h.update(np.packbits(self.free, axis=None).tobytes())
        return h.hexdigest()

    def in_bounds(self, row: int, col: int) -> bool:
        return 0 <= row < self.height and 0 <= col < self.width

    def with_free(self, free: np.ndarray) -> OccupancyGrid:
        """A copy whose free cells are ``free`` (e.g. a configuration space)."""
        state = np.where(free, FREE, np.where(self.state == UNKNOWN, UNKNOWN, OCCUPIED))
        return OccupancyGrid(state.astype(np.uint8), unknown_is_free=False,
                             resolution=self.resolution, origin=self.origin, source=self.source)


@dataclass(frozen=True)
class Frame:
    """The coordinate frame user-facing points are given in.

    ``kind`` is ``"grid"`` or ``"world"``.  Grid points are ``(x, y) = (col,
    row)``; world points are metres.  A cell ``(col, row)`` has its centre at
    ``origin + R(yaw) @ ((col + 0.5) * res, (H - 1 - row + 0.5) * res)`` in the
    world frame -- the half cell that peers often forget.
    """

    kind: str
    height: int
    resolution: float | None = None
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if self.kind not in ("grid", "world"):
            raise InputError("frame must be 'grid' or 'world'", key="frame", value=self.kind)
        if self.kind == "world" and self.resolution is None:
            raise InputError("the world frame needs a resolution (metres per cell)",
                             key="resolution")

    @classmethod
    def for_grid(cls, grid: OccupancyGrid, kind: str | None = None) -> Frame:
        if kind is None:
            kind = "grid"
        return cls(kind, grid.height, grid.resolution, grid.origin)

    @property
    def cell_size(self) -> float:
        """Frame units per cell: 1 in the grid frame, the resolution in the world frame."""
        return 1.0 if self.kind == "grid" else float(self.resolution)  # type: ignore[arg-type]

    @property
    def yaw_degrees(self) -> float:
        return math.degrees(self.origin[2]) if self.kind == "world" else 0.0

    @property
    def angle_unit(self) -> str:
        """``"radians"`` in the world frame (ROS, REP-103), ``"degrees"`` in the grid frame."""
        return "radians" if self.kind == "world" else "degrees"

    def to_grid(self, x, y):
        """Frame coordinates -> continuous grid coordinates ``(col, row)``."""
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        if self.kind == "grid":
            return x, y
        ox, oy, yaw = self.origin
        dx, dy = x - ox, y - oy
        c, s = math.cos(yaw), math.sin(yaw)
        lx, ly = c * dx + s * dy, -s * dx + c * dy  # R(-yaw) @ (dx, dy)
        res = float(self.resolution)  # type: ignore[arg-type]
        col = lx / res - 0.5
        row = self.height - 0.5 - ly / res
        return col, row

    def from_grid(self, col, row):
        """Continuous grid coordinates ``(col, row)`` -> frame coordinates."""
        col = np.asarray(col, dtype=np.float64)
        row = np.asarray(row, dtype=np.float64)
        if self.kind == "grid":
            return col, row
        ox, oy, yaw = self.origin
        res = float(self.resolution)  # type: ignore[arg-type]
        lx = (col + 0.5) * res
        ly = (self.height - 0.5 - row) * res
        c, s = math.cos(yaw), math.sin(yaw)
        return ox + c * lx - s * ly, oy + s * lx + c * ly

    def theta_to_grid(self, theta):
        """Heading in this frame (its :attr:`angle_unit`) -> grid frame degrees.

        Both count counter-clockwise: from +x in the world frame, as seen on the
        screen in the grid frame; the map's yaw is the difference.
        """
        theta = np.asarray(theta, dtype=np.float64)
        if self.kind == "world":
            theta = np.degrees(theta)
        return theta - self.yaw_degrees

    def theta_from_grid(self, theta):
        """Grid frame degrees -> heading in this frame, wrapped to ``[-180, 180)`` degrees or
        ``[-π, π)`` radians."""
        deg = wrap_degrees(np.asarray(theta, dtype=np.float64) + self.yaw_degrees)
        return np.radians(deg) if self.kind == "world" else deg

    def length_from_grid(self, cells):
        """A length in cells -> a length in frame units."""
        return np.asarray(cells, dtype=np.float64) * self.cell_size



def label_regions(free: np.ndarray) -> tuple[np.ndarray, int]:
    """4-connected components of the ``True`` cells: ``int32`` labels 1..n, 0 elsewhere.

    Labels are numbered in row-major order of each region's first cell (as
    ``scipy.ndimage.label`` numbers them).  The cells are first merged into
    horizontal runs; the runs, joined where they touch vertically, form a
    graph a few times smaller than the cells' whose components
    ``scipy.sparse.csgraph`` finds.
    """
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    free = np.asarray(free, dtype=bool)
    h, w = free.shape
    labels = np.zeros((h, w), dtype=np.int32)
    f = free.ravel()
    if not f.any():
        return labels, 0
    starts = f.copy()
    starts[1:] &= ~f[:-1]
    starts[::w] = f[::w]                              # a row's first cell starts a run
    run = np.cumsum(starts, dtype=np.int64) - 1       # run index of every free cell
    nruns = int(run[-1]) + 1
    both = f[:-w] & f[w:]                             # a cell and the one below are free
    up, down = run[:-w][both], run[w:][both]
    if up.size:
        # along a shared stretch the pair repeats: keep only where it changes
        keep = np.ones(up.size, dtype=bool)
        keep[1:] = (up[1:] != up[:-1]) | (down[1:] != down[:-1])
        up, down = up[keep], down[keep]
    idx = index_dtype(nruns)
    g = csr_matrix((np.ones(up.size, dtype=np.int8), (up.astype(idx), down.astype(idx))),
                   shape=(nruns, nruns))
    count, comp = connected_components(g, directed=False)
    # renumber by first appearance: runs are already in row-major order of their first
    # cell, so a component's first run is its first cell; the last write of a reversed
    # assignment wins, so each component keeps its smallest run index
    first = np.empty(count, dtype=np.int64)
    first[comp[::-1]] = np.arange(nruns - 1, -1, -1)
    rank = np.empty(count, dtype=np.int32)
    rank[np.argsort(first, kind="stable")] = np.arange(1, count + 1, dtype=np.int32)
    labels.ravel()[f] = rank[comp[run[f]]]
    return labels, int(count)


def is_union_of_regions(mask: np.ndarray, free: np.ndarray, seeds) -> bool:
    """True if ``mask`` is exactly the free regions that hold one of ``seeds``.

    ``mask`` must lie inside ``free``.  It is a union of whole 4-connected free
    regions when no free cell outside it touches a cell inside it; each of its
    own components must then hold a seed ``(row, col)``.  This is how a saved
    potential is checked on load.
    """
    mask = np.asarray(mask, dtype=bool)
    outside = np.asarray(free, dtype=bool) & ~mask
    if ((mask[:, :-1] & outside[:, 1:]).any() or (mask[:, 1:] & outside[:, :-1]).any()
            or (mask[:-1, :] & outside[1:, :]).any() or (mask[1:, :] & outside[:-1, :]).any()):
        return False
    labels, count = label_regions(mask)
    held = {int(labels[r, c]) for r, c in seeds} - {0}
    return len(held) == count


def cell_of(x: float, y: float) -> tuple[int, int]:
    """The cell ``(row, col)`` whose square ``[c-½, c+½) x [r-½, r+½)`` holds ``(x, y)``.

    ``x`` is the column and ``y`` the row (grid frame); the result is in array
    order.  This is the one rounding rule of fluidplan.  A non-finite point has
    no cell: it maps to ``(-1, -1)``, which is off every map.
    """
    if not (math.isfinite(x) and math.isfinite(y)):
        return -1, -1
    return int(math.floor(y + 0.5)), int(math.floor(x + 0.5))


def cells_of(x, y) -> tuple[np.ndarray, np.ndarray]:
    """:func:`cell_of` for arrays of finite points: ``(rows, cols)`` as ``int64``."""
    rows = np.floor(np.asarray(y, dtype=np.float64) + 0.5).astype(np.int64)
    cols = np.floor(np.asarray(x, dtype=np.float64) + 0.5).astype(np.int64)
    return rows, cols


def wrap_degrees(angle):
    """An angle (or array of angles) in degrees, wrapped to ``[-180, 180)``.

    A Python number gives a Python float; anything else a float64 array.
    """
    if isinstance(angle, (int, float)):
        return (angle + 180.0) % 360.0 - 180.0
    return (np.asarray(angle, dtype=np.float64) + 180.0) % 360.0 - 180.0
