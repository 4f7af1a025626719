"""What a case gives the solver: the pieces of a scene that the case readers
make and :class:`~sphysics2d.simulation.Simulation` takes.

* :class:`GateSpec`: a gate, moving boundary particles released at a time
  with a velocity (SPHysics2D's gates, the lifted gates of a TOML case).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class GateSpec:
    """A gate: moving boundary particles first..last (1-based, inclusive)
    released at time t0 with velocity (vx, vz)."""

    first: int
    last: int
    vx: float
    vz: float
    t0: float = 0.0
