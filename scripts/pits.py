"""Count pits of the distributed potential on every MovingAI map in a folder.

    python scripts/pits.py ../shared/benchmarks/movingai

A pit is a solved cell other than the sink with no strictly lower
4-neighbour (Property 1); the fluid model promises none.  For each map the
goal of the first problem of its .scen file is the sink.  Prints one line
per map and exits 1 if any pit was found.
"""

import sys
import time
from pathlib import Path

import numpy as np

from fluidplan.core.grid import Frame
from fluidplan.core.potential import solve_potential
from fluidplan.core.problem import Endpoint, Problem
from fluidplan.io.maps import load_map


def pits(phi: np.ndarray, sink) -> int:
    free = np.isfinite(phi)
    p = np.pad(np.where(free, phi, np.inf), 1, constant_values=np.inf)
    c = p[1:-1, 1:-1]
    low = np.minimum.reduce([p[2:, 1:-1], p[:-2, 1:-1], p[1:-1, 2:], p[1:-1, :-2]])
    bad = free & ~(low < c)
    bad[sink] = False
    return int(bad.sum())


def main(folder: str) -> int:
    total = 0
    for m in sorted(Path(folder).glob("*.map")):
        scen = m.with_suffix(".map.scen")
        line = scen.read_text().splitlines()[1].split()
        gx, gy = int(line[6]), int(line[7])
        grid = load_map(m).grid
        prob = Problem(grid=grid, frame=Frame.for_grid(grid), sinks=(Endpoint(gx, gy, -1.0),))
        t = time.perf_counter()
        pot = solve_potential(prob)
        n = pits(pot.phi, (gy, gx))
        total += n
        print(f"{m.name:22s} {grid.width}x{grid.height} solved={int(pot.solved.sum()):7d} "
              f"pits={n} residual={pot.info['residual']:.1e} "
              f"({pot.info['converged_by']}) {time.perf_counter() - t:.2f}s")
    print(f"total pits: {total}")
    return 1 if total else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
