"""Reading a paths.csv back for drawing (fluidplan.io.traces)."""

from __future__ import annotations

import numpy as np
import pytest

from fluidplan.core.planner import plan
from fluidplan.core.problem import Robot
from fluidplan.core.shapes import Shape
from fluidplan.core.solution import Solution
from fluidplan.errors import InputError
from fluidplan.io.paths_csv import write_paths_csv
from fluidplan.io.traces import Trace, load_traces
from tests.overlay.helpers import room_with_a_block


@pytest.fixture(scope="module")
def room():
    return room_with_a_block()


@pytest.fixture(scope="module")
def room_paths(room):
    paths = plan(Solution(room), [Robot("a", 3.0, 3.0), Robot("b", 4.0, 26.0),
                                  Robot("c", 30.0, 4.0)])
    assert all(p.reached for p in paths)
    return paths


def _write_csv(path, rows):
    head = "path_id,step,x,y,theta,col,row,phi,speed,time\n"
    path.write_text(head + "".join(",".join(str(v) for v in r) + "\n" for r in rows))


def test_a_trace_is_reached_unless_told():
    x = np.arange(3.0)
    assert Trace("t", x, x).reached
    assert not Trace("t", x, x, status="stuck").reached


def test_load_traces_reads_back_what_plan_wrote(room, room_paths, tmp_path):
    csv = tmp_path / "paths.csv"
    write_paths_csv(csv, room_paths, room.frame)
    shape = Shape("circle", radius=1.5)
    traces, warnings = load_traces(csv, room, shapes={"b": shape})
    assert warnings == []
    assert [t.name for t in traces] == [p.name for p in room_paths]
    for t, p in zip(traces, room_paths, strict=True):
        assert np.allclose(t.x, p.x, atol=1e-3) and np.allclose(t.y, p.y, atol=1e-3)
        assert np.allclose(t.theta, (p.theta + 180.0) % 360.0 - 180.0, atol=1e-3)
        assert t.reached
    assert traces[1].shape is shape and traces[0].shape is None


def test_load_traces_refuses_a_file_of_another_map(room, tmp_path):
    off = tmp_path / "off.csv"
    _write_csv(off, [("p", 0, 5, 5, 0, 5, 5, 1, 1, 0), ("p", 1, 55, 5, 0, 55, 5, 1, 1, 1)])
    with pytest.raises(InputError, match=r"off\.csv.*off the potential's 40 x 30 map"):
        load_traces(off, room)
    skew = tmp_path / "skew.csv"
    _write_csv(skew, [("p", 0, 5, 7, 0, 5, 5, 1, 1, 0)])
    with pytest.raises(InputError, match=r"skew\.csv.*does not match col,row"):
        load_traces(skew, room)


def test_poses_on_obstacles_are_kept_with_a_warning(room, tmp_path):
    wall = tmp_path / "wall.csv"
    _write_csv(wall, [("p", 0, 0, 0, 0, 0, 0, 1, 1, 0), ("p", 1, 3, 3, 0, 3, 3, 1, 1, 1)])
    traces, warnings = load_traces(wall, room)
    assert len(traces) == 1 and "obstacle" in warnings[0]
    assert "wall.csv" in warnings[0] and "step 0" in warnings[0]
    assert traces[0].x.tolist() == [0.0, 3.0]


def test_a_missing_or_foreign_file_is_an_input_error(room, tmp_path):
    with pytest.raises(InputError, match="not found"):
        load_traces(tmp_path / "none.csv", room)
    other = tmp_path / "other.csv"
    other.write_text("a,b,c\n1,2,3\n")
    with pytest.raises(InputError, match="not a paths.csv"):
        load_traces(other, room)
