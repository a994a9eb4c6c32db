"""Bitmap collision detection for a rotating line robot (seed §7, Eq. 28-38).

Two modules: :mod:`.paper` is the paper's technique step by step (the
reproduction, with the numbered reading notes of the text), and
:mod:`.rotation` builds from those steps, measured on cells, the planner's
entry point :func:`rotation_bounds`.  Conventions and design: ``docs/bitmap.md``.
"""

from .rotation import RotationBounds, rotation_bounds

__all__ = ["RotationBounds", "rotation_bounds"]
