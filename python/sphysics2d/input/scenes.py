"""Scenes built from Python: the validation problems as :class:`Case` objects,
and a builder of particle lattices for scenes that no case describes.

* :func:`granular_column`: a dry granular column between removable walls on a
  floor (Lajeunesse et al. 2004 collapse), released on both sides or on one.
* :func:`sediment_bed_dam_break`: a saturated sediment bed along a flume under
  a water reservoir held by a gate (Spinewine & Zech 2007).
* :func:`inclined_layer`: a granular layer on a periodic incline, whose steady
  state is Bagnold's profile of mu(I) theory (:func:`bagnold_velocity`).

Each returns a validated :class:`~sphysics2d.input.case.Case`; ``case.to_toml()``
writes it as a case file and ``case.to_simulation()`` runs it.  The initial
density of each phase is the Tait inverse of its hydrostatic pressure (see
:meth:`Case.particles`).  The materials of the two experiments are given as
:class:`~sphysics2d.input.case.Phase` objects below.

:class:`SceneBuilder` is for single-fluid scenes given as particle sets
rather than as a case (the accuracy ladder's tank and channel, tests): blocks
of :func:`lattice` points become boundary or fluid particles of a
:class:`~sphysics2d.simulation.Simulation`::

    b = SceneBuilder(dx=0.0025, rho0=1000.0)
    b.add_boundary(lattice(0, 0.05, -0.005, 0.0, b.dx))
    b.add_fluid(lattice(0, 0.05, b.dx, 0.05, b.dx))
    sim = b.build(h=1.3 * b.dx, b=..., tmax=1.0)

Particles are ordered as SPHysics orders them (fixed boundary, moving
boundary, fluid); the mass is rho0 times the lattice cell area.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping

import numpy as np

from .case import (_ncells, Analysis, Block, Boundary, Case, Gate, Interface, Numerics,
                   Phase, RunSettings)
from ..simulation import Simulation

#: Glass beads of Lajeunesse et al. (2004): d = 1.15 mm, rho_s = 2500 kg/m^3,
#: mu_s = tan 20.9 deg, mu_2 = tan 32.76 deg, I0 = 0.279.  The bulk density
#: takes a solid fraction of 0.62 (random close packing; the paper's phi).
#: eta_max = 5000 Pa s: below yield the material creeps at about mu_s p /
#: eta_max, 0.03 1/s under the 4 cm column (50 Pa s let the plateau of the
#: collapse sink by a quarter); with the implicit viscous step it costs
#: iterations, not time steps.
GLASS_BEADS_LAJEUNESSE = Phase(
    name="glass_beads", kind="granular", rho0=0.62 * 2500.0,
    sound_speed_coefficient=10.0, mu_s=math.tan(math.radians(20.9)),
    mu_2=math.tan(math.radians(32.76)), i0=0.279, grain_d=1.15e-3,
    grain_rho=2500.0, solid_fraction=0.62, eta_max=5000.0)

#: Saturated sand of Spinewine & Zech (2007): d = 1.82 mm, rho_s = 2683
#: kg/m^3, porosity 0.47 so a bulk density of 1892 kg/m^3, mu_s = tan 30.5
#: deg, mu_2 = tan 51.3 deg, I0 = 0.279 (the seed paper's values).
#: eta_max = 5000 Pa s: with 50 the bed below yield crept under the
#: reservoir's stress differences and flowed to the floor within 0.5 s.
SAND_SPINEWINE = Phase(
    name="sand", kind="granular", rho0=1892.0, c0=40.0,
    mu_s=math.tan(math.radians(30.5)), mu_2=math.tan(math.radians(51.3)),
    i0=0.279, grain_d=1.82e-3, grain_rho=2683.0, solid_fraction=0.53,
    eta_max=5000.0)

#: Water with its laminar viscosity; c0 of 40 m/s is > 10 times the
#: fixed-bed Ritter front speed 2 sqrt(g 0.35 m) = 3.7 m/s.
WATER = Phase(name="water", kind="water", rho0=1000.0, c0=40.0,
              viscosity="laminar", nu=1.0e-6)


def _material(value: Phase | Mapping[str, Any] | None, default: Phase,
              kind: str) -> Phase:
    """A copy of ``default`` changed by a mapping, or the given Phase."""
    if value is None:
        return dataclasses.replace(default)
    if isinstance(value, Phase):
        phase = dataclasses.replace(value)
    else:
        phase = dataclasses.replace(default, **dict(value))
    if phase.kind != kind:
        raise ValueError(f"material {phase.name!r} has kind {phase.kind!r}; "
                         f"expected {kind!r}")
    return phase


def _settings(cls, defaults: Mapping[str, Any],
              given: Mapping[str, Any] | None):
    return cls(**{**defaults, **dict(given or {})})


def _gate(x0: float, x1: float, z0: float, z1: float, walls: str | float,
          name: str) -> Gate:
    if walls == "removed" or walls == "instant":
        return Gate(x0=x0, x1=x1, z0=z0, z1=z1, removal="instant", name=name)
    if isinstance(walls, (int, float)) and not isinstance(walls, bool):
        return Gate(x0=x0, x1=x1, z0=z0, z1=z1, removal="lift",
                    lift_speed=float(walls), name=name)
    raise ValueError(f"gate/walls must be 'removed' (instant removal at t = 0) "
                     f"or a lift speed in m/s; got {walls!r}")


def granular_column(L0: float, H0: float, dx: float, *,
                    released: str = "both", walls: str | float = "removed",
                    material: Phase | Mapping[str, Any] | None = None,
                    floor_length: float | None = None,
                    wall_height: float | None = None, layers: int = 3,
                    tmax: float = 1.0, out: float = 0.01,
                    name: str = "granular_column", description: str = "",
                    run: Mapping[str, Any] | None = None,
                    numerics: Mapping[str, Any] | None = None) -> Case:
    """A dry granular column on a floor, held by walls that are removed.

    Parameters
    ----------
    L0, H0 : float
        Column length and height (m).  Released on both sides, L0 is the
        half-width and the column spans ``[-L0, L0]``; released to the right,
        it spans ``[0, L0]`` against a fixed back wall at x = 0.
    dx : float
        Particle spacing (m).
    released : {"both", "right"}
        Which side(s) are held by a removable wall.
    walls : "removed" or float
        "removed": the walls are gone at t = 0 (the run starts without them);
        a number: they are lifted at that speed (m/s) from t = 0.
    material : Phase or mapping, optional
        The granular phase (default :data:`GLASS_BEADS_LAJEUNESSE`); a
        mapping changes keys of the default.
    floor_length : float, optional
        Floor length (default 1.5 times the mu(I)-continuum runout
        ``L0 (1 + 2.2 a)`` on each released side).
    wall_height : float, optional
        Height of the removable (and back) walls (default 1.5 H0).
    layers : int
        Layers of boundary particles in the floor and walls.
    tmax, out : float
        End time and output interval (s).
    name, description : str
        Case name and a line of text.
    run, numerics : mapping, optional
        Further keys of the ``[run]`` and ``[numerics]`` tables.

    Returns
    -------
    Case
    """
    if released not in ("both", "right"):
        raise ValueError(f"released must be 'both' or 'right'; got {released!r}")
    if not (L0 > 0 and H0 > 0 and dx > 0):
        raise ValueError(f"need L0, H0, dx > 0; got {L0}, {H0}, {dx}")
    mat = _material(material, GLASS_BEADS_LAJEUNESSE, "granular")
    a = H0 / L0
    reach = 1.5 * L0 * (1.0 + 2.2 * a)
    wall_height = 1.5 * H0 if wall_height is None else float(wall_height)
    thick = layers * dx
    if released == "both":
        half = 0.5 * floor_length if floor_length is not None else reach
        boundary = Boundary(x0=-half, x1=half, z0=0.0, side_walls="none",
                            layers=layers)
        block = Block(phase=mat.name, x0=-L0, x1=L0, z0=0.0, z1=H0)
        # the gates against the cells the column fills: 2 L0 / dx rounds to
        # whole cells, which may reach past L0 (dx = 6 mm: 24 cells for 23.5)
        edge = 0.5 * _ncells(2 * L0, dx) * dx
        gates = [_gate(-edge - thick, -edge, 0.0, wall_height, walls, "left"),
                 _gate(edge, edge + thick, 0.0, wall_height, walls, "right")]
    else:
        length = floor_length if floor_length is not None else reach
        boundary = Boundary(x0=0.0, x1=length, z0=0.0, height=wall_height,
                            side_walls="left", layers=layers)
        # whole cells from the wall: the column ends at the cell edge nearest
        # L0, and the gate there
        edge = _ncells(L0, dx) * dx
        block = Block(phase=mat.name, x0=0.0, x1=edge, z0=0.0, z1=H0)
        gates = [_gate(edge, edge + thick, 0.0, wall_height, walls, "right")]
    run_t = _settings(RunSettings, dict(name=name, description=description,
                                        tmax=tmax, out=out, dt=1.0e-5,
                                        cfl=0.2, kernel="wendland",
                                        stepping="symplectic"), run)
    num = _settings(Numerics, dict(dx=dx, h_factor=1.3, eps_xsph=0.0), numerics)
    analysis = Analysis(scene="granular_collapse", x_origin=0.0, z_floor=0.0,
                        length=L0, height=H0, released=released,
                        times=[0.02, 0.04, 0.06, 0.08, 0.12])
    return Case(run=run_t, numerics=num, phases=[mat], blocks=[block],
                boundary=boundary, gates=gates, analysis=analysis)


def sediment_bed_dam_break(bed_length: float = 6.0, bed_height: float = 0.12,
                           reservoir_length: float = 3.0,
                           reservoir_depth: float = 0.35, dx: float = 0.005, *,
                           sediment: Phase | Mapping[str, Any] | None = None,
                           water: Phase | Mapping[str, Any] | None = None,
                           gate: str | float = "removed",
                           interface: Interface | None = None,
                           flume_height: float | None = None,
                           downstream_wall: bool = True, layers: int = 3,
                           tmax: float = 1.0, out: float = 0.05,
                           name: str = "dambreak_movable_bed",
                           description: str = "",
                           run: Mapping[str, Any] | None = None,
                           numerics: Mapping[str, Any] | None = None) -> Case:
    """A dam break over a saturated movable bed in a flume.

    The gate stands at x = 0 on the bed.  The bed (the saturated sediment
    phase, at its bulk density) spans the whole flume,
    ``[-reservoir_length, bed_length - reservoir_length] x [0, bed_height]``;
    the water fills ``[-reservoir_length, 0]`` from the bed up to
    ``bed_height + reservoir_depth``.  Downstream the bed is dry on top.

    Parameters
    ----------
    bed_length, bed_height : float
        Sediment bed (m); the flume is as long as the bed.
    reservoir_length, reservoir_depth : float
        Water behind the gate, depth above the bed (m).
    dx : float
        Particle spacing (m).
    sediment, water : Phase or mapping, optional
        The phases (defaults :data:`SAND_SPINEWINE`, :data:`WATER`).
    gate : "removed" or float
        Instant removal at t = 0, or a lift speed (m/s).
    interface : Interface, optional
        Water-sediment coupling (default K = 0.05, Owen and backpressure on).
    flume_height : float, optional
        Height of the flume walls and the gate above the floor (default
        bed height + 1.5 reservoir depth).
    downstream_wall : bool
        Close the flume downstream (else it ends with an open floor).
    layers : int
        Layers of boundary particles.
    tmax, out, name, description, run, numerics
        As for :func:`granular_column`.

    Returns
    -------
    Case
    """
    if not (bed_length > reservoir_length > 0):
        raise ValueError(f"need bed_length > reservoir_length > 0; got "
                         f"{bed_length}, {reservoir_length}")
    if not (bed_height > 0 and reservoir_depth > 0 and dx > 0):
        raise ValueError(f"need bed_height, reservoir_depth, dx > 0; got "
                         f"{bed_height}, {reservoir_depth}, {dx}")
    sed = _material(sediment, SAND_SPINEWINE, "granular")
    wat = _material(water, WATER, "water")
    x0, x1 = -reservoir_length, bed_length - reservoir_length
    top = bed_height + reservoir_depth
    flume_height = (bed_height + 1.5 * reservoir_depth if flume_height is None
                    else float(flume_height))
    if flume_height <= top:
        raise ValueError(f"flume_height {flume_height} must exceed the water "
                         f"surface {top}")
    boundary = Boundary(x0=x0, x1=x1, z0=0.0, height=flume_height,
                        side_walls="both" if downstream_wall else "left",
                        layers=layers)
    blocks = [Block(phase=sed.name, x0=x0, x1=x1, z0=0.0, z1=bed_height),
              Block(phase=wat.name, x0=x0, x1=0.0, z0=bed_height, z1=top)]
    gates = [_gate(0.0, layers * dx, bed_height, flume_height, gate, "gate")]
    run_t = _settings(RunSettings, dict(name=name, description=description,
                                        tmax=tmax, out=out, cfl=0.2,
                                        kernel="wendland",
                                        stepping="symplectic"), run)
    num = _settings(Numerics, dict(dx=dx, h_factor=1.3, eps_xsph=0.5), numerics)
    analysis = Analysis(scene="dam_break", x_origin=0.0, z_floor=0.0,
                        length=reservoir_length, height=reservoir_depth,
                        bed_height=bed_height, times=[0.25, 0.5, 0.75, 1.0])
    return Case(run=run_t, numerics=num, phases=[wat, sed], blocks=blocks,
                boundary=boundary, gates=gates,
                interface=interface or Interface(), analysis=analysis)


def bagnold_velocity(z, H: float, theta_deg: float, material: Phase,
                     g: float = 9.81):
    """Steady velocity of a uniform granular layer of depth H on an incline
    (mu(I) theory, GDR MiDi 2004): the stress ratio is tan(theta) at every
    depth, so I = I0 (tan theta - mu_s) / (mu_2 - tan theta) is uniform and
    du/dz = (I / d) sqrt(rho g cos(theta) (H - z) / rho_s), whence
    u(z) = (2/3) (I / d) sqrt(rho g cos(theta) / rho_s) (H^1.5 - (H - z)^1.5),
    rho the bulk density (rho0), z from the bed.  Zero for tan theta <= mu_s
    (the layer stays at rest); no steady state for tan theta >= mu_2."""
    t = math.tan(math.radians(theta_deg))
    if t >= material.mu_2:
        raise ValueError(f"tan({theta_deg} deg) = {t:.4f} >= mu_2 = "
                         f"{material.mu_2:.4f}: no steady flow")
    z = np.asarray(z, dtype=float)
    if t <= material.mu_s:
        return np.zeros_like(z)
    inertial = material.i0 * (t - material.mu_s) / (material.mu_2 - t)
    scale = (2.0 / 3.0) * inertial / material.grain_d * math.sqrt(
        material.rho0 * g * math.cos(math.radians(theta_deg))
        / material.grain_rho)
    depth = np.clip(H - z, 0.0, None)
    return scale * (H ** 1.5 - depth ** 1.5)


def inclined_layer(theta_deg: float, H: float, dx: float, *, nx: int = 20,
                   material: Phase | Mapping[str, Any] | None = None,
                   c0: float | None = None, layers: int = 3, tmax: float = 1.5,
                   numerics: Mapping[str, Any] | None = None, **options):
    """A granular layer of depth H on a plane inclined at theta, periodic
    along the slope over nx spacings: the Bagnold verification of mu(I).

    The frame is the incline's: x down the slope, z normal to the bed,
    gravity g cos(theta) along -z and g sin(theta) along x (a body force).
    The bed is ``layers`` rows of dynamic boundary particles (no-slip for
    the viscous terms); the layer starts at rest with its hydrostatic
    density.  Returns the :class:`~sphysics2d.simulation.Simulation`; the
    case it was made from is ``sim.case`` (``material``: the granular
    phase, default :data:`GLASS_BEADS_LAJEUNESSE`; ``numerics``: keys of
    ``[numerics]``; ``options``: core options that override the case's).

    ``c0``: the sound speed, by default 50 times the Bagnold surface speed
    (at least 10 sqrt(g H)): the steady profile of a weakly compressible
    layer is slower the larger the Mach number (H = 1 cm, dx = 1 mm: L2
    0.093 at c0 = 10 m/s, 0.103 at 5 m/s, 0.129 at 3 m/s).
    """
    if not (H > 0 and dx > 0 and nx >= 5):
        raise ValueError(f"need H, dx > 0 and nx >= 5; got {H}, {dx}, {nx}")
    mat = _material(material, GLASS_BEADS_LAJEUNESSE, "granular")
    th = math.radians(theta_deg)
    g = 9.81
    length = nx * dx
    if c0 is None:
        surface = float(bagnold_velocity(H, H, theta_deg, mat, g))
        c0 = max(50.0 * surface, 10.0 * math.sqrt(g * H))
    mat = dataclasses.replace(mat, c0=float(c0), sound_speed_coefficient=None)
    run_t = RunSettings(name="inclined_layer", tmax=tmax, out=tmax,
                        gravity=g * math.cos(th), cfl=0.2, kernel="wendland",
                        stepping="symplectic")
    num = _settings(Numerics, dict(dx=dx, h_factor=1.3, eps_xsph=0.0),
                    numerics)
    case = Case(run=run_t, numerics=num, phases=[mat],
                blocks=[Block(phase=mat.name, x0=0.0, x1=length, z0=0.0,
                              z1=H)],
                boundary=Boundary(x0=0.0, x1=length, z0=0.0,
                                  side_walls="none", layers=layers))
    overrides = {"body_force_x": g * math.sin(th), "periodic_x": 1,
                 "period_gap": dx}
    overrides.update(options)
    sim = case.to_simulation(**overrides)
    sim.incline = {"theta_deg": theta_deg, "H": H, "dx": dx, "g": g}
    return sim


def bagnold_error(sim) -> float:
    """L2 error of the fluid velocities of an :func:`inclined_layer` run
    against :func:`bagnold_velocity` at their heights,
    sqrt(mean((u - u_B)^2) / mean(u_B^2))."""
    inc = sim.incline
    fluid = np.asarray(sim.kind) == 2
    z, u = np.asarray(sim.z)[fluid], np.asarray(sim.u)[fluid]
    exact = bagnold_velocity(z, inc["H"], inc["theta_deg"], sim.case.phases[0],
                             inc["g"])
    return math.sqrt(np.mean((u - exact) ** 2) / np.mean(exact ** 2))


# --------------------------------------------------------------------------
# scenes given as particle sets
# --------------------------------------------------------------------------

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
