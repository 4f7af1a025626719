"""A scene pays nothing for physics it does not use.

Runs the Case1 dam break (water only: artificial viscosity, dynamic walls)
for a window of time as it is, and with one more term switched on each time
(laminar viscosity, SPS, the kernel correction, the mu(I) granular model on
the same particles), each in a fresh process so that its peak memory is its
own.  Prints ns per particle-step and the peak resident memory of the
process; the water-only line is the baseline the others are compared with,
and the water-only scene allocates none of the arrays of the others (see
`sim_prepare` in fortran/schemes/time_schemes.f90: SPS stress, gradients,
viscosities, phases, concentration, wall normals are allocated only when
used).

Then the water-only scene against the fastest variant of itself: the core
built without the optional physics (meson -Doptional_physics=false: the
branches of the laminar, SPS, kernel-correction, Riemann, mu(I) and
multi-phase terms are compile-time false and dropped).  The script builds
that core once into a cache folder (a wheel built by pip, which fetches
meson and ninja into its own build environment; rebuilt when a source file
changes), and runs the two alternately, --repeat times each, in fresh
processes; it prints the fastest run of each and their ratio.

    python benchmarks/bench_pays_nothing.py [--until 0.2] [--repeat 3] [--quick]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import sphysics2d
from benchlib import ROOT, add_quick, print_machine

CASE = ROOT / "cases" / "dambreak_box.txt"
LEAN_CACHE = Path(tempfile.gettempdir()) / "sphysics2d-lean"

VARIANTS = {
    "water only (as the case)": {},
    "+ laminar viscosity": {"viscosity": 2, "nu": 1e-6},
    "+ laminar + SPS": {"viscosity": 3, "nu": 1e-6, "sps_dp": 0.0212},
    "+ kernel correction": {"kernel_correction": 1},
    "+ mu(I) granular": {"viscosity": 4, "eta_max": 1.0, "mu_s": 0.38,
                         "mu_2": 0.64, "grain_rho": 2500.0},
}

CHILD = r"""
import json, resource, sys, time
from sphysics2d.simulation import Simulation
opts = json.loads(sys.argv[2])
sim = Simulation.from_sphysics_case(sys.argv[1], **opts)
t0 = time.process_time()
sim.run(until=float(sys.argv[3]))
cpu = time.process_time() - t0
mem = sim.memory()
print(json.dumps({"np": sim.np, "steps": sim.itime, "core_kb": sum(mem.values()) / 1024,
                  "optional_kb": mem["optional physics"] / 1024,
                  "ns": 1e9 * cpu / (sim.itime * sim.np),
                  "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def run_child(opts, until, env=None):
    # one thread: the comparison is of the work each scene does
    env = dict(os.environ if env is None else env, OMP_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", CHILD, str(CASE),
                          json.dumps(opts), str(until)],
                         capture_output=True, text=True, check=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


def source_digest() -> str:
    """A digest of everything the package is built from: a cached water-only
    build older than the sources beside it would not match their API."""
    h = hashlib.sha256()
    files = [ROOT / "meson.build", ROOT / "meson.options", ROOT / "pyproject.toml"]
    for folder in ("fortran", "python"):
        files += sorted(p for p in (ROOT / folder).rglob("*")
                        if p.is_file() and p.suffix in (".f90", ".inc", ".in", ".py", ".build", ".txt"))
    for f in files:
        if f.exists():
            h.update(f.relative_to(ROOT).as_posix().encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def lean_package(cache: Path) -> Path | None:
    """A folder holding the sphysics2d package with the water-only core
    (None, saying why, when it cannot be built)."""
    pkg = cache / source_digest()
    if (pkg / "sphysics2d").is_dir():
        return pkg
    wheels = cache / "wheel"
    shutil.rmtree(wheels, ignore_errors=True)
    print("building the water-only core (pip wheel, about a minute) ...", flush=True)
    out = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q",
                          "--wheel-dir", str(wheels), str(ROOT),
                          "-Csetup-args=-Doptional_physics=false"],
                         capture_output=True, text=True)
    built = sorted(wheels.glob("sphysics2d-*.whl"))
    if out.returncode != 0 or not built:
        tail = "\n".join((out.stderr or out.stdout).splitlines()[-15:])
        print(f"the water-only core could not be built (pip exit {out.returncode}):"
              f"\n{tail}")
        return None
    tmp = cache / (pkg.name + ".part")
    shutil.rmtree(tmp, ignore_errors=True)
    with zipfile.ZipFile(built[0]) as wheel:
        wheel.extractall(tmp)
    tmp.rename(pkg)
    shutil.rmtree(wheels, ignore_errors=True)
    return pkg


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--until", type=float, default=0.2)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--lean-cache", type=Path, default=LEAN_CACHE,
                    help="folder for the water-only build")
    add_quick(ap)
    args = ap.parse_args(argv)
    if args.quick:
        args.until, args.repeat = 0.003, 1
    print_machine()
    rows = []
    for name, opts in VARIANTS.items():
        rows.append((name, run_child(opts, args.until)))
    base = rows[0][1]["ns"]
    print(f"Case1 dam break, {rows[0][1]['np']} particles, to t = {args.until} s, "
          "one thread")
    head = (f"{'scene':28s} {'steps':>6s} {'ns/ps CPU':>10s} {'vs water':>9s} "
            f"{'core kB':>8s} {'of which optional':>18s} {'peak RSS MB':>12s}")
    print(head)
    print("-" * len(head))
    for name, r in rows:
        print(f"{name:28s} {r['steps']:6d} {r['ns']:10.0f} {r['ns'] / base:8.2f}x "
              f"{r['core_kb']:8.0f} {r['optional_kb']:18.0f} {r['rss_mb']:12.1f}")

    # the water-only scene, full core against the water-only core
    lean_dir = lean_package(args.lean_cache)
    if lean_dir is None:
        return
    lean_env = dict(os.environ, PYTHONPATH=str(lean_dir))
    full_env = dict(os.environ, PYTHONPATH=str(Path(sphysics2d.__file__).parents[1]))
    full, lean = [], []
    for _ in range(args.repeat):
        full.append(run_child({}, args.until, full_env)["ns"])
        lean.append(run_child({}, args.until, lean_env)["ns"])
    print()
    print(f"water only, fastest of {args.repeat} alternating runs each (ns/ps CPU):")
    print(f"  full core (all physics built)   {min(full):8.0f}   runs: "
          + ", ".join(f"{v:.0f}" for v in full))
    print(f"  water-only core (fastest build) {min(lean):8.0f}   runs: "
          + ", ".join(f"{v:.0f}" for v in lean))
    print(f"  full / water-only: {min(full) / min(lean):.3f}")


if __name__ == "__main__":
    main()
