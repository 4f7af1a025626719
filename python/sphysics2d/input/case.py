"""Our own case format: multi-phase scenes in TOML, as a plain :class:`Case`.

A case is a few tables (see ``cases/README_toml.md`` for the whole format)::

    [run]        name, tmax, out, dt, cfl, kernel, stepping, gravity, ...
    [numerics]   dx, h_factor or h, eps_xsph, density_filter, ndt_dbc, ...
    [[phase]]    name, kind = "water" | "granular", rho0, c0 or
                 sound_speed_coefficient, gamma; nu / alpha for water;
                 mu_s, mu_2, i0, grain_d, grain_rho, alpha_r, eta_max
    [[block]]    phase, x0, x1, z0, z1: a rectangle of that phase on a lattice
    [boundary]   the floor (and side walls) of dynamic boundary particles
    [[wall]]     extra fixed rectangles of boundary particles
    [[gate]]     removable rectangles: lifted at a speed from t0, or removed
                 instantly at t = 0
    [interface]  k (Grenier), owen, backpressure: water-sediment coupling
    [analysis]   what the run is compared with (scene kind, lengths, times)

:func:`load_case` reads and validates a file; every error names the file,
the table, the key and the value.  Unknown keys are errors.  The same
dataclasses are built from Python by :mod:`sphysics2d.input.scenes`, and
:meth:`Case.to_toml` writes a case back, so a scene built in Python is a file
too.  :meth:`Case.to_simulation` makes the particles (hydrostatic initial
density per phase) and the :class:`~sphysics2d.simulation.Simulation`.

Particle lattice (the same convention for every rectangle): a rectangle
``[x0, x1] x [z0, z1]`` is cut into square cells of side dx, one particle at
each cell centre.  Rows start at ``z0 + dx/2`` so that stacked blocks tile
(water on a bed); the columns are centred in ``[x0, x1]`` so that a column
released on both sides stays symmetric.  When a side is not a multiple of dx
the number of cells is rounded to the nearest integer (half up).  Boundary particles
lie in cells behind the wall surface, so the first fluid row is dx from the
first boundary row.
"""

from __future__ import annotations

import copy
import dataclasses
import inspect
import math
import os
import re
import stat
import sys
import tomllib
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from ..limits import check_particle_count, max_particles
from .spec import CaseSpec, GateSpec

#: Phase labels per particle, as the two-phase core takes them.
PHASE_BOUNDARY, PHASE_WATER, PHASE_SEDIMENT = 0, 1, 2
#: Particle kinds, as :attr:`Simulation.kind` (fixed, moving boundary, fluid).
KIND_FIXED, KIND_MOVING, KIND_FLUID = 0, 1, 2

KERNELS = {"gaussian": 1, "quadratic": 2, "cubic": 3, "wendland": 5}
STEPPING = {"predictor_corrector": 1, "symplectic": 3}
DENSITY_FILTERS = {"none": 0, "shepard": 1, "mls": 2}
POSITION_PRECISION = {"single": 1, "double": 2}
#: [numerics] precision: the core's arithmetic (option precision)
PRECISION = {"single": 1, "double": 2}
#: [numerics] boundary_condition: the core's mdbc option (0: dynamic boundaries)
BOUNDARY_CONDITIONS = {"dynamic": 0, "mdbc": 1, "mdbc_slip": 2}
WATER_VISCOSITY = {"artificial": 1, "laminar": 2, "sps": 3}
VISCOSITY_GRANULAR = 4
BC_DYNAMIC = 2


class CaseError(ValueError):
    """A case that cannot be read or is not valid; the message says where."""


# ---------------------------------------------------------------- key specs
#: Coordinates and lengths (m).  A thousand kilometres is far beyond any
#: flume or tank, and keeps the cell counts x / dx, the box with its wall
#: layers and the hydrostatic pressure finite (x1 = 1e30 reached numpy).
MAX_LENGTH = 1.0e6
#: Times (s): a million seconds of physical time is more steps than any run
#: can take at an SPH time step.
MAX_TIME = 1.0e6
#: Densities (kg/m^3): four times that of osmium, the densest material.
MAX_DENSITY = 1.0e5
#: Speeds (m/s): sound speed and gate speeds; the time step is about h / c0.
MAX_SPEED = 1.0e5
#: Tables of one kind (blocks, walls, gates; snapshot times): the overlap
#: check compares every pair of rectangles, and a scene is a few of them.
MAX_ITEMS = 1000
#: Characters of a text key (names, descriptions: one line of a label).
MAX_TEXT = 1000
#: Integers the core takes (Fortran default integers).
MAX_INT = 2**31 - 1


