"""Accuracy of the saved potential, checked independently of the solver (issue 3).

    python scripts/accuracy_report.py [SIZE ...]        # default: 256 1024

For every generated family, the distributed model is solved with the default
solver and the 5-point Laplacian is applied to φ by array shifts over the
grid (``core.laplacian.apply_laplacian``, not the solver's matrix or edge
list): off the sink it must equal the emission b/|F|.  The point model (two
sources, one sink on a rooms map) must be harmonic off its sources to 1e-8
of b.  Pits (cells other than the sink with no strictly lower 4-neighbour)
are counted too.  Exit 1 if any bound fails.
"""

import sys
import time

import numpy as np
from pits import pits  # scripts/pits.py, beside this script

from fluidplan import gallery
from fluidplan.core.grid import Frame, OccupancyGrid
from fluidplan.core.laplacian import apply_laplacian
from fluidplan.core.potential import solve_potential
from fluidplan.core.problem import Endpoint, Problem, Robot


def middle_free_cell(free):
    cells = np.argwhere(free)
    centre = np.array(free.shape) / 2.0
    return tuple(int(v) for v in cells[np.argmin(((cells - centre) ** 2).sum(axis=1))])


def problem(free, goal, model="distributed", robots=()):
    grid = OccupancyGrid.from_free(free)
    return Problem(grid=grid, frame=Frame.for_grid(grid), source_model=model,
                   sinks=(Endpoint(float(goal[1]), float(goal[0]), -1.0),), robots=robots)


def main(sizes) -> int:
    ok = True
    print(f"{'family':<11} {'size':>5} {'free':>9} {'its':>4} {'residual':>9} "
          f"{'max |Lφ - e| / e':>17} {'pits':>5} {'s':>6}")
    for size in sizes:
        for fam in sorted(gallery.FAMILIES):
            free = gallery.FAMILIES[fam](size, size, 11)
            goal = middle_free_cell(free)
            t0 = time.perf_counter()
            pot = solve_potential(problem(free, goal))
            dt = time.perf_counter() - t0
            e = 1.0 / free.sum()
            lap = apply_laplacian(pot.phi, free)
            lap[goal] += 1.0                      # the sink drains b = 1 beside its emission
            err = float(np.nanmax(np.abs(lap[free] - e)) / e)
            n_pits = pits(pot.phi, goal)
            ok &= err <= 1e-3 and n_pits == 0
            print(f"{fam:<11} {size:>5} {int(free.sum()):>9,} {pot.info['iterations']:>4} "
                  f"{pot.info['residual']:>9.1e} {err:>17.2e} {n_pits:>5} {dt:>6.2f}")
    free = gallery.rooms(256, 256, seed=2)
    cells = np.argwhere(free)
    goal = tuple(cells[10])
    starts = [cells[-5], cells[len(cells) // 2]]
    robots = tuple(Robot(f"r{i}", float(c), float(r)) for i, (r, c) in enumerate(starts))
    pot = solve_potential(problem(free, goal, "point", robots))
    lap = apply_laplacian(pot.phi, free)
    expect = np.zeros(free.shape)
    expect[goal] = -1.0
    for r, c in starts:
        expect[r, c] += 0.5
    err = float(np.nanmax(np.abs(lap[free] - expect[free])))
    ok &= err <= 1e-8
    print(f"point model, rooms 256², two sources of 0.5, sink -1: max |Lφ - f| = {err:.1e} "
          f"(bound 1e-8 of b = 1)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main([int(a) for a in sys.argv[1:]] or [256, 1024]))
