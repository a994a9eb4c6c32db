"""``fluidplan render``, and the overlays of ``plan --overlay`` and ``run``."""

from __future__ import annotations

import io
import json
import stat
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from fluidplan import gallery
from fluidplan.cli.main import main
from tests.cli.failures import (
    FifoReader,
    assert_same,
    assert_untouched,
    device,
    endless,
    fifo,
    is_kind,
    one_line_error,
    scenario_with_inputs,
    seed_outputs,
    snapshot,
    unix_socket,
    write,
)


def run_cli(argv, capsys):
    """Run ``fluidplan ARGV`` in-process; returns (exit code, stdout, stderr)."""
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def _map_png(path, free):
    Image.fromarray(np.where(free, 255, 0).astype(np.uint8), "L").save(path)
    return path


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """A 48 x 36 map, its potential, a plan of three starts and a shaped-robot run."""
    d = tmp_path_factory.mktemp("render")
    free = np.ones((36, 48), dtype=bool)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    free[12:24, 18:26] = False
    _map_png(d / "map.png", free)
    big = np.ones((60, 80), dtype=bool)
    big[0, :] = big[-1, :] = big[:, 0] = big[:, -1] = False
    _map_png(d / "big.png", big)
    (d / "scen.yaml").write_text(
        "version: 1\nmap: map.png\ngoal: [42, 30]\nrobots:\n"
        "  - {name: cart, start: [6, 6, 0], shape: {type: rectangle, length: 6, width: 3}}\n"
        "  - {name: scout, start: [6, 30]}\n")
    (d / "other.yaml").write_text("version: 1\nmap: big.png\ngoal: [70, 50]\n")
    for argv in (["solve", d / "map.png", "--goal", "42,30", "-o", d / "pot.npz", "-q"],
                 ["plan", "--reuse", d / "pot.npz", "--start", "4,4", "--start", "4,32",
                  "--start", "30,4", "-o", d / "plan", "--overlay", d / "plan.png", "-q"],
                 ["solve", d / "big.png", "--goal", "70,50", "-o", d / "big.npz", "-q"],
                 ["plan", "--reuse", d / "big.npz", "--start", "75,55", "-o", d / "bigplan",
                  "-q"],
                 ["run", d / "scen.yaml", "-o", d / "run", "-q"]):
        with pytest.raises(SystemExit) as exc:
            main([str(a) for a in argv])
        assert exc.value.code == 0, argv
    return d


# -- help and the happy path ------------------------------------------------------------

def test_help_has_an_example(capsys):
    code, out, err = run_cli(["render", "--help"], capsys)
    assert code == 0
    assert "Examples:" in out and "fluidplan render" in out
    for opt in ("--paths", "--layers", "--scale", "-s, --scenario", "--json", "-q"):
        assert opt in out


def test_render_writes_a_png_and_says_so(work, tmp_path, capsys):
    target = tmp_path / "o.png"
    code, out, err = run_cli(["render", work / "pot.npz", "--paths", work / "plan/paths.csv",
                              "-o", target], capsys)
    assert code == 0, err
    assert err == ""
    assert out.startswith(f"wrote {target}: ") and "3 paths" in out
    with Image.open(target) as im:
        assert im.format == "PNG" and im.size == (48 * 8, 36 * 8)


def test_scale_3_is_exactly_3w_by_3h(work, tmp_path, capsys):
    target = tmp_path / "s3.png"
    code, _, err = run_cli(["render", work / "pot.npz", "--paths", work / "plan/paths.csv",
                            "--scale", "3", "--legend", "none", "-o", target], capsys)
    assert code == 0, err
    with Image.open(target) as im:
        assert im.size == (3 * 48, 3 * 36)


