"""From an original case file to the solver's inputs, as SPHysics2D hands them on.

:func:`case_file_spec` is the whole way: the case file read
(:mod:`.casefile`), checked for what the solver runs, generated
(:mod:`.generator`) and handed on as a :class:`~sphysics2d.input.spec.CaseSpec`.

The original generator writes ``INDAT`` (list-directed REAL*4, nine digits,
which give back the same single-precision value) and ``IPART`` (``7e16.8``,
eight significant digits); the solver reads them into REAL*4 variables.  To
start from exactly the numbers the original solver starts from, the values
are rounded the same way here: IPART columns to eight significant digits and
then to single precision, INDAT reals to single precision.  The core then
computes in double precision.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..options import OPTIONS
from ..paths import resolve_case
from .casefile import CaseFileError, UnsupportedFeature, read_case_file
from .generator import generate
from .spec import CaseSpec, GateSpec
from ..io.sphysics_io import (as_printed_e16_8, floating_bodies_text,
                               read_floating_bodies)


def real4(value) -> float:
    """A REAL*4 value as a Python float."""
    return float(np.float32(value))


#: INDAT field -> core option, for the options this port runs.
_INT_MAP = {"i_kernel": "kernel", "i_algorithm": "algorithm",
            "i_densityFilter": "density_filter",
            "ndt_FilterPerform": "ndt_filter", "i_viscos": "viscosity",
            "iBC": "bc", "ndt_DBCPerform": "ndt_dbc", "ivar_dt": "variable_dt",
            "iRiemannSolver": "riemann", "iTVD": "tvd",
            "i_kernelcorrection": "kernel_correction", "i_vort": "vorticity",
            "i_EoS": "eos"}
_REAL_MAP = {"h": "h", "rho0": "rho0", "gamma": "gamma", "B": "b",
             "eps": "eps_xsph", "visc_wall": "wall_visc", "h_SWL": "h_swl",
             "coef": "coef",
             "CFL_number": "cfl", "dt": "dt", "tmax": "tmax", "out": "out",
             "trec_ini": "trec_ini", "dtrec_det": "dtrec_det",
             "t_sta_det": "t_sta_det", "t_end_det": "t_end_det"}


def case_answer_line(case, option: str) -> tuple:
    """(path, line) of the case file's answer that sets core option
    ``option`` (line None where the generator derives the value)."""
    names = {dst: src for src, dst in {**_INT_MAP, **_REAL_MAP}.items()}
    attr = names.get(option, option).lower()
    line = case.lines.get(attr) if hasattr(case, "lines") else None
    return getattr(case, "source", None), line


def solver_inputs(gen):
    """Particles, core options and gates of a generated SPHysics case."""
    indat = gen.indat
    # the original's "double" positions are REAL*8 (read back from the
    # printed digits as such), everything else REAL*4; a particle on the
    # still-water level z = h_SWL of a repulsive wall sits exactly on a
    # branch of the wall force, so the difference shows (Case6's shoreline)
    double_xz = int(getattr(gen.case, "xz_precision", 2) or 2) == 2
    particles = {key: as_printed_e16_8(getattr(gen, key),
                                       real8=double_xz and key in ("x", "z"))
                 for key in ("x", "z", "u", "w", "rho", "p", "mass")}
    options: dict[str, float | int] = {}
    for src, dst in _INT_MAP.items():
        options[dst] = int(indat[src])
    for src, dst in _REAL_MAP.items():
        options[dst] = real4(indat[src])
    # (0 unless the case steps with Verlet: then the core's default stays,
    # for a run that switches to Verlet with --set)
    if int(indat["ndt_VerletPerform"]) > 0:
        options["ndt_verlet"] = int(indat["ndt_VerletPerform"])
    if options["riemann"] > 0:
        options["beta_lim"] = real4(indat["beta_lim"])
    if options["riemann"] == 2 and options["bc"] == 2:
        # the original links its Parshikov pair terms only with the
        # repulsive boundaries; with dynamic ones it builds the plain scheme
        options["riemann"] = options["tvd"] = 0
    # viscos_val is alpha for the artificial viscosity, nu otherwise
    key = "alpha" if int(indat["i_viscos"]) == 1 else "nu"
    options[key] = real4(indat["viscos_val"])
    dx, dz = np.float32(indat["dx"]), np.float32(indat["dz"])
    # the SPS length as the original computes it, in single precision
    options["sps_dp"] = float(np.sqrt(dx * dx + dz * dz) / np.float32(2))
    periodic = indat["i_periodicOBs"]
    options["periodic_x"] = int(periodic[0])
    # the period ends one lattice step (vnorm_mass dx) past the last wall
    vnorm_mass = np.float32(1.0 if int(indat["lattice"]) == 1 else 0.5)
    options["period_gap"] = float(vnorm_mass * dx)
    options["vnorm_mass"] = float(vnorm_mass)
    # SPHysics2D holds g = 9.81 in single precision
    options["gravity"] = real4(9.81)
    # the original's "Precision of XYZ variables": 1 single, 2 double
    options["position_precision"] = int(getattr(gen.case, "xz_precision", 2) or 2)
    gates = []
    for g in getattr(gen, "gates", []) or []:
        gates.append(GateSpec(first=int(g["ngate_ini"]), last=int(g["ngate_end"]),
                              vx=real4(g["VXgate"]), vz=real4(g["VZgate"]),
                              t0=real4(g["tgate"])))
    extras = {}
    if int(indat["iBC"]) == 1:
        extras["wall_links"] = (np.asarray(gen.neighbour_prev),
                                np.asarray(gen.neighbour_next))
    paddles = []
    for wm in getattr(gen, "wavemakers", None) or []:
        kind = int(wm["i_paddleType"])
        table = np.zeros((2, 3))
        if kind == 3:
            table = np.asarray(gen.paddle_motion, dtype=float)
        paddles.append(dict(
            kind=kind, first=int(wm["nwavemaker_ini"]),
            last=int(wm["nwavemaker_end"]), xc=real4(wm["X_PaddleCentre"]),
            swl=real4(wm["paddle_SWL"]), flap_length=real4(wm["flap_length"]),
            stroke=real4(wm["stroke"]),
            amp=np.asarray(wm["A_wavemaker"], float),
            period=np.asarray(wm["Period"], float),
            t_start=np.asarray(wm["twinitial"], float), table=table))
    extras["paddles"] = paddles
    if getattr(gen, "floating_bodies", None):
        # what the original solver reads back from Floating_Bodies.txt
        _, bodies = read_floating_bodies(
            "Floating_Bodies.txt", floating_bodies_text(gen), nbf=gen.nbf,
            nb=gen.nb, double_centre=options["position_precision"] == 2)
        extras["floating_bodies"] = bodies
    wedge = getattr(gen, "sliding_wedge", None)
    if wedge and getattr(gen, "wedge_motion", None) is None:
        raise CaseFileError("the sliding wedge needs its motion file "
                            "Benchmark_4_run30.txt beside the case file (or in a "
                            "folder given with --data-dir)", gen.source,
                            gen.case.lines.get("add_sliding_wedge"))
    if wedge:
        extras["wedges"] = [dict(first=int(wedge["first"]), last=int(wedge["last"]),
                                 slope=float(wedge["bslope"]),
                                 table=np.asarray(gen.wedge_motion, float))]
    return particles, options, gates, extras


def solver_unsupported(case) -> list[UnsupportedFeature]:
    """Options of ``case`` the solver core does not run yet, in file order.

    (What the generator cannot build is reported by the generator itself.)
    """
    found = []

    def add(feature, name, detail=""):
        found.append(UnsupportedFeature(feature, case.source,
                                        case.lines.get(name), detail))

    if case.riemann_solver == 1 and case.boundary == 2:
        add("conservative Riemann solver (Vila) with dynamic boundaries",
            "riemann_solver", "the original links the conservative steps with "
            "the dynamic-boundary pair terms, which sum accelerations where "
            "momentum rates are expected (every force is divided by rho); "
            "use the repulsive boundaries (iBC = 1), as the original's Vila "
            "cases do")
    if case.periodic is not None and any(case.periodic[1:]):
        add("periodic boundaries in z", "periodic")
    found.sort(key=lambda f: f.line or 0)
    return found


def check_solver_refusals(case) -> None:
    """Raise CaseFileError for combinations whose solver the original does
    not build (its generator writes the input files, then stops at the
    makefile): Vila's conservative form with Verlet or Beeman stepping, or
    with the SPS model."""
    line = case.lines.get("riemann_solver")
    if case.riemann_solver == 1 and case.algorithm in (2, 4):
        name = {2: "Verlet", 4: "Beeman"}[case.algorithm]
        raise CaseFileError(
            f"the conservative (Vila) Riemann solver steps with predictor-"
            f"corrector or symplectic only, not {name} (the original's "
            f"generator stops)", case.source, line)
    if case.riemann_solver == 1 and case.viscosity == 3:
        raise CaseFileError(
            "the conservative (Vila) Riemann solver has no SPS model "
            "(i_viscos = 3; the original's generator stops)", case.source, line)


def check_solver_support(case) -> None:
    """Raise CaseFileError for what the original refuses to build, then
    UnsupportedFeature for the first option the core cannot run."""
    check_solver_refusals(case)
    found = solver_unsupported(case)
    if found:
        first = found[0]
        if len(found) > 1:
            first.others = found[1:]
        raise first


def case_file_spec(case, search_dirs=None, **overrides) -> CaseSpec:
    """The scene of an original SPHysics2D ``CaseN.txt`` (a path, the name
    of a bundled case such as ``"dambreak_box"``, or a parsed case) as the
    original solver starts it, from the values it reads back from ``INDAT``
    and ``IPART``.

    ``overrides`` replace core options, e.g. ``tmax=0.5``; a value of the
    case that the option table refuses (and no override replaces) is a
    CaseFileError naming its line.  ``search_dirs``: folders where the
    paddle and wedge motion files are looked for after the case file's own
    folder.
    """
    if isinstance(case, (str, Path)):
        case = read_case_file(resolve_case(case))
    check_solver_support(case)
    gen = generate(case, search_dirs=search_dirs)
    particles, options, gates, extras = solver_inputs(gen)
    for key, value in options.items():
        # a value of the case outside the option table: name its line
        if key not in overrides and OPTIONS[key].problem(value):
            source = case_answer_line(case, key)
            raise CaseFileError(
                f"the case sets {key} = {value!r}: {key} "
                f"{OPTIONS[key].problem(value)}",
                source[0], source[1])
    options.update(overrides)
    name = Path(str(getattr(gen, "source", "case"))).stem or "case"
    return CaseSpec(particles, nb=gen.nb, nbf=gen.nbf, options=options,
                    gates=gates, name=name, generated=gen,
                    wall_links=extras.get("wall_links"),
                    paddles=extras.get("paddles", ()),
                    wedges=extras.get("wedges", ()),
                    floating_bodies=extras.get("floating_bodies", ()),
                    source=getattr(case, "source", None))
