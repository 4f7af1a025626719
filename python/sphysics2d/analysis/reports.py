"""``sphysics2d report accuracy``: error against run time on reference problems.

For each problem a ladder of resolutions is run; each run records its wall
time, particle count, steps and error against the reference:

* hydrostatic tank: the bottom pressure against rho g H (relative), after
  the tank has settled;
* dam break (a 1 m x 2 m column in a 4 m tank, as SPHysics2D Case1): the
  surge front x_max of the fluid below z = 0.5 m against Koshizuka & Oka
  (1996), as the RMS of the relative error for T = t sqrt(2g/L) <= 2.5,
  and where it leaves the band of Koshizuka & Oka's and Martin & Moyce's
  measured fronts (`dambreak_data`);
* laminar Poiseuille flow between plates (periodic in x, body force): the
  L2 error of the velocity profile against the start-up flow (at 1.5 s
  within 0.5 % of the steady parabola), at h = 1.3 dx and at 2.5 dx;
* Couette flow under a moving plate (periodic in x): the L2 error of the
  velocity profile against the start-up flow;
* still water in a closed tank (1 m by 0.5 m): the lowest row's pressure
  against rho0 g (H - z) and the largest speed after 1.5 s;
* the granular collapse of the Lajeunesse column (a = 0.56, and a = 0.4):
  the runout at 0.8 s against the Lajeunesse et al. (2005) scaling law, and
  the final height at the centre against H0 (the plateau stays at rest below
  a = 0.7).

The tank, the Poiseuille and Couette flows, the still water, the dam break
and the collapses run with SPHysics' dynamic walls and with modified
dynamic walls (mDBC) side by side.

The command writes ``accuracy.md`` (the table and the observed orders of
convergence) and ``accuracy.png`` (log-log error against wall time, one
curve per problem, points labelled by dx) into a folder.  ``--full`` runs
the longer ladder kept for benchmarks.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..input.scenes import SceneBuilder, lattice
from ..input.casefile import parse_case_text
from ..simulation import FLUID, Simulation
from .dambreak_data import KOSHIZUKA_OKA, band_excursion, front_curves

from ..paths import bundled_cases, shared_dir

SHARED = shared_dir()
BUNDLED = bundled_cases()
G = 9.81


@dataclass
class Result:
    problem: str
    dx: float
    np: int
    steps: int
    wall: float
    error: float
    note: str = ""
    #: a curve the run traced (the dam break: time, front), for the
    #: differences between successive rungs (`self_convergence`)
    curve: tuple[tuple[float, ...], tuple[float, ...]] | None = None


def _timed(sim: Simulation, **run) -> float:
    t0 = time.perf_counter()
    sim.run(**run)
    return time.perf_counter() - t0


# --------------------------------------------------------------- problems

def _dam_break_case(dx: float = 0.06):
    """The bundled Case1 (dambreak_box.txt) at spacing dx, its column
    starting one spacing from the walls as the original's."""
    return parse_case_text(_dam_break_text(dx), f"dambreak_dx{dx:g}.txt")


def _dam_break_text(dx: float) -> str:
    text = (BUNDLED / "dambreak_box.txt").read_text()
    lines = text.splitlines(True)
    for k, line in enumerate(lines):
        if "particle spacing dx, dz" in line:
            lines[k] = f"{dx},{dx}           particle spacing dx, dz (m)\n"
        if "water column, x from / to" in line:
            lines[k] = f"{dx},1.              water column, x from / to (m)\n"
        if "water column, z from / to" in line:
            lines[k] = f"{dx},2.              water column, z from / to (m)\n"
    return "".join(lines)


def _dam_break_riemann_case(dx: float, solver: int):
    """Case1's dam break at spacing dx with a Riemann solver (1 Vila, 2
    Parshikov, TVD with beta 1.5): laminar viscosity and repulsive walls,
    which the solvers need."""
    answers = {"viscosity: 1 artificial": "2",
               "artificial viscosity alpha": "1e-6",
               "boundaries: 1 repulsive force": "1",
               "dynamic boundaries update their density": "0.0",
               "Riemann solver: 0 none": f"{solver}\n1,1.5   TVD, beta_lim"}
    lines = []
    for line in _dam_break_text(dx).splitlines(True):
        for key, answer in answers.items():
            if key in line:
                line = f"{answer}   {line.split(None, 1)[1]}"
        lines.append(line)
    return parse_case_text("".join(lines), f"dambreak_dx{dx:g}_riemann{solver}.txt")


