"""Particle generator: the SPHYSICSgen_2D step of SPHysics2D, for BOX domains.

:func:`generate` turns a parsed case file (:class:`~sphysics2d.casefile.SphysicsCase`)
into the initial particles and the values of every file the original
generator writes (INDAT, IPART, matlabin, gate, ...), equal to the
original's output to the last printed digit.

What is built: BOX geometry (floor inclination included) with dynamic
boundary particles (iBC = 2, two staggered layers), periodic flags, SC and
BCC lattices, the fluid fill regions of initial condition 2 and moving gates.
Every other element (BEACH, external geometry, repulsive boundaries, walls,
obstacles, wavemakers, floating bodies, particle sets, drops, corrected
boundary pressure, Riemann solvers, ideal-gas EoS) raises
:class:`~sphysics2d.casefile.UnsupportedFeature` naming the feature and the
case-file line; each element of the original is one function here, so they
can be added one at a time.

Arithmetic precision
--------------------
The original is Fortran 77 with implicit typing, so most variables are
default ``REAL`` (float32). Only positions and spacings are ``DOUBLE
PRECISION``: ``xp, zp, dx, dz`` and the fill-region bounds ``XXmin, XXmax,
ZZmin, ZZmax`` (``precision_xz.gen2D``), plus a few locals (``x1, z1`` and
``XXmin_initial`` in fill_part, ``hk`` in boundaries_bottom, ``Xwall`` in
gate). Mixed expressions are evaluated left to right, a single-precision
partial result being promoted to double when it meets a double operand.
This module mirrors each expression: :func:`_r4` rounds to float32, single
operations on two float32 values are done in float64 and rounded (exact for
+, -, *, /, sqrt), and ``powf``/``tanf``/``pow`` come from the C math
library, as in the original. Values read into ``REAL`` variables are rounded
from the case-file text directly to float32, like gfortran's ``strtof``.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from .casefile import (CaseFileError, FillRegion, Gate, SphysicsCase,
                       UnsupportedFeature)

__all__ = ["GeneratedCase", "generate", "unsupported_features"]


# --------------------------------------------------------------------------
# Single-precision arithmetic of the original
# --------------------------------------------------------------------------


def _r4(value: float) -> float:
    """Round to float32 (a Fortran ``REAL`` assignment), returned as float."""
    return float(np.float32(value))


def _real4_from_text(text: str) -> float:
    """Decimal text -> nearest float32 (ties to even), like ``strtof``.

    Going through float64 first could round twice; the exact decimal value
    decides between the float32 neighbours instead.
    """
    approx = np.float32(float(text))
    if not np.isfinite(approx):
        return float(approx)
    exact = Fraction(text)
    candidates = (np.nextafter(approx, np.float32(-np.inf)), approx,
                  np.nextafter(approx, np.float32(np.inf)))

    def key(c: np.float32) -> tuple[Fraction, int]:
        mantissa_odd = int(np.array(c, dtype=np.float32).view(np.int32)) & 1
        return abs(Fraction(float(c)) - exact), mantissa_odd

    return float(min(candidates, key=key))


def _load_libm() -> Any:
    name = ctypes.util.find_library("m")
    for candidate in (name, "libm.so.6"):
        if not candidate:
            continue
        try:
            lib = ctypes.CDLL(candidate)
        except OSError:
            continue
        lib.powf.restype = ctypes.c_float
        lib.powf.argtypes = (ctypes.c_float, ctypes.c_float)
        lib.tanf.restype = ctypes.c_float
        lib.tanf.argtypes = (ctypes.c_float,)
        return lib
    return None


_LIBM = _load_libm()


def _powf(base: float, exponent: float) -> float:
    """``REAL ** REAL`` of the original (C ``powf``)."""
    if _LIBM is not None:
        return float(_LIBM.powf(base, exponent))
    return float(np.power(np.float32(base), np.float32(exponent)))


def _tanf(angle: float) -> float:
    """``tan`` of a ``REAL`` (C ``tanf``)."""
    if _LIBM is not None:
        return float(_LIBM.tanf(angle))
    return float(np.tan(np.float32(angle)))


def _nint(value: float) -> int:
    """Fortran ``NINT``: nearest integer, halves away from zero."""
    floor = math.floor(value)
    fraction = value - floor
    if fraction > 0.5 or (fraction == 0.5 and value > 0):
        return floor + 1
    return floor


# Constants of the original, all default REAL.
_G = _r4(9.81)
_PI = _r4(4.0 * _r4(math.atan(1.0)))  # pi = 4.0*atan(1.0), folded in single
_ONE_001 = _r4(1.001)
_ZERO_999 = _r4(0.999)
_ZERO_99 = _r4(0.99)
_ONE_1 = _r4(1.1)
_EPS_XSPH = 0.5  # eps of the XSPH correction, fixed in the original


# --------------------------------------------------------------------------
# Result
# --------------------------------------------------------------------------


@dataclass
class GeneratedCase:
    """Initial particles and generator outputs of one case.

    Particle arrays are float64 holding exactly the values the original
    stores (float32 ones converted exactly), in the original order: fixed
    boundary particles 1..nbf, moving boundary particles (gates) nbf+1..nb,
    fluid nb+1..np.

    Attributes
    ----------
    case : SphysicsCase
        The parsed case file.
    source : Path
        The case file.
    x, z, u, w, rho, p, mass : ndarray
        The IPART columns.
    np_total, nb, nbf, nbfm : int
        [np, nb, nbf, nbfm] particle counts; nbfm counts the particles
        before floating bodies.
    indat : dict
        The 47 INDAT values under the names of
        :data:`sphysics2d.sphysics_io.INDAT_LAYOUT` (``i_periodicOBs`` a
        3-tuple).
    gates : list of dict
        Per gate: ``ngate_ini``, ``ngate_end`` (1-based particle indices),
        ``VXgate``, ``VZgate``, ``tgate`` (the gate file), plus ``x_gate``,
        ``z_min``, ``z_max`` as read.
    matlabin : dict
        np, vlx, vly, vlz, out, nb, nbf.
    iopt_obstacle, iopt_wavemaker, iopt_gate, iopt_floating_bodies,
    iopt_sliding_wedge : int
        First line of the obstacle, wavemaker, gate, Floating_Bodies.txt and
        Tsunami_Landslide.txt files.
    restart : dict or None
        RESTART content (itime, time, ngrab, dt) for i_restartRun = 2.
    h, B, c0, rho0, gamma : float
        Smoothing length, Tait constant, speed of sound, reference density
        and Tait exponent, as the original computes them (float32).
    dtmax_courant, dtmax_viscous : float
        The original's stability estimates of the time step.
    warnings : list of str
        What the original warns about (time step too large).
    """

    case: SphysicsCase
    source: Path
    x: np.ndarray
    z: np.ndarray
    u: np.ndarray
    w: np.ndarray
    rho: np.ndarray
    p: np.ndarray
    mass: np.ndarray
    np_total: int
    nb: int
    nbf: int
    nbfm: int
    indat: dict[str, Any]
    gates: list[dict[str, Any]]
    matlabin: dict[str, Any]
    iopt_obstacle: int
    iopt_wavemaker: int
    iopt_gate: int
    iopt_floating_bodies: int
    iopt_sliding_wedge: int
    restart: dict[str, Any] | None
    h: float
    B: float
    c0: float
    rho0: float
    gamma: float
    dtmax_courant: float
    dtmax_viscous: float
    warnings: list[str] = field(default_factory=list)

    def particle_array(self) -> np.ndarray:
        """The IPART table, shape (np, 7): x z u w rho p mass."""
        return np.column_stack([self.x, self.z, self.u, self.w, self.rho, self.p,
                                self.mass])


# --------------------------------------------------------------------------
# What is not built yet
# --------------------------------------------------------------------------


def unsupported_features(case: SphysicsCase) -> list[UnsupportedFeature]:
    """Every option of ``case`` that :func:`generate` cannot build, in file order."""
    found: list[UnsupportedFeature] = []

    def add(feature: str, line: int | None, detail: str = "") -> None:
        found.append(UnsupportedFeature(feature, case.source, line, detail))

    if case.eos == 2:
        add("ideal-gas equation of state (i_EoS = 2)", case.lines.get("eos"),
            "the original leaves B unset and divides by it")
    if case.boundary == 1:
        add("repulsive boundary particles (iBC = 1, Monaghan & Kos)",
            case.lines.get("boundary"), "needs NORMALS.init")
    if case.geometry == 2:
        add("BEACH geometry", case.lines.get("geometry"))
    elif case.geometry == 3:
        add("external geometry (i_geometry = 3, INI_POS_VEL)",
            case.lines.get("geometry"))
    if case.walls:
        add("wall inside the box", case.lines.get("add_wall"))
    if case.obstacles:
        add("obstacle", case.lines.get("add_obstacle"))
    if case.wavemakers:
        add("wavemaker", case.lines.get("add_wavemaker",
                                        case.lines.get("wavemaker_replaces_left_wall")))
    if case.sliding_wedge is not None:
        add("sliding wedge", case.lines.get("add_sliding_wedge"))
    if case.floating_bodies:
        add("floating body", case.lines.get("add_floating_body"))
    if case.initial_condition == 1:
        add("initial condition 1 (set of particles)",
            case.lines.get("initial_condition"))
    elif case.initial_condition == 3:
        add("initial condition 3 (round drop)", case.lines.get("initial_condition"))
    if case.correct_boundary_pressure == 1:
        add("corrected boundary pressure (i_correct_pb = 1)",
            case.lines.get("correct_boundary_pressure"))
    if case.solitary_wave is not None:
        add("solitary wave", case.lines.get("add_solitary_wave"))
    if case.riemann_solver > 0:
        add("Riemann solver", case.lines.get("riemann_solver"))
    found.sort(key=lambda f: f.line or 0)
    return found


def _raise_unsupported(found: list[UnsupportedFeature]) -> None:
    first = found[0]
    detail = first.detail
    if len(found) > 1:
        others = ", ".join(f"{f.feature} (line {f.line})" for f in found[1:])
        detail = "; ".join(filter(None, [detail, f"also not supported: {others}"]))
    error = UnsupportedFeature(first.feature, first.path, first.line, detail)
    error.others = found[1:]  # type: ignore[attr-defined]
    raise error


# --------------------------------------------------------------------------
# Generation
# --------------------------------------------------------------------------


@dataclass
class _Constants:
    """Equation-of-state and run constants (all REAL in the original)."""

    rho0: float
    gamma: float
    expont: float
    B: float
    c0: float
    h_swl: float
    coef: float
    h: float


class _Particles:
    """Particles in the order the original numbers them (``nn``)."""

    def __init__(self) -> None:
        self.x: list[float] = []
        self.z: list[float] = []
        self.rho: list[float] = []
        self.p: list[float] = []
        self.mass: list[float] = []

    @property
    def count(self) -> int:
        return len(self.x)

    def add_boundary(self, x: float, z: float) -> None:
        """``pos_veloc`` of a boundary particle; rho, p, mass set later."""
        self.x.append(x)
        self.z.append(z)
        self.rho.append(0.0)
        self.p.append(0.0)
        self.mass.append(0.0)

    def add_fluid(self, x: float, z: float, rho: float, p: float,
                  mass: float) -> None:
        self.x.append(x)
        self.z.append(z)
        self.rho.append(rho)
        self.p.append(p)
        self.mass.append(mass)


class _BoxBuilder:
    """``subroutine box`` and the subroutines it calls, for iBC = 2."""

    def __init__(self, case: SphysicsCase, constants: _Constants) -> None:
        self.case = case
        self.k = constants
        self.text = case.texts
        self.dx = float(self.text["dx"])      # DOUBLE PRECISION
        self.dz = float(self.text["dz"])
        self.vlx = _real4_from_text(self.text["box_lx"])   # REAL
        self.vlz = _real4_from_text(self.text["box_lz"])
        beta_deg = _real4_from_text(self.text["slope_deg"])
        self.beta = _r4(_r4(beta_deg * _PI) / 180.0)     # beta_deg*pi/180
        self.tan_beta = _tanf(self.beta)
        self.n_x = _nint(self.vlx / self.dx)              # N
        self.n_z = _nint(self.vlz / self.dz)              # L
        self.periodic = case.periodic or (0, 0, 0)
        self.lattice = case.lattice or 1
        self.vnorm_mass = 1.0 if self.lattice == 1 else 0.5
        self.particles = _Particles()
        self.gates: list[dict[str, Any]] = []
        self.nbf = self.nbfm = self.nb = 0

    def build(self) -> None:
        if self.periodic[0] != 1:
            self.boundaries_left()
            self.boundaries_right()
        if self.periodic[2] != 1:
            self.boundaries_bottom()
        self.nbf = self.particles.count
        for gate in self.case.gates:
            self.gate(gate)
        self.nbfm = self.particles.count
        self.nb = self.particles.count
        for region in self.case.fill_regions:
            self.fill_region(region)
        self.p_boundaries()

    # -- fixed boundaries (dynamic BC: two staggered layers) -------------------

    def _wall_start(self, i: int) -> int:
        """First k of a lateral wall: ``nint(hk/dz)``, hk REAL."""
        hk = _r4(i * self.dx * self.tan_beta + 0.0)
        return _nint(hk / self.dz)

    def boundaries_left(self) -> None:
        """Left wall x = 0: inner layer at k*dz, outer at (-dx/2, (k-1/2)*dz)."""
        add, dx, dz = self.particles.add_boundary, self.dx, self.dz
        k_start = self._wall_start(0)
        for k in range(k_start, self.n_z + 1):
            add(0 * dx, k * dz)
        for k in range(k_start, self.n_z + 1):
            add(-0.5 * dx, (k - 0.5) * dz)

    def boundaries_right(self) -> None:
        """Right wall x = N*dx: inner layer, then outer at (N+1/2)*dx."""
        add, dx, dz, n = self.particles.add_boundary, self.dx, self.dz, self.n_x
        k_start = self._wall_start(n)
        for k in range(k_start, self.n_z + 1):
            add(n * dx, k * dz)
        for k in range(k_start, self.n_z + 1):
            add((n + 0.5) * dx, (k - 0.5) * dz)

    def boundaries_bottom(self) -> None:
        """Floor z = x*tan(beta): inner layer i = 1..N-1 (1..N if periodic in
        X), outer layer i = 0..N-1 at ((i+1/2)*dx, hk(i) - dz/2)."""
        add, dx, dz = self.particles.add_boundary, self.dx, self.dz
        last_inner = self.n_x if self.periodic[0] == 1 else self.n_x - 1
        for i in range(1, last_inner + 1):
            hk = i * dx * self.tan_beta + 0.0   # DOUBLE in this subroutine
            add(i * dx, hk)
        for i in range(0, self.n_x):
            hk = i * dx * self.tan_beta + 0.0
            add((i + 0.5) * dx, hk - 0.5 * dz)

    # -- moving boundaries ----------------------------------------------------

    def gate(self, gate: Gate) -> None:
        """``subroutine gate``: a column at Xwall and a staggered one at
        Xwall + dx/2, from nint(ZZmin/dz) to nint(ZZmax/dz)."""
        t = gate.texts
        x_wall = float(t["x_gate"])
        z_min, z_max = float(t["z_min"]), float(t["z_max"])
        first = self.particles.count + 1
        add, dx, dz = self.particles.add_boundary, self.dx, self.dz
        for k in range(_nint(z_min / dz), _nint(z_max / dz) + 1):
            add(x_wall, k * dz)
            if (k + 0.5) * dz <= z_max:
                add(x_wall + 0.5 * dx, (k + 0.5) * dz)
        self.gates.append({
            "ngate_ini": first,
            "ngate_end": self.particles.count,
            "VXgate": _real4_from_text(t["vx"]),
            "VZgate": _real4_from_text(t["vz"]),
            "tgate": _real4_from_text(t["t_gate"]),
            "x_gate": x_wall,
            "z_min": z_min,
            "z_max": z_max,
        })

    # -- fluid ------------------------------------------------------------------

    def hydrostatic(self, z: float, z_top: float) -> tuple[float, float, float]:
        """``subroutine pressure``: rho, p, mass of a fluid particle at z
        under a free surface at z_top (ZZmax)."""
        k = self.k
        rho0_g = _r4(k.rho0 * _G)
        base = 1.0 + rho0_g * (z_top - z) / k.B           # double
        rho = _r4(k.rho0 * math.pow(base, k.expont))
        p = _r4(k.B * _r4(_powf(_r4(rho / k.rho0), k.gamma) - 1.0))
        mass = _r4(_r4(self.vnorm_mass * rho) * self.dx * self.dz)
        return rho, p, mass

    def fill_region(self, region: FillRegion) -> None:
        """``subroutine fill_part`` for a BOX: a lattice of fluid particles in
        the rectangle, snapped to the dx, dz grid, the free surface capped at
        h_SWL, BCC points between the SC ones when lattice = 2."""
        t, dx, dz = region.texts, self.dx, self.dz
        xx_min, xx_max = float(t["x_min"]), float(t["x_max"])
        zz_min, zz_max = float(t["z_min"]), float(t["z_max"])
        n_end, n_ini = _nint(xx_max / dx), _nint(xx_min / dx)
        xx_min_initial = xx_min                 # DOUBLE
        xx_max_initial = _r4(xx_max)            # REAL
        zz_max_initial = _r4(zz_max)            # REAL
        vm = self.vnorm_mass
        xx_min = n_ini * dx
        xx_max = n_end * dx
        # the original undoes its own nint snapping of XMin nearly always
        if xx_min > xx_min_initial + _r4(vm * 0.5) * dx:
            xx_min = xx_min_initial
        elif xx_min < xx_min_initial + _r4(_r4(_ZERO_99 * vm) * 0.5) * dx:
            xx_min = xx_min_initial
        l_top = _nint(zz_max / dz)
        zz_max = l_top * dz
        l_bottom = _nint(zz_min / dz)
        zz_min = l_bottom * dz
        if zz_max > self.k.h_swl:
            zz_max = self.k.h_swl
        if self.case.boundary == 1:
            l_bottom -= 1
            zz_min = _r4(l_bottom + 0.5) * dz

        # The lowest fluid level ZZmin_BC1 is only set when the snapped ZMin
        # is above the floor start; otherwise the original reads it unset.
        if not 0.0 < zz_min:
            raise CaseFileError(
                f"fill region ZMin {t['z_min']!r} rounds to z = {zz_min:g} <= 0: "
                "the original generator then uses an unset variable (ZZmin_BC1) "
                "and its particles are undefined; start the fluid at least "
                "half a dz above 0", self.case.source, region.lines.get("z_min"))
        zz_min_bc1 = 0.0

        tan_beta, lattice, bc = self.tan_beta, self.lattice, self.case.boundary
        x_lower = _ZERO_999 * xx_min_initial
        x_upper = _r4(_ZERO_999 * xx_max_initial) + 0.5 * dx
        z_upper = _ONE_001 * zz_max
        bcc_x_limit = _ONE_001 * xx_max
        for i in range(n_ini, n_end + 1):
            hk = _r4((i - n_ini) * dx * tan_beta + 0.0)
            if i == n_ini and hk < zz_min:
                zz_min_bc1 = hk
            zz_inf = min(zz_min_bc1, hk)
            k_first = int(zz_inf / dz)
            k_last = int(zz_max / dz)
            if k_last * dz < zz_max_initial:
                k_last += 1
            for k in range(k_first, k_last + 1):
                x1 = xx_min + (i - n_ini) * dx
                z1 = zz_inf + (k - k_first) * dz
                hk2 = _r4((x1 - n_ini * dx) * tan_beta + 0.0)
                if (z1 > _r4(_ONE_001 * hk2) + 0.25 * dz and z1 < z_upper
                        and x_lower < x1 < x_upper):
                    self.particles.add_fluid(x1, z1, *self.hydrostatic(z1, zz_max))
                if lattice == 2:
                    x1 = xx_min + (i - n_ini + 0.5) * dx
                    z1 = zz_inf + (k - k_first + 0.5) * dz
                    hk2 = _r4((x1 - n_ini * dx) * tan_beta + 0.0)
                    if x1 <= bcc_x_limit and z1 <= z_upper:
                        if bc == 2 or (z1 > _r4(_ONE_001 * hk2) + 0.25 * dz
                                       and z1 < z_upper
                                       and x_lower < x1 < x_upper):
                            self.particles.add_fluid(
                                x1, z1, *self.hydrostatic(z1, zz_max))

    # -- boundary particle state --------------------------------------------------

    def p_boundaries(self) -> None:
        """``subroutine p_boundaries``: boundary particles at rest at rho0,
        zero pressure, mass rho0*dx*dz (half of it per layer for dynamic BC)."""
        rho0 = self.k.rho0
        cell = _r4(self.dx * self.dz)          # dr, REAL
        half = _r4(_r4(0.5 * rho0) * cell)
        full = _r4(rho0 * cell)
        for n in range(self.nb):
            self.particles.rho[n] = rho0
            self.particles.p[n] = 0.0
            if self.case.boundary == 1 or n >= self.nbfm:
                self.particles.mass[n] = full
            else:
                self.particles.mass[n] = half


def _constants(case: SphysicsCase) -> _Constants:
    """Tait constants of the main program (single precision throughout)."""
    text = case.texts
    h_swl = _real4_from_text(text["h_swl"])
    coef = _real4_from_text(text["sound_speed_coef"])
    coef2 = _r4(coef * coef)
    rho0, gamma = 1000.0, 7.0
    expont = _r4(1.0 / gamma)
    b = _r4(_r4(_r4(_r4(coef2 * rho0) * _G) * h_swl) / 7.0)
    c0 = _powf(_r4(_r4(b * 7.0) / rho0), 0.5)
    dx, dz = float(text["dx"]), float(text["dz"])
    coefficient = _real4_from_text(text["h_coefficient"])
    h = _r4(coefficient * math.sqrt(dx * dx + dz * dz))
    return _Constants(rho0=rho0, gamma=gamma, expont=expont, B=b, c0=c0,
                      h_swl=h_swl, coef=coef, h=h)


def _stability_checks(case: SphysicsCase, k: _Constants, dt: float
                      ) -> tuple[float, float, list[str]]:
    """The original's Courant and viscous time-step estimates."""
    dx, dz = float(case.texts["dx"]), float(case.texts["dz"])
    cr = _real4_from_text(case.texts["cfl_number"])
    c_max = _r4(math.sqrt(_r4(_r4(k.B * k.gamma) / k.rho0)))
    v_max = max(_r4(_ONE_1 * c_max), c_max)
    dtmax_courant = _r4(cr * min(dx, dz) / v_max)
    dtmax_viscous = _r4(cr * min(dx, dz) ** 2 / _r4(101.0 * _r4(1.0e-6)))
    warnings = []
    for name, limit in (("Courant", dtmax_courant), ("viscous", dtmax_viscous)):
        if limit < dt:
            warnings.append(f"dt = {dt:.8g} is above the {name} limit "
                            f"{limit:.8g} of the original's stability check")
    return dtmax_courant, dtmax_viscous, warnings


