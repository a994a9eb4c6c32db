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
import sys
from pathlib import Path

import numpy as np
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
