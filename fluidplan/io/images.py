"""Images written atomically (PNG, GIF, SVG), with fixed options: same pixels, same bytes."""

from __future__ import annotations

from .atomic import atomic_write

__all__ = ["save_png", "save_gif", "save_svg"]


def save_png(image, target) -> None:
    """Write a Pillow ``image`` to ``target`` as PNG, atomically.

    The file appears complete or not at all (:func:`~fluidplan.io.atomic.atomic_write`:
    a temporary file beside ``target``, renamed into place), and the encoder's
    options are fixed (no optimisation pass, zlib level 6), so the same image
    always gives the same bytes.  A ``target`` that is a directory is an
    :class:`~fluidplan.errors.InputError`.
    """
    with atomic_write(target, "wb") as fh:
        image.save(fh, format="PNG", optimize=False, compress_level=6)


def save_gif(frames, durations, target) -> None:
    """Write palette ``frames`` (one shared palette) as a looping GIF animation, atomically.

    ``durations`` are each frame's display time in ms.  Pillow stores each frame
    after the first as the rectangle that changed, so a still background costs
    its bytes once.  Nothing is written when encoding fails.
    """
    with atomic_write(target, "wb") as fh:
        frames[0].save(fh, format="GIF", save_all=True, append_images=list(frames[1:]),
                       duration=list(durations), loop=0, optimize=False, disposal=1)


def save_svg(text: str, target) -> None:
    """Write an SVG document (UTF-8), atomically."""
    with atomic_write(target, "wb") as fh:
        fh.write(text.encode("utf-8"))