def generate(case: SphysicsCase) -> GeneratedCase:
    """Generate the initial particles of a case, as SPHYSICSgen_2D does.

    Parameters
    ----------
    case : SphysicsCase
        From :func:`sphysics2d.casefile.read_case_file`.

    Returns
    -------
    GeneratedCase

    Raises
    ------
    UnsupportedFeature
        For the first option (in file order) not built yet; its message
        lists the others.
    CaseFileError
        For answers whose result in the original is undefined.
    """
    found = unsupported_features(case)
    if found:
        _raise_unsupported(found)
    k = _constants(case)
    box = _BoxBuilder(case, k)
    box.build()
    parts = box.particles
    n_total = parts.count

    def real4(name: str) -> float:
        return _real4_from_text(case.texts[name])

    dt = real4("dt")
    dtmax_courant, dtmax_viscous, warnings = _stability_checks(case, k, dt)
    # the original turns ndt_DBCPerform = 0 into 1 (no correction) and
    # writes 0 for repulsive boundaries
    ndt_dbc = max(case.ndt_dbc_perform or 0, 1) if case.boundary == 2 else 0
    indat: dict[str, Any] = {
        "i_kernel": case.kernel,
        "i_algorithm": case.algorithm,
        "i_densityFilter": case.density_filter,
        "i_viscos": case.viscosity,
        "iBC": case.boundary,
        "i_periodicOBs": tuple(box.periodic),
        "lattice": box.lattice,
        "i_EoS": case.eos,
        "h_SWL": k.h_swl,
        "B": k.B,
        "gamma": k.gamma,
        "coef": k.coef,
        "eps": _EPS_XSPH,
        "rho0": k.rho0,
        "viscos_val": real4("viscosity_value"),
        "visc_wall": real4("wall_viscosity") if case.boundary == 1 else 0.0,
        "vlx": box.vlx,
        "vly": 0.0,
        "vlz": box.vlz,
        "dx": box.dx,
        "dy": 0.0,
        "dz": box.dz,
        "h": k.h,
        "np": n_total,
        "nb": box.nb,
        "nbf": box.nbf,
        "ivar_dt": case.variable_dt,
        "dt": dt,
        "tmax": real4("tmax"),
        "out": real4("out"),
        "trec_ini": real4("trec_ini"),
        "dtrec_det": real4("dtrec_det"),
        "t_sta_det": real4("t_sta_det"),
        "t_end_det": real4("t_end_det"),
        "i_restartRun": case.restart_run,
        "CFL_number": real4("cfl_number"),
        "TE0": 0.0,
        "i_kernelcorrection": case.kernel_correction,
        "iRiemannSolver": case.riemann_solver,
        "iTVD": 0,
        "beta_lim": 0.0,
        "i_vort": case.vorticity,
        "ndt_VerletPerform": case.ndt_verlet_perform,
        "ndt_FilterPerform": case.ndt_filter_perform,
        "ndt_DBCPerform": ndt_dbc,
    }
    matlabin = {"np": n_total, "vlx": box.vlx, "vly": 0.0, "vlz": box.vlz,
                "out": indat["out"], "nb": box.nb, "nbf": box.nbf}
    restart = ({"itime": 0, "time": 0.0, "ngrab": 0, "dt": dt}
               if case.restart_run == 2 else None)
    zeros = np.zeros(n_total)
    return GeneratedCase(
        case=case, source=case.source,
        x=np.array(parts.x, dtype=np.float64),
        z=np.array(parts.z, dtype=np.float64),
        u=zeros.copy(), w=zeros.copy(),
        rho=np.array(parts.rho, dtype=np.float64),
        p=np.array(parts.p, dtype=np.float64),
        mass=np.array(parts.mass, dtype=np.float64),
        np_total=n_total, nb=box.nb, nbf=box.nbf, nbfm=box.nbfm,
        indat=indat, gates=box.gates, matlabin=matlabin,
        iopt_obstacle=0, iopt_wavemaker=0, iopt_gate=1 if box.gates else 0,
        iopt_floating_bodies=0, iopt_sliding_wedge=0, restart=restart,
        h=k.h, B=k.B, c0=k.c0, rho0=k.rho0, gamma=k.gamma,
        dtmax_courant=dtmax_courant, dtmax_viscous=dtmax_viscous,
        warnings=warnings)
