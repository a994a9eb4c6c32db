"""Fixtures of the oracle tests: a crop of a real ROS map from tests/fixtures."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"


@pytest.fixture(scope="session")
def rosmap_crop():
    """40 x 40 cells of Nav2's tb3_sandbox (free_thresh 0.196, unknown blocked)."""
    img = np.asarray(Image.open(FIXTURES / "rosmaps/tb3_sandbox/tb3_sandbox.pgm"), float)
    free = (255.0 - img) / 255.0 < 0.196
    return free[150:190, 150:190].copy()
