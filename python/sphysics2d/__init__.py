"""sphysics2d: a modern port of SPHysics2D v2.2 with a two-phase mu(I) extension.

numpy is the only import-time dependency; the compiled core is loaded on first
use by :mod:`sphysics2d.simulation`, so the case reader and generator work
without it.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
