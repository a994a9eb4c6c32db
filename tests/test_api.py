"""The Python API in the map's frame: metres and radians in and out on a ROS map, cells and
degrees on a plain image; its exports, plotting and DataFrame."""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np
import pytest

import fluidplan
from fluidplan import api
from fluidplan.core.solution import Solution as CoreSolution
from fluidplan.errors import InputError
from tests.conftest import save_map

ROOT = Path(__file__).resolve().parents[1]
TB3 = ROOT / "tests" / "fixtures" / "rosmaps" / "tb3_sandbox" / "tb3_sandbox.yaml"
# the map's own YAML: 384 x 384 cells of 5 cm, origin (-10, -10), yaw 0
RES, OX, OY, H = 0.05, -10.0, -10.0, 384
GOAL = (1.5, 0.5)
STARTS = [(-2.0, -0.5), (0.5, 1.5, 1.57)]


def _metres(col, row):
    """map_server's cell centre (yaw 0), written out here rather than taken from Frame."""
    return OX + (np.asarray(col) + 0.5) * RES, OY + (H - 0.5 - np.asarray(row)) * RES


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


@pytest.fixture(scope="module")
def tb3():
    sol = fluidplan.solve_map(TB3, goal=GOAL)
    return sol, sol.plan(STARTS)


def test_a_ros_map_gives_metres_and_radians_back(tb3):
    sol, paths = tb3
    assert isinstance(sol, fluidplan.Solution) and sol.frame.kind == "world"
    assert [p.name for p in paths] == ["start1", "start2"]
    for p, start in zip(paths, STARTS, strict=True):
        assert p.reached, p.reason
        assert p.frame.kind == "world" and p.angle_unit == "radians" and p.length_unit == "m"
        # metres: the first pose is the start as given, the last within half a cell's
        # diagonal of the goal (the sink is the goal's cell centre)
        assert (p.x[0], p.y[0]) == pytest.approx(start[:2], abs=1e-9)
        assert p.start == pytest.approx(start[:2], abs=1e-9)
        assert math.hypot(p.x[-1] - GOAL[0], p.y[-1] - GOAL[1]) <= RES * math.sqrt(0.5) + 1e-9
        # the cells are the same poses, by the map's formula
        mx, my = _metres(p.col, p.row)
        np.testing.assert_allclose(p.x, mx, atol=1e-9)
        np.testing.assert_allclose(p.y, my, atol=1e-9)
        assert np.abs(p.x).max() < 10 and p.col.min() > 100        # not cells
        # radians, counter-clockwise from +x: each pose faces the way it came from the last
        moving = np.hypot(np.diff(p.x), np.diff(p.y)) > 1e-9
        heading = np.arctan2(np.diff(p.y), np.diff(p.x))
        assert moving.sum() > 20
        np.testing.assert_allclose(_wrap(p.theta[1:][moving] - heading[moving]), 0, atol=1e-6)
        assert np.all((p.theta >= -np.pi) & (p.theta < np.pi))
        # lengths and clearances in metres
        seg = np.hypot(np.diff(p.x), np.diff(p.y)).sum()
        assert p.length() == pytest.approx(seg, rel=1e-9)
        assert p.length() == pytest.approx(p.planned.length() * RES, rel=1e-12)
        assert p.min_clearance == pytest.approx(p.planned.min_clearance * RES, rel=1e-12)
    # a heading given in radians is kept in radians
    assert paths[1].theta[0] == pytest.approx(1.57, abs=1e-9)


def test_the_grid_frame_stays_reachable_on_a_ros_map(tb3):
    sol, paths = tb3
    p = paths[0]
    (g,) = sol.plan(STARTS[:1], frame="grid")
    assert g.frame.kind == "grid" and g.angle_unit == "degrees"
    np.testing.assert_array_equal(g.x, p.col)
    np.testing.assert_array_equal(g.y, p.row)
    np.testing.assert_allclose(np.radians(g.theta), _wrap(p.theta), atol=1e-9)
    assert g.length() == pytest.approx(p.length() / RES)
    # the planner's own result, in cells and degrees, as plan returned before
    assert g.planned.x is g.col
    same = p.in_frame("grid")
    np.testing.assert_array_equal(same.x, g.x)


