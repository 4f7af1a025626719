"""The solver options: one table of each option's type, unit and allowed range.

Every way an option enters a run reads this table: ``sphysics2d run --set``
(:func:`parse_option`), the :class:`~sphysics2d.simulation.Simulation`
constructor that every case reader and the checkpoint loader go through
(:func:`check_option`), the Fortran core's own check of each value it is
handed (``option_table.f90``, generated from this table at build
time by ``fortran/core/gen_option_table.py``) and the option list of the docs
(``docs/options.md``, :func:`markdown_table`; a test keeps it in step).
So the four cannot disagree.

The ranges say what the solver can run, not what is wise: a CFL number of
0.9 is accepted, 1e308 is not.  Combinations of options (a Riemann solver
needs repulsive walls, SPS needs a spacing) are checked by the core when a
run starts.

This module imports nothing but the standard library: the build reads it.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

INF = math.inf


@dataclass(frozen=True)
class Option:
    """One option: its name, type, unit, allowed values and meaning.

    A real option must be finite and inside ``[lo, hi]`` (an end is left
    out with ``lo_open`` or ``hi_open``); an integer one inside the range or,
    when ``choices`` is given, one of them.  ``special`` values are allowed
    besides (``-1``: "the default that depends on the scene").
    """

    name: str
    kind: type
    unit: str
    meaning: str
    lo: float = -INF
    hi: float = INF
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[int, ...] = ()
    special: tuple[float, ...] = ()
    #: words a user may give instead of a code ("wendland" for 5)
    names: tuple[tuple[str, int], ...] = ()

    def code_of(self, word: str) -> int | None:
        """The code a name stands for (case and '-' or ' ' ignored)."""
        key = word.strip().lower().replace("-", "_").replace(" ", "_")
        return dict(self.names).get(key)

    def allowed(self, with_names: bool = True) -> str:
        """The allowed values, in words ("> 0", "in [0, 1]", "0, 1 or 2"),
        and the names that stand for codes."""
        if self.choices:
            values = [str(v) for v in self.choices]
            text = ", ".join(values[:-1]) + " or " + values[-1]
        else:
            lo_inf, hi_inf = self.lo == -INF, self.hi == INF
            if lo_inf and hi_inf:
                text = "any finite value" if self.kind is float else "any integer"
            elif hi_inf:
                text = (">" if self.lo_open else ">=") + f" {self.lo:g}"
            elif lo_inf:
                text = ("<" if self.hi_open else "<=") + f" {self.hi:g}"
            else:
                text = (("in (" if self.lo_open else "in [") + f"{self.lo:g}, "
                        f"{self.hi:g}" + (")" if self.hi_open else "]"))
        if self.special:
            text += " (or " + ", ".join(f"{v:g}" for v in self.special) + ")"
        if self.names and with_names:
            text += "; or " + ", ".join(n for n, _ in self.names)
        return text

    def problem(self, value) -> str | None:
        """Why ``value`` is not allowed, or None when it is."""
        if self.kind is int:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                return f"must be an integer ({self.allowed()})"
            if isinstance(value, float) and not (math.isfinite(value)
                                                 and value.is_integer()):
                return f"must be an integer ({self.allowed()})"
            value = int(value)
        else:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                return f"must be a number ({self.allowed()})"
            if not math.isfinite(value):
                return f"must be finite ({self.allowed()})"
        if value in self.special:
            return None
        if self.choices:
            ok = value in self.choices
        else:
            ok = ((value > self.lo if self.lo_open else value >= self.lo)
                  and (value < self.hi if self.hi_open else value <= self.hi))
            if self.kind is int:
                ok = ok and abs(value) < 2**31
        return None if ok else f"must be {self.allowed()}"


def _int(name, unit, meaning, **kw) -> Option:
    return Option(name, int, unit, meaning, **kw)


def _real(name, unit, meaning, **kw) -> Option:
    return Option(name, float, unit, meaning, **kw)


_POS = {"lo": 0.0, "lo_open": True}
_NONNEG = {"lo": 0.0}
_FLAG = {"choices": (0, 1)}
_COUNT = {"lo": 0}

#: Every option of the core, by name.
OPTIONS: dict[str, Option] = {o.name: o for o in (
    # -- the scheme --
    _int("kernel", "", "kernel: 1 Gaussian, 2 quadratic, 3 cubic spline, "
         "5 Wendland", choices=(1, 2, 3, 5),
         names=(("gaussian", 1), ("quadratic", 2), ("cubic", 3),
                ("wendland", 5))),
    _int("algorithm", "", "time stepping: 1 predictor-corrector, 2 Verlet, "
         "3 symplectic, 4 Beeman", choices=(1, 2, 3, 4),
         names=(("predictor_corrector", 1), ("verlet", 2), ("symplectic", 3),
                ("beeman", 4))),
    _int("density_filter", "", "density filter: 0 none, 1 Shepard, 2 MLS",
         choices=(0, 1, 2),
         names=(("none", 0), ("shepard", 1), ("mls", 2))),
    _int("ndt_filter", "steps", "steps between density filterings", **_COUNT),
    _int("viscosity", "", "viscosity: 1 artificial, 2 laminar, 3 laminar + "
         "SPS, 4 mu(I) granular or multi-phase", choices=(1, 2, 3, 4),
         names=(("artificial", 1), ("laminar", 2), ("sps", 3),
                ("granular", 4))),
    _int("bc", "", "boundaries: 1 repulsive, 2 dynamic", choices=(1, 2),
         names=(("repulsive", 1), ("dynamic", 2))),
    _int("ndt_dbc", "steps", "steps between updates of the dynamic "
         "boundary particles' density", **_COUNT),
    _int("variable_dt", "", "1: the time step adapts (CFL); 0: fixed dt",
         **_FLAG),
    _int("position_precision", "", "positions held in 1 single or 2 double "
         "precision", choices=(1, 2)),
    _int("periodic_x", "", "1: periodic along x", **_FLAG),
    _int("owen", "", "1: Owen's mixture viscosity at the water-sediment "
         "interface", **_FLAG),
    _int("backpressure", "", "pore pressure in the sediment's EOS: 0 off, "
         "1 the initial water column, 2 the water column now",
         choices=(0, 1, 2)),
    _int("noslip_walls", "", "1: no-slip walls for the viscous terms, 0: "
         "free slip, -1: no-slip for granular scenes only", special=(-1,),
         **_FLAG),
    _int("precision", "", "the arithmetic of the run: 2 double (the "
         "default), 1 single (water scenes without a Riemann solver; the "
         "core built in single precision)", choices=(1, 2),
         names=(("single", 1), ("double", 2))),
    _int("mdbc", "", "modified dynamic boundaries (English et al. 2022): "
         "0 off (the walls' density by continuity), 1 no-slip, 2 free slip",
         choices=(0, 1, 2),
         names=(("off", 0), ("dbc", 0), ("noslip", 1), ("no_slip", 1),
                ("on", 1), ("slip", 2), ("free_slip", 2))),
    _int("ndt_verlet", "steps", "Verlet: steps between Euler steps",
         **_COUNT),
    _int("eos", "", "equation of state: 1 Tait, 2 ideal gas, 3 Morris",
         choices=(1, 2, 3),
         names=(("tait", 1), ("ideal_gas", 2), ("morris", 3))),
    _int("kernel_correction", "", "0 none, 1 kernel correction, 2 kernel "
         "gradient correction", choices=(0, 1, 2),
         names=(("none", 0), ("kc", 1), ("kgc", 2))),
    _int("vorticity", "", "1: write the vorticity (VORT files)", **_FLAG),
    _int("riemann", "", "Riemann solver: 0 none, 1 Vila (conservative), "
         "2 Parshikov", choices=(0, 1, 2),
         names=(("none", 0), ("vila", 1), ("parshikov", 2))),
    _int("tvd", "", "1: MUSCL reconstruction with the beta-minmod limiter",
         **_FLAG),
    _int("viscous_implicit", "", "1: the granular viscous term implicit in "
         "the velocity", **_FLAG),
    _int("implicit_maxit", "", "iteration limit of the implicit solve",
         lo=1, hi=10**7),
    _int("granular_form", "", "granular viscous term: 1 the paper's, 2 the "
         "whole stress", choices=(1, 2)),
    # -- the fluid and the scheme's constants --
    _real("h", "m", "smoothing length", **_POS),
    _real("rho0", "kg/m^3", "reference density", **_POS),
    _real("gamma", "", "exponent of the Tait equation of state", lo=0.0,
          hi=60.0, lo_open=True, hi_open=True),
    _real("b", "Pa", "pressure constant B of the equation of state", **_POS),
    _real("alpha", "", "artificial viscosity coefficient", **_NONNEG),
    _real("eps_xsph", "", "XSPH coefficient epsilon", lo=0.0, hi=1.0),
    _real("cfl", "", "Courant number of the variable time step (above 1 "
          "the schemes are expected to go unstable; the stability report "
          "tries up to 2)", lo=0.0, hi=10.0, lo_open=True),
    _real("dt", "s", "first (or fixed) time step", **_POS),
    _real("nu", "m^2/s", "kinematic viscosity (laminar, SPS)", **_NONNEG),
    _real("wall_visc", "m^2/s", "viscosity of the repulsive walls",
          **_NONNEG),
    _real("h_swl", "m", "still-water depth (repulsive walls' force scale)",
          **_NONNEG),
    _real("coef", "", "sound speed coefficient: c0 = coef sqrt(g h_swl)",
          **_POS),
    _real("sps_dp", "m", "SPS filter length sqrt(dx^2 + dz^2) / 2",
          **_NONNEG),
    _real("eta_h", "", "eta of the pair terms' 1 / (r^2 + eta^2), in "
          "units of h (SPHysics: 0.1; its bias of the viscous terms does not "
          "fall with dx)", lo=0.0, hi=1.0, lo_open=True),
    _real("period_gap", "m", "periodic scenes: the gap across the period",
          **_NONNEG),
    _real("vnorm_mass", "", "lattice factor of the repulsive forces "
          "(1 SC, 0.5 BCC)", **_POS),
    _real("gravity", "m/s^2", "gravity, acting along -z", lo=-1e4, hi=1e4),
    _real("body_force_x", "m/s^2", "a body force along x", lo=-1e4, hi=1e4),
    # -- timing and output --
    _real("tmax", "s", "end time", **_POS),
    _real("out", "s", "interval between PART files", **_POS),
    _real("trec_ini", "s", "time of the first PART file", **_NONNEG),
    _real("dtrec_det", "s", "interval between detailed outputs (0: none)",
          **_NONNEG),
    _real("t_sta_det", "s", "start of the detailed outputs"),
    _real("t_end_det", "s", "end of the detailed outputs (-1: none)"),
    # -- runtime guards --
    _real("rho_min_ratio", "", "stop when a fluid density falls below this "
          "fraction of rho0", lo=0.0, hi=1.0, hi_open=True),
    _real("rho_max_ratio", "", "stop when a fluid density rises above this "
          "multiple of rho0", lo=1.0, lo_open=True, hi=1e6),
    _real("max_lost_fraction", "", "stop when more of the fluid has left "
          "the domain", lo=0.0, hi=1.0),
    _real("dt_min", "s", "stop when the time step falls below (0: off)",
          **_NONNEG),
    _real("max_energy_growth", "", "stop when the fluid's energy grows by "
          "more than this fraction (0: off; -1: 0.25, off where work is "
          "done on the fluid)", **_NONNEG, special=(-1.0,)),
    # -- mu(I) granular material --
    _real("mu_s", "", "mu(I): static friction coefficient", **_NONNEG),
    _real("mu_2", "", "mu(I): limiting friction coefficient", **_NONNEG),
    _real("i0", "", "mu(I): reference inertial number", **_POS),
    _real("grain_d", "m", "grain diameter", **_POS),
    _real("grain_rho", "kg/m^3", "grain density", **_POS),
    _real("alpha_r", "1/s", "regularisation strain rate of mu(I)", **_POS),
    _real("eta_max", "Pa s", "viscosity cap of mu(I)", **_POS),
    _real("c_nu", "", "viscous time step factor: dt <= c_nu h^2 / nu_max",
          **_POS),
    _real("interface_k", "", "Grenier's interface coefficient K",
          **_NONNEG),
    _real("beta_lim", "", "beta of the beta-minmod limiter (TVD; the core "
          "takes 1 to 2 when TVD is on)"),
    _real("density_diffusion", "", "delta-SPH density diffusion delta",
          lo=0.0, hi=1.0),
    _real("implicit_tol", "", "relative tolerance of the implicit solve",
          lo=0.0, hi=1.0, lo_open=True, hi_open=True),
    _real("implicit_omega", "", "SSOR factor of the implicit solve's "
          "preconditioner", lo=0.0, hi=2.0, lo_open=True, hi_open=True),
)}

#: Options of one phase of a multi-phase scene.
PHASE_OPTIONS: dict[str, Option] = {o.name: o for o in (
    _int("granular", "", "1: a mu(I) granular phase, 0: Newtonian", **_FLAG),
    *(OPTIONS[k] for k in ("rho0", "b", "gamma", "nu", "mu_s", "mu_2", "i0",
                           "grain_d", "grain_rho", "alpha_r", "eta_max")),
)}

INT_OPTIONS = tuple(k for k, o in OPTIONS.items() if o.kind is int)
REAL_OPTIONS = tuple(k for k, o in OPTIONS.items() if o.kind is float)

#: A number as a case file or a command line writes it: no underscores,
#: no hexadecimal, no "nan" or "inf".
_REAL_TEXT = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eEdD][+-]?[0-9]+)?")
_INT_TEXT = re.compile(r"[+-]?[0-9]+")
#: No option needs more digits than this; longer text is a slip.
_MAX_TEXT = 64


class OptionError(ValueError):
    """An option value that is not allowed; the message names it."""


def check_option(name: str, value, where: str | None = None,
                 table: dict[str, Option] = OPTIONS):
    """``value`` as the option's type, or :class:`OptionError` naming
    ``where`` (default: the option), the value and what is allowed."""
    opt = table.get(name)
    where = where or f"option {name!r} = {value!r}"
    if opt is None:
        raise OptionError(f"{where}: unknown option; known: "
                          + ", ".join(table))
    reason = opt.problem(value)
    if reason:
        raise OptionError(f"{where}: {name} {reason}")
    return int(value) if opt.kind is int else float(value)


def parse_number(text: str, kind: type, where: str):
    """Read ``text`` as an integer or a real, strictly: a value that
    overflows, NaN, inf and forms like ``1_0`` or ``0x10`` are refused."""
    token = text.strip()
    pattern = _INT_TEXT if kind is int else _REAL_TEXT
    if len(token) > _MAX_TEXT or not pattern.fullmatch(token):
        shown = token if len(token) <= _MAX_TEXT else token[:_MAX_TEXT] + "..."
        what = "an integer" if kind is int else "a finite number"
        raise OptionError(f"{where}: {shown!r} is not {what}")
    if kind is int:
        return int(token)
    value = float(token.replace("d", "e").replace("D", "e"))
    if not math.isfinite(value):
        raise OptionError(f"{where}: {token} overflows a double")
    return value


def parse_option(name: str, text: str, where: str | None = None,
                 table: dict[str, Option] = OPTIONS):
    """Option ``name`` from its text (as ``--set name=text`` gives it)."""
    where = where or f"--set {name}={text}"
    opt = table.get(name)
    if opt is None:
        raise OptionError(f"{where}: unknown option; expected NAME=VALUE "
                          "with NAME one of " + ", ".join(table))
    if opt.names:
        code = opt.code_of(text)
        if code is not None:
            return code
        if not _INT_TEXT.fullmatch(text.strip()):
            shown = text if len(text) <= _MAX_TEXT else text[:_MAX_TEXT] + "..."
            raise OptionError(f"{where}: {shown.strip()!r} is not a {name}: "
                              f"must be {opt.allowed()}")
    return check_option(name, parse_number(text, opt.kind, where), where,
                        table)


def markdown_table() -> str:
    """The option list of the docs (``docs/options.md``)."""
    lines = ["| option | type | unit | allowed | meaning |",
             "| --- | --- | --- | --- | --- |"]
    for o in OPTIONS.values():
        kind = "integer" if o.kind is int else "real"
        lines.append(f"| `{o.name}` | {kind} | {o.unit} | {o.allowed()} | "
                     f"{o.meaning} |")
    return "\n".join(lines) + "\n"


#: The line of docs/options.md after which the table stands.
DOCS_MARKER = "<!-- the option table, written by python -m sphysics2d.options -->"


def write_docs(path: str) -> None:
    """Put the current table into the docs page at ``path``, after
    :data:`DOCS_MARKER` (the text before it stays)."""
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    head = text.split(DOCS_MARKER)[0]
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(head + DOCS_MARKER + "\n\n" + markdown_table())


if __name__ == "__main__":  # pragma: no cover - a maintenance command
    import sys

    write_docs(sys.argv[1] if len(sys.argv) > 1 else "docs/options.md")
