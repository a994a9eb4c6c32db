"""Failure paths of every command: one clear line, a documented exit code, no debris.

Each case is asserted for

* the exit code (SPEC.md: 0, 2, 3, 4, 1; 130/143 on SIGINT/SIGTERM);
* the message: exactly one line on stderr, no traceback, naming the file and,
  where it applies, the line, key or value;
* the files left behind: no output, no stray temporary (``.*.tmp``) in the
  output folder, and outputs of an earlier run untouched.
"""

from __future__ import annotations

import csv
import os
import socket
import stat
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

FLUIDPLAN = Path(sys.executable).with_name("fluidplan")


RUN_OUTPUTS = ("potential.npz", "paths.csv", "summary.csv", "overlay.png")


def one_line_error(r, code: int, *needles: str) -> str:
    """Assert exit ``code`` and one message line holding every needle; returns the line."""
    assert r.code == code, (r.code, r.err)
    assert "Traceback" not in r.err and "Traceback" not in r.out
    assert r.err.endswith("\n") and r.err.count("\n") == 1, repr(r.err)
    for n in needles:
        assert n in r.err, (n, r.err)
    return r.err.strip()


def seed_outputs(folder: Path, names=RUN_OUTPUTS) -> dict[str, bytes]:
    """Outputs of an earlier run, which a failed run must leave byte for byte."""
    folder.mkdir(parents=True, exist_ok=True)
    old = {}
    for n in names:
        old[n] = f"earlier {n}\n".encode()
        (folder / n).write_bytes(old[n])
    return old


def assert_untouched(folder: Path, old: dict[str, bytes]) -> None:
    now = {p.name: p.read_bytes() for p in folder.iterdir()}
    assert now == old, sorted(now)


def no_temporaries(*folders: Path) -> None:
    for f in folders:
        if f.is_dir():
            stray = [p.name for p in f.iterdir() if p.name.startswith(".")
                     and p.name.endswith(".tmp")]
            assert stray == [], stray


def read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def scenario(folder: Path, body: str, name: str = "s.yaml") -> Path:
    return write(folder / name, "version: 1\nmap: room.png\n" + body)


def bad_images(folder: Path, room_png: Path) -> dict[str, tuple[Path, str]]:
    data = room_png.read_bytes()
    (folder / "empty.png").write_bytes(b"")
    (folder / "corrupt.png").write_bytes(data[: len(data) // 2])
    (folder / "notimage.png").write_bytes(b"this is not an image\n" * 20)
    (folder / "afolder.png").mkdir()
    Image.fromarray(np.zeros((30, 40), np.uint8)).save(folder / "black.png")
    return {
        "missing": (folder / "none.png", "not found"),
        "empty": (folder / "empty.png", "empty"),
        "corrupt": (folder / "corrupt.png", "corrupt or truncated"),
        "not-an-image": (folder / "notimage.png", "not an image"),
        "a-folder": (folder / "afolder.png", "directory"),
        "all-obstacle": (folder / "black.png", "no free cell"),
    }


BAD_IMAGES = ("missing", "empty", "corrupt", "not-an-image", "a-folder", "all-obstacle")


# -- hostile files (issue 14): special files, made only under a test's own folder -----------

def fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


def device(path: Path, major: int, minor: int, *, block: bool = False) -> Path:
    """A device node under a test's folder (never a real /dev entry); skips without
    CAP_MKNOD.  (1, 3) is a null device, (1, 5) a zero device, (1, 7) a full device;
    majors 240-254 are reserved for local use: opening such a node fails (ENXIO), so a
    test can never write anywhere through one."""
    kind = stat.S_IFBLK if block else stat.S_IFCHR
    try:
        os.mknod(path, kind | 0o666, os.makedev(major, minor))
    except (PermissionError, OSError) as exc:
        pytest.skip(f"cannot make device nodes here ({exc})")
    return path


def unix_socket(path: Path) -> Path:
    s = socket.socket(socket.AF_UNIX)
    try:
        s.bind(str(path))
    except OSError as exc:          # a path too long for a socket address
        pytest.skip(f"cannot bind a socket here ({exc})")
    finally:
        s.close()
    return path


class FifoReader(threading.Thread):
    """Reads a FIFO to its end in a thread (what a pipeline's next step would do)."""

    def __init__(self, path: Path) -> None:
        super().__init__(daemon=True)
        self.path, self.data = path, b""

    def run(self) -> None:
        with open(self.path, "rb") as fh:
            self.data = fh.read()


def is_kind(path: Path, kind) -> bool:
    """``path`` (not followed) is still of ``kind``: stat.S_ISCHR, S_ISFIFO, ..."""
    return kind(os.lstat(path).st_mode)


def temporaries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(".")
                  and p.name.endswith(".tmp")) if folder.is_dir() else []


def scenario_with_inputs(folder: Path, png: Path) -> dict[str, Path]:
    """A scenario that reaches three files indirectly: its map, its start list, and a ROS
    map whose image is a PGM (a second scenario on it).  Returns every path by name."""
    Image.open(png).save(folder / "room.pgm")
    write(folder / "ros.yaml", "image: room.pgm\nresolution: 0.5\norigin: [0, 0, 0]\n")
    write(folder / "st.csv", "x,y,name\n10,25,csv\n")
    scen = write(folder / "s.yaml", f"version: 1\nmap: {png.name}\ngoal: [35, 20]\n"
                                    "robots: [{name: a, start: [3, 3]}]\nstarts: st.csv\n")
    ros_scen = write(folder / "r.yaml", "version: 1\nmap: ros.yaml\ngoal: [17.75, 4.75]\n"
                                        "robots: [{name: a, start: [1.75, 13.25]}]\n")
    return {"scenario": scen, "ros_scenario": ros_scen, "map": png, "starts": folder / "st.csv",
            "ros": folder / "ros.yaml", "pgm": folder / "room.pgm"}


def snapshot(paths) -> dict[Path, bytes]:
    return {p: p.read_bytes() for p in paths}


def assert_same(before: dict[Path, bytes]) -> None:
    for p, data in before.items():
        assert p.read_bytes() == data, p


def endless(folder: Path, kind: str, name: str) -> tuple[Path, str]:
    """An input that never ends or never opens, and what its refusal says: a FIFO nobody
    writes to, a zero device, or a sparse file of ``size`` (kind "sparse:<bytes>")."""
    path = folder / name
    if kind == "fifo":
        return fifo(path), "FIFO (named pipe), not a regular file"
    if kind == "zero":
        return device(path, 1, 5), "character device, not a regular file"
    if kind.startswith("sparse:"):
        with open(path, "wb") as fh:
            fh.truncate(int(kind.split(":")[1]))
        return path, "more than the"
    raise ValueError(kind)


def default_signals() -> None:
    """In the child: the default disposition of the signals a shell's background job (or
    nohup) ignores, which the process would inherit and keep ignoring, as it should."""
    import signal

    for sig in (signal.SIGINT, signal.SIGQUIT, signal.SIGHUP):
        signal.signal(sig, signal.SIG_DFL)