def dam_break_front(dx: float, t_end: float = 0.57,
                    data: Path | None = None, mdbc: int = 0) -> Result:
    """Case1's dam break at spacing dx; error of the front against
    Koshizuka & Oka for T <= 2.5, and (the note) where it stands against
    the band of Koshizuka & Oka's and Martin & Moyce's fronts
    (`dambreak_data`; ``data`` the folder of their files); ``mdbc`` 1: with
    mDBC walls."""
    case = _dam_break_case(dx)
    sim = Simulation.from_sphysics_case(case, tmax=t_end, out=0.01,
                                        **({"mdbc": mdbc} if mdbc else {}))
    fluid = np.asarray(sim.kind) == FLUID
    times, fronts = [], []

    def record(s, event):
        x, z = np.asarray(s.x), np.asarray(s.z)
        m = fluid & (z < 0.5) & np.asarray(s.active)
        times.append(s.time)
        fronts.append(float(x[m].max()))

    wall = _timed(sim, callback=record)
    curves = front_curves(Path(data) if data
                          else SHARED / "data" / "dambreak_front")
    ref_t, ref_z = curves[KOSHIZUKA_OKA]
    big_l = 1.0
    t_ref = ref_t / math.sqrt(2 * G / big_l)
    keep = (ref_t <= 2.5) & (t_ref <= max(times))
    ours = np.interp(t_ref[keep], times, fronts) / big_l
    rel = (ours - ref_z[keep]) / ref_z[keep]
    big_t = [t * math.sqrt(2 * G / big_l) for t in times]
    big_z = [f / big_l for f in fronts]
    return Result("dam break front (Koshizuka & Oka)"
                  + (", mDBC" if mdbc else ""), dx, sim.np, sim.itime,
                  wall, float(np.sqrt(np.mean(rel**2))),
                  note=band_note(big_t, big_z, curves),
                  curve=(tuple(big_t), tuple(big_z)))


def band_note(t, z, curves) -> str:
    """Where a front (T, Z) stands against the experiments' band
    (`dambreak_data.band_excursion`, T <= 2.5): the share of times inside
    it and how far, and where, it leaves it."""
    b = band_excursion(t, z, curves)
    parts = [f"in the experiments' band {100 * b['inside']:.0f} % of the time"]
    for side in ("ahead", "behind"):
        if b[side] > 0:
            parts.append(f"{100 * b[side]:.1f} % {side} at T = "
                         f"{b['t_' + side]:.2f}")
    return "; ".join(parts)


WALLS = {0: "", 1: ", mDBC + delta-SPH"}


def hydrostatic_tank(dx: float, depth: float = 0.5, t_end: float = 1.0,
                     mdbc: int = 0) -> Result:
    """Water at rest in a tank 0.5 m wide (`tank_at_rest`, h = 2 dx); error
    of the bottom pressure against rho g H.  The pressure is fitted linearly
    in z over the fluid of the middle half of the tank and taken at the
    floor z = 0 (the particle pressure of the lowest row alone is dominated
    by the wall layer).  Dynamic walls with the Shepard filter every 30
    steps, or (``mdbc`` 1) modified dynamic walls and delta-SPH 0.1.  At
    SPHysics2D's h = 1.3 dx, two wall rows and masses rho0 dx^2 the tank
    breathes (6.5, 1.3, 5.5, 1.6 % from dx 4 cm to 5 mm, dynamic walls;
    docs/design.md)."""
    width = 0.5
    rho0 = 1000.0
    walls = (dict(mdbc=mdbc, density_diffusion=0.1) if mdbc
             else dict(density_filter=1, ndt_filter=30))
    sim = tank_at_rest(dx, width, depth, 2.0, "hydrostatic tank",
                       tmax=t_end, out=t_end, **walls)
    wall = _timed(sim)
    fluid = np.asarray(sim.kind) == FLUID
    x, z, p = (np.asarray(a)[fluid] for a in (sim.x, sim.z, sim.p))
    mid = np.abs(x - width / 2) < width / 4
    slope, p_floor = np.polyfit(z[mid], p[mid], 1)
    err = abs(p_floor - rho0 * G * depth) / (rho0 * G * depth)
    speed = float(np.hypot(np.asarray(sim.u), np.asarray(sim.w))[fluid].max())
    return Result("hydrostatic tank (bottom pressure)" + WALLS[mdbc], dx,
                  sim.np, sim.itime, wall, float(err),
                  f"residual speed {speed / math.sqrt(G * depth):.2g} sqrt(gH)")


POISEUILLE = {"nu": 1e-3, "g": 0.1, "c0": 0.5, "rho0": 1000.0}


def _wall_rows(h_factor: float) -> int:
    """Rows of wall particles a wall needs at h = ``h_factor`` dx: as many
    as the kernel's reach 2h spans, at least three."""
    return max(3, math.ceil(2 * h_factor - 1e-9))


def poiseuille_scene(n_across: int, height: float = 0.05,
                     t_end: float = 1.5, mdbc: int = 0, h_factor: float = 1.3,
                     eta_h: float = 0.1) -> Simulation:
    """Plates below z = 0 and above z = height (each as many rows of wall
    particles as the kernel's reach 2h spans, at least three), fluid between
    them driven by a body force along x, periodic in x over 20 spacings;
    ``mdbc`` the core's option (0 dynamic walls, 1 mDBC no-slip, 2 mDBC
    free slip); h = ``h_factor`` dx; ``eta_h`` the regularisation eta / h
    of the pair terms."""
    nu, g, c0, rho0 = (POISEUILLE[k] for k in ("nu", "g", "c0", "rho0"))
    dx = height / n_across
    b = SceneBuilder(dx, rho0)
    length = 20 * dx
    rows = _wall_rows(h_factor)
    b.add_boundary(lattice(0, length - dx, -rows * dx, -dx, dx))
    b.add_boundary(lattice(0, length - dx, height + dx, height + rows * dx,
                           dx))
    b.add_fluid(lattice(0, length - dx, 0.0, height, dx))
    extra = {"mdbc": mdbc} if mdbc else {}
    if eta_h != 0.1:
        extra["eta_h"] = eta_h
    return b.build(h=h_factor * dx, b=rho0 * c0**2 / 7, rho0=rho0,
                   gravity=0.0, body_force_x=g, kernel=5, algorithm=3,
                   viscosity=2, nu=nu, bc=2, ndt_dbc=1, periodic_x=1,
                   period_gap=dx, eps_xsph=0.0, cfl=0.2, dt=1e-4, tmax=t_end,
                   out=t_end, **extra)


