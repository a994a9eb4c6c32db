"""Shared fixtures: small maps on disk and an in-process CLI runner."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import settings
from PIL import Image

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

# `make test` (and so CI) runs the property tests derandomized: the same examples
# every run, so a red CI always reproduces.  `make test-all` and a bare pytest
# explore fresh random examples (and keep failures in .hypothesis/).
settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("explore", print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "explore"))


@dataclass
class Result:
    code: int
    out: str
    err: str


@pytest.fixture()
def cli(capsys):
    """Run ``fluidplan ARGS`` in-process through the real entry point."""
    from fluidplan.cli.main import main

    def run(*args) -> Result:
        capsys.readouterr()
        try:
            main([str(a) for a in args])
            code = 0
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 1
        cap = capsys.readouterr()
        return Result(code, cap.out, cap.err)

    return run


def save_map(path, free: np.ndarray) -> None:
    Image.fromarray(np.where(free, 255, 0).astype(np.uint8), "L").save(path)


@pytest.fixture()
def room_map(tmp_path):
    """A 40 x 30 room with a wall and a door, and a separate closed cell block."""
    free = np.ones((30, 40), bool)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    free[:, 20] = False
    free[12:16, 20] = True                 # the door
    free[2:6, 30:36] = False               # a closed box ...
    free[3:5, 31:35] = True                # ... with a pocket inside: another free region
    path = tmp_path / "room.png"
    save_map(path, free)
    return path, free
