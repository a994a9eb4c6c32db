"""The SVG overlay (fluidplan.overlay.svg): a raster map and the paths as polylines."""

from __future__ import annotations

import base64
import io
import xml.etree.ElementTree as ET

import numpy as np
from PIL import Image

from fluidplan.core.planner import plan
from fluidplan.core.problem import Robot
from fluidplan.core.solution import Solution
from fluidplan.overlay.svg import render_svg
from tests.overlay.test_crop import building

NS = {"s": "http://www.w3.org/2000/svg"}


def _points(el) -> np.ndarray:
    return np.array([[float(v) for v in p.split(",")] for p in el.get("points").split()])


def test_one_polyline_per_path_on_its_poses(room, room_paths):
    k = 5
    svg = render_svg(room, room_paths, scale=k, crop=False, legend="none")
    root = ET.fromstring(svg.text)
    assert root.tag == "{http://www.w3.org/2000/svg}svg"
    assert (root.get("width"), root.get("height")) == (str(40 * k), str(30 * k))
    lines = root.findall(".//s:polyline[@class='path']", NS)
    assert [el.get("data-path-id") for el in lines] == [p.name for p in room_paths]
    for el, p in zip(lines, room_paths, strict=True):
        pts = _points(el)
        assert np.allclose(pts[:, 0], (p.x + 0.5) * k, atol=0.006)
        assert np.allclose(pts[:, 1], (p.y + 0.5) * k, atol=0.006)
    # the map is a PNG of the image's size, embedded
    href = root.find("s:image", NS).get("href")
    assert href.startswith("data:image/png;base64,")
    with Image.open(io.BytesIO(base64.b64decode(href.split(",", 1)[1]))) as im:
        assert im.size == (40 * k, 30 * k)
    assert len(root.findall(".//s:circle[@class='goal']", NS)) == 1


def test_the_legend_is_text_naming_each_path(room, room_paths):
    svg = render_svg(room, room_paths, scale=8, crop=False, legend="below")
    root = ET.fromstring(svg.text)
    assert int(root.get("height")) > 30 * 8 and svg.legend == "below"
    texts = [t.text for t in root.findall(".//s:g[@id='legend']//s:text", NS)]
    assert [p.name for p in room_paths] == [t for t in texts if t in {"a", "b", "c"}]
    assert any(t.startswith("phi") for t in texts)


def test_a_cropped_svg_moves_the_polylines_with_the_map():
    pot = building()
    paths = plan(Solution(pot), [Robot("a", 52.0, 32.0)])
    svg = render_svg(pot, paths, scale=4, legend="none")
    pts = _points(ET.fromstring(svg.text).find(".//s:polyline[@class='path']", NS))
    # the box starts 3 cells before the room's first column (50) and row (30)
    assert np.allclose(pts[:, 0], (paths[0].x - 47 + 0.5) * 4, atol=0.006)
    assert np.allclose(pts[:, 1], (paths[0].y - 27 + 0.5) * 4, atol=0.006)
