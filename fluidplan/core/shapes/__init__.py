"""Shaped robots that rotate (seed §7): footprint, configuration space, 3-DOF motion.

``shape``      the body-frame footprint (:class:`Shape`).
``footprint``  a footprint placed at poses on the lattice; exact clearance.
``cspace``     the configuration space of a shape on a grid: where it fits.
``follow``     the seed's follow of the global path, turns bounded by the bitmap method.
``search``     the (x, y, θ) lattice search where the follow fails.

The package face exports only :class:`Shape`, so that ``core.problem`` can
name it without importing the planners above it.
"""

from .shape import Shape

__all__ = ["Shape"]