def _shown(value: Any, limit: int = 80) -> str:
    """``repr(value)`` for a message, shortened when it is long."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


class _Invalid(CaseError):
    """A bad value of one key, before the table it sits in is known."""

    def __init__(self, key: str, value: Any, reason: str):
        self.key, self.value, self.reason = key, value, reason
        super().__init__(f"key {key!r} = {_shown(value)}: {reason}")


def _range(lo: float | None = None, hi: float | None = None, *,
           lo_open: bool = False, hi_open: bool = False, why: str = ""):
    """A check of ``lo <= v <= hi`` (strict on an open end) that names the
    bound a value breaks; ``why`` says what the bounds are about."""
    note = f" ({why})" if why else ""

    def check(v) -> str | None:
        if lo is not None and not (v > lo if lo_open else v >= lo):
            # "> 0" alone: that a length is positive needs no note
            return (f"must be {'>' if lo_open else '>='} {lo:g}"
                    + (note if lo != 0 else ""))
        if hi is not None and not (v < hi if hi_open else v <= hi):
            return f"must be {'<' if hi_open else '<='} {hi:g}{note}"
        return None
    return check


_at_least_one = _range(1)
_fraction = _range(0, 1)
_coordinate = _range(-MAX_LENGTH, MAX_LENGTH, why="a coordinate in metres")
_length = _range(0, MAX_LENGTH, lo_open=True, why="a length in metres")
_depth = _range(0, MAX_LENGTH, why="a length in metres")
_time = _range(0, MAX_TIME, lo_open=True, why="seconds of physical time")
_time_or_zero = _range(0, MAX_TIME, why="seconds of physical time")
_density_bounds = _range(0, MAX_DENSITY, lo_open=True, why="kg/m^3")
_speed = _range(0, MAX_SPEED, lo_open=True, why="m/s")
_friction = _range(0, 10, why="a friction coefficient, tan 84 deg")
#: h / dx: the neighbours of a particle grow as (h / dx)^2, about 200 at 4
MAX_H_FACTOR = 4.0
_H_WHY = "h / dx; a particle has some 200 neighbours at 4"


def _density(v) -> str | None:
    # a thousandth of the density of air: below it rho0 dx^2, the mass of a
    # particle, underflows
    if 0 < v < 1.0e-3:
        return "must be >= 0.001 (kg/m^3)"
    return _density_bounds(v)


def _ssor_factor(v) -> str | None:
    return None if 0 < v < 2 else "must be in (0, 2)"


def _tait_exponent(v) -> str | None:
    # (the core's density diffusion takes rho^(gamma - 2) by the bits of
    # an exponent below 64)
    if not 0 < v < 60:
        return "must be in (0, 60)"
    # below 1 the pressure hardly follows the density (gamma = 1e-300 gives
    # a fluid without pressure)
    return None if v >= 1 else "must be >= 1"


def _snapshot_times(v: list) -> str | None:
    if len(v) > MAX_ITEMS:
        return f"has {len(v)} times, more than {MAX_ITEMS}"
    for t in v:
        if not 0 <= t <= MAX_TIME:
            return f"has {t!r}: each time must be in [0, {MAX_TIME:g}] s"
    return None


def _key(default: Any = MISSING, kind: type = float,
         check: Callable[[Any], str | None] | None = None,
         choices: Mapping | tuple | None = None, optional: bool = False):
    """A dataclass field that is also a TOML key.

    ``kind`` is the Python type of the value (int is accepted for float),
    ``check`` returns a reason when the value is bad, ``choices`` lists the
    allowed strings, ``optional`` allows None (key absent, no default).
    """
    meta = {"kind": kind, "check": check, "choices": choices,
            "optional": optional}
    if isinstance(default, list):
        return field(default_factory=lambda d=default: list(d), metadata=meta)
    return field(default=default, metadata=meta)


def _real(name: str, value: Any, raw: Any) -> float:
    """A TOML number as a finite float (an integer of 400 digits overflows)."""
    try:
        value = float(value)
    except OverflowError:
        raise _Invalid(name, raw, "overflows a double") from None
    if not math.isfinite(value):
        raise _Invalid(name, raw, "must be finite")
    return value


def _coerce(name: str, value: Any, meta: Mapping) -> Any:
    """The value of key ``name`` converted to its type, or :class:`_Invalid`."""
    if value is None:
        if meta["optional"]:
            return None
        raise _Invalid(name, value, "is required")
    raw = value  # reported as written
    kind = meta["kind"]
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise _Invalid(name, value, "must be a number")
        value = _real(name, value, raw)
    elif kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _Invalid(name, value, "must be an integer")
        if abs(value) > MAX_INT:
            raise _Invalid(name, value, f"must be <= {MAX_INT} in size")
    elif kind is bool:
        if not isinstance(value, bool):
            raise _Invalid(name, value, "must be true or false")
    elif kind is str:
        if not isinstance(value, str):
            raise _Invalid(name, value, "must be a string")
        if len(value) > MAX_TEXT:
            raise _Invalid(name, value, f"has {len(value)} characters, more "
                           f"than {MAX_TEXT}")
        # labels are one line: they go into logs, HDF5 attributes and the
        # comment line to_toml writes
        if any(ord(c) < 32 or ord(c) == 127 for c in value):
            raise _Invalid(name, value, "must not hold control characters "
                           "(newlines, tabs, NUL)")
    elif kind is list:
        if (not isinstance(value, (list, tuple))
                or any(isinstance(v, bool) or not isinstance(v, (int, float))
                       for v in value)):
            raise _Invalid(name, value, "must be a list of numbers")
        value = [_real(name, v, raw) for v in value]
    choices = meta["choices"]
    if choices is not None and isinstance(value, str) and value not in choices:
        raise _Invalid(name, value, "must be one of "
                       + ", ".join(repr(c) for c in choices))
    check = meta["check"]
    if check is not None and not isinstance(value, str):
        reason = check(value)
        if reason:
            raise _Invalid(name, raw, reason)
    return value


class _Table:
    """Key checking shared by the tables of a case."""

    #: The TOML name of the table, e.g. "[run]" or "[[phase]]".
    TABLE = ""

    def __post_init__(self):
        for f in fields(self):
            if "kind" in f.metadata:
                setattr(self, f.name, _coerce(f.name, getattr(self, f.name),
                                              f.metadata))
        self._validate()

    def _validate(self) -> None:
        """Checks between keys of the table (override)."""

    @classmethod
    def keys(cls) -> list[str]:
        return [f.name for f in fields(cls) if "kind" in f.metadata]

    def to_dict(self) -> dict:
        """The keys that differ from their defaults (None left out)."""
        out = {}
        for f in fields(self):
            if "kind" not in f.metadata:
                continue
            value = getattr(self, f.name)
            if value is None:
                continue
            default = (f.default if f.default is not MISSING else
                       f.default_factory() if f.default_factory is not MISSING
                       else MISSING)
            if default is MISSING or value != default:
                out[f.name] = value
        return out


# ---------------------------------------------------------------- tables
@dataclass(kw_only=True)
class RunSettings(_Table):
    """``[run]``: what is run and for how long."""

    TABLE = "[run]"
    name: str = _key("case", str)
    description: str = _key("", str)
    tmax: float = _key(MISSING, float, _time)
    out: float = _key(MISSING, float, _time)
    #: first (or, with variable_dt = false, fixed) time step; default
    #: 0.1 h / c0 of the fastest phase
    dt: float | None = _key(None, float, _time, optional=True)
    #: Courant number: above 1 a sound wave crosses more than h in a step
    cfl: float = _key(0.2, float, _range(0, 1, lo_open=True))
    kernel: str = _key("wendland", str, choices=tuple(KERNELS))
    stepping: str = _key("symplectic", str, choices=tuple(STEPPING))
    variable_dt: bool = _key(True, bool)
    gravity: float = _key(9.81, float, _range(0, 1.0e4,
                                              why="m/s^2, a thousand g"))
    #: "yes": continue exactly from the checkpoint in the output folder
    #: (``sphysics2d run --restart``); "auto": if there is one
    restart: str = _key("no", str, choices=("no", "yes", "auto"))

    def _validate(self) -> None:
        # a first step past the end is a run of one step to t = dt
        if self.dt is not None and self.dt > self.tmax:
            raise _Invalid("dt", self.dt, f"must be <= tmax = {self.tmax!r}")


@dataclass(kw_only=True)
class Numerics(_Table):
    """``[numerics]``: resolution and the numerical options of the solver."""

    TABLE = "[numerics]"
    dx: float = _key(MISSING, float, _length)
    #: h = h_factor dx unless h is given
    h_factor: float = _key(1.3, float, _range(0, MAX_H_FACTOR, lo_open=True,
                                             why=_H_WHY))
    h: float | None = _key(None, float, _length, optional=True)
    #: XSPH epsilon: the velocity moves towards the neighbours' mean, at
    #: most all the way
    eps_xsph: float = _key(0.5, float, _fraction)
    density_filter: str = _key("none", str, choices=tuple(DENSITY_FILTERS))
    ndt_filter: int = _key(30, int, _at_least_one)
    #: "dynamic": wall particles with their own density (SPHysics' DBC);
    #: "mdbc": modified dynamic boundaries, the walls' density from their
    #: ghost in the fluid and a no-slip wall; "mdbc_slip": the same with a
    #: free-slip wall (docs/model.md, "Boundaries")
    boundary_condition: str = _key("dynamic", str,
                                   choices=tuple(BOUNDARY_CONDITIONS))
    ndt_dbc: int = _key(1, int, _at_least_one)
    #: viscous time-step factor (explicit diffusion is stable below ~0.25)
    c_nu: float = _key(0.125, float, _range(0, 1, lo_open=True))
    position_precision: str = _key("double", str,
                                   choices=tuple(POSITION_PRECISION))
    #: the core's arithmetic: "double", or "single" for water cases (the
    #: core built in single precision; docs/performance.md)
    precision: str = _key("double", str, choices=tuple(PRECISION))
    #: run guards: the density stays in (rho_min_ratio, rho_max_ratio) rho0,
    #: at most max_lost_fraction of the fluid leaves, dt stays >= dt_min
    rho_min_ratio: float = _key(0.5, float, _range(0, 1, hi_open=True))
    rho_max_ratio: float = _key(2.0, float, _range(1, 1.0e6, lo_open=True))
    max_lost_fraction: float = _key(0.1, float, _fraction)
    dt_min: float = _key(0.0, float, _time_or_zero)
    # -- a granular phase, alone or with water (mu(I)); README "Two-phase
    #    model and granular rheology" says why each is on by default --
    #: delta-SPH density diffusion coefficient with its hydrostatic
    #: correction (default 0.1 in a granular or two-phase case, between
    #: particles of one phase; 0 in a water case)
    density_diffusion: float | None = _key(None, float, _fraction,
                                           optional=True)
    #: the granular viscous term implicit in the velocity, so that eta_max
    #: does not set the time step (default true in a granular or two-phase
    #: case with symplectic stepping; not available in a water-only case)
    implicit_viscosity: bool | None = _key(None, bool, optional=True)
    #: relative residual of that solve, in the norm of its preconditioner
    #: (the collapse's velocities within 6e-9 m/s of a converged solve;
    #: its runout moves less than with round-off: docs/design.md)
    implicit_tol: float = _key(1.0e-8, float, _range(0, 1, lo_open=True,
                                                     hi_open=True))
    #: relaxation factor of its SSOR preconditioner, in (0, 2)
    implicit_omega: float = _key(1.7, float, _ssor_factor)
    #: "full": the divergence of the whole stress eta (grad v + grad v^T)
    #: (default in a single-phase granular case); "laminar": the paper's
    #: laminar term with the harmonic-mean viscosity (eq. 17) alone, which
    #: leaves out div(eta grad v^T)
    granular_stress: str | None = _key(None, str, choices=("full", "laminar"),
                                       optional=True)

    @property
    def smoothing_length(self) -> float:
        return self.h if self.h is not None else self.h_factor * self.dx


@dataclass(kw_only=True)
class Phase(_Table):
    """``[[phase]]``: a material.  ``kind = "water"`` (Newtonian, viscosity
    ``laminar`` with nu, ``artificial`` with alpha, or ``sps``) or
    ``"granular"`` (mu(I) rheology; rho0 is the bulk density, grain_rho the
    density of the grains)."""

    TABLE = "[[phase]]"
    name: str = _key(MISSING, str)
    kind: str = _key(MISSING, str, choices=("water", "granular"))
    rho0: float = _key(MISSING, float, _density)
    gamma: float = _key(7.0, float, _tait_exponent)
    #: speed of sound; or c0 = sound_speed_coefficient * sqrt(g H), H the
    #: height of the fluid blocks of the case (default coefficient 10)
    c0: float | None = _key(None, float, _speed, optional=True)
    sound_speed_coefficient: float | None = _key(
        None, float, _range(0, 1000, lo_open=True), optional=True)
    # water
    viscosity: str | None = _key(None, str, choices=tuple(WATER_VISCOSITY),
                                 optional=True)
    nu: float | None = _key(None, float, _range(0, 1, why="m^2/s, a million "
                                               "times water's"), optional=True)
    alpha: float | None = _key(None, float, _range(0, 10), optional=True)
    # granular, mu(I)
    mu_s: float | None = _key(None, float, _friction, optional=True)
    mu_2: float | None = _key(None, float, _friction, optional=True)
    i0: float | None = _key(None, float, _range(0, 10, lo_open=True),
                            optional=True)
    grain_d: float | None = _key(None, float, _range(0, 1, lo_open=True,
                                                     why="m"), optional=True)
    grain_rho: float | None = _key(None, float, _density, optional=True)
    alpha_r: float | None = _key(None, float, _range(0, 1.0e6, lo_open=True),
                                 optional=True)
    eta_max: float | None = _key(None, float, _range(0, 1.0e9, lo_open=True,
                                                     why="Pa s"), optional=True)
    solid_fraction: float | None = _key(None, float, _range(0, 1, lo_open=True),
                                        optional=True)

    GRANULAR_KEYS = ("mu_s", "mu_2", "i0", "grain_d", "grain_rho", "alpha_r",
                     "eta_max", "solid_fraction")
    WATER_KEYS = ("viscosity", "nu", "alpha")

    def _validate(self) -> None:
        if self.c0 is not None and self.sound_speed_coefficient is not None:
            raise _Invalid("c0", self.c0, "give c0 or sound_speed_coefficient, "
                           "not both")
        if self.kind == "water":
            for k in self.GRANULAR_KEYS:
                if getattr(self, k) is not None:
                    raise _Invalid(k, getattr(self, k),
                                   "is a key of granular phases; this phase "
                                   "has kind = 'water'")
            if self.viscosity is None:
                self.viscosity = "laminar"
            if self.viscosity == "artificial":
                if self.alpha is None:
                    raise _Invalid("alpha", None, "is required with "
                                   "viscosity = 'artificial'")
                if self.nu is not None:
                    raise _Invalid("nu", self.nu, "is not used with viscosity "
                                   "= 'artificial' (give alpha)")
            else:
                if self.alpha is not None:
                    raise _Invalid("alpha", self.alpha, "is used only with "
                                   "viscosity = 'artificial'")
                if self.nu is None:
                    self.nu = 1.0e-6
        else:
            for k in self.WATER_KEYS:
                if getattr(self, k) is not None:
                    raise _Invalid(k, getattr(self, k),
                                   "is a key of water phases; this phase has "
                                   "kind = 'granular'")
            for k in ("mu_s", "mu_2", "i0", "grain_d", "grain_rho"):
                if getattr(self, k) is None:
                    raise _Invalid(k, None, "is required for a granular phase")
            if self.alpha_r is None:
                self.alpha_r = 1.0e-6
            if self.eta_max is None:
                # the value the bundled collapse and movable bed validate
                # (50 Pa s let the collapse's plateau sink and the bed creep)
                self.eta_max = 5000.0
            if self.mu_2 < self.mu_s:
                raise _Invalid("mu_2", self.mu_2,
                               f"must be >= mu_s = {self.mu_s}")
            if self.solid_fraction is not None and self.solid_fraction > 1:
                raise _Invalid("solid_fraction", self.solid_fraction,
                               "must be <= 1")

    @property
    def label(self) -> int:
        """Phase label of its particles: 1 water, 2 granular/sediment."""
        return PHASE_WATER if self.kind == "water" else PHASE_SEDIMENT

    def sound_speed(self, g: float, height: float) -> float:
        if self.c0 is not None:
            return self.c0
        coef = (10.0 if self.sound_speed_coefficient is None
                else self.sound_speed_coefficient)
        return coef * math.sqrt(max(g, 1e-12) * height)


@dataclass(kw_only=True)
class Block(_Table):
    """``[[block]]``: a rectangle of particles of one phase, at rest."""

    TABLE = "[[block]]"
    phase: str = _key(MISSING, str)
    x0: float = _key(MISSING, float, _coordinate)
    x1: float = _key(MISSING, float, _coordinate)
    z0: float = _key(MISSING, float, _coordinate)
    z1: float = _key(MISSING, float, _coordinate)
    #: lattice spacing of this block (default [numerics] dx)
    dx: float | None = _key(None, float, _length, optional=True)

    def _validate(self) -> None:
        _check_rectangle(self)


@dataclass(kw_only=True)
class Boundary(_Table):
    """``[boundary]``: a floor at z0 from x0 to x1 (the inner faces of the
    side walls), with side walls of the given height: ``side_walls = "both"``
    is a box, ``"none"`` a floor only."""

    TABLE = "[boundary]"
    x0: float = _key(MISSING, float, _coordinate)
    x1: float = _key(MISSING, float, _coordinate)
    z0: float = _key(0.0, float, _coordinate)
    height: float = _key(0.0, float, _depth)
    side_walls: str = _key("both", str, choices=("both", "left", "right",
                                                  "none"))
    #: (the kernel of h = 4 dx reaches 8 dx; more layers are idle)
    layers: int = _key(3, int, _range(1, 100))

    def _validate(self) -> None:
        if not self.x1 > self.x0:
            raise _Invalid("x1", self.x1, f"must be > x0 = {self.x0}")
        if self.side_walls != "none" and not self.height > 0:
            raise _Invalid("height", self.height, "must be > 0 with side walls")


@dataclass(kw_only=True)
class Wall(_Table):
    """``[[wall]]``: a fixed rectangle of boundary particles."""

    TABLE = "[[wall]]"
    x0: float = _key(MISSING, float, _coordinate)
    x1: float = _key(MISSING, float, _coordinate)
    z0: float = _key(MISSING, float, _coordinate)
    z1: float = _key(MISSING, float, _coordinate)

    def _validate(self) -> None:
        _check_rectangle(self)


@dataclass(kw_only=True)
class Gate(_Table):
    """``[[gate]]``: a rectangle of boundary particles that holds the fluid
    until t0.  ``removal = "lift"`` moves it up at lift_speed from t0 (it
    stops at the top of the initial domain); ``"instant"`` removes it at
    t = 0, i.e. the run starts without it."""

    TABLE = "[[gate]]"
    x0: float = _key(MISSING, float, _coordinate)
    x1: float = _key(MISSING, float, _coordinate)
    z0: float = _key(MISSING, float, _coordinate)
    z1: float = _key(MISSING, float, _coordinate)
    removal: str = _key("instant", str, choices=("instant", "lift"))
    lift_speed: float | None = _key(None, float, _speed, optional=True)
    t0: float = _key(0.0, float, _time_or_zero)
    name: str = _key("gate", str)

    def _validate(self) -> None:
        _check_rectangle(self)
        if self.removal == "lift" and self.lift_speed is None:
            raise _Invalid("lift_speed", None, "is required with "
                           "removal = 'lift'")
        if self.removal == "instant":
            if self.lift_speed is not None:
                raise _Invalid("lift_speed", self.lift_speed, "is used only "
                               "with removal = 'lift'")
            if self.t0 != 0:
                # the core cannot delete particles during a run
                raise _Invalid("t0", self.t0, "instant removal happens at "
                               "t = 0; use removal = 'lift' for a later "
                               "release")


@dataclass(kw_only=True)
class Interface(_Table):
    """``[interface]``: coupling of a water and a granular (sediment) phase."""

    TABLE = "[interface]"
    #: Grenier et al. interface repulsion coefficient (0.01 to 0.1)
    k: float = _key(0.05, float, _fraction)
    #: Owen mixture viscosity for water-sediment pairs
    owen: bool = _key(True, bool)
    #: water-column backpressure in the sediment equation of state
    backpressure: bool = _key(True, bool)
    #: which water column: "current" (the water above each sediment particle
    #: now, updated at every force evaluation) or "initial" (taken once at
    #: the start and held fixed, the paper's reading)
    pore_pressure: str = _key("current", str, choices=("current", "initial"))


@dataclass(kw_only=True)
class Analysis(_Table):
    """``[analysis]``: what the run is compared with (used by the figures)."""

    TABLE = "[analysis]"
    scene: str = _key("none", str, choices=("none", "granular_collapse",
                                             "dam_break"))
    #: the column's centre (collapse) or the gate (dam break)
    x_origin: float = _key(0.0, float, _coordinate)
    z_floor: float = _key(0.0, float, _coordinate)
    #: L0 (half-width released on both sides, or length) / reservoir length
    length: float | None = _key(None, float, _length, optional=True)
    #: H0 / reservoir depth above the bed
    height: float | None = _key(None, float, _length, optional=True)
    #: bed height (dam break over a movable bed)
    bed_height: float = _key(0.0, float, _depth)
    released: str = _key("both", str, choices=("both", "right"))
    times: list = _key([], list, _snapshot_times)


def _check_rectangle(t) -> None:
    if not t.x1 > t.x0:
        raise _Invalid("x1", t.x1, f"must be > x0 = {t.x0}")
    if not t.z1 > t.z0:
        raise _Invalid("z1", t.z1, f"must be > z0 = {t.z0}")


# ---------------------------------------------------------------- particles
@dataclass
class ParticleSet:
    """Particles of a case in SPHysics order (fixed boundary, gates, fluid).

    ``phase``: 0 boundary, 1 water, 2 granular/sediment; ``kind``: 0 fixed,
    1 moving boundary, 2 fluid; ``block``: index of the [[block]] of each
    fluid particle (-1 for boundaries); ``p``: the hydrostatic pressure the
    density was made from (total, Pa); ``p_back``: the backpressure of each
    particle (the hydrostatic pore water pressure of sediment particles when
    the interface has backpressure on, else 0), which the core adds to the
    EOS pressure; ``gates``: (first, last) 1-based
    particle ranges of the lifted gates, in [[gate]] order.
    """

    x: np.ndarray
    z: np.ndarray
    rho: np.ndarray
    mass: np.ndarray
    p: np.ndarray
    p_back: np.ndarray
    phase: np.ndarray
    kind: np.ndarray
    block: np.ndarray
    nb: int
    nbf: int
    gate_ranges: list[tuple[int, int]]

    @property
    def np(self) -> int:
        return len(self.x)

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays :class:`Simulation` takes (at rest)."""
        n = len(self.x)
        return {"x": self.x.copy(), "z": self.z.copy(), "u": np.zeros(n),
                "w": np.zeros(n), "rho": self.rho.copy(),
                "mass": self.mass.copy()}


