"""The subcommands that list: ``options`` (every solver option, and the
values a case sets) and ``cases`` (the bundled cases)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..limits import DEFAULT_MAX_PARTICLES, particle_limit
from ..paths import bundled_cases, resolve_case
from .common import EXIT_BAD_INPUT, EXIT_OK, count

#: Folder of the bundled cases (installed with the package).
BUNDLED_CASES = bundled_cases()


def _case_options(path: Path, data_dirs) -> dict:
    """The core options a case file or TOML case sets, by name."""
    if path.suffix == ".toml":
        from ..input.case import load_case

        opts, _ = load_case(path).core_options()
        return opts
    from ..input.casefile import read_case_file
    from ..input.generator import generate
    from ..input.sphysics_bridge import solver_inputs

    return solver_inputs(generate(read_case_file(path),
                                  search_dirs=data_dirs))[1]


def cmd_options(args) -> int:
    """List every solver option: type, unit, allowed values, meaning, and
    the value a case sets."""
    from ..options import OPTIONS

    values = {}
    if args.case:
        try:
            path = resolve_case(args.case)
            with particle_limit(args.max_particles):
                values = _case_options(path, args.data_dir)
        except (FileNotFoundError, ValueError) as err:
            print(f"sphysics2d: {err}", file=sys.stderr)
            return EXIT_BAD_INPUT
    for opt in OPTIONS.values():
        unit = f" [{opt.unit}]" if opt.unit else ""
        head = f"{opt.name}{unit}"
        if opt.name in values:
            head += f" = {values[opt.name]:g}"
        print(f"{head}\n    {opt.meaning}; {opt.allowed()}")
    print("\nSet one with: sphysics2d run CASE --set NAME=VALUE; a TOML "
          "case's own keys with dotted names (--set run.tmax=0.5, --set "
          "numerics.dx=0.01; cases/README_toml.md).")
    return EXIT_OK


def _case_file_descriptions() -> dict[str, str]:
    """What each bundled SPHysics case file is, from the cases' README
    (a case file has no room for a title)."""
    out = {}
    readme = BUNDLED_CASES / "README.md"
    if readme.is_file():
        for line in readme.read_text(encoding="utf-8").splitlines():
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if len(cells) >= 2 and cells[0].startswith("`") and \
                    cells[0].endswith(".txt`"):
                same = f" ({cells[2]})" if len(cells) > 2 and cells[2] else ""
                out[cells[0].strip("`")] = cells[1] + same
    return out


def cmd_cases(args) -> int:
    """List the bundled cases with a line about each."""
    import tomllib

    described = _case_file_descriptions()
    for path in sorted(BUNDLED_CASES.glob("*")):
        if path.suffix == ".toml":
            try:
                data = tomllib.loads(path.read_text())
                what = data.get("run", {}).get("description", "")
                if "sweep" in data:
                    what = ("sweep file (sphysics2d sweep): "
                            + data["sweep"].get("description", ""))
            except tomllib.TOMLDecodeError:
                what = "(unreadable)"
        elif path.suffix == ".txt":
            what = described.get(path.name, "SPHysics2D case file")
        else:
            continue
        print(f"{path.name:48s} {what}")
    print(f"(in {BUNDLED_CASES}; run one with: sphysics2d run NAME)")
    return EXIT_OK


def add_parsers(sub) -> None:
    """The subcommands options and cases."""
    op = sub.add_parser("options", help="list every solver option",
                        description="Every solver option that --set takes: "
                        "its unit, meaning and allowed values (names such as "
                        "kernel=wendland stand for codes), and with CASE the "
                        "value that case sets.")
    op.add_argument("case", nargs="?", help="a case file or bundled case")
    op.add_argument("--data-dir", action="append", metavar="DIR",
                    help="folder of the case's motion files")
    op.add_argument("--max-particles", type=count(1, 10**12),
                    default=DEFAULT_MAX_PARTICLES, metavar="N",
                    help=argparse.SUPPRESS)
    op.set_defaults(func=cmd_options)
    cs = sub.add_parser("cases", help="list the bundled cases",
                        description="List the bundled case files.")
    cs.set_defaults(func=cmd_cases)
