"""is_simple_polygon: vectorised, equal to the plain pairwise definition; the vertex cap."""

from __future__ import annotations

import numpy as np
import pytest

from fluidplan.core.shapes.shape import MAX_POLYGON_VERTICES, Shape, is_simple_polygon
from fluidplan.errors import InputError


def _reference(points) -> bool:
    """The definition, pair by pair in plain Python (the implementation before issue 14)."""
    def orient(a, b, c):
        v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        return 0 if abs(v) < 1e-12 else (1 if v > 0 else -1)

    def on_seg(a, b, c):
        return (min(a[0], b[0]) - 1e-12 <= c[0] <= max(a[0], b[0]) + 1e-12
                and min(a[1], b[1]) - 1e-12 <= c[1] <= max(a[1], b[1]) + 1e-12)

    def cross(p1, p2, q1, q2):
        o1, o2, o3, o4 = orient(p1, p2, q1), orient(p1, p2, q2), orient(q1, q2, p1), \
            orient(q1, q2, p2)
        if o1 != o2 and o3 != o4:
            return True
        return ((o1 == 0 and on_seg(p1, p2, q1)) or (o2 == 0 and on_seg(p1, p2, q2))
                or (o3 == 0 and on_seg(q1, q2, p1)) or (o4 == 0 and on_seg(q1, q2, p2)))

    n = len(points)
    for i in range(n):
        for j in range(i + 1, n):
            if np.allclose(points[i], points[j]):
                return False
    for i in range(n):
        for j in range(i + 1, n):
            if (j + 1) % n == i or (i + 1) % n == j:
                continue
            if cross(points[i], points[(i + 1) % n], points[j], points[(j + 1) % n]):
                return False
    return True


def _polygons(rng):
    """Star-shaped (simple) polygons, random (mostly crossing) ones, lattice ones that
    touch or repeat a vertex, and collinear runs."""
    for _ in range(150):
        n = int(rng.integers(3, 40))
        t = np.sort(rng.uniform(0, 2 * np.pi, n))
        r = rng.uniform(0.5, 3.0, n)
        yield np.stack([r * np.cos(t), r * np.sin(t)], axis=1)
        yield rng.uniform(-3, 3, (n, 2))
        yield rng.integers(-2, 3, (min(n, 8), 2)).astype(float)
    yield np.array([[0, 0], [2, 0], [2, 2], [1, 0], [0, 2]], float)      # vertex on an edge
    yield np.array([[0, 0], [1, 0], [2, 0], [2, 1], [0, 1]], float)      # collinear run
    yield np.array([[0, 0], [2, 0], [1, 1], [2, 2], [0, 2], [1, 1]], float)   # repeated


def test_the_vectorised_test_agrees_with_the_definition():
    rng = np.random.default_rng(14)
    seen = set()
    for pts in _polygons(rng):
        want = _reference(pts)
        assert is_simple_polygon(pts) == want, pts.tolist()
        seen.add(want)
    assert seen == {True, False}


def test_a_large_polygon_is_validated_in_blocks():
    t = np.linspace(0, 2 * np.pi, MAX_POLYGON_VERTICES, endpoint=False)
    ring = np.stack([np.cos(t), np.sin(t)], axis=1) * (3 + 0.5 * np.sin(7 * t))[:, None]
    assert is_simple_polygon(ring)
    ring[100], ring[700 % len(ring)] = ring[700 % len(ring)].copy(), ring[100].copy()
    assert not is_simple_polygon(ring)          # two far vertices swapped: edges cross


@pytest.mark.parametrize("n", [MAX_POLYGON_VERTICES + 1, 5000])
def test_more_vertices_than_the_cap_are_refused(n):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    with pytest.raises(InputError, match=f"at most {MAX_POLYGON_VERTICES} vertices") as exc:
        Shape("polygon", points=np.stack([np.cos(t), np.sin(t)], axis=1))
    assert exc.value.key == "shape.points" and exc.value.value == n