def _ncells(length: float, dx: float) -> int:
    """Cells of side dx in a length, rounded half up (a length of 17.5 dx,
    whatever its floating-point error, gives 18 cells)."""
    q = length / dx
    if not math.isfinite(q):
        raise CaseError(f"a length of {length!r} m holds too many cells of "
                        f"dx = {dx!r} m to count")
    return max(1, math.floor(q + 0.5 + 1e-9))


def _cell_count(length: float, dx: float) -> float:
    """:func:`_ncells` as a float, inf when the count overflows: particles
    are counted with it before anything is made."""
    q = length / dx
    return float(max(1, math.floor(q + 0.5 + 1e-9))) if math.isfinite(q) \
        else math.inf


def _rect_count(x0: float, x1: float, z0: float, z1: float,
                dx: float) -> float:
    """Particles :func:`cell_centres` would make, as a float."""
    return _cell_count(x1 - x0, dx) * _cell_count(z1 - z0, dx)


def cell_centres(x0: float, x1: float, z0: float, z1: float,
                 dx: float) -> np.ndarray:
    """Cell centres of a rectangle (see the module docstring), (n, 2), rows of
    constant z from the bottom."""
    nx, nz = _ncells(x1 - x0, dx), _ncells(z1 - z0, dx)
    xs = 0.5 * (x0 + x1) + dx * (np.arange(nx) - 0.5 * (nx - 1))
    zs = z0 + dx * (np.arange(nz) + 0.5)
    zz, xx = np.meshgrid(zs, xs, indexing="ij")
    return np.column_stack([xx.ravel(), zz.ravel()])


