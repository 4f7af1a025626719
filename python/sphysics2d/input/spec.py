"""What a case gives the solver, whichever format it was written in.

An original SPHysics2D case file (:func:`~sphysics2d.input.sphysics_bridge.case_file_spec`:
read, generated as SPHYSICSgen_2D does, rounded as the original solver reads
it back) and a TOML case (:meth:`~sphysics2d.input.case.Case.to_spec`) both
become a :class:`CaseSpec`: the particles, the core options, the moving
parts (gates, paddles, wedges, floating bodies), the phases, and what the
writers need to know of where it came from.
:meth:`Simulation.from_case <sphysics2d.simulation.Simulation.from_case>`
makes the run of one.

* :class:`GateSpec`: a gate, moving boundary particles released at a time
  with a velocity (SPHysics2D's gates, the lifted gates of a TOML case).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np


@dataclass(frozen=True)
class GateSpec:
    """A gate: moving boundary particles first..last (1-based, inclusive)
    released at time t0 with velocity (vx, vz)."""

    first: int
    last: int
    vx: float
    vz: float
    t0: float = 0.0


@dataclass
class CaseSpec:
    """A scene ready for the solver.

    The fields up to ``floating_bodies`` are the arguments of
    :class:`~sphysics2d.simulation.Simulation` (its docstring says what each
    holds); the rest say where the scene came from.
    """

    #: arrays ``x z u w rho mass`` (and ``p``, ``te``), fixed boundary
    #: particles first, then moving boundary particles, then fluid
    particles: Mapping[str, np.ndarray]
    #: boundary particles, and of these the fixed ones
    nb: int
    nbf: int
    #: core options by name
    options: dict[str, float | int]
    gates: Sequence[GateSpec] = ()
    #: a label for the outputs
    name: str = "case"
    #: for repulsive boundaries, each boundary particle's neighbours along
    #: its wall (1-based indices)
    wall_links: tuple[np.ndarray, np.ndarray] | None = None
    #: multi-phase scenes: each particle's phase (0 boundary, 1.. fluid) and
    #: each phase's options
    phase: np.ndarray | None = None
    phase_options: Mapping[int, Mapping[str, float | int]] | None = None
    #: the pore water pressure added to each particle's EOS
    backpressure: np.ndarray | None = None
    paddles: Sequence[Mapping[str, Any]] = ()
    wedges: Sequence[Mapping[str, Any]] = ()
    floating_bodies: Sequence[Mapping[str, Any]] = ()
    #: the generator's output, for a case file (the original's writers
    #: reproduce its files from it)
    generated: Any = None
    #: the case file the scene was read from, if any
    source: Path | None = None
    #: what the run's HDF5 file records of the case (a TOML case's
    #: :meth:`~sphysics2d.input.case.Case.summary`)
    summary: dict = field(default_factory=dict)

    def simulation_arguments(self) -> dict[str, Any]:
        """The keyword arguments of :class:`~sphysics2d.simulation.Simulation`."""
        args = {"particles": self.particles, "nb": self.nb, "nbf": self.nbf,
                "options": self.options, "gates": self.gates,
                "name": self.name, "generated": self.generated,
                "wall_links": self.wall_links, "paddles": self.paddles,
                "wedges": self.wedges,
                "floating_bodies": self.floating_bodies}
        if self.phase is not None:
            args["phase"] = self.phase
            args["phase_options"] = self.phase_options
        if self.backpressure is not None:
            args["backpressure"] = self.backpressure
        return args