def poiseuille_profile(z, t: float, width: float, g: float, nu: float,
                       terms: int = 200) -> np.ndarray:
    """The start-up Poiseuille flow from rest between plates at 0 and
    ``width`` (Morris et al. 1997, eq. 21): the parabola g z (width - z) /
    (2 nu) less the decaying series of its sine modes."""
    z = np.asarray(z, dtype=float)
    u = g / (2 * nu) * z * (width - z)
    for n in range(terms):
        k = 2 * n + 1
        u -= (4 * g * width**2 / (nu * math.pi**3 * k**3)
              * np.sin(k * math.pi * z / width)
              * math.exp(-(k * math.pi / width) ** 2 * nu * t))
    return u


def poiseuille_error(sim: Simulation, n_across: int,
                     height: float = 0.05) -> float:
    """L2 error of the velocity profile against the start-up flow at the
    run's time (`poiseuille_profile`; by 1.5 s within 0.5 % of its steady
    parabola), the walls halfway between the last wall row and the first
    fluid row."""
    dx = height / n_across
    fluid = np.asarray(sim.kind) == FLUID
    z, u = np.asarray(sim.z)[fluid], np.asarray(sim.u)[fluid]
    exact = poiseuille_profile(z + dx / 2, sim.time, height + dx,
                               POISEUILLE["g"], POISEUILLE["nu"])
    return math.sqrt(np.mean((u - exact) ** 2) / np.mean(exact**2))


def poiseuille(n_across: int, height: float = 0.05, t_end: float = 1.5,
               mdbc: int = 0, refined: bool = False) -> Result:
    """Laminar Poiseuille flow, periodic in x; L2 error of the profile.
    ``refined``: h = 2.5 dx and eta = 0.01 h.  At a fixed h / dx the
    lattice sum of the viscous term misses the Laplacian by a fixed
    fraction (2.6 % at h = 1.3 dx, 0.6 % at 1.7, 0.003 % at 2.5 for the
    Wendland kernel), a floor under the error that refinement cannot
    lower; eta = 0.1 h adds a bias of its own (docs/validation/accuracy.md)."""
    sim = poiseuille_scene(n_across, height, t_end, mdbc,
                           *((2.5, 0.01) if refined else ()))
    wall = _timed(sim)
    return Result("Poiseuille flow (profile L2)" + (", mDBC" if mdbc else "")
                  + (", h = 2.5 dx, eta = 0.01 h" if refined else ""),
                  height / n_across, sim.np, sim.itime, wall,
                  poiseuille_error(sim, n_across, height))


COUETTE = {"nu": 1e-3, "u_top": 0.02, "c0": 0.5, "rho0": 1000.0}


def couette_profile(z, t: float, width: float, u_top: float, nu: float,
                    terms: int = 400) -> np.ndarray:
    """The start-up Couette flow between a plate at rest at 0 and one moving
    at ``u_top`` from t = 0 at ``width``: the line u_top z / width less the
    decaying series of its sine modes."""
    z = np.asarray(z, dtype=float)
    u = u_top * z / width
    for n in range(1, terms + 1):
        u += (2 * u_top / (n * math.pi) * (-1) ** n
              * np.sin(n * math.pi * z / width)
              * math.exp(-(n * math.pi / width) ** 2 * nu * t))
    return u


def couette_scene(n_across: int, height: float = 0.05, t_end: float = 1.5,
                  mdbc: int = 0) -> Simulation:
    """Plates below z = 0 (at rest) and above z = height (moving along x at
    u_top from t = 0, a gate), three rows each, the fluid between them at
    rest, periodic in x over 20 spacings; laminar viscosity."""
    from ..input.spec import GateSpec

    nu, u_top, c0, rho0 = (COUETTE[k] for k in ("nu", "u_top", "c0", "rho0"))
    dx = height / n_across
    length = 20 * dx
    floor = lattice(0, length - dx, -3 * dx, -dx, dx)
    lid = lattice(0, length - dx, height + dx, height + 3 * dx, dx)
    fluid = lattice(0, length - dx, 0.0, height, dx)
    pts = np.vstack([floor, lid, fluid])
    n = len(pts)
    u = np.zeros(n)
    u[len(floor):len(floor) + len(lid)] = u_top
    options = dict(h=1.3 * dx, b=rho0 * c0**2 / 7, rho0=rho0, gravity=0.0,
                   kernel=5, algorithm=3, viscosity=2, nu=nu, bc=2, ndt_dbc=1,
                   periodic_x=1, period_gap=dx, eps_xsph=0.0, cfl=0.2,
                   dt=1e-4, tmax=t_end, out=t_end)
    if mdbc:
        options["mdbc"] = mdbc
    nb = len(floor) + len(lid)
    return Simulation({"x": pts[:, 0], "z": pts[:, 1], "u": u,
                       "w": np.zeros(n), "rho": np.full(n, rho0),
                       "mass": np.full(n, rho0 * dx * dx)},
                      nb=nb, nbf=len(floor), options=options,
                      gates=[GateSpec(len(floor) + 1, nb, u_top, 0.0, 0.0)],
                      name="couette")


