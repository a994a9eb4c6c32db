"""fluidplan run: scenarios that are refused, and runs that finish with some start unreached."""

from __future__ import annotations

import pytest

from tests.cli.failures import (
    BAD_IMAGES,
    RUN_OUTPUTS,
    assert_same,
    assert_untouched,
    bad_images,
    endless,
    one_line_error,
    read_csv,
    scenario,
    scenario_with_inputs,
    seed_outputs,
    snapshot,
    write,
)


@pytest.mark.parametrize("case", BAD_IMAGES)
def test_bad_image_in_a_scenario(cli, room, case):
    folder, png, _ = room
    img, text = bad_images(folder, png)[case]
    scen = write(folder / "s.yaml", f"version: 1\nmap: {img.name}\ngoal: [5, 5]\n"
                                    "robots: [{name: a, start: [3, 3]}]\n")
    for cmd in ("run", "check"):
        out = folder / f"out-{cmd}"
        old = seed_outputs(out)
        r = cli(cmd, scen, "-o", out) if cmd == "run" else cli(cmd, scen)
        one_line_error(r, 2, img.name, text)
        assert_untouched(out, old)


def test_sink_in_sinks_list_on_an_obstacle_names_its_index(cli, room):
    folder, _, _ = room
    scen = scenario(folder, "sinks:\n  - {at: [35, 20]}\n  - {at: [20, 3], rate: 1}\n")
    one_line_error(cli("check", scen), 2, "s.yaml:5", "sinks[1].at", "obstacle")


YAML_SYNTAX = [
    ("goal: [35, 20\nrobots: []\n", 4, "expected ',' or ']'"),
    ("goal: [35, 20]\n  robots: []\n", 4, "expected <block end>"),
    ("goal: [35, 20]\n\trobots: []\n", 4, "'\\t'"),
    ("goal: {at: [35, 20]\n", 4, "syntax error"),
    ("goal: [35, 20]\nrobots:\n  - {name: a, start: [3, 3]}\n  - name: 'b\n", 7,
     "while scanning a quoted scalar on line 6"),
    ("goal: [35, 20]\ngoal: [3, 3]\n", 4, "duplicate key 'goal' (first on line 3)"),
    ("goal: *anchor\n", 3, "syntax error"),
]


@pytest.mark.parametrize("body,line,text", YAML_SYNTAX)
def test_yaml_syntax_errors_give_the_line(cli, room, body, line, text):
    folder, _, _ = room
    scen = scenario(folder, body)
    out = folder / "out"
    old = seed_outputs(out)
    for args in (("check", scen), ("run", scen, "-o", out)):
        one_line_error(cli(*args), 2, f"s.yaml:{line}", text)
    assert_untouched(out, old)


def test_hostile_yaml_is_refused_quickly(cli, room):
    """Deep nesting, a "billion laughs" of aliases, a NUL byte: exit 2, one line each."""
    folder, _, _ = room
    deep = scenario(folder, "goal: " + "[" * 3000 + "]" * 3000 + "\n", "deep.yaml")
    one_line_error(cli("check", deep), 2, "deep.yaml", "nested too deeply")
    laughs = "".join(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 9) + "]\n"
                     for i in range(1, 10))
    bomb = write(folder / "bomb.yaml", "l0: &l0 [lol]\n" + laughs + "version: 1\n")
    one_line_error(cli("check", bomb), 2, "bomb.yaml:1", "unknown key 'l0'")
    nul = scenario(folder, "goal: [35, 20]\nname: \x00\n", "nul.yaml")
    one_line_error(cli("check", nul), 2, "nul.yaml:4", "U+0000")
    alias = scenario(folder, "goal: [35, 20]\nrobots:\n  - &r {name: a, start: [3, 3], "
                             "colour: red}\n  - *r\n", "alias.yaml")
    one_line_error(cli("check", alias), 2, "alias.yaml:5", "robots[0].colour")


