"""Real robots on a real map (issue 12): Nav2's warehouse, cropped, at its own 3 cm cells.

The fixture ``tests/fixtures/rosmaps/warehouse-aisles`` is a crop of Nav2's
``warehouse.pgm`` (two rack rows and their aisles; see its README).  Every check
here is independent of the planner: the map is read from the PGM with Pillow and
map_server's trinary thresholds, footprints are checked pose by pose and motion by
motion by the triangle/SAT raster checker of ``tests/shape_checker.py``, and disc
clearances by the brute-force distance of ``tests/helpers.py``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from tests.cli.failures import read_csv
from tests.helpers import path_clearance
from tests.shape_checker import check_motion

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "rosmaps" / "warehouse-aisles"
RES = 0.03
AMR = [(-0.4, -0.3), (0.4, -0.3), (0.4, 0.3), (-0.4, 0.3)]
CART = [(-0.4, -0.3), (0.4, -0.3), (0.4, 0.3), (-0.1, 0.3), (-0.1, 0.1), (-0.4, 0.1)]
TB3 = 0.105
GOAL = (-9.835, -23.545)

SCENARIO = f"""\
version: 1
map: {FIXTURE / 'warehouse-aisles.yaml'}
goal: [{GOAL[0]}, {GOAL[1]}]
robots:
  - name: amr
    start: [-5.485, -6.595, 1.5708]
    shape: {{type: rectangle, length: 0.8, width: 0.6}}
  - name: cart
    start: [-1.885, -23.995, 3.1416]
    shape: {{type: polygon, points: {json.dumps([list(p) for p in CART])}}}
  - name: tb3
    start: [-7.285, -10.795]
    shape: {{type: circle, radius: {TB3}}}
"""


def _occupied() -> np.ndarray:
    """map_server's trinary reading of the PGM (negate 0): free when (255 - v) / 255 is
    below free_thresh 0.1; everything else (occupied, and the racks drawn as unknown
    grey) blocks."""
    v = np.asarray(Image.open(FIXTURE / "warehouse-aisles.pgm"), dtype=np.float64)
    return ~((255.0 - v) / 255.0 < 0.1)


def _fluidplan(*args) -> tuple[int, str]:
    """``fluidplan ARGS`` in-process through the real entry point: (exit code, stdout)."""
    import contextlib
    import io

    from fluidplan.cli.main import main

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        try:
            main([str(a) for a in args])
            code = 0
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 1
    return code, out.getvalue()


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    """One ``fluidplan run`` of the AMR, the L-cart and a TurtleBot3 disc."""
    folder = tmp_path_factory.mktemp("warehouse")
    scen = folder / "fleet.yaml"
    scen.write_text(SCENARIO)
    r = _fluidplan("run", scen, "-o", folder / "out", "--json", "-q")
    rows = read_csv(folder / "out" / "paths.csv")
    summary = {s["path_id"]: s for s in read_csv(folder / "out" / "summary.csv")}
    return r, rows, summary, scen


def _poses(rows, name):
    mine = [r for r in rows if r["path_id"] == name]
    col = np.array([float(r["col"]) for r in mine])
    row = np.array([float(r["row"]) for r in mine])
    theta = np.array([float(r["theta"]) for r in mine])
    return col, row, theta, [r["motion"] for r in mine]


def test_every_robot_reaches_the_goal(fleet):
    (code, out), _, summary, _ = fleet
    assert code == 0, out
    assert {k: s["status"] for k, s in summary.items()} == {
        "amr": "reached", "cart": "reached", "tb3": "reached"}
    assert all(s["reason"] == "" for s in summary.values())


@pytest.mark.parametrize("name,outline", [("amr", AMR), ("cart", CART)])
def test_shaped_poses_and_motions_collide_with_nothing_as_written(fleet, name, outline):
    _, rows, summary, _ = fleet
    col, row, theta, _ = _poses(rows, name)
    body = [(bx / RES, by / RES) for bx, by in outline]          # metres -> cells
    # world radians (REP-103) -> grid degrees: the map has yaw 0, rows run down
    assert check_motion(_occupied(), body, col, row, np.degrees(theta)) == []
    assert math.hypot(col[-1] - 35, row[-1] - 625) < 1e-6       # at the goal's cell centre
    assert float(summary[name]["min_clearance"]) > 0


@pytest.mark.parametrize("name", ["amr", "cart", "tb3"])
def test_poses_are_evenly_spaced_with_no_repeated_pose(fleet, name):
    _, rows, _, _ = fleet
    col, row, theta, motion = _poses(rows, name)
    step = np.hypot(np.diff(col), np.diff(row))
    turn = np.abs(np.angle(np.exp(1j * np.diff(theta))))
    assert np.all((step > 1e-9) | (turn > 1e-9)), "a pose repeats the one before it"
    assert step.max() <= 1.0 + 2e-3                                 # --spacing: one cell
    assert motion[0] == "start" and set(motion[1:]) <= {"move", "turn"}
    # a turn stands still, a move does not
    still = step <= 1e-9
    assert all((m == "turn") == s for m, s in zip(motion[1:], still, strict=True))


def test_the_disc_keeps_its_radius_and_the_default_clearance_where_the_aisle_allows(fleet):
    _, rows, summary, _ = fleet
    col, row, _, _ = _poses(rows, "tb3")
    free = ~_occupied()
    exact = path_clearance(free, col, row) * RES                    # from the centre, metres
    assert exact > TB3
    # its start keeps 0.66 m and the aisles 1.5 m or more: the default, 0.55 m from the
    # centre (Nav2's inflation radius), holds all along, within 5 mm
    assert exact > 0.55 - 0.005
    assert float(summary["tb3"]["min_clearance"]) == pytest.approx(exact - TB3, abs=2e-3)


def test_check_agrees_with_run_and_says_how_it_decided(fleet):
    _, _, _, scen = fleet
    code, out = _fluidplan("check", scen, "--json")
    assert code == 0, out
    doc = json.loads(out)
    got = {s["name"]: (s["status"], s["reaches_goal"]) for s in doc["starts"]}
    assert got == {"amr": ("reached", True), "cart": ("reached", True),
                   "tb3": ("reached", True)}
    assert all(s["decided_by"] for s in doc["starts"])