def couette(n_across: int, height: float = 0.05, t_end: float = 1.5,
            mdbc: int = 0) -> Result:
    """Couette flow, periodic in x: the L2 error of the velocity profile
    against the start-up flow at the run's time (`couette_profile`), the
    walls halfway between the last wall row and the first fluid row."""
    sim = couette_scene(n_across, height, t_end, mdbc)
    wall = _timed(sim)
    dx = height / n_across
    fluid = np.asarray(sim.kind) == FLUID
    z, u = np.asarray(sim.z)[fluid], np.asarray(sim.u)[fluid]
    exact = couette_profile(z + dx / 2, sim.time, height + dx,
                            COUETTE["u_top"], COUETTE["nu"])
    err = math.sqrt(np.mean((u - exact) ** 2) / np.mean(exact**2))
    return Result("Couette flow (profile L2)" + (", mDBC" if mdbc else ""),
                  dx, sim.np, sim.itime, wall, err)


def tank_at_rest(dx: float, width: float, depth: float, h_factor: float,
                 name: str, **options) -> Simulation:
    """Water at rest in a tank of ``width`` to ``depth``, started
    hydrostatic: h = ``h_factor`` dx, walls (floor and sides, to 0.1 above
    the surface) as many rows thick as 2h spans, at least three, the fluid
    at half a spacing from their planes x = 0, x = width, z = 0; every
    particle at the Tait density of its depth and of mass rho dx^2, so
    that the volumes tile the lattice (a mass of rho0 dx^2 makes the deep
    particles' volumes 1 % short and the tank breathes); artificial
    viscosity 0.1 and the Wendland kernel, then ``options``."""
    rho0, c0 = 1000.0, 10 * math.sqrt(G * depth)
    b_tait = rho0 * c0**2 / 7
    far = (_wall_rows(h_factor) - 0.5) * dx
    fluid = lattice(dx / 2, width - dx / 2, dx / 2, depth - dx / 2, dx)
    pts = np.vstack([
        lattice(-far, width + far, -far, -0.5 * dx, dx),
        lattice(-far, -0.5 * dx, 0.5 * dx, depth + 0.1, dx),
        lattice(width + 0.5 * dx, width + far, 0.5 * dx, depth + 0.1, dx),
        fluid])
    nb = len(pts) - len(fluid)
    n = len(pts)
    rho = rho0 * (1 + rho0 * G * np.maximum(depth - pts[:, 1], 0) / b_tait
                  ) ** (1 / 7)
    options = dict(h=h_factor * dx, b=b_tait, rho0=rho0, gravity=G,
                   viscosity=1, alpha=0.1, kernel=5, **options)
    return Simulation({"x": pts[:, 0], "z": pts[:, 1], "u": np.zeros(n),
                       "w": np.zeros(n), "rho": rho, "mass": rho * dx * dx},
                      nb=nb, nbf=nb, options=options, name=name)


def still_water_scene(dx: float, mdbc: int = 1, width: float = 1.0,
                      depth: float = 0.5, t_end: float = 1.5,
                      h_factor: float = 2.0) -> Simulation:
    """A closed tank of water at rest (`tank_at_rest`), with, for ``mdbc``,
    mDBC walls and delta-SPH 0.1, otherwise dynamic walls and no
    diffusion.  At h = 1.7 dx the square lattice of the mDBC tank at
    dx = 1 cm settles to 7e-4 sqrt(gH) by 0.5 s, then rearranges near the
    floor (1e-2 sqrt(gH) by 1.5 s); at 2.0 dx it keeps settling
    (docs/validation/accuracy.md)."""
    walls = dict(mdbc=mdbc, density_diffusion=0.1) if mdbc else {}
    return tank_at_rest(dx, width, depth, h_factor, "still water",
                        algorithm=3, tmax=t_end, out=t_end, **walls)


def still_water(dx: float, mdbc: int = 1, width: float = 1.0,
                depth: float = 0.5, t_end: float = 1.5) -> Result:
    """The still-water tank (`still_water_scene`) after t_end: the mean
    pressure of the lowest fluid row against rho0 g (H - z) (the error),
    and the largest speed over sqrt(g H) (the note)."""
    sim = still_water_scene(dx, mdbc, width, depth, t_end)
    rho0 = 1000.0
    wall = _timed(sim)
    fluid = np.asarray(sim.kind) == FLUID
    z, p = np.asarray(sim.z)[fluid], np.asarray(sim.p)[fluid]
    low = z < z.min() + 0.5 * dx
    err = abs(np.mean(p[low]) / (rho0 * G * (depth - np.mean(z[low]))) - 1)
    speed = float(np.hypot(np.asarray(sim.u), np.asarray(sim.w))[fluid].max())
    return Result("still water tank (lowest row's pressure)"
                  + (", mDBC + delta-SPH" if mdbc else ", DBC"), dx, sim.np,
                  sim.itime, wall, float(err),
                  f"largest speed {speed / math.sqrt(G * depth):.2g} "
                  "sqrt(gH)")


