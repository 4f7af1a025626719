"""The ``sphysics2d`` command: run cases, compare runs, make pictures.

One module per group of subcommands, each holding its subcommands' options
(``add_parsers``) beside what they do (``cmd_*``): :mod:`.run` (run),
:mod:`.results` (compare, plot, convert), :mod:`.info` (options, cases),
:mod:`.studies` (report, sweep, plot-sweep); :mod:`.common` holds the exit
statuses, the argument types and the reading of ``--set``.
"""

from __future__ import annotations

import argparse
import logging
import sys

from .._version import __version__
from . import info, results, run, studies
from .common import (EXIT_BAD_INPUT, EXIT_BLOWUP, EXIT_FAILED, EXIT_LIMIT,
                     EXIT_OK, setup_logging)

__all__ = ["main", "build_parser", "EXIT_OK", "EXIT_FAILED", "EXIT_BAD_INPUT",
           "EXIT_BLOWUP", "EXIT_LIMIT"]


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="sphysics2d",
        description="2D SPH of water and of water-sediment flows: a port "
        "of SPHysics2D v2.2 (its CaseN.txt files run unchanged) with the "
        "mu(I) granular rheology and a two-phase water-sediment model "
        "(TOML cases).")
    p.add_argument("--version", action="version",
                   version=f"sphysics2d {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    for group in (run, results, info, studies):
        group.add_parsers(sub)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    quiet, verbose = getattr(args, "quiet", False), getattr(args, "verbose", 0)
    setup_logging(logging.WARNING if quiet else
                  logging.DEBUG if verbose else logging.INFO)
    return args.func(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
