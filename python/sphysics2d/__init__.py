"""sphysics2d: a modern port of SPHysics2D v2.2 with a two-phase mu(I) extension.

numpy is the only import-time dependency; the compiled core is loaded on first
use by :mod:`sphysics2d.simulation`, so the case reader and generator work
without it.  ``sphysics2d.load(RUN)`` opens a run (ours or the original's)
as an xarray Dataset.
"""

__version__ = "0.1.0"

from .io.dataset import load  # noqa: E402  (numpy only; xarray when called)

__all__ = ["__version__", "load"]