def _filled_extent(x0, x1, z0, z1, dx) -> tuple[float, float, float, float]:
    """The rectangle the cells of :func:`cell_centres` actually cover."""
    nx, nz = _ncells(x1 - x0, dx), _ncells(z1 - z0, dx)
    xc = 0.5 * (x0 + x1)
    return xc - 0.5 * nx * dx, xc + 0.5 * nx * dx, z0, z0 + nz * dx


def _centre_span(x0, x1, z0, z1, dx) -> tuple[float, float, float, float]:
    """The first and last particle centres of :func:`cell_centres` in x and
    in z."""
    nx, nz = _ncells(x1 - x0, dx), _ncells(z1 - z0, dx)
    xc, half = 0.5 * (x0 + x1), 0.5 * (nx - 1) * dx
    return xc - half, xc + half, z0 + 0.5 * dx, z0 + (nz - 0.5) * dx


def boundary_rects(b: Boundary, dx: float) -> list[tuple[float, ...]]:
    """The rectangles of the floor and the side walls, in the order of
    :func:`boundary_points`: the floor reaches under a wall only."""
    left = b.side_walls in ("both", "left")
    right = b.side_walls in ("both", "right")
    depth = b.layers * dx
    fx0 = b.x0 - depth if left else b.x0
    fx1 = b.x1 + depth if right else b.x1
    rects = [(fx0, fx1, b.z0 - depth, b.z0)]
    if left:
        rects.append((b.x0 - depth, b.x0, b.z0, b.z0 + b.height))
    if right:
        rects.append((b.x1, b.x1 + depth, b.z0, b.z0 + b.height))
    return rects


def boundary_points(b: Boundary, dx: float) -> np.ndarray:
    """Particles of the floor and side walls, (n, 2)."""
    return np.vstack([cell_centres(*r, dx) for r in boundary_rects(b, dx)])