def test_yaml_12_floats_are_numbers(cli, room):
    """``tol: 1e-8`` is a number (YAML 1.2, yaml-cpp); PyYAML alone reads a string."""
    folder, _, _ = room
    scen = scenario(folder, "goal: [35, 20]\nsolver: {tol: 1e-8}\nspeed: {max: 2E0}\n")
    assert cli("check", scen).code == 0
    scen = scenario(folder, "goal: [35, 20]\nsolver: {tol: '1e-8'}\n")
    one_line_error(cli("check", scen), 2, "s.yaml:4", "solver.tol", "must be a number")


EXTREMES = [
    ("speed: {alpha: 1.0e+300, max: 1.0e+300}", "s.yaml:4", "speed.alpha", "at most 1e+15"),
    ("planner: {max_steps: 99999999999999999999999}", "s.yaml:4", "planner.max_steps",
     "at most"),
    ("frame: world\nresolution: 1.0e-300", "s.yaml:5", "resolution", "at least 1e-09"),
    ("origin: [1.0e+300, 0, 0]", "s.yaml:4", "origin[0]", "at most"),
    ("robots: [{name: a, start: [3, 3], shape: {type: circle, radius: 1.0e+3}}]", "s.yaml:4",
     "robots[0].shape", "more than the whole map's diagonal"),
    ("robots: [{name: a, start: [3, 3, 0], shape: {type: rectangle, length: 60, width: 2}}]",
     "s.yaml:4", "robots[0].shape", "fits nowhere"),
    ("robots: [{name: a, start: [3, 3], shape: {type: polygon, points: [[0, 0], "
     "[1.0e+300, 0], [0, 1]]}}]", "s.yaml:4", "robots[0].shape.points[1][0]", "at most"),
]


@pytest.mark.parametrize("body,where,key,text", EXTREMES)
def test_absurd_numbers_are_refused_not_overflowed(cli, room, body, where, key, text):
    folder, _, _ = room
    scen = scenario(folder, "goal: [35, 20]\n" + body + "\n")
    out = folder / "out"
    one_line_error(cli("run", scen, "-o", out), 2, where, key, text)
    assert not out.exists()


UNKNOWN_KEYS = [
    ("goal: [35, 20]\nbogus: 3\n", "s.yaml:4", "unknown key 'bogus'"),
    ("goal: [35, 20]\nsolver: {method: sor, tolerance: 1.0e-3}\n", "s.yaml:4",
     "solver.tolerance: unknown key 'tolerance'"),
    ("goal: [35, 20]\nrobots:\n  - {name: a, start: [3, 3]}\n  - {name: b, start: [4, 4], "
     "colour: red}\n", "s.yaml:6", "robots[1].colour: unknown key 'colour'"),
    ("goal: [35, 20]\noccupancy:\n  negate: false\n  threshold: 0.5\n", "s.yaml:6",
     "occupancy.threshold"),
    ("sinks: [{at: [35, 20], weight: 2}]\n", "s.yaml:3", "sinks[0].weight"),
    ("goal: [35, 20]\nplanner: {method: fdc, rho: 3, smooth: true}\n", "s.yaml:4",
     "planner.smooth"),
]


@pytest.mark.parametrize("body,where,text", UNKNOWN_KEYS)
def test_unknown_keys_are_named_with_their_line(cli, room, body, where, text):
    folder, _, _ = room
    one_line_error(cli("check", scenario(folder, body)), 2, where, text)


def test_unbalanced_source_and_sink_rates(cli, room):
    folder, _, _ = room
    scen = scenario(folder, "source_model: point\nsinks: [{at: [35, 20], rate: 1}]\n"
                            "sources:\n  - {at: [3, 3], rate: 1}\n  - {at: [5, 5], rate: 0.5}\n")
    out = folder / "out"
    old = seed_outputs(out)
    for args in (("check", scen), ("run", scen, "-o", out)):
        one_line_error(cli(*args), 2, "s.yaml:5", "sources", "sum to zero", "1.5")
    assert_untouched(out, old)
    # a source in a region without a sink breaks Eq. (2) per region
    scen = scenario(folder, "source_model: point\ngoal: [35, 20]\n"
                            "sources:\n  - {at: [3, 3], rate: 0.5}\n  - {at: [33, 4], rate: 0.5}\n"
                            "robots: [{name: a, start: [3, 3]}]\n")
    for args in (("run", scen, "-o", out), ("solve", "-s", scen, "-o", out / "potential.npz")):
        one_line_error(cli(*args), 2, "s.yaml", "sources", "region", "[33.0, 4.0]")
    assert_untouched(out, old)


