"""PNG writing (fluidplan.io.images): fixed bytes, atomic replacement, clear refusals."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from fluidplan.errors import InputError
from fluidplan.io.atomic import live_temporaries, output_batch
from fluidplan.io.images import save_png


def _picture() -> Image.Image:
    rng = np.random.default_rng(3)
    return Image.fromarray(rng.integers(0, 256, (30, 40, 3), dtype=np.uint8), "RGB")


class _HalfWritten:
    """An image whose encoder dies halfway: some PNG bytes, then an error."""

    def save(self, fh, **options):
        fh.write(b"\x89PNG\r\n\x1a\n half a picture")
        raise RuntimeError("the encoder died")


def test_the_same_image_gives_the_same_bytes(tmp_path):
    for name in ("1.png", "2.png"):
        save_png(_picture(), tmp_path / name)
    a, b = (tmp_path / "1.png").read_bytes(), (tmp_path / "2.png").read_bytes()
    assert a == b
    assert a[:8] == b"\x89PNG\r\n\x1a\n"
    with Image.open(io.BytesIO(a)) as back:
        assert back.size == (40, 30)
        assert np.array_equal(np.asarray(back), np.asarray(_picture()))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["1.png", "2.png"]  # no temporaries


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "o.png"
    save_png(_picture(), target)
    old = target.read_bytes()
    with pytest.raises(RuntimeError, match="encoder died"):
        save_png(_HalfWritten(), target)
    assert target.read_bytes() == old
    assert [p.name for p in tmp_path.iterdir()] == ["o.png"]
    assert live_temporaries() == set()


def test_a_failed_first_write_leaves_no_file_and_no_folder(tmp_path):
    with pytest.raises(RuntimeError):
        save_png(_HalfWritten(), tmp_path / "new" / "deeper" / "o.png")
    assert list(tmp_path.iterdir()) == []          # the folders it made are gone too
    (tmp_path / "old").mkdir()
    with pytest.raises(RuntimeError):
        save_png(_HalfWritten(), tmp_path / "old" / "new" / "o.png")
    assert [p.name for p in tmp_path.iterdir()] == ["old"]   # a folder it found stays
    assert list((tmp_path / "old").iterdir()) == []


def test_inside_a_batch_the_png_appears_only_when_the_batch_commits(tmp_path):
    target = tmp_path / "o.png"
    with output_batch():
        save_png(_picture(), target)
        assert not target.exists() and len(live_temporaries()) == 1
    assert target.exists() and live_temporaries() == set()
    with pytest.raises(KeyError), output_batch():
        save_png(Image.new("RGB", (2, 2)), target)
        raise KeyError("a later step failed")
    with Image.open(target) as kept:
        assert kept.size == (40, 30)  # the first picture, untouched
    assert [p.name for p in tmp_path.iterdir()] == ["o.png"]


def test_save_png_refuses_a_directory(tmp_path):
    with pytest.raises(InputError, match="directory"):
        save_png(_picture(), tmp_path)
