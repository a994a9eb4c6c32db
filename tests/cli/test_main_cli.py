"""The command group: internal errors and usage errors, each one line."""

from __future__ import annotations

from tests.cli.failures import (
    assert_untouched,
    one_line_error,
    scenario,
    seed_outputs,
)


def test_internal_error_is_exit_1_with_a_hint(cli, room, monkeypatch):
    import fluidplan.overlay as overlay

    folder, _, _ = room
    scen = scenario(folder, "goal: [35, 20]\nrobots: [{name: a, start: [3, 3]}]\n")

    def bug(*a, **k):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(overlay, "render_overlay", bug)
    out = folder / "out"
    old = seed_outputs(out)
    r = cli("run", scen, "-o", out)
    assert r.code == 1 and "Traceback" not in r.err
    assert r.err.splitlines() == ["fluidplan: internal error: ZeroDivisionError: a bug",
                                  "fluidplan: this is a bug; run again with --debug for the "
                                  "traceback"]
    assert_untouched(out, old)
    r = cli("--debug", "run", scen, "-o", out)
    assert r.code == 1 and "Traceback" in r.err and "ZeroDivisionError" in r.err
    assert_untouched(out, old)


def test_usage_errors_are_one_line(cli, room):
    folder, png, _ = room
    for args, text in ((("solve", "--frobnicate"), "--frobnicate"),
                       (("bogus",), "No such command 'bogus'"),
                       (("plan", "--reuse"), "'--reuse' requires an argument"),
                       (("solve", png, "--goal", "35,20", "--tol", "5"), "--tol"),
                       (("solve", png, "--goal", "35,20", "--solver", "magic"), "'magic'"),
                       (("plan", "--reuse", "p.npz", "--method", "teleport"), "'teleport'")):
        one_line_error(cli(*args), 2, text, "--help")
