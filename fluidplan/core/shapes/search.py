"""A* over the (x, y, θ) lattice, where the seed's follow of the global path fails.

The seed admits its method fails in "narrow passages ... composed of continuous
turns"; there the robot searches the lattice of poses of
:class:`~fluidplan.core.shapes.cspace.ConfigurationSpace` toward a cell further
along the global path.  Translations cost their length, a rotation step the arc
its farthest point travels; the heuristic is the straight-line distance, which
is admissible.  The search stays inside a window and a budget of expansions, so
it is local and bounded.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

from .cspace import ConfigurationSpace
from .footprint import SUB

__all__ = ["SEARCH_BUDGET", "SearchWindow", "lattice_search"]

#: States a local search may expand before giving up.
SEARCH_BUDGET = 150_000

_SQ2 = math.sqrt(2.0)
#: (dx, dy, dk, length) of each lattice move, in lattice steps.
_LATTICE_MOVES = [(1, 0, 0, 1.0), (-1, 0, 0, 1.0), (0, 1, 0, 1.0), (0, -1, 0, 1.0),
                  (1, 1, 0, _SQ2), (1, -1, 0, _SQ2), (-1, 1, 0, _SQ2), (-1, -1, 0, _SQ2),
                  (0, 0, 1, 0.0), (0, 0, -1, 0.0)]


@dataclass(frozen=True)
class SearchWindow:
    """Where a search may go and how long it may take.

    ``pad`` cells around the path stretch it aims along, or the whole map when
    ``whole_map``; at most ``budget`` expansions.
    """

    pad: int
    budget: int
    whole_map: bool = False

    @classmethod
    def local(cls, radius: float) -> SearchWindow:
        return cls(pad=int(math.ceil(radius)) + 5, budget=SEARCH_BUDGET)

    @classmethod
    def wide(cls, radius: float) -> SearchWindow:
        return cls(pad=int(math.ceil(radius)) + 12, budget=3 * SEARCH_BUDGET, whole_map=True)


def lattice_search(cs: ConfigurationSpace, start: tuple[int, int, int],
                   cells: list[tuple[int, int]], target_idx: int, window: SearchWindow
                   ) -> tuple[list[tuple[int, int, int]] | None, int]:
    """Lattice poses from ``start`` (exclusive) to one on the cell ``cells[target_idx]``.

    Returns ``(poses or None, expansions)``.
    """
    fp = cs.fp
    ix, iy, k = start
    tr, tc = cells[target_idx]
    if window.whole_map:
        r0, r1, c0, c1 = 0, cs.h - 1, 0, cs.w - 1
    else:
        here = (int(round(iy / SUB)), int(round(ix / SUB)))
        span = cells[max(0, target_idx - 40):target_idx + 1] + [here]
        pad = window.pad
        r0 = max(min(r for r, _ in span) - pad, 0)
        r1 = min(max(r for r, _ in span) + pad, cs.h - 1)
        c0 = max(min(c for _, c in span) - pad, 0)
        c1 = min(max(c for _, c in span) + pad, cs.w - 1)
    rot_cost = 2 * math.pi * fp.radius / fp.K * 0.5
    goal_x, goal_y = tc * SUB, tr * SUB
    frontier = [(math.hypot(goal_x - ix, goal_y - iy) / SUB, 0.0, start)]
    came: dict = {start: None}
    cost = {start: 0.0}
    found = None
    n = 0
    while frontier and n < window.budget:
        _, g, s = heapq.heappop(frontier)
        if g > cost[s] + 1e-12:
            continue
        n += 1
        sx, sy, sk = s
        if (int(round(sy / SUB)), int(round(sx / SUB))) == (tr, tc):
            found = s
            break
        for dx, dy, dk, step in _LATTICE_MOVES:
            nx, ny, nk = sx + dx, sy + dy, (sk + dk) % fp.K
            if not (c0 * SUB <= nx <= c1 * SUB and r0 * SUB <= ny <= r1 * SUB):
                continue
            nxt = (nx, ny, nk)
            ng = g + (step / SUB if dk == 0 else rot_cost)
            if ng < cost.get(nxt, math.inf) - 1e-12:
                if not cs.lattice_free(nx, ny, nk):
                    cost[nxt] = -1.0  # blocked: never better
                    continue
                cost[nxt] = ng
                came[nxt] = s
                hx = math.hypot(goal_x - nx, goal_y - ny) / SUB
                heapq.heappush(frontier, (ng + hx, ng, nxt))
    if found is None:
        return None, n
    seq = []
    s = found
    while s is not None and s != start:
        seq.append(s)
        s = came[s]
    seq.reverse()
    return seq, n