@pytest.mark.parametrize("value,text", [("-0.05", "must be positive"), ("0", "must be positive"),
                                        (".nan", "finite"), ("'fine'", "must be a number")])
def test_bad_resolution(cli, room, value, text):
    folder, _, _ = room
    scen = scenario(folder, f"goal: [35, 20]\nframe: world\nresolution: {value}\n")
    one_line_error(cli("check", scen), 2, "s.yaml:5", "resolution", text)


SHAPES = [
    ("{type: rectangle, length: -2, width: 1}", "robots[0].shape.length", "must be positive"),
    ("{type: rectangle, length: 2}", "robots[0].shape", "needs 'width'"),
    ("{type: hexagon, side: 2}", "robots[0].shape.type", "rectangle, polygon or circle"),
    ("{type: circle, radius: .inf}", "robots[0].shape.radius", "finite"),
    ("{type: circle, radius: 1, length: 3}", "robots[0].shape.length", "unknown key"),
    ("{type: polygon, points: [[0, 0], [1, 1]]}", "robots[0].shape.points", "at least 3"),
    ("{type: polygon, points: [[0, 0], [1, 0], [2, 0]]}", "robots[0].shape.points",
     "collinear"),
    ("{type: polygon, points: [[0, 0], [1, 1], [1, 0], [0, 1]]}", "robots[0].shape.points",
     "not simple"),
    ("{type: polygon, points: [[0, 0], [1, 0, 5], [0, 1]]}", "robots[0].shape.points[1]",
     "[x, y]"),
    ("{type: polygon, points: 3}", "robots[0].shape.points", "list"),
    ("[1, 2]", "robots[0].shape", "mapping"),
]


@pytest.mark.parametrize("shape,key,text", SHAPES)
def test_bad_robot_shapes(cli, room, shape, key, text):
    folder, _, _ = room
    scen = scenario(folder, f"goal: [35, 20]\nrobots:\n  - name: cart\n    start: [3, 3, 0]\n"
                            f"    shape: {shape}\n")
    out = folder / "out"
    old = seed_outputs(out)
    r = cli("run", scen, "-o", out)
    one_line_error(r, 2, "s.yaml:7", key, text)
    assert_untouched(out, old)


def test_bad_start_csv_of_a_scenario(cli, room):
    folder, _, _ = room
    write(folder / "st.csv", "x,y,name\n3,3,a\n4,x,b\n")
    scen = scenario(folder, "goal: [35, 20]\nstarts: st.csv\n")
    for args in (("check", scen), ("run", scen, "-o", folder / "out")):
        one_line_error(cli(*args), 2, "st.csv:3", "'y'", "'x'")
    assert not (folder / "out").exists()
    write(folder / "st.csv", "x,y,name\n3,3,a\n")
    scen = scenario(folder, "goal: [35, 20]\nstarts: st.csv\nrobots: [{name: a, start: [5, 5]}]\n")
    one_line_error(cli("check", scen), 2, "st.csv:2", "already a robot's name")
    scen = scenario(folder, "goal: [35, 20]\nstarts: nothere.csv\n")
    one_line_error(cli("check", scen), 2, "nothere.csv", "not found")
    (folder / "bin.csv").write_bytes(b"x,y\n3,\xff\xfe\n")
    scen = scenario(folder, "goal: [35, 20]\nstarts: bin.csv\n")
    one_line_error(cli("check", scen), 2, "bin.csv", "not UTF-8")
    scen = scenario(folder, "goal: [35, 20]\nstarts: [3, 3]\n")
    one_line_error(cli("check", scen), 2, "s.yaml:4", "starts", "CSV file")


