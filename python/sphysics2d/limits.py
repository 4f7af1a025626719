"""How large a scene may be before anything is allocated for it.

A typing slip in a spacing (``dx = 2e-5`` for ``2e-3``) asks for a hundred
million particles.  The case readers count the particles a scene would make
from its geometry alone and refuse it here, with the count and the memory it
would take, before numpy or the core allocates anything.  The limit is raised
with ``sphysics2d run --max-particles N`` or, from Python, with
:func:`particle_limit`.
"""

from __future__ import annotations

import contextlib
import math
from typing import Iterator

#: Particles a scene may have unless the user allows more: a few GiB of
#: memory at :data:`BYTES_PER_PARTICLE`, and several days of run time.
DEFAULT_MAX_PARTICLES = 2_000_000

#: Memory a particle takes through a run, all copies together: the
#: generator's arrays, the core's state, rates, sorted copies and neighbour
#: lists (about 200 bytes a particle in the core for a water scene, more
#: with the optional physics), the Python side's copies and the outputs'
#: buffers.  An upper estimate, for the message.
BYTES_PER_PARTICLE = 1500

_limit = DEFAULT_MAX_PARTICLES


def max_particles() -> int:
    """The largest particle count a scene may have now."""
    return _limit


@contextlib.contextmanager
def particle_limit(n: int) -> Iterator[None]:
    """Allow scenes of up to ``n`` particles inside the ``with`` block."""
    global _limit
    if not (isinstance(n, int) and n >= 1):
        raise ValueError(f"--max-particles {n!r}: must be a whole number >= 1")
    old, _limit = _limit, n
    try:
        yield
    finally:
        _limit = old


def memory_text(n: float) -> str:
    """The memory ``n`` particles take, in words."""
    nbytes = n * BYTES_PER_PARTICLE
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if nbytes >= size:
            return f"{nbytes / size:.3g} {unit}"
    return f"{nbytes / 1024:.3g} KiB"


def check_particle_count(n: float, where: str) -> None:
    """Refuse a scene of ``n`` particles (an estimate is fine; ``inf`` and
    NaN are refused too) when it exceeds the limit.  ``where`` names what
    set the count: a file and line, a key, a value."""
    if not (math.isfinite(n) and n <= _limit):
        count = f"{n:.3g}" if not math.isfinite(n) or n >= 1e15 else f"{int(n):,}"
        raise ValueError(
            f"{where}: the scene would have {count} particles (about "
            f"{memory_text(n) if math.isfinite(n) else 'unbounded memory'}), "
            f"more than the {_limit:,} allowed; check the spacing and the "
            f"sizes, or allow it with --max-particles")