def original_case1_front() -> Result | None:
    """The original SPHysics2D's own Case1 (from its outputs in
    ../shared/reference/Case1): the same front error, with the run time
    its README gives scaled to the compared window (T <= 2.5)."""
    from ..io.sphysics_io import read_dt, read_part_file

    folder = SHARED / "reference" / "Case1"
    data = SHARED / "data" / "dambreak_front" / "koshizuka_oka_1996_exp_front.csv"
    if not (folder.is_dir() and data.exists()):
        return None
    times = read_dt(folder / "DT")[:, 0]
    nb = 801
    t_list, fronts = [0.0], [1.0]
    for k, t in enumerate(times, start=1):
        path = folder / f"PART_{k:04d}.gz"
        if t > 0.6:
            break
        if path.exists():
            a = read_part_file(path)[nb:]
            t_list.append(float(t))
            fronts.append(float(a[a[:, 1] < 0.5, 0].max()))
    ref = np.loadtxt(data, delimiter=",", skiprows=1)
    t_ref = ref[:, 0] / math.sqrt(2 * G)
    keep = (ref[:, 0] <= 2.5) & (t_ref <= max(t_list))
    ours = np.interp(t_ref[keep], t_list, fronts)
    rel = (ours - ref[keep, 1]) / ref[keep, 1]
    # README: 157.7 s of solver CPU for 3 s of simulated time
    return Result("original SPHysics2D Case1 (its outputs)", 0.03, 5123,
                  0, 157.7 * 0.57 / 3.0, float(np.sqrt(np.mean(rel**2))))


def granular_collapse(dx: float, aspect: float = 0.56, t_end: float = 0.8,
                      mdbc: int = 0) -> list[Result]:
    """The Lajeunesse column (half-width L0 = 0.0705 m, height a L0) at
    spacing dx: the runout against the Lajeunesse et al. (2005) scaling law
    (L_inf = 0.142 m at a = 0.56), with lambda = Delta L / (L0 a) against
    Lube's 1.2, Lajeunesse's 1.8 and the mu(I) continuum's 2.2, and the
    final height at the centre against H0 (below a = 0.7 the top of the
    column stays at rest); ``mdbc`` 1: on an mDBC floor."""
    from .measures import collapse_runout_scaling, deposit_height, runout
    from ..input.scenes import granular_column

    l0 = 0.0705
    h0 = round(aspect * l0, 6)
    numerics = {"boundary_condition": "mdbc"} if mdbc else None
    sim = granular_column(l0, h0, dx, tmax=t_end, out=t_end,
                          numerics=numerics).to_simulation()
    wall = _timed(sim)
    fluid = np.asarray(sim.kind) == FLUID
    x, z = np.asarray(sim.x), np.asarray(sim.z)
    # the front of the deposit: grains thrown ahead of it, detached by more
    # than three spacings, do not count
    got = runout(x, z, fluid, min_height=0.5 * dx, max_gap=3 * dx)
    want = collapse_runout_scaling(l0, h0)
    height = deposit_height(x, z, fluid, half_width=0.25 * l0, top_offset=0.5 * dx)
    tag = f"a = {aspect:g}" + (", mDBC" if mdbc else "")
    lam = (got - l0) / (l0 * (h0 / l0))
    return [Result(f"granular collapse runout, {tag} (Lajeunesse law)", dx,
                   sim.np, sim.itime, wall, abs(got - want) / want,
                   note=f"lambda = {lam:.2f} (Lube 1.2, Lajeunesse 1.8, "
                   "mu(I) 2.2)"),
            Result(f"granular collapse final height, {tag} (H0)", dx, sim.np,
                   sim.itime, wall, abs(height - h0) / h0,
                   note="same run as the runout")]


LADDERS = {
    # one coarse rung of each problem: checks that the report runs
    "smoke": {"dam": (0.08,), "tank": (0.05,), "poiseuille": (8,),
              "collapse": (0.007,), "still": (0.05,), "dam_mdbc": (0.08,),
              "collapse_mdbc": (0.007,), "couette": (8,)},
    # (the mDBC dam break and collapses on their two coarsest rungs: the
    # ladder is what the tests run)
    "reduced": {"dam": (0.08, 0.06, 0.045, 0.03), "tank": (0.05, 0.04, 0.03, 0.02),
                "poiseuille": (8, 10, 14, 20),
                "collapse": (0.007, 0.006, 0.005, 0.0035),
                "still": (0.04, 0.02), "dam_mdbc": (0.08, 0.06),
                "collapse_mdbc": (0.007, 0.006), "couette": (10, 20)},
    "full": {"dam": (0.06, 0.04, 0.03, 0.02, 0.015), "tank": (0.04, 0.02, 0.01, 0.005),
             "poiseuille": (10, 20, 40, 80),
             "collapse": (0.005, 0.0035, 0.0025, 0.00179),
             "still": (0.04, 0.02, 0.01),
             "dam_mdbc": (0.06, 0.04, 0.03, 0.02, 0.015),
             "collapse_mdbc": (0.005, 0.0035, 0.0025, 0.00179),
             "couette": (10, 20, 40, 80)},
}