def test_run_with_mixed_starts_writes_everything_and_exits_3(cli, room):
    folder, _, _ = room
    write(folder / "st.csv", "x,y,name\n3,3,good\n33,4,pocket\n0,0,wall\n")
    scen = scenario(folder, "goal: [35, 20]\nstarts: st.csv\nrobots: [{name: r, start: [5, 5]}]\n")
    out = folder / "out"
    r = cli("run", scen, "-o", out, "-q")
    assert r.code == 3 and "Traceback" not in r.err
    assert sorted(p.name for p in out.iterdir()) == sorted(RUN_OUTPUTS)
    status = {s["path_id"]: s["status"] for s in read_csv(out / "summary.csv")}
    assert status == {"r": "reached", "good": "reached", "pocket": "unreachable",
                      "wall": "start_blocked"}


def test_start_on_an_obstacle_in_a_scenario_is_an_error(cli, room):
    """A robot of the scenario (not a start list) on a wall is bad input, per SPEC."""
    folder, _, _ = room
    scen = scenario(folder, "goal: [35, 20]\nrobots:\n  - {name: a, start: [3, 3]}\n"
                            "  - {name: b, start: [20, 5]}\n")
    one_line_error(cli("run", scen, "-o", folder / "out"), 2, "s.yaml:6", "robots[1].start",
                   "obstacle")
    assert not (folder / "out").exists()


# -- issue 14 --------------------------------------------------------------------------------

@pytest.mark.parametrize("moved,output", [("map", "overlay.png"), ("starts", "paths.csv"),
                                          ("starts", "summary.csv"), ("pgm", "overlay.png")])
def test_run_never_overwrites_what_its_scenario_reads(cli, room, moved, output):
    """The scenario's map, start list or ROS image lies in OUTDIR under an output's name."""
    folder, png, _ = room
    f = scenario_with_inputs(folder, png)
    out = folder / "out"
    out.mkdir()
    target = out / output
    f[moved].rename(target)
    scen = f["ros_scenario"] if moved == "pgm" else f["scenario"]
    if moved == "pgm":
        write(f["ros"], f["ros"].read_text().replace("room.pgm", "out/overlay.png"))
    else:
        write(scen, scen.read_text().replace(f[moved].name, f"out/{output}"))
    before = snapshot([target])
    r = cli("run", scen, "-o", out)
    one_line_error(r, 2, output, "output would overwrite an input file")
    assert_same(before)
    assert sorted(p.name for p in out.iterdir()) == [output]


@pytest.mark.parametrize("what,kind", [("scenario", "fifo"), ("scenario", "zero"),
                                       ("scenario", f"sparse:{(4 << 20) + 1}"),
                                       ("map", "fifo"), ("map", "zero"),
                                       ("starts", "fifo"), ("starts", "zero")])
def test_endless_inputs_a_scenario_reaches_are_refused_unread(cli, room, what, kind):
    folder, _, _ = room
    name = {"scenario": "x.yaml", "map": "x.png", "starts": "x.csv"}[what]
    path, text = endless(folder, kind, name)
    scen = path if what == "scenario" else scenario(
        folder, "goal: [35, 20]\nrobots: [{name: a, start: [3, 3]}]\n"
        + ("starts: x.csv\n" if what == "starts" else "")).resolve()
    if what == "map":
        write(scen, scen.read_text().replace("map: room.png", "map: x.png"))
    out = folder / "out"
    old = seed_outputs(out)
    for args in (("check", scen), ("run", scen, "-o", out)):
        one_line_error(cli(*args), 2, name, text)
    assert_untouched(out, old)


BAD_NAMES = [
    ("nul", "a\x00b", "U+0000"), ("cr", "a\rb", "U+000D"), ("lf", "a\nb", "U+000A"),
    ("osc", "\x1b]0;pwned\x07", "U+001B"), ("csi-c1", "a\x9b31mb", "U+009B"),
    ("del", "a\x7f", "U+007F"), ("tab", "a\tb", "U+0009"), ("rlo", "a\u202eb", "U+202E"),
    ("line-sep", "a\u2028b", "U+2028"), ("bom", "\ufeffa", "U+FEFF"),
    ("zero-width", "a\u200bb", "U+200B"), ("blank", "   ", "must not be empty"),
    ("padded", " a", "white space"), ("long", "x" * 201, "at most 200 characters"),
]