# ---------------------------------------------------------------- the case
@dataclass
class Case:
    """A scene and its run settings (see the module docstring)."""

    run: RunSettings
    numerics: Numerics
    phases: list[Phase]
    blocks: list[Block]
    boundary: Boundary | None = None
    walls: list[Wall] = field(default_factory=list)
    gates: list[Gate] = field(default_factory=list)
    interface: Interface | None = None
    analysis: Analysis = field(default_factory=Analysis)
    #: where the case was read from (for messages)
    source: str = "<python>"

    def __post_init__(self):
        self.validate()

    # ------------------------------------------------------------ checks
    def _err(self, where: str, msg: str) -> CaseError:
        return CaseError(f"{self.source}: {where}: {msg}")

    def phase(self, name: str) -> Phase:
        for ph in self.phases:
            if ph.name == name:
                return ph
        raise KeyError(name)

    def validate(self) -> None:
        """Checks across tables; raises :class:`CaseError`."""
        if not self.phases:
            raise self._err("[[phase]]", "at least one phase is required")
        if not self.blocks:
            raise self._err("[[block]]", "at least one block is required")
        for label, items in (("[[block]]", self.blocks),
                             ("[[wall]]", self.walls),
                             ("[[gate]]", self.gates)):
            if len(items) > MAX_ITEMS:
                raise self._err(label, f"{len(items)} tables, more than the "
                                f"{MAX_ITEMS} a case may have")
        names = [p.name for p in self.phases]
        for i, p in enumerate(self.phases):
            if names.count(p.name) > 1:
                raise self._err(f"[[phase]] {i + 1}",
                                f"key 'name' = {p.name!r}: names must be unique")
        kinds = [p.kind for p in self.phases]
        if kinds.count("water") > 1 or kinds.count("granular") > 1:
            raise self._err("[[phase]]", "at most one water and one granular "
                            f"phase are supported; got kinds {kinds}")
        for i, b in enumerate(self.blocks):
            if b.phase not in names:
                raise self._err(f"[[block]] {i + 1}",
                                f"key 'phase' = {b.phase!r}: no such phase "
                                f"(phases: {', '.join(names)})")
        used = {b.phase for b in self.blocks}
        for i, p in enumerate(self.phases):
            if p.name not in used:
                raise self._err(f"[[phase]] {i + 1}", f"phase {p.name!r} has "
                                "no [[block]]")
        if self.interface is not None and len(self.phases) < 2:
            raise self._err("[interface]", "needs a water and a granular "
                            "phase; this case has one phase")
        if len(self.phases) == 2 and self.interface is None:
            self.interface = Interface()
        if len(self.phases) == 2 and self.interface.backpressure:
            rho_w = self.reference_phase.rho0
            for i, p in enumerate(self.phases):
                # the pore water is taken off the bed's weight
                if p.kind == "granular" and not p.rho0 > rho_w:
                    raise self._err(f"[[phase]] {i + 1} ({p.name!r})",
                                    f"key 'rho0' = {p.rho0!r}: must be above "
                                    f"the water's rho0 = {rho_w!r} with "
                                    "[interface] backpressure = true (the "
                                    "saturated bed's buoyant weight)")
        if len(self.phases) == 2:
            for i, p in enumerate(self.phases):
                if p.kind == "water" and p.viscosity != "laminar":
                    raise self._err(f"[[phase]] {i + 1} ({p.name!r})",
                                    f"key 'viscosity' = {p.viscosity!r}: a "
                                    "two-phase case needs 'laminar' water "
                                    "(the core's per-phase models)")
        self._check_spacing()
        self._check_sound_speeds()
        # before anything counts cells one by one
        self._check_particle_count()
        # overlapping rectangles put two particles in one place
        rects = ([(f"[[block]] {i + 1}", self._block_extent(b))
                  for i, b in enumerate(self.blocks)]
                 + [(f"[[wall]] {i + 1}", self._extent(w))
                    for i, w in enumerate(self.walls)]
                 + [(f"[[gate]] {i + 1}", self._extent(g))
                    for i, g in enumerate(self.gates)]
                 + [("[boundary]", r) for r in self._boundary_rects()])
        tol = 1e-3 * self.numerics.dx
        for a in range(len(rects)):
            for c in range(a + 1, len(rects)):
                (na, ra), (nc, rc) = rects[a], rects[c]
                if (min(ra[1], rc[1]) - max(ra[0], rc[0]) > tol
                        and min(ra[3], rc[3]) - max(ra[2], rc[2]) > tol):
                    raise self._err(nc, f"overlaps {na}")
        if self.numerics.h is None and self.numerics.h_factor < 1.0:
            raise self._err("[numerics]", f"key 'h_factor' = "
                            f"{self.numerics.h_factor!r}: must be >= 1")
        single_granular = (len(self.phases) == 1
                           and self.phases[0].kind == "granular")
        n = self.numerics
        for key, allowed, where in (
                ("implicit_viscosity", single_granular or self.is_two_phase,
                 "a granular or a two-phase case"),
                ("granular_stress", single_granular,
                 "a case with a single granular phase")):
            value = getattr(n, key)
            if value is not None and value is not False and value != 0 \
                    and not allowed:
                raise self._err("[numerics]", f"key {key!r} = {value!r}: "
                                f"is for {where}")
        if n.precision == "single" and (single_granular or self.is_two_phase):
            raise self._err("[numerics]", "key 'precision' = 'single': is "
                            "for water cases (a granular or two-phase case "
                            "computes in double)")
        if n.implicit_viscosity and self.run.stepping != "symplectic":
            raise self._err("[numerics]", "key 'implicit_viscosity' = true: "
                            "needs stepping = 'symplectic' in [run]")
        self._check_domain()

    def _check_spacing(self) -> None:
        """h against the spacings: below dx a particle has hardly a
        neighbour, above MAX_H_FACTOR dx the neighbour lists explode."""
        n = self.numerics
        h = n.smoothing_length
        if n.h is not None and not 1.0 <= h / n.dx <= MAX_H_FACTOR:
            raise self._err("[numerics]", f"key 'h' = {n.h!r}: must be in "
                            f"[dx, {MAX_H_FACTOR:g} dx] = [{n.dx:.6g}, "
                            f"{MAX_H_FACTOR * n.dx:.6g}]")
        for i, b in enumerate(self.blocks):
            if b.dx is not None and not 1.0 <= h / b.dx <= MAX_H_FACTOR:
                raise self._err(f"[[block]] {i + 1}", f"key 'dx' = {b.dx!r}: "
                                f"must be in [h / {MAX_H_FACTOR:g}, h] = "
                                f"[{h / MAX_H_FACTOR:.6g}, {h:.6g}]")

    def _check_sound_speeds(self) -> None:
        """c0 and B of each phase, and the gates against them."""
        g, height = self.run.gravity, self.fluid_height
        slowest = math.sqrt(g * height)
        for i, ph in enumerate(self.phases):
            where = f"[[phase]] {i + 1} ({ph.name!r})"
            if ph.c0 is not None:
                key, value = "c0", ph.c0
            else:
                key, value = ("sound_speed_coefficient",
                              ph.sound_speed_coefficient)
                if g == 0:
                    raise self._err(where, "c0 = coefficient sqrt(g H) needs "
                                    "gravity > 0; give c0")
            shown = f"key {key!r} = {_shown(value)}"
            if value is None:
                shown = "the default sound_speed_coefficient = 10"
            c = self.sound_speed(ph)
            if not c <= MAX_SPEED:
                raise self._err(where, f"{shown}: gives c0 = {c:.6g} m/s, "
                                f"more than {MAX_SPEED:g}")
            # a slower sound compresses the fluid at rest by a third and more
            if c < slowest:
                raise self._err(where, f"{shown}: gives c0 = {c:.6g} m/s: must "
                                f"be >= sqrt(g H) = {slowest:.6g} m/s (H = "
                                f"{height:.6g} m, the height of the blocks; "
                                "10 sqrt(g H) is usual)")
            b = self.tait_b(ph)
            if not (math.isfinite(b) and b > 0):
                raise self._err(where, f"{shown}, rho0 = {ph.rho0!r}, gamma = "
                                f"{ph.gamma!r}: B = rho0 c0^2 / gamma = {b!r} "
                                "must be finite and > 0")
        fastest = max(self.sound_speed(p) for p in self.phases)
        for i, gt in enumerate(self.gates):
            if gt.lift_speed is not None and gt.lift_speed >= fastest:
                raise self._err(f"[[gate]] {i + 1} ({gt.name!r})",
                                f"key 'lift_speed' = {gt.lift_speed!r}: must "
                                f"be below the sound speed c0 = {fastest:.6g} "
                                "m/s")

    def _particle_parts(self) -> list[tuple[float, str]]:
        """Particles each part of the scene makes, counted from the
        geometry alone, with the spacing key that sets the count."""
        dx = self.numerics.dx
        numerics_dx = f"[numerics] key 'dx' = {dx!r}"
        parts = []
        if self.boundary is not None:
            parts += [(_rect_count(*r, dx), numerics_dx)
                      for r in boundary_rects(self.boundary, dx)]
        parts += [(_rect_count(w.x0, w.x1, w.z0, w.z1, dx), numerics_dx)
                  for w in self.walls]
        parts += [(_rect_count(g.x0, g.x1, g.z0, g.z1, dx), numerics_dx)
                  for g in self.gates if g.removal != "instant"]
        for i, b in enumerate(self.blocks):
            where = (numerics_dx if b.dx is None else
                     f"[[block]] {i + 1}: key 'dx' = {b.dx!r}")
            parts.append((_rect_count(b.x0, b.x1, b.z0, b.z1, b.dx or dx),
                          where))
        return parts

    def particle_count(self) -> float:
        """The particles :meth:`particles` makes, counted without making
        them (inf when the count overflows)."""
        return sum(n for n, _ in self._particle_parts())

    def _check_particle_count(self) -> None:
        parts = self._particle_parts()
        total = sum(n for n, _ in parts)
        if total <= max_particles():
            return
        # name the spacing of the part that makes most of them
        where = max(parts, key=lambda p: p[0])[1]
        try:
            check_particle_count(total, f"{self.source}: {where}")
        except ValueError as err:
            raise CaseError(str(err)) from None

    def _check_domain(self) -> None:
        """Every rectangle inside the box of the boundary particles: the
        core loses a fluid particle left or right of them or below them."""
        dx = self.numerics.dx
        b = self.boundary
        structures = ([(f"[[wall]] {i + 1}", w) for i, w in
                       enumerate(self.walls)]
                      + [(f"[[gate]] {i + 1} ({g.name!r})", g)
                         for i, g in enumerate(self.gates)])
        if b is not None:
            spans = [_centre_span(*r, dx) for r in boundary_rects(b, dx)]
            what = "[boundary]"
        else:
            spans = [_centre_span(t.x0, t.x1, t.z0, t.z1, dx)
                     for _, t in structures
                     if getattr(t, "removal", "") != "instant"]
            what = "the walls and lifted gates"
        if not spans:
            return  # nothing bounds the scene: the core keeps every particle
        xlo, xhi = min(s[0] for s in spans), max(s[1] for s in spans)
        zlo = min(s[2] for s in spans)
        scale = max(abs(xlo), abs(xhi), abs(zlo))
        tol = 1e-6 * dx + 1e-12 * scale
        sides = f"x in [{xlo:.6g}, {xhi:.6g}], z >= {zlo:.6g}"
        box = sides
        # a closed box has a top: fluid above its walls spills out
        ztop = None
        if b is not None and b.side_walls == "both":
            ztop = _filled_extent(*boundary_rects(b, dx)[1], dx)[3]
            box += f", z <= {ztop:.6g}"

        def coords(t) -> str:
            return (f"x0 = {t.x0!r}, x1 = {t.x1!r}, z0 = {t.z0!r}, "
                    f"z1 = {t.z1!r}")

        for i, blk in enumerate(self.blocks):
            bdx = blk.dx or dx
            x0, x1, z0, _ = _centre_span(blk.x0, blk.x1, blk.z0, blk.z1, bdx)
            top = _filled_extent(blk.x0, blk.x1, blk.z0, blk.z1, bdx)[3]
            if (x0 < xlo - tol or x1 > xhi + tol or z0 < zlo - tol
                    or (ztop is not None and top > ztop + tol)):
                raise self._err(f"[[block]] {i + 1}", f"{coords(blk)}: lies "
                                f"outside the box of {what}, {box} (its "
                                "particles would be lost at once)")
        if b is None:
            return
        # the scene's top: walls and gates start below it
        zmax = max([b.z0 + b.height] + [blk.z1 for blk in self.blocks])
        for label, t in structures:
            x0, x1, z0, _ = _centre_span(t.x0, t.x1, t.z0, t.z1, dx)
            if (x0 < xlo - tol or x1 > xhi + tol or z0 < zlo - tol
                    or t.z0 >= zmax):
                raise self._err(label, f"{coords(t)}: lies outside the box of "
                                f"[boundary], {sides}, or above the scene "
                                f"(z0 must be below z = {zmax:.6g})")

    def _boundary_rects(self) -> list[tuple[float, float, float, float]]:
        b = self.boundary
        if b is None:
            return []
        d = b.layers * self.numerics.dx
        rects = [(b.x0 - d, b.x1 + d, b.z0 - d, b.z0)]
        if b.side_walls in ("both", "left"):
            rects.append((b.x0 - d, b.x0, b.z0, b.z0 + b.height))
        if b.side_walls in ("both", "right"):
            rects.append((b.x1, b.x1 + d, b.z0, b.z0 + b.height))
        return rects

    def _extent(self, r) -> tuple[float, float, float, float]:
        return _filled_extent(r.x0, r.x1, r.z0, r.z1, self.numerics.dx)

    def _block_extent(self, b: Block):
        return _filled_extent(b.x0, b.x1, b.z0, b.z1, b.dx or self.numerics.dx)

    # ------------------------------------------------------------ derived
    @property
    def reference_phase(self) -> Phase:
        """The phase of the global core options (and of the boundaries)."""
        water = [p for p in self.phases if p.kind == "water"]
        return water[0] if water else self.phases[0]

    @property
    def backpressure_mode(self) -> int:
        """The core's ``backpressure`` option: 0 off, 1 the initial water
        column held fixed, 2 the water column now."""
        if not self.interface.backpressure:
            return 0
        return 2 if self.interface.pore_pressure == "current" else 1

    @property
    def is_two_phase(self) -> bool:
        return len(self.phases) == 2

    @property
    def fluid_height(self) -> float:
        """Height spanned by the fluid blocks (for sound speed coefficients)."""
        return (max(b.z1 for b in self.blocks)
                - min(b.z0 for b in self.blocks))

    def sound_speed(self, phase: Phase) -> float:
        return phase.sound_speed(self.run.gravity, self.fluid_height)

    def tait_b(self, phase: Phase) -> float:
        """B = rho0 c0^2 / gamma of a phase."""
        return phase.rho0 * self.sound_speed(phase) ** 2 / phase.gamma

    def particles(self) -> ParticleSet:
        """The particles: boundaries, then gates, then fluid blocks."""
        # again: the limit may have changed since the case was checked
        self._check_particle_count()
        dx = self.numerics.dx
        fixed = []
        if self.boundary is not None:
            fixed.append(boundary_points(self.boundary, dx))
        fixed += [cell_centres(w.x0, w.x1, w.z0, w.z1, dx) for w in self.walls]
        fixed_pts = np.vstack(fixed) if fixed else np.zeros((0, 2))
        moving, gate_ranges = [], []
        first = len(fixed_pts) + 1
        for g in self.gates:
            if g.removal == "instant":
                continue  # removed at t = 0: not in the run
            pts = cell_centres(g.x0, g.x1, g.z0, g.z1, dx)
            moving.append(pts)
            gate_ranges.append((first, first + len(pts) - 1))
            first += len(pts)
        moving_pts = np.vstack(moving) if moving else np.zeros((0, 2))
        nbf = len(fixed_pts)
        nb = nbf + len(moving_pts)

        g = self.run.gravity
        fx, fz, frho, fmass, fp, fback, fphase, fblock = ([] for _ in range(8))
        extents = [self._block_extent(b) for b in self.blocks]
        backpressure = (self.is_two_phase and self.interface.backpressure)
        rho_w = self.reference_phase.rho0
        for i, b in enumerate(self.blocks):
            ph = self.phase(b.phase)
            bdx = b.dx or dx
            pts = cell_centres(b.x0, b.x1, b.z0, b.z1, bdx)
            x, z = pts[:, 0], pts[:, 1]
            p_total = np.zeros(len(x))
            p_pore = np.zeros(len(x))
            # weight of every block above the particle in its column
            for j, (ex0, ex1, ez0, ez1) in enumerate(extents):
                inside = (x >= ex0) & (x <= ex1)
                thick = np.clip(ez1 - np.maximum(z, ez0), 0.0, None) * inside
                other = self.phase(self.blocks[j].phase)
                p_total += other.rho0 * g * thick
                # hydrostatic pore water: the water above and in the pores
                p_pore += rho_w * g * thick
            # with backpressure the pore pressure is added to the sediment's
            # EOS, whose density then carries the effective (buoyant) load
            p_back = (p_pore if backpressure and ph.kind == "granular"
                      else np.zeros(len(x)))
            with np.errstate(all="ignore"):
                rho = ph.rho0 * (1.0 + (p_total - p_back) / self.tait_b(ph)) \
                    ** (1.0 / ph.gamma)
            if len(rho) and not (np.isfinite(rho).all() and rho.min() > 0):
                raise self._err(f"[[block]] {i + 1}", f"the initial density of "
                                f"phase {ph.name!r} (rho0 = {ph.rho0!r}, "
                                f"c0 = {self.sound_speed(ph):.6g}, gamma = "
                                f"{ph.gamma!r}) is {float(rho.min())!r} at "
                                "rest: not a density")
            fx.append(x); fz.append(z); frho.append(rho); fp.append(p_total)
            fback.append(p_back)
            fmass.append(np.full(len(x), ph.rho0 * bdx * bdx))
            fphase.append(np.full(len(x), ph.label, dtype=np.int8))
            fblock.append(np.full(len(x), i, dtype=np.int32))
        nbnd = nb
        bx = np.concatenate([fixed_pts[:, 0], moving_pts[:, 0]])
        bz = np.concatenate([fixed_pts[:, 1], moving_pts[:, 1]])
        # boundary particles follow the equation of state of the global
        # options (the water phase when there is one, else the only phase)
        bph = self.reference_phase
        x = np.concatenate([bx] + fx)
        z = np.concatenate([bz] + fz)
        rho = np.concatenate([np.full(nbnd, bph.rho0)] + frho)
        mass = np.concatenate([np.full(nbnd, bph.rho0 * dx * dx)] + fmass)
        p = np.concatenate([np.zeros(nbnd)] + fp)
        p_back = np.concatenate([np.zeros(nbnd)] + fback)
        phase = np.concatenate([np.zeros(nbnd, dtype=np.int8)] + fphase)
        kind = np.full(len(x), KIND_FLUID, dtype=np.int8)
        kind[:nbf] = KIND_FIXED
        kind[nbf:nb] = KIND_MOVING
        block = np.concatenate([np.full(nbnd, -1, dtype=np.int32)] + fblock)
        return ParticleSet(x=x, z=z, rho=rho, mass=mass, p=p, p_back=p_back,
                           phase=phase,
                           kind=kind, block=block, nb=nb, nbf=nbf,
                           gate_ranges=gate_ranges)

    def core_options(self) -> tuple[dict, dict]:
        """Core options, and per-phase options ``{label: {...}}``.

        A single-phase case puts its material in the global options and
        has no per-phase options.  A two-phase case runs the core's
        multi-phase mode: global ``viscosity = 4`` and the water's EOS (the
        boundaries use it), each phase's EOS and model in its own options.
        """
        r, n = self.run, self.numerics
        h = n.smoothing_length
        fastest = max(self.sound_speed(p) for p in self.phases)
        opts: dict[str, float | int] = {
            "h": h, "kernel": KERNELS[r.kernel],
            "algorithm": STEPPING[r.stepping], "cfl": r.cfl,
            "dt": r.dt if r.dt is not None else 0.1 * h / fastest,
            "tmax": r.tmax, "out": r.out, "gravity": r.gravity,
            "variable_dt": int(r.variable_dt),
            "density_filter": DENSITY_FILTERS[n.density_filter],
            "ndt_filter": n.ndt_filter, "bc": BC_DYNAMIC,
            "ndt_dbc": n.ndt_dbc, "eps_xsph": n.eps_xsph, "c_nu": n.c_nu,
            "position_precision": POSITION_PRECISION[n.position_precision],
            "rho_min_ratio": n.rho_min_ratio, "rho_max_ratio": n.rho_max_ratio,
            "max_lost_fraction": n.max_lost_fraction, "dt_min": n.dt_min,
        }
        if BOUNDARY_CONDITIONS[n.boundary_condition]:
            opts["mdbc"] = BOUNDARY_CONDITIONS[n.boundary_condition]
        if PRECISION[n.precision] != PRECISION["double"]:
            opts["precision"] = PRECISION[n.precision]
        if not self.is_two_phase:
            opts.update(self._material_options(self.phases[0]))
            if self.phases[0].kind == "granular":
                opts.update(self.granular_numerics())
            elif n.density_diffusion:
                opts["density_diffusion"] = n.density_diffusion
            return opts, {}
        ref = self.reference_phase
        opts.update(rho0=ref.rho0, gamma=ref.gamma, b=self.tait_b(ref),
                    viscosity=VISCOSITY_GRANULAR, alpha=0.0,
                    interface_k=self.interface.k,
                    owen=int(self.interface.owen),
                    backpressure=self.backpressure_mode)
        opts.update(self.granular_numerics())
        phase_options = {}
        for ph in self.phases:
            po: dict[str, float | int] = {
                "granular": int(ph.kind == "granular"), "rho0": ph.rho0,
                "b": self.tait_b(ph), "gamma": ph.gamma}
            if ph.kind == "water":
                po["nu"] = ph.nu
            else:
                po.update(mu_s=ph.mu_s, mu_2=ph.mu_2, i0=ph.i0,
                          grain_d=ph.grain_d, grain_rho=ph.grain_rho,
                          alpha_r=ph.alpha_r, eta_max=ph.eta_max)
            phase_options[ph.label] = po
        return opts, phase_options

    def granular_numerics(self) -> dict:
        """Core options of a case with a granular phase: delta-SPH density
        diffusion (0.1; in a two-phase case between particles of one phase),
        the implicit viscous step (with symplectic stepping) and, with a
        single granular phase, the whole stress divergence, unless
        [numerics] says otherwise."""
        n = self.numerics
        delta = 0.1 if n.density_diffusion is None else n.density_diffusion
        implicit = (self.run.stepping == "symplectic"
                    if n.implicit_viscosity is None else n.implicit_viscosity)
        out = {"density_diffusion": delta, "viscous_implicit": int(implicit),
               "implicit_tol": n.implicit_tol,
               "implicit_omega": n.implicit_omega}
        if not self.is_two_phase:
            stress = "full" if n.granular_stress is None else n.granular_stress
            out["granular_form"] = 2 if stress == "full" else 1
        return out

    def _material_options(self, ph: Phase) -> dict:
        out: dict[str, float | int] = {"rho0": ph.rho0, "gamma": ph.gamma,
                                       "b": self.tait_b(ph)}
        if ph.kind == "water":
            out["viscosity"] = WATER_VISCOSITY[ph.viscosity]
            if ph.viscosity == "artificial":
                out["alpha"] = ph.alpha
            else:
                out["alpha"] = 0.0
                out["nu"] = ph.nu
            if ph.viscosity == "sps":
                out["sps_dp"] = math.sqrt(2.0) * self.numerics.dx / 2.0
        else:
            out.update(viscosity=VISCOSITY_GRANULAR, alpha=0.0, mu_s=ph.mu_s,
                       mu_2=ph.mu_2, i0=ph.i0, grain_d=ph.grain_d,
                       grain_rho=ph.grain_rho, alpha_r=ph.alpha_r,
                       eta_max=ph.eta_max)
        return out

    def gate_specs(self, particles: ParticleSet | None = None) -> list:
        """The lifted gates as :class:`~sphysics2d.input.spec.GateSpec`."""
        ps = particles if particles is not None else self.particles()
        lifted = [g for g in self.gates if g.removal == "lift"]
        return [GateSpec(first, last, 0.0, g.lift_speed, g.t0)
                for g, (first, last) in zip(lifted, ps.gate_ranges)]

    def to_spec(self, **overrides) -> CaseSpec:
        """What this case gives the solver: its particles, core options
        (``overrides``, core options by name such as ``tmax=0.01``,
        replace the values the case gives), lifted gates and, for two
        phases, each particle's phase, the phases' options and the
        backpressure."""
        return self._spec(self.particles(), overrides)

    def _spec(self, ps: ParticleSet, overrides: Mapping[str, Any]) -> CaseSpec:
        opts, phase_options = self.core_options()
        opts.update(overrides)
        spec = CaseSpec(ps.arrays(), nb=ps.nb, nbf=ps.nbf, options=opts,
                        gates=self.gate_specs(ps), name=self.run.name,
                        source=self.source, summary=self.summary())
        if self.is_two_phase:
            spec.phase, spec.phase_options = ps.phase, phase_options
            if self.interface.backpressure:
                spec.backpressure = ps.p_back
        return spec

    def to_simulation(self, **overrides):
        """The :class:`~sphysics2d.simulation.Simulation` of this case.

        ``overrides`` are core options by name (``tmax=0.01``, ``cfl=0.1``);
        they replace the values the case gives.  A two-phase case needs a
        core whose ``Simulation`` takes ``phase`` and ``phase_options``.
        """
        from ..simulation import Simulation

        ps = self.particles()
        spec = self._spec(ps, overrides)
        if self.is_two_phase:
            params = inspect.signature(Simulation.__init__).parameters
            if "phase" not in params or "backpressure" not in params:
                raise NotImplementedError(
                    f"{self.source}: a two-phase case needs the two-phase core "
                    "(Simulation(..., phase=, phase_options=, backpressure=)), "
                    "which this build does not have")
        sim = Simulation.from_case(spec)
        # kept for writers and figures (phase labels, the scene)
        sim.case = self
        sim.phase_labels = ps.phase
        return sim

    # ------------------------------------------------------------ overrides
    def with_overrides(self, settings: Mapping[str, Any], *,
                       origin: str = "--set") -> "Case":
        """A copy with ``{"table.key": value}`` replaced, e.g.
        ``{"run.tmax": 0.1, "numerics.dx": 0.005, "phase.sand.eta_max": 20}``
        (``block.N.key`` / ``gate.N.key`` with N from 1), checked by the
        rules of the file.  A message names the setting as
        ``{origin} run.tmax=nan`` (``sphysics2d run --set`` comes here)."""
        # a shallow copy, checked once the settings are in
        new = copy.copy(self)
        new.phases, new.blocks = list(self.phases), list(self.blocks)
        new.walls, new.gates = list(self.walls), list(self.gates)
        singles = {"run": "run", "numerics": "numerics",
                   "boundary": "boundary", "interface": "interface",
                   "analysis": "analysis"}
        lists = {"phase": "phases", "block": "blocks", "wall": "walls",
                 "gate": "gates"}
        for dotted, value in settings.items():
            label = f"{origin} {_setting(dotted, value)}"
            parts = str(dotted).split(".")
            if parts[0] in singles and len(parts) == 2:
                target = getattr(new, singles[parts[0]])
                if target is None:
                    raise CaseError(f"{self.source}: {label}: the case has no "
                                    f"[{parts[0]}] table")
                setattr(new, singles[parts[0]],
                        _replace_key(target, parts[1], value, label,
                                     self.source))
            elif parts[0] in lists and len(parts) == 3:
                items = getattr(new, lists[parts[0]])
                idx = _find_item(items, parts[1], label, self.source)
                items[idx] = _replace_key(items[idx], parts[2], value, label,
                                          self.source)
            else:
                raise CaseError(f"{self.source}: {label}: expected TABLE.KEY "
                                "or phase|block|wall|gate.NAME_OR_N.KEY")
        try:
            new.validate()
        except CaseError as err:
            if not settings:
                raise
            # the rule broken across tables, after the settings that broke it
            text = str(err)
            if text.startswith(f"{self.source}: "):
                text = text[len(self.source) + 2:]
            labels = " ".join(_setting(k, v) for k, v in settings.items())
            raise CaseError(f"{self.source}: {origin} {labels}: {text}") \
                from None
        return new

    # ------------------------------------------------------------ writing
    def to_toml(self) -> str:
        """The case as TOML text that :func:`load_case` reads back."""
        lines = []
        if self.run.description:
            lines.append(f"# {self.run.description}")
        for name, table in (("run", self.run), ("numerics", self.numerics)):
            lines += ["", f"[{name}]"] + _toml_items(table, always=("tmax", "out",
                                                                    "dx", "name"))
        for name, items in (("phase", self.phases), ("block", self.blocks)):
            for t in items:
                lines += ["", f"[[{name}]]"] + _toml_items(t)
        if self.boundary is not None:
            lines += ["", "[boundary]"] + _toml_items(self.boundary,
                                                      always=("z0",))
        for name, items in (("wall", self.walls), ("gate", self.gates)):
            for t in items:
                lines += ["", f"[[{name}]]"] + _toml_items(t, always=("removal",))
        if self.interface is not None:
            lines += ["", "[interface]"] + _toml_items(
                self.interface, always=("k", "owen", "backpressure"))
        if self.analysis.scene != "none":
            lines += ["", "[analysis]"] + _toml_items(self.analysis,
                                                      always=("scene",))
        return "\n".join(lines).lstrip("\n") + "\n"

    def write(self, path: str | Path) -> Path:
        path = Path(path)
        path.write_text(self.to_toml())
        return path

    def summary(self) -> dict:
        """A JSON-able description (for the parameters of output files)."""
        return {"name": self.run.name, "source": self.source,
                "phases": [p.to_dict() for p in self.phases],
                "analysis": self.analysis.to_dict() | {
                    "scene": self.analysis.scene},
                "dx": self.numerics.dx}


