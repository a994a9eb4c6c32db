"""render_overlay as a whole: sizes and scales, the layer list, counts, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from fluidplan.core.shapes import Shape
from fluidplan.errors import InputError
from fluidplan.io.traces import Trace
from fluidplan.overlay import (
    DEFAULT_LAYERS,
    LAYERS,
    auto_scale,
    parse_layers,
    render_overlay,
)
from tests.overlay.helpers import draw, px, ramp

# -- size and scale ---------------------------------------------------------------------


@pytest.mark.parametrize("legend", ["auto", "inside", "none"])
def test_scale_3_gives_exactly_3w_by_3h(room, room_paths, legend):
    drawn = render_overlay(room, room_paths, scale=3, legend=legend)
    img = drawn.image
    assert img.mode == "RGB"
    # the legend does not fit in a 120 x 90 image: it goes in a strip below the map
    assert drawn.legend == ("none" if legend == "none" else "below")
    assert img.width == 3 * 40 and img.height >= 3 * 30
    if legend == "none":
        assert img.size == (3 * 40, 3 * 30)
    else:
        assert np.array_equal(px(img)[:90], px(draw(room, room_paths, scale=3, legend="none")))


@pytest.mark.parametrize("k", [1, 2, 5])
def test_every_layer_alone_keeps_the_size(room, room_paths, k):
    for layer in LAYERS:
        assert draw(room, room_paths, scale=k, layers=[layer],
                    legend="none").size == (40 * k, 30 * k)


def test_auto_scale_aims_at_about_1000_pixels():
    assert auto_scale((30, 40)) == 8
    assert auto_scale((200, 100)) == 5
    assert auto_scale((2048, 2048)) == 1
    assert auto_scale((1, 1)) == 8


def test_default_render_uses_auto_scale(room):
    assert draw(room).size == (40 * 8, 30 * 8)


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "3"])
def test_bad_scale_is_an_input_error(room, bad):
    with pytest.raises(InputError, match="^scale: must be a whole number") as err:
        draw(room, scale=bad)
    assert err.value.key == "scale"


def test_an_absurd_image_is_refused_before_allocating(room):
    with pytest.raises(InputError, match="more than 268,435,456 pixels; use a smaller scale"):
        draw(room, scale=100_000)


# -- layers -----------------------------------------------------------------------------

def test_parse_layers_orders_and_validates():
    assert parse_layers("paths, map") == ("map", "paths")
    assert parse_layers(["robots", "MAP"]) == ("map", "robots")
    assert parse_layers("all") == LAYERS
    assert parse_layers(None) == DEFAULT_LAYERS
    with pytest.raises(InputError, match="unknown layer 'flows'"):
        parse_layers("map,flows")
    with pytest.raises(InputError, match="^layers: no layer given"):
        parse_layers(" , ")


def test_layers_are_drawn_in_their_order_whatever_the_order_asked(room, room_paths):
    a = draw(room, room_paths, scale=2, layers="paths,contours,map")
    b = draw(room, room_paths, scale=2, layers=["map", "contours", "paths"])
    assert np.array_equal(px(a), px(b))


# -- what was drawn ---------------------------------------------------------------------

def test_the_result_says_what_was_drawn(room, room_paths):
    drawn = render_overlay(room, room_paths, scale=2, layers="paths,map,flow", legend="none")
    assert drawn.image.size == (80, 60)
    assert drawn.scale == 2 and drawn.layers == ("map", "flow", "paths")
    assert drawn.color_scale is None and drawn.arrows > 0 and drawn.footprints == 0
    drawn = render_overlay(room, room_paths, layers="potential", color_scale="rank")
    assert drawn.scale == 8 and drawn.color_scale == "rank" and drawn.arrows == 0


def test_no_library_message_names_a_command_line_flag(room):
    for kw in ({"scale": 0}, {"scale": 100_000}, {"layers": "heat"}, {"layers": ","},
               {"legend": "left"}, {"color_scale": "cubic", "layers": "potential"}):
        with pytest.raises(InputError) as err:
            draw(room, **kw)
        assert err.value.key == next(iter(kw)) and "--" not in str(err.value), kw


def test_arrow_and_footprint_counts_are_bounded_on_large_maps():
    pot = ramp(600, 600, wall=False)
    x = np.linspace(5, 590, 400)
    traces = [Trace(f"t{i}", x, np.full_like(x, 5.0 + i), shape=Shape("rectangle", 3, 2))
              for i in range(300)]
    drawn = render_overlay(pot, traces, scale=1)
    assert drawn.image.size == (600, 600)
    assert 0 < drawn.arrows <= 6000
    assert 0 < drawn.footprints <= 4000 + 2 * len(traces)


# -- determinism ------------------------------------------------------------------------

def test_two_identical_calls_give_identical_pixels(room, room_paths):
    shaped = [Trace(p.name, p.x, p.y, theta=p.theta, shape=Shape("rectangle", 4, 2))
              for p in room_paths]
    a, b = (draw(room, shaped, scale=3) for _ in range(2))
    assert a.size[0] == 120 and a.size[1] >= 90
    assert a.tobytes() == b.tobytes()