@pytest.mark.parametrize("case,name,text", BAD_NAMES)
def test_a_robot_name_with_control_characters_is_refused(cli, room, case, name, text):
    """One rule for every name (fluidplan.io.names): here a scenario's robots[].name."""
    import json

    folder, _, _ = room
    scen = scenario(folder, "goal: [35, 20]\nrobots:\n  - {name: ok, start: [3, 3]}\n"
                    f"  - {{name: {json.dumps(name)}, start: [10, 25]}}\n")   # YAML escapes
    out = folder / "out"
    old = seed_outputs(out)
    for args in (("check", scen), ("run", scen, "-o", out)):
        one_line_error(cli(*args), 2, "s.yaml:6", "robots[1].name", text)
    assert_untouched(out, old)


def test_names_that_are_not_text_are_refused(cli, room):
    folder, _, _ = room
    for value in ("5", "[a]", "{a: 1}", "true"):
        scen = scenario(folder, f"goal: [35, 20]\nrobots: [{{name: {value}, start: [3, 3]}}]\n")
        one_line_error(cli("check", scen), 2, "robots[0].name", "must be text")


FORMULAS = ["=HYPERLINK(\"http://x\")", "+1", "-x", "@SUM(A1)", "'quoted", "=cart"]


def test_formula_names_are_neutralised_in_the_csvs_and_read_back(cli, room):
    """OWASP: a cell beginning with = + - @ gets a leading quote (as does one beginning with
    a quote, so reading back is exact); JSON and stderr keep the name as given, and render
    reads paths.csv back to the names (a shaped robot keeps its footprint)."""
    import json

    import yaml

    folder, _, _ = room
    robots = [{"name": n, "start": [3 + 2 * i, 3]} for i, n in enumerate(FORMULAS[:-1])]
    robots.append({"name": "=cart", "start": [4, 24, 0],
                   "shape": {"type": "rectangle", "length": 2, "width": 1}})
    robots.append({"name": "-far", "start": [33, 4]})           # unreachable: a warning
    scen = write(folder / "s.yaml", yaml.safe_dump({"version": 1, "map": "room.png",
                                                    "goal": [35, 20], "robots": robots}))
    out = folder / "out"
    r = cli("run", scen, "-o", out)
    assert r.code == 3, r.err
    assert "warning: -far: unreachable" in r.err
    r = cli("plan", "--reuse", out / "potential.npz", "-s", scen, "-o", folder / "again",
            "--json")
    assert r.code == 3, r.err
    assert {p["path_id"] for p in json.loads(r.out)["paths"]} == set(FORMULAS) | {"-far"}
    for f in ("summary.csv", "paths.csv"):
        ids = {row["path_id"] for row in read_csv(out / f)}
        assert all(i.startswith("'") for i in ids), (f, ids)
        assert {i[1:] for i in ids} >= set(FORMULAS)
    r = cli("render", out / "potential.npz", "-s", scen, "--paths", out / "paths.csv", "-o",
            folder / "r.png", "--layers", "map,paths,robots", "--json")
    assert r.code == 0, r.err
    assert json.loads(r.out)["footprints"] > 0 and json.loads(r.out)["paths"] == len(FORMULAS)


@pytest.mark.parametrize("failure,code", [("bug", 1), ("interrupt", 130), ("hangup", 129),
                                          ("bad-input", 2)])
def test_a_failed_run_leaves_no_folder_it_created(cli, room, monkeypatch, failure, code):
    """OUTDIR (and every folder above it that the run made) goes again when the run fails
    after creating it; folders that were there before stay."""
    import signal

    import fluidplan.overlay as overlay
    from fluidplan.cli.main import Terminated
    from fluidplan.errors import InputError

    folder, _, _ = room
    scen = scenario(folder, "goal: [35, 20]\nrobots: [{name: a, start: [3, 3]}]\n")
    raised = {"bug": ZeroDivisionError("a bug"), "interrupt": KeyboardInterrupt(),
              "hangup": Terminated(signal.SIGHUP),
              "bad-input": InputError("late refusal", path="x")}[failure]

    def fail(*a, **k):
        raise raised

    monkeypatch.setattr(overlay, "render_overlay", fail)
    (folder / "kept").mkdir()
    for out in (folder / "new" / "deeper" / "out", folder / "kept" / "out"):
        r = cli("run", scen, "-o", out)
        assert r.code == code, r.err
    assert sorted(p.name for p in folder.iterdir() if p.is_dir()) == ["kept"]
    assert list((folder / "kept").iterdir()) == []


