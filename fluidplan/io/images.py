"""PNG images written atomically, with fixed options: the same pixels give the same bytes."""

from __future__ import annotations

from .atomic import atomic_write

__all__ = ["save_png"]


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
