"""The shaped-robot acceptance table (issue 5), with the independent checker.

    python scripts/shape_report.py

For each shape on each test map: status, path length, fallback searches,
bitmap-limited turns, smallest footprint clearance, and the number of
collisions the independent checker (tests/shape_checker.py) finds (must be 0).
"""

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fluidplan import gallery  # noqa: E402
from fluidplan.core.grid import Frame, OccupancyGrid  # noqa: E402
from fluidplan.core.planner import plan  # noqa: E402
from fluidplan.core.problem import Endpoint, Problem, Robot  # noqa: E402
from fluidplan.core.shapes import Shape  # noqa: E402
from fluidplan.core.solution import solve  # noqa: E402
from tests.builders import three_rooms  # noqa: E402
from tests.shape_checker import check_motion  # noqa: E402

SHAPES = {
    "rectangle 10x3": Shape("rectangle", length=10, width=3),
    "triangle 7x4": Shape("polygon", points=[[-3, -2], [4, 0], [-3, 2]]),
    "L-shape 8x5.5": Shape("polygon", points=[[-4, -1.5], [4, -1.5], [4, 1.5], [-1, 1.5],
                                              [-1, 4], [-4, 4]]),
    "rectangle 9x8": Shape("rectangle", length=9, width=8),
}


def maps():
    free = three_rooms()
    yield "three rooms, doors 6 wide in walls 3 thick", free, (60, 60), (12.0, 20.0, 90.0)
    free = gallery.l_corridor(96, width=9)
    rows, cols = np.nonzero(free)
    top = (int(rows.min()) + 6, int(cols[rows == rows.min()].mean()))
    right = (int(rows[cols == cols.max()].mean()), int(cols.max()) - 6)
    yield "L corridor 9 wide", free, top, (float(right[1]), float(right[0]), None)
    free = np.array(__import__("PIL.Image", fromlist=["Image"]).open(
        Path(__file__).resolve().parents[1] / "maps" / "narrow_door.png")) > 127
    yield "maps/narrow_door.png", free, (60, 60), (30.0, 15.0, 0.0)


def main() -> None:
    print("| map | shape | status | length | fallback searches | bitmap-limited turns "
          "| min clearance | checker collisions | seconds |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, free, goal, start in maps():
        grid = OccupancyGrid.from_free(free)
        sol = solve(Problem(grid=grid, frame=Frame.for_grid(grid),
                            sinks=(Endpoint(float(goal[1]), float(goal[0]), -1.0),)),
                    shapes=list(SHAPES.values()))
        for sname, shape in SHAPES.items():
            t = time.perf_counter()
            (p,) = plan(sol, [Robot(sname, start[0], start[1], start[2], shape)])
            dt = time.perf_counter() - t
            bad = (len(check_motion(~free, shape.outline(), p.x, p.y, p.theta))
                   if p.reached else "-")
            length = f"{p.length():.1f}" if p.reached else "-"
            clear = f"{p.min_clearance:.2f}" if p.reached else "-"
            print(f"| {name} | {sname} | {p.status} | {length} | "
                  f"{p.info.get('searches', '-')} | {p.info.get('bitmap_limited', '-')} | "
                  f"{clear} | {bad} | {dt:.1f} |")


if __name__ == "__main__":
    main()
