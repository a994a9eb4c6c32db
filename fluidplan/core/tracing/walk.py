"""Walking cell to cell down a potential, many starts at once.

A method is a *successor rule*: given the cells the walkers stand on, the cell
each steps to next (``-1`` where the rule has none).  ``sfm`` and ``descent``
are tables computed once for every cell (:class:`~.field.DescentField`), as is
``shortest`` (:mod:`.route`, given as ``route``); ``fdc`` is computed for the
cells visited and kept.  Where a rule has no
successor, the seed's escape (Property 2) routes the walker to the nearest
lower cell; the route is spliced into its path.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from .fdc import fdc_successor
from .field import DescentField

__all__ = ["CELL_METHODS", "successor_rule", "walk_cells", "splice"]

#: The methods that walk from cell centre to cell centre.
CELL_METHODS = ("sfm", "fdc", "descent", "shortest")

SuccessorRule = Callable[[np.ndarray], np.ndarray]


def successor_rule(field: DescentField, method: str, rho: float = 3.0,
                   route: np.ndarray | None = None) -> SuccessorRule:
    """The next cell of each cell in an array of flat indices, by ``method``."""
    if method == "sfm":
        table = field.sfm_successor
        return lambda cur: table[cur]
    if method == "descent":
        table = field.shortest_successor
        return lambda cur: table[cur]
    if method == "shortest":
        if route is None:
            raise ValueError("the shortest route needs its successor table")
        return lambda cur: route[cur]
    if method == "fdc":
        cache = np.full(field.h * field.w, -2, dtype=np.int64)   # -2: not computed yet

        def fdc(cur: np.ndarray) -> np.ndarray:
            need = cache[cur] == -2
            if need.any():
                todo = np.unique(cur[need])
                cache[todo] = fdc_successor(field, todo, rho)
            return cache[cur]

        return fdc
    raise ValueError(f"unknown cell method {method!r}")


def splice(values: Sequence, rows: Sequence[int], inserts: dict[int, list]) -> list:
    """``values[j]`` (recorded at history row ``rows[j]``) with ``inserts[row]`` put before it."""
    out: list = []
    for v, r in zip(values, rows, strict=True):
        extra = inserts.get(int(r))
        if extra:
            out.extend(extra)
        out.append(v)
    return out


def walk_cells(field: DescentField, starts: np.ndarray, next_cells: SuccessorRule,
               max_steps: int) -> tuple[list[np.ndarray], list[int], list[bool]]:
    """Walk cell to cell from each start (flat indices) to a sink.

    Returns per start: the cells visited, the number of escapes used, and
    whether a sink was reached.
    """
    k = starts.size
    pos = starts.copy()
    done = field.is_sink(pos)
    failed = np.zeros(k, dtype=bool)
    hist = [pos.copy()]
    jumps: dict[int, dict[int, list[int]]] = {}      # walker -> history row -> escape cells
    escapes = np.zeros(k, dtype=np.int64)
    step = 0
    while not (done | failed).all() and step < max_steps:
        step += 1
        active = ~(done | failed)
        idx = np.flatnonzero(active)
        cur = pos[idx]
        nxt = next_cells(cur)
        for j in np.flatnonzero(nxt < 0):  # Property 2 escape: rare, handled one by one
            route = field.escape_route(int(cur[j]))
            i = int(idx[j])
            if route is None:
                failed[i] = True
                nxt[j] = cur[j]
                continue
            jumps.setdefault(i, {})[step] = route[:-1]
            escapes[i] += 1
            nxt[j] = route[-1]
        pos[idx] = nxt
        done[idx] = field.is_sink(nxt)
        row = np.full(k, -1, dtype=np.int64)
        row[idx] = nxt
        hist.append(row)
    failed |= ~done
    table = np.stack(hist, axis=0)
    cells = []
    for i in range(k):
        col = table[:, i]
        col = col[col >= 0]              # a walker's rows are a prefix of the history
        if i in jumps:
            col = np.asarray(splice(col.tolist(), range(col.size), jumps[i]), dtype=np.int64)
        cells.append(col)
    return cells, escapes.tolist(), (~failed).tolist()