def test_a_plain_image_keeps_cells_and_degrees(tmp_path):
    free = np.ones((30, 40), bool)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    free[5:25, 20] = False
    save_map(tmp_path / "room.png", free)
    sol = fluidplan.solve_map(tmp_path / "room.png", goal=(35, 20))
    (p,) = sol.plan([(3, 3, 90)])
    assert p.reached and p.frame.kind == "grid" and p.angle_unit == "degrees"
    np.testing.assert_array_equal(p.x, p.col)
    assert (p.x[0], p.y[0]) == (3.0, 3.0) and p.theta[0] == 90.0
    assert (p.x[-1], p.y[-1]) == pytest.approx((35.0, 20.0), abs=1e-9)
    # degrees counter-clockwise on screen: rows run down, so -dy
    moving = np.hypot(np.diff(p.x), np.diff(p.y)) > 1e-9
    heading = np.degrees(np.arctan2(-np.diff(p.y), np.diff(p.x)))
    np.testing.assert_allclose(((p.theta[1:] - heading + 180) % 360 - 180)[moving], 0,
                               atol=1e-6)
    with pytest.raises(InputError, match="resolution"):
        sol.plan([(3, 3)], frame="world")


def test_robot_at_takes_the_maps_units(tb3):
    sol, _ = tb3
    body = fluidplan.Shape("rectangle", length=0.30, width=0.20)
    r = fluidplan.robot_at(sol, -2.0, -0.5, math.pi / 2, shape=body, name="amr")
    assert isinstance(r, fluidplan.Robot) and r.name == "amr"
    assert _metres(r.x, r.y) == pytest.approx((-2.0, -0.5), abs=1e-9)
    assert r.theta == pytest.approx(90.0)                       # the grid frame's degrees
    assert (r.shape.length, r.shape.width) == pytest.approx((6.0, 4.0))
    # planned as given: a Robot is in cells, and the path comes back in metres
    (p,) = sol.plan([fluidplan.robot_at(sol, -2.0, -0.5)])
    assert (p.x[0], p.y[0]) == pytest.approx((-2.0, -0.5), abs=1e-9)
    loaded = fluidplan.load_map(TB3)
    assert fluidplan.robot_at(loaded, -2.0, -0.5).x == pytest.approx(r.x)