def _setting(dotted: Any, value: Any) -> str:
    """An override as the command line writes it: ``run.tmax=nan``."""
    text = value if isinstance(value, str) else _toml_value(value)
    return f"{dotted}={text if len(text) <= 80 else text[:77] + '...'}"


def _find_item(items, name: str, label: str, source: str) -> int:
    if name.isdigit() and 1 <= int(name) <= len(items):
        return int(name) - 1
    for i, t in enumerate(items):
        if getattr(t, "name", None) == name:
            return i
    raise CaseError(f"{source}: {label}: no item {name!r} (there are "
                    f"{len(items)})")


def _replace_key(table, key: str, value, label: str, source: str):
    if key not in type(table).keys():
        raise CaseError(f"{source}: {label}: unknown key {key!r} "
                        f"of {type(table).TABLE} (known: "
                        f"{', '.join(type(table).keys())})")
    try:
        return dataclasses.replace(table, **{key: value})
    except _Invalid as err:
        raise CaseError(f"{source}: {label}: {err}") from None


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return str(v)


def _toml_items(table: _Table, always: tuple = ()) -> list[str]:
    values = table.to_dict()
    for k in always:
        if hasattr(table, k) and getattr(table, k) is not None:
            values.setdefault(k, getattr(table, k))
    order = type(table).keys()
    return [f"{k} = {_toml_value(values[k])}" for k in order if k in values]


