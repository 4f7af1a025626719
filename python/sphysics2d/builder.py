"""Build scenes from Python: particle blocks, boundaries, options.

A small builder for scenes that are not SPHysics case files (validation
problems, our own cases)::

    b = SceneBuilder(dx=0.0025, rho0=1000.0)
    b.add_boundary(lattice(0, 0.05, -0.005, 0.0, b.dx))
    b.add_fluid(lattice(0, 0.05, b.dx, 0.05, b.dx))
    sim = b.build(h=1.3 * b.dx, b=..., tmax=1.0)

Particles are ordered as SPHysics orders them (fixed boundary, moving
boundary, fluid); the mass is rho0 times the lattice cell area.
"""

from __future__ import annotations

import numpy as np

from .simulation import Simulation


def lattice(x0: float, x1: float, z0: float, z1: float, dx: float,
            dz: float | None = None) -> np.ndarray:
    """Points of a simple cubic lattice with x0 <= x <= x1, z0 <= z <= z1
    (inclusive within dx/1000), as an (n, 2) array, rows of constant z."""
    dz = dx if dz is None else dz
    nx = int(np.floor((x1 - x0) / dx + 1e-3)) + 1
    nz = int(np.floor((z1 - z0) / dz + 1e-3)) + 1
    xs = x0 + dx * np.arange(nx)
    zs = z0 + dz * np.arange(nz)
    zz, xx = np.meshgrid(zs, xs, indexing="ij")
    return np.column_stack([xx.ravel(), zz.ravel()])


class SceneBuilder:
    """Collects particles of a scene, then makes a :class:`Simulation`."""

    def __init__(self, dx: float, rho0: float = 1000.0, dz: float | None = None):
        self.dx = float(dx)
        self.dz = float(dx if dz is None else dz)
        self.rho0 = float(rho0)
        self._fixed: list[np.ndarray] = []
        self._fluid: list[np.ndarray] = []

    def add_boundary(self, points) -> None:
        """Fixed boundary particles at ``points`` (n, 2)."""
        self._fixed.append(np.asarray(points, dtype=float).reshape(-1, 2))

    def add_fluid(self, points) -> None:
        """Fluid particles at rest at ``points`` (n, 2)."""
        self._fluid.append(np.asarray(points, dtype=float).reshape(-1, 2))

    def build(self, *, name: str = "scene", hydrostatic_depth: float | None = None,
              **options) -> Simulation:
        """The Simulation of the collected particles.

        ``hydrostatic_depth``: if given, the fluid starts with the Tait
        density of the hydrostatic pressure rho0 g (depth - z) (needs the
        options ``b`` and ``gravity``); otherwise at rho0.
        """
        fixed = np.vstack(self._fixed) if self._fixed else np.zeros((0, 2))
        fluid = np.vstack(self._fluid) if self._fluid else np.zeros((0, 2))
        pts = np.vstack([fixed, fluid])
        n, nb = len(pts), len(fixed)
        rho = np.full(n, self.rho0)
        if hydrostatic_depth is not None:
            # fluid and (dynamic) wall particles start at the hydrostatic
            # density of their depth, so that the walls hold the fluid from
            # the first step instead of letting it fall in
            g = float(options.get("gravity", 9.81))
            b = float(options["b"])
            gamma = float(options.get("gamma", 7.0))
            p = self.rho0 * g * np.maximum(hydrostatic_depth - pts[:, 1], 0.0)
            rho = self.rho0 * (1 + p / b) ** (1 / gamma)
        particles = {"x": pts[:, 0], "z": pts[:, 1], "u": np.zeros(n),
                     "w": np.zeros(n), "rho": rho,
                     "mass": np.full(n, self.rho0 * self.dx * self.dz)}
        return Simulation(particles, nb=nb, nbf=nb, options=options, name=name)