def test_paths_frame_equals_the_csv_the_cli_writes(tb3, cli, tmp_path):
    pd = pytest.importorskip("pandas")
    sol, paths = tb3
    pot = tmp_path / "potential.npz"
    assert cli("solve", TB3, "--goal", "1.5,0.5", "-o", pot, "-q").code == 0
    args = [a for s in STARTS for a in ("--start", ",".join(str(v) for v in s))]
    assert cli("plan", "--reuse", pot, *args, "-o", tmp_path / "out", "-q").code == 0
    with open(tmp_path / "out" / "paths.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    df = fluidplan.paths_frame(paths)
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == list(rows[0])
    assert len(df) == len(rows)
    assert list(df["path_id"]) == [r["path_id"] for r in rows]
    assert list(df["motion"]) == [r["motion"] for r in rows]
    assert df["step"].tolist() == [int(r["step"]) for r in rows]
    for col in ("x", "y", "theta", "col", "row", "phi", "speed", "time"):
        written = np.array([float(r[col]) for r in rows])
        decimals = max(len(r[col].partition(".")[2]) for r in rows)
        np.testing.assert_allclose(df[col].to_numpy(), written, rtol=0,
                                   atol=0.51 * 10.0 ** -decimals, err_msg=col)


def test_paths_frame_holds_only_reached_paths_like_the_csv(tb3):
    pytest.importorskip("pandas")
    sol, _ = tb3
    paths = sol.plan([(-2.0, -0.5), (-9.9, -9.9)])         # the second: outside the walls
    assert not paths[1].reached
    df = fluidplan.paths_frame(paths)
    assert set(df["path_id"]) == {"start1"} and len(df) == paths[0].steps


def test_plot_draws_one_line_per_path_in_metres(tb3):
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure

    sol, paths = tb3
    ax = Figure().add_subplot()
    assert sol.plot(paths, ax=ax) is ax
    assert len(ax.lines) == len(paths)
    for line, p in zip(ax.lines, paths, strict=True):
        assert line.get_label() == p.name
        np.testing.assert_array_equal(line.get_xdata(), p.x)
        np.testing.assert_array_equal(line.get_ydata(), p.y)
    # the map's extent in metres: origin -10 m, 384 cells of 5 cm
    assert ax.get_xlim() == pytest.approx((-10.0, -10.0 + 384 * RES))
    assert ax.get_ylim() == pytest.approx((-10.0, -10.0 + 384 * RES))
    (img,) = ax.images
    assert img.get_extent() == pytest.approx([-10.0, 9.2, -10.0, 9.2])
    assert ax.collections                                        # contours and markers
    bare = Figure().add_subplot()
    sol.plot(paths, ax=bare, contours=False)
    assert len(bare.lines) == len(paths)


def test_plot_without_an_axes_makes_a_figure(tb3):
    mpl = pytest.importorskip("matplotlib")
    mpl.use("Agg")
    import matplotlib.pyplot as plt

    sol, paths = tb3
    ax = sol.plot(paths[:1], frame="grid")
    try:
        assert len(ax.lines) == 1
        np.testing.assert_array_equal(ax.lines[0].get_xdata(), paths[0].col)
        assert ax.get_ylim()[0] > ax.get_ylim()[1]               # rows run down
    finally:
        plt.close(ax.figure)


def test_missing_extras_name_them(tb3, monkeypatch):
    sol, paths = tb3
    monkeypatch.setitem(sys.modules, "matplotlib", None)        # import matplotlib fails
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match=r"fluidplan\[plot\]"):
        sol.plot(paths)
    with pytest.raises(ImportError, match=r"fluidplan\[pandas\]"):
        fluidplan.paths_frame(paths)


def test_the_public_names():
    assert fluidplan.__all__ == api.__all__
    for name in fluidplan.__all__:
        assert getattr(fluidplan, name) is getattr(api, name)
    from fluidplan.core.problem import Robot
    from fluidplan.core.shapes.shape import Shape

    assert fluidplan.Robot is Robot and fluidplan.Shape is Shape
    assert issubclass(fluidplan.Solution, CoreSolution)
    assert set(fluidplan.__all__) <= set(dir(fluidplan))
    with pytest.raises(AttributeError):
        fluidplan.no_such_name  # noqa: B018


def test_py_typed_ships_with_the_package():
    tomllib = pytest.importorskip("tomllib")                    # Python >= 3.11
    assert (ROOT / "fluidplan" / "py.typed").is_file()
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "py.typed" in meta["tool"]["setuptools"]["package-data"]["fluidplan"]
    project = meta["project"]
    assert "Typing :: Typed" in project["classifiers"]
    assert project["license"] == "MIT" and (ROOT / "LICENSE").is_file()
    extras = project["optional-dependencies"]
    assert any(d.startswith("matplotlib") for d in extras["plot"])
    assert any(d.startswith("pandas") for d in extras["pandas"])
    assert {d.split(">")[0] for d in extras["plot"] + extras["pandas"]} <= {
        d.split(">")[0] for d in extras["dev"]}


def test_solutions_saved_and_loaded_keep_the_api(tb3, tmp_path):
    sol, paths = tb3
    sol.save(tmp_path / "p.npz")
    back = fluidplan.load_solution(tmp_path / "p.npz")
    assert isinstance(back, fluidplan.Solution) and back.frame == sol.frame
    (q,) = back.plan(STARTS[:1])
    np.testing.assert_allclose(q.x, paths[0].x, atol=1e-9)
