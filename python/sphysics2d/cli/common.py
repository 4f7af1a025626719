"""What the subcommands share: exit statuses, the messages' logger, the
argument types and the reading of ``--set``."""

from __future__ import annotations

import argparse
import logging
import math
import shlex
import sys

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_BLOWUP, EXIT_LIMIT = 0, 1, 2, 3, 4

#: The command's messages (stderr, "sphysics2d: ..."): -q warnings and
#: errors only, -v also debugging detail.
log = logging.getLogger("sphysics2d")


def parse_overrides(items, allow_case_keys: bool = False):
    """``--set name=value`` pairs: core options, read strictly and checked
    against the option table (:mod:`.options`), and, for our TOML cases,
    dotted case keys (``run.tmax=0.1``), which the case reader checks."""
    import tomllib

    from ..options import parse_option

    out, case_keys = {}, {}
    for item in items or []:
        name, sep, text = item.partition("=")
        name = name.strip()
        if sep and allow_case_keys and "." in name:
            try:
                case_keys[name] = tomllib.loads(f"v = {text}")["v"]
            except (tomllib.TOMLDecodeError, ValueError):
                case_keys[name] = text
            continue
        shown = item if len(item) <= 80 else item[:80] + "..."
        if not sep:
            raise ValueError(f"--set {shown!r}: expected NAME=VALUE")
        out[name] = parse_option(name, text, f"--set {shown}")
    return (out, case_keys) if allow_case_keys else out


def with_sets(err: Exception, items) -> str:
    """An error of the core about the options, with the ``--set`` values
    that went into them (the core names the option, not the command line)."""
    msg = str(err)
    if items and "--set" not in msg:
        msg += " [the options included " + " ".join(
            f"--set {shlex.quote(item)}" for item in items) + "]"
    return msg


def positive_real(text: str) -> float:
    """An argparse type: a finite real > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r}: must be finite and > 0")
    return value


def count(lo: int, hi: int):
    """An argparse type: a whole number in [lo, hi]."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not a whole number") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(
                f"{text}: must be {lo} to {hi}" if hi < 2**31
                else f"{text}: must be at least {lo}")
        return value
    return parse


def setup_logging(level: int) -> None:
    """Messages to stderr as ``sphysics2d: ...``, at ``level``."""
    logger = logging.getLogger("sphysics2d")
    for handler in list(logger.handlers):
        logger.removeHandler(handler)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("sphysics2d: %(message)s"))
    logger.addHandler(handler)
    logger.setLevel(level)
    logger.propagate = False
