"""Generated map families for tests, benchmarks and figures.

Every generator returns a boolean array ``free`` of shape ``(height, width)``,
indexed ``[row, col]``, ``True`` = free.  The outer ring of cells is blocked
unless a docstring says otherwise, and the free cells always form exactly ONE
4-connected region, because the fluid model solves the potential on one region
(SPEC: the 5-point Laplacian couples 4-neighbours only).  Each docstring says
how that is guaranteed: *by construction*, by *carving connections* (a random
spanning tree), or by *keeping the largest 4-connected component*.

Random generators take ``seed`` and draw everything from
``np.random.default_rng(seed)``, so the same arguments give the same array.
All families are vectorised (no per-cell Python loops) so that a 4096 x 4096
map takes a few seconds on one core; mazes use Kruskal's algorithm through
:func:`scipy.sparse.csgraph.minimum_spanning_tree` on random edge weights.

Only numpy, scipy and the standard library are used here: no file I/O.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ._common import keep_largest_region, random_free_cells
from .draw import fig1, fill_polygon
from .mazes import maze, serpentine
from .natural import caves, forest
from .rooms import doors, l_corridor, rooms, warehouse

__all__ = [
    "FAMILIES",
    "caves",
    "doors",
    "fig1",
    "fill_polygon",
    "forest",
    "keep_largest_region",
    "l_corridor",
    "maze",
    "random_free_cells",
    "rooms",
    "serpentine",
    "warehouse",
]

# -- 10. registry -------------------------------------------------------------
#: Map families with one signature ``(height, width, seed) -> free`` and their
#: default parameters.  ``serpentine`` is deterministic and ignores the seed.
FAMILIES: dict[str, Callable[[int, int, int], np.ndarray]] = {
    "rooms": lambda height, width, seed: rooms(height, width, seed=seed),
    "forest": lambda height, width, seed: forest(height, width, seed=seed),
    "caves": lambda height, width, seed: caves(height, width, seed=seed),
    "warehouse": lambda height, width, seed: warehouse(height, width, seed=seed),
    "serpentine": lambda height, width, seed: serpentine(height, width),
    "maze1": lambda height, width, seed: maze(height, width, corridor=1, wall=1, seed=seed),
    "maze3": lambda height, width, seed: maze(height, width, corridor=3, wall=1, seed=seed),
}