def _run_job(job):
    fn, arg = job
    return fn(arg)


def run_accuracy(ladder: str = "reduced", progress=None,
                 map_jobs=None) -> list[Result]:
    """Every problem over its ladder of resolutions.

    ``map_jobs(fn, jobs, progress=...)``, e.g.
    :func:`sphysics2d.sweep.map_tasks` on a Dask cluster, runs the runs
    (one a task) instead of this process, one after another; the results
    come in the same order either way."""
    import functools

    lad = LADDERS[ladder]
    jobs = ([(dam_break_front, dx) for dx in lad["dam"]]
            + [(functools.partial(dam_break_front, mdbc=1), dx)
               for dx in lad["dam_mdbc"]]
            + [(hydrostatic_tank, dx) for dx in lad["tank"]]
            + [(functools.partial(hydrostatic_tank, mdbc=1), dx)
               for dx in lad["tank"]]
            + [(poiseuille, n) for n in lad["poiseuille"]]
            + [(functools.partial(poiseuille, mdbc=1), n)
               for n in lad["poiseuille"]]
            + [(functools.partial(poiseuille, mdbc=m, refined=True), n)
               for m in (0, 1) for n in lad["poiseuille"]]
            + [(functools.partial(couette, mdbc=m), n)
               for m in (0, 1) for n in lad["couette"]]
            + [(functools.partial(still_water, mdbc=m), dx)
               for m in (0, 1) for dx in lad["still"]]
            + [(functools.partial(granular_collapse, aspect=a, mdbc=m), dx)
               for m in (0, 1) for a in (0.56, 0.4)
               for dx in lad["collapse_mdbc" if m else "collapse"]])
    out = []

    def take(got):
        if isinstance(got, BaseException):
            raise got
        for r in (got if isinstance(got, list) else [got]):
            out.append(r)
            if progress:
                progress(r)

    if map_jobs is None:
        for job in jobs:
            take(_run_job(job))
    else:
        map_jobs(_run_job, jobs, progress=take)
    orig = original_case1_front()
    if orig is not None:
        out.append(orig)
        if progress:
            progress(orig)
    return out


def self_convergence(results: list[Result], t_max: float = 2.5
                     ) -> dict[str, list[tuple[float, float, float]]]:
    """For each problem whose runs traced a curve: the RMS difference,
    relative to the finer run, between the curves of successive rungs
    (coarser dx, finer dx, difference), on the finer run's samples up to
    T = t_max."""
    out: dict[str, list[tuple[float, float, float]]] = {}
    for name in dict.fromkeys(r.problem for r in results):
        rs = sorted((r for r in results if r.problem == name
                     and r.curve is not None), key=lambda r: -r.dx)
        for a, b in zip(rs, rs[1:]):
            ta, fa = (np.asarray(v) for v in a.curve)
            tb, fb = (np.asarray(v) for v in b.curve)
            keep = (tb <= min(t_max, ta.max(), tb.max())) & (tb >= ta.min())
            if not keep.any():
                continue
            diff = (np.interp(tb[keep], ta, fa) - fb[keep]) / fb[keep]
            out.setdefault(name, []).append(
                (a.dx, b.dx, float(np.sqrt(np.mean(diff**2)))))
    return out


def self_convergence_orders(steps: dict[str, list[tuple[float, float, float]]]
                            ) -> dict[str, float]:
    """The observed order from the last two differences of each problem,
    log(d1 / d2) / log(dx1 / dx2) (the ratio of the rungs' coarser dx: an
    estimate where the refinement ratio is not constant)."""
    orders = {}
    for name, diffs in steps.items():
        if len(diffs) >= 2 and diffs[-1][2] > 0 and diffs[-2][2] > 0:
            (c1, _, d1), (c2, _, d2) = diffs[-2], diffs[-1]
            orders[name] = math.log(d1 / d2) / math.log(c1 / c2)
    return orders


def observed_orders(results: list[Result]) -> dict[str, float]:
    """Slope of log(error) against log(dx) between the two finest runs."""
    orders = {}
    for name in dict.fromkeys(r.problem for r in results):
        rs = sorted((r for r in results if r.problem == name), key=lambda r: r.dx)
        if name.startswith("original"):
            continue
        if len(rs) >= 2 and rs[0].error > 0 and rs[1].error > 0:
            orders[name] = (math.log(rs[1].error / rs[0].error)
                            / math.log(rs[1].dx / rs[0].dx))
    return orders


