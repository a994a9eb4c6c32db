"""The animation of the robots (fluidplan.overlay.animate): where each frame puts them."""

from __future__ import annotations

import numpy as np
import pytest

from fluidplan.core.problem import Shape
from fluidplan.errors import InputError
from fluidplan.io.traces import Trace
from fluidplan.overlay import Box, _moved
from fluidplan.overlay.animate import gif_scale, pose_at, render_animation
from fluidplan.overlay.colour import PALETTE


def _centre(frame, rgb):
    """The mean pixel (x, y) of colour ``rgb`` in a palette frame, and how many there are."""
    px = np.asarray(frame.convert("RGB"))
    ys, xs = np.nonzero(np.all(px == np.array(rgb, dtype=np.uint8), axis=2))
    return (xs.mean(), ys.mean(), xs.size) if xs.size else (np.nan, np.nan, 0)


def test_each_frame_shows_the_robot_where_time_puts_it(room, room_paths):
    path = room_paths[0]
    k, n = 4, 9
    anim = render_animation(room, [path], scale=k, frames=n, crop=False, legend="none",
                            layers="map,paths")
    assert len(anim.frames) == n and len({f.size for f in anim.frames}) == 1
    assert anim.frames[0].size == (40 * k, 30 * k)
    assert all(f.getpalette() == anim.frames[0].getpalette() for f in anim.frames)
    end = float(path.time[-1])
    seen = []
    for i, frame in enumerate(anim.frames):
        t = end * i / (n - 1)
        # where the robot must be, by linear interpolation in time of the path's poses
        x, y = np.interp(t, path.time, path.x), np.interp(t, path.time, path.y)
        cx, cy, count = _centre(frame, PALETTE[0])
        assert count > 10, i
        assert abs(cx - (x + 0.5) * k) < 1.0 and abs(cy - (y + 0.5) * k) < 1.0, (i, t)
        seen.append((cx, cy))
    assert np.hypot(*np.subtract(seen[0], seen[-1])) > 20 * k   # it went somewhere
    assert anim.durations == [80] * (n - 1) + [80 + 1200]   # 12 fps, to 1/100 s


def test_a_shaped_robot_is_its_footprint_and_a_disc_robot_its_disc(room):
    x = np.linspace(5.0, 30.0, 6)
    y = np.full(6, 5.0)
    t = np.linspace(0.0, 10.0, 6)
    cart = Trace("cart", x, y, theta=np.zeros(6), shape=Shape("rectangle", 6, 2), time=t)
    anim = render_animation(room, [cart], scale=4, frames=3, crop=False, legend="none",
                            layers="map,paths")
    px = np.asarray(anim.frames[1].convert("RGB"))
    mask = np.all(px == np.array(PALETTE[0], dtype=np.uint8), axis=2)
    ys, xs = np.nonzero(mask)
    # at t = 5 the cart is at x = 17.5 heading along +x: 6 cells long, 2 wide
    assert abs(xs.mean() - 18.0 * 4) < 1.0 and abs(ys.mean() - 5.5 * 4) < 1.0
    assert 5 * 4 <= xs.max() - xs.min() + 1 <= 6 * 4 + 1
    assert ys.max() - ys.min() + 1 <= 2 * 4 + 1
    dot = Trace("dot", x, y, time=t)
    disc = render_animation(room, [dot], scale=4, frames=3, crop=False, legend="none",
                            layers="map,paths", radius=3.0)
    px = np.asarray(disc.frames[1].convert("RGB"))
    ys, xs = np.nonzero(np.all(px == np.array(PALETTE[0], dtype=np.uint8), axis=2))
    assert 5 * 4 <= xs.max() - xs.min() + 1 <= 6 * 4 + 1   # a disc of radius 3 cells


def test_a_trail_fades_behind_the_robot(room, room_paths):
    anim = render_animation(room, room_paths[:1], scale=4, frames=5, crop=False,
                            legend="none", layers="map,paths")
    first, middle = (np.asarray(anim.frames[i].convert("RGB")) for i in (0, 2))
    # tints of the path's colour (mixed with white) that the still picture does not hold
    colours = {tuple(c) for c in middle.reshape(-1, 3).tolist()} - {
        tuple(c) for c in first.reshape(-1, 3).tolist()}
    r, g, b = PALETTE[0]
    tints = [c for c in colours if c[0] >= r and c[1] > g and c[2] > b]
    assert len(tints) >= 3


def test_poses_between_times_turn_the_short_way():
    tr = Trace("t", np.array([0.0, 10.0]), np.array([0.0, 0.0]),
               theta=np.array([170.0, -170.0]), time=np.array([0.0, 2.0]))
    m = _moved(tr, Box(0, 1, 0, 11), 0.0)
    x, y, th = pose_at(m, m.time, 1.0)
    assert (x, y) == (5.0, 0.0) and abs(((th + 180) % 360) - 0) < 1e-9   # through 180
    assert pose_at(m, m.time, -1.0)[0] == 0.0 and pose_at(m, m.time, 9.0)[0] == 10.0


@pytest.mark.parametrize("kw,key", [({"frames": 0}, "frames"), ({"frames": 10_000}, "frames"),
                                    ({"fps": 0}, "fps"), ({"fps": 2.5}, "fps")])
def test_bad_counts_are_refused(room, kw, key):
    with pytest.raises(InputError) as err:
        render_animation(room, [], **kw)
    assert err.value.key == key


def test_gif_scale_aims_at_about_640_pixels():
    assert gif_scale((30, 40)) == 8 and gif_scale((114, 121)) == 5
    assert gif_scale((2000, 1000)) == 1