# ---------------------------------------------------------------- reading
_SINGLE_TABLES = {"run": RunSettings, "numerics": Numerics,
                  "boundary": Boundary, "interface": Interface,
                  "analysis": Analysis}
_ARRAY_TABLES = {"phase": Phase, "block": Block, "wall": Wall, "gate": Gate}
_REQUIRED = ("run", "numerics", "phase", "block")


def _build(cls, table, where: str, source: str):
    if not isinstance(table, dict):
        raise CaseError(f"{source}: {where}: must be a table")
    known = cls.keys()
    for key in table:
        if key not in known:
            raise CaseError(f"{source}: {where}: unknown key {key!r} = "
                            f"{table[key]!r} (known: {', '.join(known)})")
    for f in fields(cls):
        if ("kind" in f.metadata and f.name not in table
                and f.default is MISSING and f.default_factory is MISSING):
            raise CaseError(f"{source}: {where}: key {f.name!r} is required")
    try:
        return cls(**table)
    except _Invalid as err:
        raise CaseError(f"{source}: {where}: {err}") from None


def case_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Case:
    """A :class:`Case` from parsed TOML (a dict of tables)."""
    for key in data:
        if key not in _SINGLE_TABLES and key not in _ARRAY_TABLES:
            raise CaseError(f"{source}: unknown table [{key}] (known: "
                            + ", ".join(list(_SINGLE_TABLES)
                                        + list(_ARRAY_TABLES)) + ")")
    for key in _REQUIRED:
        if key not in data:
            brackets = f"[[{key}]]" if key in _ARRAY_TABLES else f"[{key}]"
            raise CaseError(f"{source}: missing table {brackets}")
    parts: dict[str, Any] = {}
    for key, cls in _SINGLE_TABLES.items():
        if key in data:
            parts[key] = _build(cls, data[key], f"[{key}]", source)
    for key, cls in _ARRAY_TABLES.items():
        items = data.get(key, [])
        if not isinstance(items, list):
            raise CaseError(f"{source}: [{key}] must be an array of tables: "
                            f"write [[{key}]]")
        if len(items) > MAX_ITEMS:
            raise CaseError(f"{source}: [[{key}]]: {len(items)} tables, more "
                            f"than the {MAX_ITEMS} a case may have")
        built = []
        for i, t in enumerate(items):
            label = f"[[{key}]] {i + 1}"
            if isinstance(t, dict) and isinstance(t.get("name"), str):
                label += f" ({t['name']!r})"
            built.append(_build(cls, t, label, source))
        parts[key] = built
    kwargs = dict(run=parts["run"], numerics=parts["numerics"],
                  phases=parts["phase"], blocks=parts["block"],
                  boundary=parts.get("boundary"), walls=parts["wall"],
                  gates=parts["gate"], interface=parts.get("interface"),
                  source=source)
    if "analysis" in parts:
        kwargs["analysis"] = parts["analysis"]
    return Case(**kwargs)