def write_report(results: list[Result], outdir: str | Path) -> tuple[Path, Path]:
    """accuracy.md and accuracy.png in outdir."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..io.sphysics_io import atomic_write_text

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    orders = observed_orders(results)
    lines = ["| problem | dx (m) | particles | steps | wall (s) | error | note |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in results:
        steps = r.steps if r.steps else "-"
        lines.append(f"| {r.problem} | {r.dx:.4g} | {r.np} | {steps} | "
                     f"{r.wall:.2f} | {100 * r.error:.2f} % | {r.note} |")
    lines.append("")
    lines.append("The original's line uses the PART files it kept (0.02, 0.04, "
                 "0.06, 0.2, 0.4 s: a coarser sampling of its front than ours, "
                 "every 0.01 s) and its solver CPU time from "
                 "../shared/reference/README.md scaled to t = 0.57 s.")
    lines.append("")
    lines.append("Observed order of convergence (the two finest runs): "
                 + "; ".join(f"{k}: {v:.2f}" for k, v in orders.items()))
    steps = self_convergence(results)
    if steps:
        lines.append("")
        lines.append("Self-convergence (the RMS relative difference of the "
                     "front curves of successive rungs, T <= 2.5): "
                     + "; ".join(f"{name}: " + ", ".join(
                         f"{a:.3g} to {b:.3g} m {100 * d:.2f} %"
                         for a, b, d in diffs)
                         for name, diffs in steps.items()))
        sc_orders = self_convergence_orders(steps)
        if sc_orders:
            lines.append("")
            lines.append("Observed order of the self-convergence (the last "
                         "two differences): " + "; ".join(
                             f"{k}: {v:.2f}" for k, v in sc_orders.items()))
    md = atomic_write_text(outdir / "accuracy.md", "\n".join(lines) + "\n")
    fig, ax = plt.subplots(figsize=(7.5, 5), dpi=110)
    for name in dict.fromkeys(r.problem for r in results):
        rs = [r for r in results if r.problem == name]
        ax.loglog([r.wall for r in rs], [100 * r.error for r in rs],
                  "s" if name.startswith("original") else "o-", label=name)
        for r in rs:
            ax.annotate(f"{r.dx:.3g}", (r.wall, 100 * r.error), fontsize=7,
                        xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("wall time (s), one thread")
    ax.set_ylabel("error (%)")
    ax.set_title("sphysics2d: error against run time (labels: dx in m)")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    png = outdir / "accuracy.png"
    tmp = outdir / ".accuracy.png.tmp.png"
    fig.savefig(tmp)
    plt.close(fig)
    tmp.replace(png)
    return md, png


# --------------------------------------------------------------- stability

@dataclass
class StabilityRow:
    scene: str
    setting: str
    outcome: str          # "stable", "stopped: <guard>", "limit: ..."
    t_end: float
    steps: int
    wall: float
    detail: str


def _stable_checks(sim, e0):
    """How a run that finished ended: "stable" (mechanical energy not grown
    by more than 5 %, no particle lost), "degraded" (particles lost through
    the walls) or "unstable" (energy created).  Viscous dissipation lowers
    the energy of a dam break: a decrease is not a failure."""
    fluid = np.asarray(sim.kind) == FLUID
    e = sim.energy()
    growth = (e[1] + e[2]) / (e0[1] + e0[2]) - 1
    rho = np.asarray(sim.rho)[fluid & np.asarray(sim.active)]
    rho0 = sim.options["rho0"]
    lost = int(sim.clock["lost"])
    detail = (f"energy {100 * growth:+.2f} %, lost {lost}, rho/rho0 in "
              f"[{rho.min() / rho0:.3f}, {rho.max() / rho0:.3f}]")
    if growth > 0.05:
        return f"unstable: energy {100 * growth:+.0f} %", detail
    if lost:
        return f"degraded: {lost} lost", detail
    return "stable", detail


def _run_scene(scene: str, setting: str, make, until=None, max_wall=60.0):
    from ..core import RunLimitReached, SPHBlowUp, SPHError

    t0 = time.perf_counter()
    try:
        sim = make()
    except (SPHError, ValueError) as err:
        return StabilityRow(scene, setting, "refused", 0.0, 0,
                            time.perf_counter() - t0, str(err)[:160])
    e0 = sim.energy()
    try:
        sim.run(until=until, max_wall=max_wall)
        outcome, detail = _stable_checks(sim, e0)
    except SPHBlowUp as err:
        msg = str(err)
        outcome = "stopped: " + msg.split('"')[1] if '"' in msg else "stopped"
        detail = msg[:200]
    except RunLimitReached as err:
        outcome, detail = "limit reached", str(err)[:240]
    return StabilityRow(scene, setting, outcome, sim.time, sim.itime,
                        time.perf_counter() - t0, detail)


def run_stability(progress=None) -> list[StabilityRow]:
    """The stiff and extreme scenes, each bounded in time and wall time."""
    from ..input.case import load_case

    rows = []

    def add(row):
        rows.append(row)
        if progress:
            progress(row)

    dam = _dam_break_case(0.06)
    c_ref = math.sqrt(9.81 * 2.0)
    for coef in (3, 5, 80):
        b = 1000.0 * (coef * c_ref) ** 2 / 7
        add(_run_scene("dam break dx 0.06", f"sound speed coefficient {coef}",
                       lambda b=b: Simulation.from_sphysics_case(dam, b=b, tmax=0.4),
                       max_wall=60))
    names = {1: "predictor-corrector", 2: "Verlet", 3: "symplectic", 4: "Beeman"}
    for alg in (1, 2, 3, 4):
        for cfl in (0.4, 1.0, 2.0):
            add(_run_scene("dam break dx 0.06", f"{names[alg]}, CFL {cfl}",
                           lambda a=alg, c=cfl: Simulation.from_sphysics_case(
                               dam, algorithm=a, cfl=c, tmax=0.3)))
    # the Riemann solvers' own schemes (repulsive walls, laminar viscosity)
    for solver, label, algs in ((1, "Vila", (1, 3)), (2, "Parshikov", (1, 2, 3))):
        rcase = _dam_break_riemann_case(0.06, solver)
        for alg in algs:
            for cfl in ((0.4, 1.0, 2.0) if solver == 1 else (0.4, 1.0)):
                add(_run_scene("dam break dx 0.06, repulsive walls",
                               f"{label}, {names[alg]}, CFL {cfl}",
                               lambda c=rcase, a=alg, f=cfl:
                               Simulation.from_sphysics_case(
                                   c, algorithm=a, cfl=f, tmax=0.3,
                                   ndt_verlet=40)))
    add(_run_scene("dam break dx 0.06", "Morris EOS (the original lost the fluid)",
                   lambda: Simulation.from_sphysics_case(dam, eos=3, tmax=0.4)))
    add(_run_scene("dam break dx 0.06", "fixed dt 10x the stable one",
                   lambda: Simulation.from_sphysics_case(dam, variable_dt=0,
                                                         dt=3e-3, tmax=0.3)))
    # a fluid particle put inside the floor, and two on top of each other
    def misplaced(where):
        from ..input.sphysics_bridge import solver_inputs
        from ..input.generator import generate

        gen = generate(dam)
        parts, opts, gates, extras = solver_inputs(gen)
        k = gen.nb + 10
        if where == "wall":
            parts["z"][k] = -0.5 * 0.06
        else:
            parts["x"][k], parts["z"][k] = parts["x"][k + 1], parts["z"][k + 1]
        opts.update(tmax=0.3)
        return Simulation(parts, nb=gen.nb, nbf=gen.nbf, options=opts)
    add(_run_scene("dam break dx 0.06", "a fluid particle inside the floor",
                   lambda: misplaced("wall")))
    add(_run_scene("dam break dx 0.06", "two particles on top of each other",
                   lambda: misplaced("overlap")))
    # a gate lifted faster than the sound speed (c0 = 15.8 m/s)
    gate_case = BUNDLED / "dambreak_wet_bed_gate.txt"
    text = "".join("0.,40.   gate velocity VX, VZ (m/s)\n"
                   if "gate velocity" in line else line
                   for line in gate_case.read_text().splitlines(True))
    fast = parse_case_text(text, "gate_40ms.txt")
    add(_run_scene("wet-bed dam break, gate", "gate lifted at 40 m/s > c0",
                   lambda: Simulation.from_sphysics_case(fast, tmax=0.05)))
    # mu(I): with the explicit viscous step a very large viscosity cap
    # collapses the time step; the implicit step (the case's) takes it
    collapse = BUNDLED / "granular_collapse_lajeunesse_coarse.toml"
    add(_run_scene("granular collapse (coarse)",
                   "explicit viscosity, eta_max = 1e5 Pa s, 3 s wall limit",
                   lambda: load_case(collapse).to_simulation(
                       eta_max=1e5, viscous_implicit=0), max_wall=3.0))
    add(_run_scene("granular collapse (coarse)",
                   "implicit viscosity, eta_max = 1e5 Pa s",
                   lambda: load_case(collapse).to_simulation(eta_max=1e5,
                                                             tmax=0.3)))
    add(_run_scene("granular collapse (coarse)", "the case (eta_max = 5000 Pa s)",
                   lambda: load_case(collapse).to_simulation(tmax=0.3)))
    # density ratio across the water-sediment interface
    bed = BUNDLED / "dambreak_movable_bed_spinewine_coarse.toml"
    for rho_s, k in ((1892.0, 0.05), (2650.0, 0.05), (2650.0, 0.0), (4000.0, 0.05)):
        add(_run_scene("movable bed (coarse)",
                       f"sediment rho0 {rho_s:g} (ratio {rho_s / 1000:.2f}), K = {k}",
                       lambda r=rho_s, kk=k: load_case(bed).with_overrides(
                           {"phase.sand.rho0": r, "interface.k": kk,
                            "run.tmax": 0.25}).to_simulation()))
    return rows


def write_stability(rows: list[StabilityRow], outdir: str | Path) -> Path:
    from ..io.sphysics_io import atomic_write_text

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    lines = ["| scene | setting | outcome | t reached (s) | steps | wall (s) | detail |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        detail = r.detail.replace("|", "/").replace("\n", " ")
        lines.append(f"| {r.scene} | {r.setting} | {r.outcome} | {r.t_end:.4g} | "
                     f"{r.steps} | {r.wall:.1f} | {detail} |")
    return atomic_write_text(outdir / "stability.md", "\n".join(lines) + "\n")
