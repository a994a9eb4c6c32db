"""Path quality on the generated map families (issue 4's thresholds), every method.

    python scripts/family_quality.py [SIZE] [STARTS]        # default: 256 120

One distributed solve per family (goal: the free cell nearest the centre),
then STARTS random free starts planned by each method.  Validity is checked
by the bench's own sampler (fluidplan.bench.quality.check_path, not the
planner's geometry); the optimum is an octile Dijkstra without corner
cutting.  Prints length / optimum (median, p95, max), the smallest and mean
clearance and the total turning, beside the optimal grid path's.  Exit 1 if
any path is invalid or the default method misses median <= 1.15 / p95 <= 1.5.
"""

import sys

import numpy as np

from fluidplan.api import plan, solve
from fluidplan.bench import peers
from fluidplan.bench.common import centre_cell
from fluidplan.bench.quality import path_metrics
from fluidplan.core.grid import Frame, OccupancyGrid
from fluidplan.core.problem import Endpoint, Problem
from fluidplan.gallery import FAMILIES, random_free_cells

METHODS = ("shortest", "descent", "sfm", "fdc", "streamline")


def main(size: int, k: int) -> int:
    ok = True
    print(f"{'family':<11} {'method':<18} {'reached':>8} {'valid':>6} {'median':>7} {'p95':>6} "
          f"{'max':>6} {'min clr':>8} {'mean clr':>9} {'turning°':>9}")
    for fam in sorted(FAMILIES):
        free = FAMILIES[fam](size, size, 7)
        goal = centre_cell(free)
        grid = OccupancyGrid.from_free(free)
        pot = solve(Problem(grid=grid, frame=Frame.for_grid(grid),
                            sinks=(Endpoint(float(goal[1]), float(goal[0]), -1.0),)))
        rows, cols = random_free_cells(free, k, seed=3)
        starts = [(float(c), float(r)) for r, c in zip(rows, cols, strict=True)]
        dist, pred, _, _ = peers.dijkstra_from(free, goal)
        cmap = peers.clearance_map(free)
        w = free.shape[1]
        opt = dist[rows * w + cols]
        seqs = peers.extract_paths(pred, rows * w + cols)
        ref = [path_metrics(free, cmap, s % w * 1.0, s // w * 1.0, (c, r), (goal[1], goal[0]))
               for s, r, c in zip(seqs, rows, cols, strict=True)]
        for method in METHODS:
            paths = plan(pot, starts, method=method)
            ratios, mins, means, turns, valid = [], [], [], [], 0
            reached = sum(p.reached for p in paths)
            for p, r, c, d in zip(paths, rows, cols, opt, strict=True):
                if not p.reached:
                    continue
                m = path_metrics(free, cmap, p.x, p.y, (c, r), (goal[1], goal[0]))
                valid += m["valid"]
                if d > 0:
                    ratios.append(m["length"] / d)
                mins.append(m["clearance"])
                means.append(m["mean_clearance"])
                turns.append(m["turning"])
            ratios = np.array(ratios)
            med, p95 = float(np.median(ratios)), float(np.percentile(ratios, 95))
            ok &= valid == reached == len(paths)
            if method == "shortest":
                ok &= med <= 1.15 and p95 <= 1.5
            label = method + (" (default)" if method == "shortest" else "")
            print(f"{fam:<11} {label:<18} {reached:>4}/{len(paths):<3} {valid:>6} {med:>7.3f} "
                  f"{p95:>6.3f} {ratios.max():>6.3f} {np.median(mins):>8.2f} "
                  f"{np.median(means):>9.2f} {np.median(turns):>9.0f}")
        print(f"{fam:<11} {'octile optimum':<18} {'':>8} {sum(m['valid'] for m in ref):>6} "
              f"{1.0:>7.3f} {1.0:>6.3f} {1.0:>6.3f} "
              f"{np.median([m['clearance'] for m in ref]):>8.2f} "
              f"{np.median([m['mean_clearance'] for m in ref]):>9.2f} "
              f"{np.median([m['turning'] for m in ref]):>9.0f}")
    return 0 if ok else 1


if __name__ == "__main__":
    args = [int(a) for a in sys.argv[1:]]
    sys.exit(main(*(args + [256, 120][len(args):])))