@pytest.mark.parametrize("body,key,text", [
    ("speed: {min: 1.0e-300}\n", "speed.min", "between 1e-06 and 1e+06"),
    ("speed: {max: 1.0e+15}\n", "speed.max", "between 1e-06 and 1e+06"),
    ("speed: {alpha: 1.0e-7}\n", "speed.alpha", "between 1e-06 and 1e+06"),
    ("speed: {max: 2.0e+6, min: 1.0}\n", "speed.max", "between 1e-06 and 1e+06"),
    ("speed: {accel: 1.0e-300}\n", "speed.accel", "between 1e-06 and 1e+06"),
    ("sinks: [{at: [35, 20], rate: 1.0e-300}]\n", "sinks[0].rate", "between 1e-06 and 1e+06"),
    ("sinks: [{at: [35, 20], rate: 1.0e+12}]\n", "sinks[0].rate", "between 1e-06 and 1e+06"),
    ("goal: [35, 20]\nsource_model: point\nsources: [{at: [3, 3], rate: 1.0e-7}]\n",
     "sources[0].rate", "between 1e-06 and 1e+06"),
])
def test_values_the_outputs_cannot_write_are_refused(cli, room, body, key, text):
    """Speeds of 1e-300 gave times of 300 digits, 1e15 speeds nan in paths.csv, rates of
    1e-300 a potential whose gradients underflow: refused where they are read."""
    folder, _, _ = room
    if not body.startswith(("goal", "sinks")):
        body = "goal: [35, 20]\n" + body
    scen = scenario(folder, body + "robots: [{name: a, start: [3, 3]}]\n")
    out = folder / "out"
    old = seed_outputs(out)
    for args in (("check", scen), ("run", scen, "-o", out)):
        one_line_error(cli(*args), 2, "s.yaml", key, text)
    assert_untouched(out, old)


def test_values_at_the_bounds_are_written_as_plain_decimals(cli, room):
    folder, _, _ = room
    scen = scenario(folder, "sinks: [{at: [35, 20], rate: 1.0e-6}]\n"
                    "speed: {min: 1.0e-6, alpha: 1.0e-6, max: 1.0e+6}\n"
                    "robots: [{name: a, start: [3, 3]}]\n")
    assert cli("run", scen, "-o", folder / "out", "-q").code == 0
    for f in ("paths.csv", "summary.csv"):
        text = (folder / "out" / f).read_text()
        assert "nan" not in text and "e+" not in text and "e-" not in text
        assert max(len(v) for line in text.splitlines() for v in line.split(",")) < 30


@pytest.mark.parametrize("body,column,cause", [
    # a world frame whose coordinates paths.csv cannot write with the decimals it needs
    ("frame: world\nresolution: 0.5\norigin: [1.0e+14, 0, 0]\ngoal: [100000000000017.75, 4.75]\n"
     "robots: [{name: a, start: [100000000000001.75, 13.25]}]\n", "x",
     "the map's origin and resolution"),
    # metres per cell and speeds that make the travel time too long to write
    ("frame: world\nresolution: 10000\ngoal: [355000, 95000]\n"
     "speed: {min: 1.0e-6, alpha: 1.0e-6, max: 1.0e-6}\n"
     "robots: [{name: a, start: [35000, 265000]}]\n", "time", "the speeds"),
])
def test_outputs_that_validated_inputs_cannot_fill_are_refused_not_written(cli, room, body,
                                                                           column, cause):
    folder, _, _ = room
    scen = scenario(folder, body)
    out = folder / "out"
    old = seed_outputs(out)
    r = cli("run", scen, "-o", out)
    one_line_error(r, 2, "paths.csv", f"column {column!r} would hold", "cannot write", cause)
    assert_untouched(out, old)