def test_json_reports_what_was_drawn(work, tmp_path, capsys):
    target = tmp_path / "j.png"
    code, out, err = run_cli(["render", work / "pot.npz", "--paths", work / "plan/paths.csv",
                              "--layers", "paths,map", "--scale", "2", "-o", target, "--json",
                              "--legend", "none"], capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert doc["layers"] == ["map", "paths"] and doc["format"] == "png"
    assert (doc["width"], doc["height"], doc["scale"]) == (96, 72, 2)
    # the free cells fill the map but for its wall: with the margin, the whole map
    assert doc["crop"] == [0, 0, 48, 36] and doc["legend"] == "none"
    assert doc["paths"] == 3 and doc["output"] == str(target)
    assert doc["color_scale"] is None and doc["warnings"] == []


def test_quiet_prints_nothing(work, tmp_path, capsys):
    code, out, err = run_cli(["render", work / "pot.npz", "-o", tmp_path / "q.png", "-q"],
                             capsys)
    assert (code, out, err) == (0, "", "")
    assert (tmp_path / "q.png").exists()


def test_two_identical_calls_give_identical_bytes(work, tmp_path, capsys):
    for name in ("a.png", "b.png"):
        code, _, err = run_cli(["render", work / "pot.npz", "--paths",
                                work / "plan/paths.csv", "-o", tmp_path / name, "-q"], capsys)
        assert code == 0, err
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()


def test_layers_change_the_picture(work, tmp_path, capsys):
    pics = {}
    for layers in ("map", "map,paths", "map,potential", "map,contours", "map,flow"):
        target = tmp_path / f"{layers.replace(',', '_')}.png"
        code, _, err = run_cli(["render", work / "pot.npz", "--paths", work / "plan/paths.csv",
                                "--layers", layers, "--scale", "2", "-o", target, "-q"], capsys)
        assert code == 0, err
        pics[layers] = np.asarray(Image.open(target).convert("RGB"))
    base = pics.pop("map")
    for layers, pic in pics.items():
        assert not np.array_equal(pic, base), layers


def test_scenario_gives_the_robots_layer_its_shapes(work, tmp_path, capsys):
    args = ["render", work / "run/potential.npz", "--paths", work / "run/paths.csv",
            "--layers", "map,paths,robots", "--scale", "4", "--json"]
    code, out, err = run_cli(args + ["-o", tmp_path / "plain.png"], capsys)
    assert code == 0, err
    assert json.loads(out)["footprints"] == 0  # paths.csv carries no shapes
    code, out, err = run_cli(args + ["-s", work / "scen.yaml", "-o", tmp_path / "shaped.png"],
                             capsys)
    assert code == 0, err
    assert json.loads(out)["footprints"] >= 2
    plain = np.asarray(Image.open(tmp_path / "plain.png"))
    shaped = np.asarray(Image.open(tmp_path / "shaped.png"))
    assert (np.any(plain != shaped, axis=2)).sum() > 100


def test_plan_overlay_and_run_overlay_use_the_renderer(work):
    for png in (work / "plan.png", work / "run/overlay.png"):
        with Image.open(png) as im:
            assert im.format == "PNG" and im.size == (48 * 8, 36 * 8)
            colours = len(np.unique(np.asarray(im.convert("RGB")).reshape(-1, 3), axis=0))
        assert colours > 100  # the potential, not just the map


# -- bad input --------------------------------------------------------------------------

INPUT = "fluidplan: error: "            # a bad file: the one error boundary of cli/main.py
USAGE = "fluidplan render: error: "     # a bad option value: click's usage error, one line


def _bad_cases(work, tmp):
    skew = tmp / "skew.csv"
    lines = (work / "plan/paths.csv").read_text().splitlines()
    head, first, *rest = lines
    cells = first.split(",")
    cells[2] = str(float(cells[2]) + 7.0)  # x no longer matches col
    skew.write_text("\n".join([head, ",".join(cells), *rest]) + "\n")
    pot = work / "pot.npz"
    return {
        "missing potential": (["render", tmp / "nope.npz"], "nope.npz", INPUT),
        "missing paths": (["render", pot, "--paths", tmp / "none.csv"], "none.csv", INPUT),
        "paths of a bigger map": (["render", pot, "--paths", work / "bigplan/paths.csv"],
                                  "off the potential's 48 x 36 map", INPUT),
        "col,row inconsistent": (["render", pot, "--paths", skew], "does not match col,row",
                                 INPUT),
        "not a paths file": (["render", pot, "--paths", work / "scen.yaml"], "not a paths.csv",
                             INPUT),
        "unknown layer": (["render", pot, "--layers", "map,heat"],
                          "'--layers': unknown layer 'heat'", USAGE),
        "no layer": (["render", pot, "--layers", ","], "'--layers': no layer given", USAGE),
        "scale 0": (["render", pot, "--scale", "0"], "'--scale': '0' is less than 1", USAGE),
        "scale text": (["render", pot, "--scale", "big"], "'--scale': 'big' is not a whole",
                       USAGE),
        "scale too large": (["render", pot, "--scale", "100000"],
                            "'--scale': a 48 x 36 map at 100000 pixels per cell", USAGE),
        "colour scale": (["render", pot, "--color-scale", "cubic"],
                         "'--color-scale': 'cubic' is not one of", USAGE),
        "legend": (["render", pot, "--legend", "left"], "'--legend': 'left' is not one of",
                   USAGE),
        "scenario of another map": (["render", pot, "-s", work / "other.yaml"], "another map",
                                    INPUT),
        "a potential that is not one": (["render", work / "map.png"], "map.png", INPUT),
    }


CASES = ["missing potential", "missing paths", "paths of a bigger map", "col,row inconsistent",
         "not a paths file", "unknown layer", "no layer", "scale 0", "scale text",
         "scale too large", "colour scale", "legend", "scenario of another map",
         "a potential that is not one"]


@pytest.mark.parametrize("case", CASES)
def test_bad_input_exits_2_with_one_clear_line_and_no_image(work, tmp_path, capsys, case):
    argv, needle, prefix = _bad_cases(work, tmp_path)[case]
    target = tmp_path / "out" / "overlay.png"
    code, out, err = run_cli(argv + ["-o", target], capsys)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(prefix)
    assert needle in lines[0]
    if prefix == USAGE:
        assert lines[0].endswith("(see 'fluidplan render --help')")
    assert "Traceback" not in err
    assert not target.exists()
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_option_values_are_read_case_blind(work, tmp_path, capsys):
    code, out, err = run_cli(["render", work / "pot.npz", "--color-scale", "LOG", "--legend",
                              "Below", "--scale", " AUTO ", "--layers", "Map, Potential",
                              "-o", tmp_path / "c.png", "--json"], capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert doc["color_scale"] == "log" and doc["layers"] == ["map", "potential"]
    assert doc["scale"] == 8 and doc["height"] > 36 * 8  # the legend strip below


def test_output_never_overwrites_an_input(work, tmp_path, capsys):
    pot = tmp_path / "pot.npz"
    pot.write_bytes((work / "pot.npz").read_bytes())
    code, out, err = run_cli(["render", pot, "-o", pot], capsys)
    assert code == 2 and "unknown picture format '.npz'" in err
    assert pot.read_bytes() == (work / "pot.npz").read_bytes()
    link = tmp_path / "pot.png"                 # the same file under a PNG name
    link.symlink_to(pot)
    code, out, err = run_cli(["render", pot, "-o", link], capsys)
    assert code == 2 and "overwrite an input" in err
    assert pot.read_bytes() == (work / "pot.npz").read_bytes()


def test_poses_on_obstacles_are_drawn_with_a_warning(work, tmp_path, capsys):
    csv = tmp_path / "wall.csv"
    csv.write_text("path_id,step,x,y,theta,col,row,phi,speed,time\n"
                   "p,0,20,15,0,20,15,1,1,0\np,1,30,15,0,30,15,1,1,1\n")
    code, out, err = run_cli(["render", work / "pot.npz", "--paths", csv,
                              "-o", tmp_path / "w.png"], capsys)
    assert code == 0
    assert "warning" in err and "obstacle" in err
    assert (tmp_path / "w.png").exists()


def test_a_real_process_fails_cleanly(work, tmp_path):
    target = tmp_path / "x.png"
    proc = subprocess.run([sys.executable, "-m", "fluidplan.cli.main", "render",
                           str(work / "pot.npz"), "--layers", "map,heat", "-o", str(target)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "unknown layer 'heat'" in proc.stderr
    assert not target.exists()


def test_a_real_process_renders(work, tmp_path):
    target = tmp_path / "ok.png"
    proc = subprocess.run([sys.executable, "-m", "fluidplan.cli.main", "render",
                           str(work / "pot.npz"), "--paths", str(work / "plan/paths.csv"),
                           "--scale", "1", "--legend", "none", "-o", str(target)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert Image.open(target).size == (48, 36)


def test_generated_maps_render_too(tmp_path, capsys):
    _map_png(tmp_path / "maze.png", gallery.maze(41, 41, corridor=3, wall=1, seed=1))
    free = gallery.maze(41, 41, corridor=3, wall=1, seed=1)
    r, c = np.argwhere(free)[0]
    code, _, err = run_cli(["solve", tmp_path / "maze.png", "--goal", f"{c},{r}",
                            "-o", tmp_path / "m.npz", "-q"], capsys)
    assert code == 0, err
    code, out, err = run_cli(["render", tmp_path / "m.npz", "-o", tmp_path / "m.png", "--json"],
                             capsys)
    assert code == 0, err
    assert json.loads(out)["color_scale"] in ("linear", "log", "rank")


def test_a_ros_map_in_the_world_frame(tmp_path, capsys):
    """x, y are metres in the world frame there: the check of x,y against col,row uses it,
    and a paths file of a map of another height no longer lines up."""
    for name, rows in (("ros", 30), ("tall", 40)):
        free = np.ones((rows, 40), dtype=bool)
        free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
        _map_png(tmp_path / f"{name}.png", free)
        (tmp_path / f"{name}.yaml").write_text(
            f"image: {name}.png\nresolution: 0.1\norigin: [-2.0, -1.0, 0.0]\n"
            "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
        for argv in (["solve", tmp_path / f"{name}.yaml", "--goal", "1.5,0.5",
                      "-o", tmp_path / f"{name}.npz", "-q"],
                     ["plan", "--reuse", tmp_path / f"{name}.npz", "--start", "-1.5,1.2",
                      "-o", tmp_path / name, "-q"]):
            code, _, err = run_cli(argv, capsys)
            assert code == 0, (argv, err)
    code, out, err = run_cli(["render", tmp_path / "ros.npz", "--paths",
                              tmp_path / "ros/paths.csv", "-o", tmp_path / "ok.png", "--json"],
                             capsys)
    assert code == 0, err
    assert json.loads(out)["paths"] == 1
    target = tmp_path / "bad.png"
    code, out, err = run_cli(["render", tmp_path / "ros.npz", "--paths",
                              tmp_path / "tall/paths.csv", "-o", target], capsys)
    assert code == 2 and out == "" and not target.exists()
    assert "tall/paths.csv" in err and "world frame" in err


# -- failures --------------------------------------------------------------------------------

@pytest.mark.parametrize("text,where,msg", [
    ("path_id,step,x,y\n", "p.csv:1", "header must be"),
    ("HEADER\nstart1,0,3,3,0,3,3,1,1,0\nstart1,1,3,x,0,3,3,1,1,0\n", "p.csv:3",
     "column 'y' is not a number"),
    ("HEADER\nstart1,0,3,3,0,3,3,1,1,0\nstart1,1,3,3,0,nan,3,1,1,0\n", "p.csv:3",
     "column 'col' must be finite"),
    ("HEADER\n\"a\nb\",0,3,3,0,3,3,1,1,0\nc,0,3,3\n", "p.csv:4", "expected 10 values"),
    ("HEADER\nstart1,0,500,3,0,500,3,1,1,0\n", "p.csv", "off the potential's 40 x 30 map"),
])
def test_bad_paths_csv_for_render(cli, room, room_potential, text, where, msg):
    from fluidplan.io.paths_csv import PATH_COLUMNS

    folder, _, _ = room
    write(folder / "p.csv", text.replace("HEADER", ",".join(PATH_COLUMNS)))
    out = folder / "out"
    old = seed_outputs(out, ["overlay.png"])
    r = cli("render", room_potential, "--paths", folder / "p.csv", "-o", out / "overlay.png")
    one_line_error(r, 2, where, msg)
    assert_untouched(out, old)


# -- issue 14 --------------------------------------------------------------------------------

def test_render_never_overwrites_an_input_its_scenario_reaches(cli, room, room_potential):
    folder, png, _ = room
    f = scenario_with_inputs(folder, png)
    (folder / "st.png").hardlink_to(f["starts"])
    before = snapshot(f.values())
    for output, what in ((f["map"], "the map"), (folder / "st.png", "the start list of")):
        r = cli("render", room_potential, "-s", f["scenario"], "-o", output)
        one_line_error(r, 2, output.name, "output would overwrite an input file", what)
    r = cli("plan", "--reuse", room_potential, "--start", "3,3", "-o", folder / "o", "-q")
    assert r.code == 0, r.err
    (folder / "paths.png").symlink_to(folder / "o" / "paths.csv")
    r = cli("render", room_potential, "--paths", folder / "o" / "paths.csv", "-o",
            folder / "paths.png")
    one_line_error(r, 2, "paths.png", "output would overwrite an input file")
    assert_same(before)


@pytest.mark.parametrize("name", ["x.jpg", "x", "x.png.bak"])
def test_render_and_overlay_refuse_what_they_cannot_write(cli, room, room_potential, name):
    """render writes .png, .svg and .gif: another extension is exit 2 naming them, not PNG
    bytes under its name; plan's --overlay writes PNG only."""
    folder, _, _ = room
    r = cli("render", room_potential, "-o", folder / name)
    one_line_error(r, 2, "'-o' / '--output'", "unknown picture format", name,
                   "*.png, *.svg or *.gif")
    r = cli("plan", "--reuse", room_potential, "--start", "3,3", "-o", folder / "o",
            "--overlay", folder / name)
    one_line_error(r, 2, "--overlay", "only PNG images are written", name)
    assert not (folder / name).exists() and not (folder / "o").exists()
    for ok in ("X.PNG", "y.Png", "z.SVG", "w.Gif"):
        assert cli("render", room_potential, "-o", folder / ok, "-q").code == 0
    assert (folder / "z.SVG").read_bytes().startswith(b"<svg")
    assert (folder / "w.Gif").read_bytes()[:6] == b"GIF89a"



def test_render_to_special_files(cli, room, room_potential):
    folder, _, _ = room
    null = device(folder / "null", 1, 3)
    pipe = fifo(folder / "pipe")
    (folder / "out.png").symlink_to("null")
    for target in (null, folder / "out.png"):
        assert cli("render", room_potential, "-o", target, "-q").code == 0
    assert is_kind(null, stat.S_ISCHR) and is_kind(folder / "out.png", stat.S_ISLNK)
    reader = FifoReader(pipe)
    reader.start()
    r = cli("render", room_potential, "-o", pipe, "--json")
    reader.join()
    assert r.code == 0, r.err
    assert json.loads(r.out)["width"] == Image.open(io.BytesIO(reader.data)).width
    sock = unix_socket(folder / "s.png")
    one_line_error(cli("render", room_potential, "-o", sock), 2, "s.png", "socket")


@pytest.mark.parametrize("kind", ["fifo", "zero", f"sparse:{(2 << 30) + 1}"])
def test_endless_paths_files_are_refused_unread(cli, room, room_potential, kind):
    folder, _, _ = room
    path, text = endless(folder, kind, "paths.csv")
    r = cli("render", room_potential, "--paths", path, "-o", folder / "o.png")
    one_line_error(r, 2, "paths.csv", text)
    assert not (folder / "o.png").exists()


# -- SVG and GIF --------------------------------------------------------------------------

def _csv_poses(path):
    """paths.csv read with the csv module: ``{path_id: (time, col, row)}``, in file order."""
    import csv

    out = {}
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            t, c, r = out.setdefault(row["path_id"], ([], [], []))
            t.append(float(row["time"]))
            c.append(float(row["col"]))
            r.append(float(row["row"]))
    return {k: tuple(np.array(v) for v in vs) for k, vs in out.items()}


def test_svg_has_one_polyline_per_path_on_the_csv_poses(work, tmp_path, capsys):
    import xml.etree.ElementTree as ET

    target = tmp_path / "o.svg"
    code, out, err = run_cli(["render", work / "pot.npz", "--paths", work / "plan/paths.csv",
                              "--no-crop", "--scale", "4", "-o", target, "--json"], capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert doc["format"] == "svg" and (doc["width"], doc["scale"]) == (48 * 4, 4)
    root = ET.parse(target).getroot()
    ns = {"s": "http://www.w3.org/2000/svg"}
    lines = root.findall(".//s:polyline[@class='path']", ns)
    poses = _csv_poses(work / "plan/paths.csv")
    assert len(lines) == len(poses) == 3
    for el in lines:
        _, col, row = poses[el.get("data-path-id")]
        pts = np.array([[float(v) for v in p.split(",")] for p in el.get("points").split()])
        assert np.allclose(pts, np.stack([(col + 0.5) * 4, (row + 0.5) * 4], axis=1),
                           atol=0.006)


def test_gif_shows_every_robot_where_paths_csv_time_puts_it(work, tmp_path, capsys):
    from fluidplan.overlay.colour import PALETTE

    target = tmp_path / "movie.gif"
    k, n = 4, 12
    code, out, err = run_cli(["render", work / "run/potential.npz", "--paths",
                              work / "run/paths.csv", "-s", work / "scen.yaml", "-o", target,
                              "--frames", str(n), "--fps", "6", "--no-crop", "--scale", str(k),
                              "--legend", "none", "--json"], capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert (doc["format"], doc["frames"], doc["fps"]) == ("gif", n, 6)
    poses = _csv_poses(work / "run/paths.csv")
    assert list(poses) == ["cart", "scout"]
    end = max(float(t[-1]) for t, _, _ in poses.values())
    assert doc["seconds"] == pytest.approx(end, abs=1e-3)
    checked = 0
    with Image.open(target) as im:
        assert im.format == "GIF" and im.n_frames == n and im.size == (48 * k, 36 * k)
        assert im.info["duration"] == 170   # 1/6 s, to the 1/100 s of GIF
        for i in range(n):
            im.seek(i)
            frame = np.asarray(im.convert("RGB"))
            t = end * i / (n - 1)
            where = {name: (np.interp(t, tm, col), np.interp(t, tm, row))
                     for name, (tm, col, row) in poses.items()}
            if np.hypot(*np.subtract(where["cart"], where["scout"])) < 8:
                continue  # the two robots overlap near the goal
            for j, (x, y) in enumerate(where.values()):
                ys, xs = np.nonzero(np.all(frame == np.array(PALETTE[j], np.uint8), axis=2))
                assert xs.size > 4, (i, j)
                assert abs(xs.mean() - (x + 0.5) * k) < 1.5, (i, j)
                assert abs(ys.mean() - (y + 0.5) * k) < 1.5, (i, j)
            checked += 1
    assert checked >= n // 2


def test_gif_defaults_to_60_frames_at_12_fps_about_640_pixels(work, tmp_path, capsys):
    target = tmp_path / "d.gif"
    code, out, err = run_cli(["render", work / "pot.npz", "--paths", work / "plan/paths.csv",
                              "-o", target], capsys)
    assert code == 0, err
    assert "60 frames at 12 fps" in out
    with Image.open(target) as im:
        assert im.n_frames == 60 and im.size[0] <= 640 + 8


@pytest.mark.parametrize("argv,needle", [
    (["--frames", "5"], "'--frames': is for an animation only"),
    (["--fps", "5"], "'--fps': is for an animation only"),
])
def test_animation_options_need_a_gif(work, tmp_path, capsys, argv, needle):
    target = tmp_path / "o.png"
    code, out, err = run_cli(["render", work / "pot.npz", "-o", target] + argv, capsys)
    assert code == 2 and out == "" and needle in err and err.count("\n") == 1
    assert not target.exists()


@pytest.mark.parametrize("argv,needle", [
    (["--frames", "0"], "'--frames': 0 is not in the range 1<=x<=500"),
    (["--fps", "500"], "'--fps': 500 is not in the range 1<=x<=50"),
])
def test_bad_animation_options_exit_2_and_write_nothing(work, tmp_path, capsys, argv, needle):
    target = tmp_path / "out" / "m.gif"
    code, out, err = run_cli(["render", work / "pot.npz", "-o", target] + argv, capsys)
    assert code == 2 and out == "" and needle in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("name", ["m.gif", "m.svg"])
def test_a_failed_write_leaves_nothing_half_written(work, tmp_path, capsys, monkeypatch, name):
    import fluidplan.io.images as images

    def broken(fh, *args, **kw):
        fh.write(b"GIF89a half")
        raise OSError(28, "No space left on device")

    target = tmp_path / "out" / name
    old = tmp_path / "old" / name
    old.parent.mkdir()
    old.write_bytes(b"the old picture")
    monkeypatch.setattr(images, "atomic_write", _failing(images.atomic_write, broken))
    for dest in (target, old):
        code, out, err = run_cli(["render", work / "pot.npz", "-o", dest], capsys)
        assert code == 2 and out == "" and "No space left on device" in err, err
    assert not (tmp_path / "out").exists()
    assert old.read_bytes() == b"the old picture" and list(old.parent.iterdir()) == [old]


def _failing(atomic_write, broken):
    """``atomic_write`` whose file object fails like a full disk once written to."""
    import contextlib

    @contextlib.contextmanager
    def wrapped(path, mode="wb"):
        with atomic_write(path, mode) as fh:
            class Full:
                def write(self, data):
                    broken(fh)

                def __getattr__(self, name):
                    return getattr(fh, name)

            yield Full()

    return wrapped


def test_render_crops_to_the_free_area_and_no_crop_keeps_the_map(tmp_path, capsys):
    # a map that is mostly wall, like a ROS map's unknown border: a 30 x 20 room at
    # columns 40-69, rows 25-44 of a 120 x 90 map
    free = np.zeros((90, 120), dtype=bool)
    free[25:45, 40:70] = True
    _map_png(tmp_path / "m.png", free)
    code, _, err = run_cli(["solve", tmp_path / "m.png", "--goal", "65,40", "-o",
                            tmp_path / "m.npz", "-q"], capsys)
    assert code == 0, err
    code, _, err = run_cli(["plan", "--reuse", tmp_path / "m.npz", "--start", "42,27", "-o",
                            tmp_path / "p", "-q"], capsys)
    assert code == 0, err
    args = ["render", tmp_path / "m.npz", "--paths", tmp_path / "p/paths.csv", "--scale", "4",
            "--legend", "none", "--json", "--layers", "map,potential,contours,paths"]
    code, out, err = run_cli(args + ["-o", tmp_path / "cut.png"], capsys)
    assert code == 0, err
    # the margin: 5% of the room's 30 columns is 1.5 cells, less than the least, 3 cells
    assert json.loads(out)["crop"] == [40 - 3, 25 - 3, 70 + 3, 45 + 3]
    cut = np.asarray(Image.open(tmp_path / "cut.png").convert("RGB"))
    assert cut.shape == (4 * 26, 4 * 36, 3)
    code, out, err = run_cli(args + ["--no-crop", "-o", tmp_path / "whole.png"], capsys)
    assert code == 0, err
    assert json.loads(out)["crop"] == [0, 0, 120, 90]
    whole = np.asarray(Image.open(tmp_path / "whole.png").convert("RGB"))
    assert whole.shape == (4 * 90, 4 * 120, 3)
    assert np.array_equal(cut, whole[4 * 22:4 * 48, 4 * 37:4 * 73])   # the same pixels
    # each pose of paths.csv, away from the goal's ring, is on its path's colour
    from fluidplan.overlay.colour import PALETTE

    (_, col, row), = _csv_poses(tmp_path / "p/paths.csv").values()
    for c, r in zip(col[1:], row[1:], strict=True):
        if np.hypot(c - 65, r - 40) < 2:
            continue
        u, v = int((c - 37 + 0.5) * 4), int((r - 22 + 0.5) * 4)
        near = cut[v - 1:v + 2, u - 1:u + 2].reshape(-1, 3)
        assert (near == np.array(PALETTE[0])).all(axis=1).any(), (c, r)