#: The largest case file read.  A case is a few kilobytes (the bundled ones
#: are under 5 kB); a megabyte leaves room for long comments and lists of
#: times, and refuses a data file or a device named by mistake before it is
#: read into memory (and before tomllib spends seconds on it).
MAX_CASE_BYTES = 1 << 20
#: Parts of a dotted key or table name (the format needs two: run.tmax).
#: tomllib's memory grows as the square of the parts: 10 000 of them, a line
#: of 20 kB, take 400 MB.
MAX_KEY_PARTS = 32
#: The tokens of a dotted key: its parts (quoted or bare, with the spaces
#: around them) and dots.  Comments, multi-line strings and anything else
#: end a key; strings are taken whole so that their dots do not count.
_KEY_TOKEN = re.compile(
    r'(?P<other>"""(?:[^\\]|\\.)*?"""' r"|'''[\s\S]*?'''|#[^\n]*)"
    r'|(?P<part>"(?:[^"\\\n]|\\.)*"' r"|'[^'\n]*'|[A-Za-z0-9_\- \t]+)"
    r"|(?P<dot>\.)|[\s\S]")


def _longest_dotted_key(text: str) -> tuple[int, int]:
    """(parts, line) of the longest dotted key or table name of TOML text
    (a lexical scan, before tomllib sees the text)."""
    if not any(line.count(".") >= MAX_KEY_PARTS for line in text.splitlines()):
        return 0, 0  # the usual case: no line has enough dots
    best, best_at, dots = 0, 0, 0
    for m in _KEY_TOKEN.finditer(text):
        if m.lastgroup == "dot":
            dots += 1
            if dots + 1 > best:
                best, best_at = dots + 1, m.start()
        elif m.lastgroup != "part":
            dots = 0
    return best, text.count("\n", 0, best_at) + 1


def loads_case(text: str, source: str = "<string>") -> Case:
    """A :class:`Case` from TOML text."""
    if len(text) > MAX_CASE_BYTES:
        raise CaseError(f"{source}: {len(text)} characters, more than the "
                        f"{MAX_CASE_BYTES} a case file may have")
    parts, line = _longest_dotted_key(text)
    if parts > MAX_KEY_PARTS:
        raise CaseError(f"{source}: line {line}: a dotted key of {parts} "
                        f"parts, more than {MAX_KEY_PARTS}")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise CaseError(f"{source}: not valid TOML: {err}") from None
    except RecursionError:
        raise CaseError(f"{source}: not valid TOML: arrays or inline tables "
                        "nested too deeply") from None
    except ValueError:
        # Python's limit on the digits of an integer it converts
        digits = sys.get_int_max_str_digits()
        long = re.search(r"[0-9A-Fa-fxob_]{%d,}" % digits, text)
        at = (f" at line {text.count(chr(10), 0, long.start()) + 1}"
              if long else "")
        raise CaseError(f"{source}: not valid TOML: a number{at} has more "
                        f"than {digits} digits") from None
    return case_from_dict(data, source)


def load_case(path: str | Path) -> Case:
    """Read and validate a TOML case file (UTF-8, a regular file of at most
    :data:`MAX_CASE_BYTES`)."""
    path = Path(path)
    try:
        # stat first: opening a FIFO waits for a writer, a device is endless
        st = os.stat(path)
        if not stat.S_ISREG(st.st_mode):
            raise CaseError(f"{path}: not a regular file (a case is a TOML "
                            "text file)")
        if st.st_size > MAX_CASE_BYTES:
            raise CaseError(f"{path}: {st.st_size} bytes, more than the "
                            f"{MAX_CASE_BYTES} a case file may have")
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as f:
            if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
                raise CaseError(f"{path}: not a regular file (a case is a "
                                "TOML text file)")
            data = f.read(MAX_CASE_BYTES + 1)
    except OSError as err:
        raise CaseError(f"{path}: cannot read: {err.strerror or err}") \
            from None
    if len(data) > MAX_CASE_BYTES:
        raise CaseError(f"{path}: more than the {MAX_CASE_BYTES} bytes a "
                        "case file may have")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        raise CaseError(f"{path}: not UTF-8 text: byte {err.start} (line "
                        f"{line}) is {data[err.start:err.start + 1]!r}: "
                        f"{err.reason}") from None
    return loads_case(text, str(path))
