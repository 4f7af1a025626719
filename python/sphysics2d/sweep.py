"""Studies of many runs: parameter sweeps and ladders on a Dask cluster.

A *sweep file* (TOML) names a base case, the settings to vary and the
quantities to extract from each run (the format is in ``docs/sweeps.md``)::

    [sweep]
    case = "granular_collapse_lajeunesse_coarse"

    [set]                                   # every run
    "run.tmax" = 0.15

    [grid]                                  # every combination
    "phase.glass_beads.mu_s" = [0.30, 0.45]
    eta_max = [500.0, 5000.0]               # a solver option by name

    [extract]
    front = [0.05, 0.1]
    runout = true

:func:`run` runs it on ``dask.distributed`` (a :class:`~distributed.LocalCluster`
of one single-threaded worker per core unless a scheduler address is
given) and returns a :class:`pandas.DataFrame`, one row a run; it also writes
``results.csv`` and ``results.parquet`` in the output folder, beside one
folder per run.

Each run is ``sphysics2d run CASE -o RUNDIR --set NAME=VALUE ... --restart=auto``
in a child process of the Dask task: the settings go through exactly the
path of the command line, the Fortran core's state stays in that process
(one crash or blow-up cannot touch another run or the worker), and a run
folder holds what the command leaves (outputs, ``checkpoint.npz``,
``run_summary.json``) plus ``run.log`` (the command's messages) and
``sweep_run.json`` (the settings, the command line, the outcome).  Rerunning
a sweep skips the runs whose outcome is final and continues the others
exactly from their checkpoints.

dask, distributed and pandas are imported only when a sweep runs
(``pip install 'sphysics2d[sweep]'``).
"""

from __future__ import annotations

import hashlib
import importlib
import itertools
import json
import logging
import math
import os
import re
import shlex
import signal
import subprocess
import sys
import time
import tomllib
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

__all__ = ["Sweep", "SweepError", "SweepDependencyError", "load", "run",
           "extract_quantities", "run_command", "write_results",
           "plot_results", "map_tasks", "local_cluster_size",
           "EXTRA_HINT"]

log = logging.getLogger("sphysics2d.sweep")

#: What to install when dask or pandas is missing.
EXTRA_HINT = "pip install 'sphysics2d[sweep]'"

#: The keys of each table of a sweep file.
SWEEP_KEYS = ("case", "name", "description", "output", "scheduler",
              "connect_timeout", "workers", "threads", "retries", "max_wall",
              "format")
EXTRACT_KEYS = ("front", "front_below", "runout", "final_height", "energy",
                "functions")
TABLES = ("sweep", "set", "grid", "zip", "variant", "extract")

#: Outcomes of a run that a rerun of the sweep keeps (the others run again,
#: from their checkpoints).
FINAL = ("finished", "invalid", "stopped")
#: Exit statuses of ``sphysics2d run`` (cli.EXIT_*) and the outcome each is.
OUTCOME_OF_EXIT = {0: "finished", 1: "failed", 2: "invalid", 3: "stopped",
                   4: "limit"}

RESULTS_NAME = "results"
RUN_RECORD = "sweep_run.json"
RUN_LOG = "run.log"
SWEEP_LOG = "sweep.log"
#: The columns every row has, after the run's name and its parameters.
STATUS_COLUMNS = ("status", "reason", "guard")
RUN_COLUMNS = ("steps", "t_end", "wall_time_s", "particles", "attempts",
               "reused")


class SweepError(ValueError):
    """A sweep file, or a setting given with it, that cannot be run; the
    message names the file, the key and the value."""


class SweepDependencyError(SweepError, ImportError):
    """dask.distributed or pandas is not installed."""


class RunCrashed(RuntimeError):
    """A run's process ended by a signal or an unexpected exit status (the
    Dask task fails, and is retried up to the sweep's ``retries``)."""


# ------------------------------------------------------------------ reading

@dataclass
class Extract:
    """The quantities to extract from each finished run."""

    front: list[float] = field(default_factory=list)
    front_below: float | None = None
    runout: bool = False
    final_height: bool = False
    energy: list[float] = field(default_factory=list)
    #: column name -> "module:function"
    functions: dict[str, str] = field(default_factory=dict)

    def columns(self) -> list[str]:
        cols = [f"front@{t:g}" for t in self.front]
        if self.runout:
            cols.append("runout")
        if self.final_height:
            cols.append("final_height")
        for t in self.energy:
            cols += [f"KE_fluid@{t:g}", f"PE_fluid@{t:g}"]
        return cols + list(self.functions)

    def as_dict(self) -> dict:
        return {"front": list(self.front), "front_below": self.front_below,
                "runout": self.runout, "final_height": self.final_height,
                "energy": list(self.energy), "functions": dict(self.functions)}

    def digest(self) -> str:
        return _digest(self.as_dict())


@dataclass
class Sweep:
    """A sweep as read from its file (:func:`load`)."""

    source: str
    #: the case as given (a bundled name or a path) and the file it is
    case: str
    case_path: Path
    #: the fixed settings of every run, then each run's own
    settings: dict[str, Any]
    runs: list[dict[str, Any]]
    #: the names that vary, in the order of the file
    parameters: list[str]
    extract: Extract
    name: str = "sweep"
    description: str = ""
    output: Path | None = None
    scheduler: str | None = None
    connect_timeout: float = 10.0
    workers: int | None = None
    threads: int = 1
    retries: int = 1
    max_wall: float | None = None
    format: str = "sphysics,hdf5"
    #: folder of the sweep file (its module:function quantities are found
    #: there too)
    folder: Path = field(default_factory=Path.cwd)
    #: the case's [analysis] table (TOML cases), for runout and height
    analysis: dict = field(default_factory=dict)

    @property
    def is_toml(self) -> bool:
        return self.case_path.suffix == ".toml"

    def case_digest(self) -> str:
        return hashlib.sha256(self.case_path.read_bytes()).hexdigest()


def _shown(value: Any, limit: int = 80) -> str:
    try:
        text = json.dumps(value)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _flatten(table: Mapping, prefix: str = "") -> dict[str, Any]:
    """``{"phase": {"sand": {"rho0": 2}}}`` (TOML's unquoted dotted keys) as
    ``{"phase.sand.rho0": 2}``; quoted dotted keys stay as they are."""
    out = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, f"{name}."))
        else:
            out[name] = value
    return out


def _check_value(value: Any, where: str) -> None:
    """A setting's value: a number, a string, a boolean, or a list of them."""
    ok = (bool, int, float, str)
    if isinstance(value, list):
        if not value or not all(isinstance(v, ok) for v in value):
            raise SweepError(f"{where}: must be a number, a string, true or "
                             "false, or a non-empty list of them")
    elif not isinstance(value, ok):
        raise SweepError(f"{where}: must be a number, a string, true or false")


def _known(options: Mapping, case) -> str:
    return ("solver options (sphysics2d options lists them)"
            + (" or the case's TABLE.KEY / phase|block|wall|gate.NAME_OR_N.KEY"
               if case is not None else ""))


def _check_name(name: str, case, where: str) -> None:
    """A setting's name: a solver option, or for a TOML case one of its
    dotted keys; ``case`` is the loaded TOML case (None: an original case
    file)."""
    from .options import OPTIONS

    if "." not in name:
        if name not in OPTIONS:
            raise SweepError(f"{where}: no solver option {name!r}; expected "
                             + _known(OPTIONS, case))
        return
    if case is None:
        raise SweepError(f"{where}: dotted names are the keys of a TOML "
                         "case; the base case is an original case file, "
                         "which takes solver options by name only")
    singles = {"run": case.run, "numerics": case.numerics,
               "boundary": case.boundary, "interface": case.interface,
               "analysis": case.analysis}
    lists = {"phase": case.phases, "block": case.blocks, "wall": case.walls,
             "gate": case.gates}
    parts = name.split(".")
    if parts[0] in singles and len(parts) == 2:
        table = singles[parts[0]]
        if table is None:
            raise SweepError(f"{where}: the case has no [{parts[0]}] table")
    elif parts[0] in lists and len(parts) == 3:
        items = lists[parts[0]]
        label = parts[1]
        found = [t for i, t in enumerate(items)
                 if (label.isdigit() and int(label) == i + 1)
                 or getattr(t, "name", None) == label]
        if not found:
            names = [getattr(t, "name", None) for t in items]
            named = [n for n in names if n]
            raise SweepError(
                f"{where}: the case has no [[{parts[0]}]] {label!r} (it has "
                f"{len(items)}" + (f": {', '.join(named)}" if named else "")
                + "; name one by its name or its number from 1)")
        table = found[0]
    else:
        raise SweepError(f"{where}: expected a solver option or TABLE.KEY "
                         "or phase|block|wall|gate.NAME_OR_N.KEY")
    key = parts[-1]
    if key not in type(table).keys():
        raise SweepError(f"{where}: unknown key {key!r} of "
                         f"{type(table).TABLE} (known: "
                         f"{', '.join(type(table).keys())})")


def _number(value, where: str, *, lo: float | None = None,
            integer: bool = False, positive: bool = False) -> float:
    kinds = (int,) if integer else (int, float)
    if isinstance(value, bool) or not isinstance(value, kinds) or (
            isinstance(value, float) and not math.isfinite(value)):
        raise SweepError(f"{where}: must be a finite "
                         + ("whole number" if integer else "number"))
    if positive and value <= 0:
        raise SweepError(f"{where}: must be > 0")
    if lo is not None and value < lo:
        raise SweepError(f"{where}: must be at least {lo:g}")
    return value


def _times(value, where: str) -> list[float]:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        value = [value]
    if not isinstance(value, list) or not value:
        raise SweepError(f"{where}: must be a time (s) or a non-empty list "
                         "of times")
    return [float(_number(v, f"{where} (item {i + 1} = {_shown(v)})", lo=0))
            for i, v in enumerate(value)]


def _function(spec: Any, where: str, folder: Path) -> Callable:
    """The function of a ``module:function`` quantity (imported here to
    check it; the workers import it again, with the sweep file's folder on
    their path)."""
    if not (isinstance(spec, str) and re.fullmatch(
            r"[A-Za-z_][\w.]*:[A-Za-z_][\w.]*", spec)):
        raise SweepError(f"{where}: expected 'module:function' (a function "
                         "of the run's sphysics2d.load() Dataset)")
    try:
        return _import_function(spec, folder)
    except Exception as err:  # noqa: BLE001 -- whatever the import raised
        raise SweepError(f"{where}: cannot import it: "
                         f"{type(err).__name__}: {err}") from None


def _import_function(spec: str, folder: Path | None) -> Callable:
    module, _, attr = spec.partition(":")
    if folder is not None and str(folder) not in sys.path:
        sys.path.insert(0, str(folder))
    obj = importlib.import_module(module)
    for part in attr.split("."):
        obj = getattr(obj, part)
    if not callable(obj):
        raise TypeError(f"{spec} is not callable")
    return obj


def _extract(table: Any, src: str, folder: Path) -> Extract:
    if table is None:
        return Extract()
    if not isinstance(table, dict):
        raise SweepError(f"{src}: [extract] must be a table")
    ex = Extract()
    for key, value in table.items():
        where = f"{src}: [extract] key {key!r} = {_shown(value)}"
        if key not in EXTRACT_KEYS:
            raise SweepError(f"{src}: [extract]: unknown key {key!r} (known: "
                             f"{', '.join(EXTRACT_KEYS)})")
        if key in ("front", "energy"):
            setattr(ex, key, _times(value, where))
        elif key == "front_below":
            ex.front_below = float(_number(value, where))
        elif key in ("runout", "final_height"):
            if not isinstance(value, bool):
                raise SweepError(f"{where}: must be true or false")
            setattr(ex, key, value)
        else:
            items = value
            if isinstance(value, list):
                items = {}
                for v in value:
                    items[str(v).rpartition(":")[2]
                          if isinstance(v, str) else str(v)] = v
            if not isinstance(items, dict) or not items:
                raise SweepError(f"{where}: expected a list of "
                                 "'module:function' or a table COLUMN = "
                                 "'module:function'")
            for col, spec in items.items():
                _function(spec, f"{src}: [extract] functions {col!r} = "
                          f"{_shown(spec)}", folder)
                ex.functions[str(col)] = spec
    return ex


def _resolve_case(text: Any, src: str, folder: Path) -> Path:
    from .paths import resolve_case

    where = f"{src}: [sweep] key 'case' = {_shown(text)}"
    if not isinstance(text, str) or not text.strip():
        raise SweepError(f"{where}: expected a case file or the name of a "
                         "bundled case")
    near = folder / text
    if Path(text).is_absolute() or near.exists():
        path = Path(text) if Path(text).is_absolute() else near
        if not path.is_file():
            raise SweepError(f"{where}: {path} is not a file")
        return path.resolve()
    try:
        return resolve_case(text).resolve()
    except FileNotFoundError:
        raise SweepError(f"{where}: no such case file beside the sweep file "
                         "nor a bundled case (sphysics2d cases lists them)"
                         ) from None


def _combine(data: dict, src: str) -> tuple[list[dict], dict[str, str]]:
    """The runs of [grid] (every combination), [zip] (lists taken
    together) and [[variant]] (one run each): each variant with each grid
    point with each zip row."""
    where_of, label_of = {}, {}
    grid = _flatten(data.get("grid") or {})
    zipped = _flatten(data.get("zip") or {})
    variants = data.get("variant")
    for table, items in (("grid", grid), ("zip", zipped)):
        if table in data and not isinstance(data[table], dict):
            raise SweepError(f"{src}: [{table}] must be a table")
        if table in data and not items:
            raise SweepError(f"{src}: [{table}] is empty: give each "
                             "parameter a list of values")
        for name, values in items.items():
            where = f"{src}: [{table}] key {name!r} = {_shown(values)}"
            if not isinstance(values, list):
                raise SweepError(f"{where}: must be a list of values")
            if not values:
                raise SweepError(f"{where}: an empty list gives no run")
            for i, v in enumerate(values):
                _check_value(v, f"{where}: item {i + 1} = {_shown(v)}")
            if name in where_of:
                raise SweepError(f"{where}: {name!r} is also in "
                                 f"{where_of[name]}")
            where_of[name] = f"[{table}]"
            label_of[name] = f"[{table}] key {name!r} = {_shown(values)}"
    if zipped:
        lengths = {name: len(v) for name, v in zipped.items()}
        if len(set(lengths.values())) > 1:
            raise SweepError(f"{src}: [zip]: the lists must be of one length; "
                             "they are " + ", ".join(
                                 f"{k} {n}" for k, n in lengths.items()))
    if variants is not None:
        if not isinstance(variants, list) or not all(
                isinstance(v, dict) for v in variants):
            raise SweepError(f"{src}: variant must be an array of tables "
                             "([[variant]])")
        if not variants:
            raise SweepError(f"{src}: [[variant]]: no variant")
        flat = []
        for k, v in enumerate(variants):
            v = _flatten(v)
            for name, value in v.items():
                where = (f"{src}: [[variant]] {k + 1} key {name!r} = "
                         f"{_shown(value)}")
                _check_value(value, where)
                if name in where_of and where_of[name] != "[[variant]]":
                    raise SweepError(f"{where}: {name!r} is also in "
                                     f"{where_of[name]}")
                where_of[name] = "[[variant]]"
                label_of.setdefault(name, f"[[variant]] {k + 1} key {name!r} "
                                          f"= {_shown(value)}")
            flat.append(v)
        variants = flat
    if not (grid or zipped or variants):
        raise SweepError(f"{src}: no runs: give a [grid] (every combination), "
                         "a [zip] (lists taken together) or [[variant]] "
                         "tables (one run each)")
    grid_rows = [dict(zip(grid, combo))
                 for combo in itertools.product(*grid.values())] or [{}]
    zip_rows = [dict(zip(zipped, row))
                for row in zip(*zipped.values())] or [{}]
    runs = []
    for v in variants or [{}]:
        for g in grid_rows:
            for z in zip_rows:
                runs.append({**v, **g, **z})
    return runs, label_of


def load(source: str | os.PathLike | Mapping, *,
         base: str | os.PathLike | None = None) -> Sweep:
    """A sweep from its TOML file (or from the same tables as a dict, whose
    paths are taken from ``base``, default the current folder).

    Raises :class:`SweepError` naming the file, the key and the value:
    an unknown table or key, a parameter that is neither a solver option
    nor a key of the case, an empty grid, lists of a zip of unequal lengths,
    a quantity function that does not import, a case that is not found."""
    if isinstance(source, Mapping):
        data, src = dict(source), "<dict>"
        folder = Path(base) if base is not None else Path.cwd()
        stem = "sweep"
    else:
        path = Path(source)
        src = str(source)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise SweepError(f"{src}: no such sweep file") from None
        except IsADirectoryError:
            raise SweepError(f"{src}: is a folder, not a sweep file") from None
        except (OSError, UnicodeDecodeError) as err:
            raise SweepError(f"{src}: cannot read it: {err}") from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise SweepError(f"{src}: not TOML: {err}") from None
        folder = path.resolve().parent
        stem = path.stem
    for key in data:
        if key not in TABLES:
            raise SweepError(f"{src}: unknown table or key {key!r} (known: "
                             + ", ".join(f"[{t}]" for t in TABLES[:3])
                             + ", [zip], [[variant]], [extract])")
    head = data.get("sweep")
    if not isinstance(head, dict):
        raise SweepError(f"{src}: a [sweep] table with the key 'case' is "
                         "required")
    for key in head:
        if key not in SWEEP_KEYS:
            raise SweepError(f"{src}: [sweep]: unknown key {key!r} = "
                             f"{_shown(head[key])} (known: "
                             f"{', '.join(SWEEP_KEYS)})")
    if "case" not in head:
        raise SweepError(f"{src}: [sweep]: the key 'case' is required (a "
                         "case file or the name of a bundled case)")
    case_path = _resolve_case(head["case"], src, folder)
    case = None
    analysis = {}
    if case_path.suffix == ".toml":
        from .input.case import CaseError, load_case

        try:
            case = load_case(case_path)
        except CaseError as err:
            raise SweepError(f"{src}: [sweep] key 'case' = "
                             f"{_shown(head['case'])}: {err}") from None
        analysis = case.analysis.to_dict()
    settings = _flatten(data.get("set") or {})
    if "set" in data and not isinstance(data["set"], dict):
        raise SweepError(f"{src}: [set] must be a table")
    for name, value in settings.items():
        where = f"{src}: [set] key {name!r} = {_shown(value)}"
        _check_value(value, where)
        _check_name(name, case, where)
    runs, label_of = _combine(data, src)
    names = list(label_of)
    for name, label in label_of.items():
        if name in settings:
            raise SweepError(f"{src}: {label}: it is in [set] too; a "
                             "setting is either fixed or varied")
        _check_name(name, case, f"{src}: {label}")
    seen = {}
    for k, r in enumerate(runs):
        key = _digest(r)
        if key in seen:
            raise SweepError(f"{src}: runs {seen[key] + 1} and {k + 1} have "
                             f"the same settings ({_shown(r)})")
        seen[key] = k
    extract = _extract(data.get("extract"), src, folder)
    clash = set(extract.columns()) & (set(names) | set(STATUS_COLUMNS)
                                      | set(RUN_COLUMNS) | {"run"})
    if clash:
        raise SweepError(f"{src}: [extract]: column(s) {sorted(clash)} clash "
                         "with the parameters or the table's own columns")
    sw = Sweep(source=src, case=head["case"], case_path=case_path,
               settings=settings, runs=runs, parameters=names,
               extract=extract, name=stem, folder=folder, analysis=analysis)
    for key in ("name", "description", "scheduler", "format"):
        if key in head:
            value = head[key]
            if not isinstance(value, str) or not value.strip():
                raise SweepError(f"{src}: [sweep] key {key!r} = "
                                 f"{_shown(value)}: must be a non-empty text")
            setattr(sw, key, value.strip())
    if "format" in head:
        formats = {f.strip() for f in sw.format.split(",") if f.strip()}
        bad = formats - {"sphysics", "hdf5", "vtkhdf"}
        if bad or not formats:
            raise SweepError(f"{src}: [sweep] key 'format' = "
                             f"{_shown(head['format'])}: use sphysics, hdf5, "
                             "vtkhdf, comma-separated")
        if "hdf5" not in formats and "sphysics" not in formats:
            raise SweepError(f"{src}: [sweep] key 'format' = "
                             f"{_shown(head['format'])}: the quantities are "
                             "read from hdf5 or sphysics outputs; keep one")
    if "output" in head:
        value = head["output"]
        if not isinstance(value, str) or not value.strip():
            raise SweepError(f"{src}: [sweep] key 'output' = {_shown(value)}:"
                             " must be a folder")
        sw.output = folder / value
    for key, integer, lo in (("workers", True, 1), ("threads", True, 1),
                             ("retries", True, 0)):
        if key in head:
            setattr(sw, key, int(_number(head[key], f"{src}: [sweep] key "
                                         f"{key!r} = {_shown(head[key])}",
                                         lo=lo, integer=integer)))
    for key in ("connect_timeout", "max_wall"):
        if key in head:
            setattr(sw, key, float(_number(head[key], f"{src}: [sweep] key "
                                           f"{key!r} = {_shown(head[key])}",
                                           positive=True)))
    return sw


# ---------------------------------------------------------------- the runs

def _digest(value: Any) -> str:
    return hashlib.sha256(json.dumps(value, sort_keys=True, default=str)
                          .encode()).hexdigest()


def _text(value: Any, toml: bool) -> str:
    """A value as ``--set NAME=TEXT`` takes it: TOML text for a case key,
    the option's own text (a number or a name) for a solver option."""
    if isinstance(value, bool):
        return ("true" if value else "false") if toml else str(int(value))
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else (
            "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf"))
    if isinstance(value, int):
        return str(value)
    if isinstance(value, list):
        return "[" + ", ".join(_text(v, True) for v in value) + "]"
    return json.dumps(value) if toml else str(value)


def _value_text(value: Any) -> str:
    """A value in a run folder's name."""
    if isinstance(value, float):
        text = f"{value:.6g}"
    elif isinstance(value, list):
        text = "-".join(_value_text(v) for v in value)
    else:
        text = str(value).lower() if isinstance(value, bool) else str(value)
    return re.sub(r"[^A-Za-z0-9.+-]+", "-", text).strip("-") or "x"


def run_name(params: Mapping[str, Any], digest: str) -> str:
    """A run's folder: its parameters (the last part of each dotted name)
    and the first 8 hex digits of the digest of all its settings."""
    parts = [f"{re.sub(r'[^A-Za-z0-9_]+', '_', k.rsplit('.', 1)[-1])}="
             f"{_value_text(v)}" for k, v in params.items()]
    name = "_".join(parts)
    if len(name) > 96:
        name = name[:96].rstrip("_=-")
    return f"{name}_{digest[:8]}" if name else f"run_{digest[:8]}"


def run_command(sweep: Sweep, params: Mapping[str, Any], rundir: str | Path,
                *, program: Sequence[str] = ("sphysics2d",)) -> list[str]:
    """The command line of one run (what the sweep runs, and what reruns
    it alone): ``sphysics2d run CASE -o RUNDIR --set ...``."""
    words = [*program, "run", str(sweep.case_path), "-o", str(rundir),
             "--threads", str(sweep.threads), "--restart=auto", "--format",
             sweep.format]
    if sweep.max_wall is not None:
        words += ["--max-wall", repr(sweep.max_wall)]
    for name, value in {**sweep.settings, **params}.items():
        words += ["--set", f"{name}={_text(value, '.' in name)}"]
    return words


def _jobs(sweep: Sweep, outdir: Path) -> list[dict]:
    case_digest = sweep.case_digest()
    jobs = []
    for params in sweep.runs:
        digest = _digest({"case": case_digest,
                          "settings": {**sweep.settings, **params}})
        name = run_name(params, digest)
        rundir = outdir / name
        jobs.append({
            "name": name, "rundir": str(rundir), "params": dict(params),
            "digest": digest,
            "argv": run_command(sweep, params, rundir, program=()),
            "shown": shlex.join(run_command(sweep, params, rundir)),
            "threads": sweep.threads,
            "extract": sweep.extract.as_dict(),
            "extract_digest": sweep.extract.digest(),
            "analysis": dict(sweep.analysis),
            "folder": str(sweep.folder),
        })
    return jobs


def _read_json(path: Path) -> dict:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _write_record(rundir: Path, record: dict) -> None:
    from .io.sphysics_io import atomic_write_text

    atomic_write_text(rundir / RUN_RECORD, json.dumps(
        record, indent=2, default=_json_default, allow_nan=False) + "\n")


def _json_default(value):
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating,)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.bool_):
        return bool(value)
    return str(value)


def _clean(value):
    """A row value fit for JSON (NaN as None)."""
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def _final_row(job: dict) -> dict | None:
    """The stored row of a run whose outcome is final and whose quantities
    are those asked now, else None."""
    record = _read_json(Path(job["rundir"]) / RUN_RECORD)
    if (record.get("digest") == job["digest"]
            and record.get("outcome") in FINAL
            and record.get("extract_digest") == job["extract_digest"]
            and isinstance(record.get("row"), dict)):
        return record["row"]
    return None


def _outcome_on_disk(rundir: Path, digest: str) -> str | None:
    """A final outcome that the run folder records (``sweep_run.json`` of
    the same settings, or a run summary saying it finished)."""
    record = _read_json(rundir / RUN_RECORD)
    if record.get("digest") == digest and record.get("outcome") in FINAL:
        return record["outcome"]
    summary = _read_json(rundir / "run_summary.json")
    if record.get("digest") in (None, digest) and \
            summary.get("status") == "finished":
        return "finished"
    return None


def _reason_from_log(log_text: str) -> str:
    """The command's last error or warning line in this attempt's log."""
    lines = [ln[len("sphysics2d: "):] for ln in log_text.splitlines()
             if ln.startswith("sphysics2d: ")]
    skip = ("t = ", "removed ", "restarted ", "case ")
    keep = [ln for ln in lines if not ln.startswith(skip)]
    text = keep[-1] if keep else (log_text.strip().splitlines() or [""])[-1]
    return text[:500]


def _die_with_parent() -> None:
    """Ask Linux to kill this process when its parent (the Dask worker)
    dies, so that a lost worker leaves no run behind writing its folder."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)          # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _child_watched(parent: int) -> bool:
    """In the process of a run: die with the worker ``parent``; False if it
    has died already."""
    _die_with_parent()
    return os.getppid() == parent


#: The program of a run's process (``python -c``, arguments: the worker's
#: process id, then those of ``sphysics2d run``): watched by its worker,
#: then the command line's ``main``.  The command is a program of its own
#: here, so this module imports nothing of the command line.
_CHILD = ("import signal, sys\n"
          "from sphysics2d.sweep import _child_watched\n"
          "if not _child_watched(int(sys.argv[1])):\n"
          "    sys.exit(128 + signal.SIGKILL)   # the worker died meanwhile\n"
          "from sphysics2d.cli import main\n"
          "sys.exit(main(sys.argv[2:]))\n")


def _stop_requested(event_name: str | None) -> bool:
    if not event_name:
        return False
    try:
        from distributed import Event

        return Event(event_name).is_set()
    except Exception:  # noqa: BLE001 -- no scheduler: nothing asked
        return False


def _lock(rundir: Path):
    """An exclusive lock on the run folder (POSIX): a second sweep, or a
    task rescheduled while the old run is still dying, waits for it."""
    try:
        import fcntl
    except ImportError:
        return None
    fd = os.open(rundir / ".sweep.lock", os.O_RDWR | os.O_CREAT, 0o644)
    deadline = time.monotonic() + 60
    while True:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return fd
        except BlockingIOError:
            if time.monotonic() > deadline:
                os.close(fd)
                raise RunCrashed(f"{rundir}: another process has held the "
                                 "run folder for 60 s (a second sweep "
                                 "writing the same folder?)") from None
            time.sleep(0.5)


def run_task(job: dict, stop_event: str | None = None) -> dict:
    """One run of a sweep (the Dask task): the run unless its folder
    records a final outcome, then its quantities.  Returns the row."""
    rundir = Path(job["rundir"])
    rundir.mkdir(parents=True, exist_ok=True)
    record = _read_json(rundir / RUN_RECORD)
    if record.get("digest") != job["digest"]:
        record = {}
    record.update({"format": "sphysics2d-sweep-run", "name": job["name"],
                   "digest": job["digest"], "parameters": job["params"],
                   "command": job["shown"]})
    outcome = _outcome_on_disk(rundir, job["digest"])
    reason = record.get("reason", "") if outcome else ""
    exit_status = record.get("exit_status")
    if outcome is None:
        fd = _lock(rundir)
        try:
            outcome, reason, exit_status = _attempt(job, rundir, record,
                                                    stop_event, fd)
        finally:
            if fd is not None:
                os.close(fd)
    summary = _read_json(rundir / "run_summary.json")
    row = _row(job, outcome, reason, summary, record)
    if outcome == "finished":
        quantities, problems = extract_quantities(
            rundir, Extract(**job["extract"]), job["analysis"],
            folder=Path(job["folder"]))
        row.update(quantities)
        if problems:
            row["reason"] = "; ".join(problems)[:1000]
    record.update({"outcome": outcome, "reason": row["reason"],
                   "exit_status": exit_status,
                   "extract_digest": job["extract_digest"],
                   "row": {k: _clean(v) for k, v in row.items()}})
    _write_record(rundir, record)
    return row


def _attempt(job: dict, rundir: Path, record: dict, stop_event: str | None,
             lock_fd: int | None) -> tuple[str, str, int | None]:
    """Run the command once (continuing from the checkpoint if there is
    one); the outcome, its reason and the exit status.  Raises
    :class:`RunCrashed` when the process dies by a signal or exits
    unexpectedly."""
    attempts = int(record.get("attempts", 0)) + 1
    record["attempts"] = attempts
    record["outcome"] = "running"
    try:
        from distributed import get_worker

        record["worker"] = get_worker().address
    except (ImportError, ValueError):
        record["worker"] = None
    env = dict(os.environ, OMP_NUM_THREADS=str(job["threads"]))
    argv = [sys.executable, "-c", _CHILD, str(os.getpid()), *job["argv"]]
    logpath = rundir / RUN_LOG
    with open(logpath, "ab") as logf:
        start_offset = logf.tell()
        stamp = time.strftime("%Y-%m-%d %H:%M:%S")
        logf.write(f"# sphysics2d sweep: attempt {attempts} at {stamp} on "
                   f"{record['worker'] or 'this machine'}\n# {job['shown']}\n"
                   .encode())
        logf.flush()
        proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=logf,
                                stderr=subprocess.STDOUT, env=env,
                                start_new_session=True,
                                pass_fds=() if lock_fd is None else (lock_fd,))
        record["pid"] = proc.pid
        _write_record(rundir, record)
        stopped = False
        try:
            last_check = time.monotonic()
            while True:
                try:
                    code = proc.wait(timeout=0.5)
                    break
                except subprocess.TimeoutExpired:
                    pass
                if time.monotonic() - last_check > 2.0:
                    last_check = time.monotonic()
                    if _stop_requested(stop_event):
                        stopped = True
                        _end(proc)
        except BaseException:
            _end(proc)
            raise
        code = proc.returncode
    record["exit_status"] = code
    record["pid"] = None
    with open(logpath, "rb") as fh:
        fh.seek(start_offset)
        text = fh.read().decode("utf-8", "replace")
    if stopped:
        return "interrupted", "the sweep was stopped", code
    if code in OUTCOME_OF_EXIT:
        outcome = OUTCOME_OF_EXIT[code]
        summary = _read_json(rundir / "run_summary.json")
        stop = summary.get("stop") if isinstance(summary.get("stop"),
                                                 dict) else None
        if outcome in ("stopped", "limit") and stop and stop.get("message"):
            reason = str(stop["message"])[:500]
        else:
            reason = "" if outcome == "finished" else _reason_from_log(text)
        return outcome, reason, code
    how = (f"killed by signal {-code} ({signal.Signals(-code).name})"
           if code < 0 and -code in signal.Signals._value2member_map_
           else f"exit status {code}")
    record["outcome"] = "crashed"
    record["reason"] = f"the run's process was {how}: {_reason_from_log(text)}"
    _write_record(rundir, record)
    raise RunCrashed(f"{job['name']}: {record['reason']}")


def _end(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _row(job: dict, outcome: str, reason: str, summary: dict,
         record: dict) -> dict:
    steps = summary.get("steps", {}) if isinstance(summary.get("steps"),
                                                   dict) else {}
    times = summary.get("time", {}) if isinstance(summary.get("time"),
                                                  dict) else {}
    guards = summary.get("guards", {}) if isinstance(summary.get("guards"),
                                                     dict) else {}
    parts = summary.get("particles", {}) if isinstance(
        summary.get("particles"), dict) else {}
    row = {"run": job["name"], **job["params"], "status": outcome,
           "reason": reason or "", "guard": guards.get("stopped_by") or ""}
    row.update({c: math.nan for c in Extract(**job["extract"]).columns()})
    row.update({"steps": steps.get("total"), "t_end": times.get("end"),
                "wall_time_s": summary.get("wall_time_s"),
                "particles": parts.get("total"),
                "attempts": int(record.get("attempts", 0)),
                "reused": False})
    for key in ("steps", "t_end", "wall_time_s", "particles"):
        if row[key] is None:
            row[key] = math.nan
    return row


# ------------------------------------------------------------- quantities

def _dx_of(ds) -> float:
    dx = ds.attrs.get("dx")
    if isinstance(dx, (int, float)) and dx > 0:
        return float(dx)
    h = ds.attrs.get("h")
    return float(h) / 1.3 if isinstance(h, (int, float)) and h > 0 else 0.0


def extract_quantities(rundir: str | Path, extract: Extract,
                       analysis: Mapping | None = None, *,
                       folder: Path | None = None) -> tuple[dict, list[str]]:
    """The quantities of a finished run (its folder): a dict column ->
    value, and the problems met (a quantity that cannot be had is NaN).

    * ``front@T``: the largest x of the active fluid particles (below
      ``front_below`` if set) in the frame nearest T, NaN without a frame
      within half an output interval;
    * ``runout``: the deposit's runout at the last frame (the largest
      distance from the case's ``[analysis] x_origin`` of the particles more
      than half a spacing above its ``z_floor``, grains detached by more
      than three spacings left out), as ``sphysics2d report accuracy``;
    * ``final_height``: the height above ``z_floor`` of the highest fluid
      particle within a quarter of ``[analysis] length`` of ``x_origin``
      at the last frame;
    * ``KE_fluid@T``, ``PE_fluid@T``: the fluid's energies (J/m) from the
      ENERGY series, linearly between its lines;
    * each function of ``functions``: called with the run's
      :func:`sphysics2d.load` Dataset; a number, or a dict of numbers (one
      column ``NAME.KEY`` each).
    """
    from .io.dataset import load as load_run
    from .plotting.figures import frames_at
    from .analysis.measures import deposit_height, runout

    analysis = dict(analysis or {})
    out = {c: math.nan for c in extract.columns()}
    problems = []
    if not out:
        return out, problems
    try:
        ds = load_run(rundir)
    except Exception as err:  # noqa: BLE001 -- a damaged run folder
        return out, [f"cannot read the run: {type(err).__name__}: {err}"]
    kind = np.asarray(ds["kind"].values)
    fluid = kind == 2
    times = np.asarray(ds["time"].values, dtype=float)
    active = (np.asarray(ds["active"].values, dtype=bool)
              if "active" in ds else np.ones((len(times), len(kind)), bool))
    dx = _dx_of(ds)
    x_centre = float(analysis.get("x_origin", 0.0) or 0.0)
    z_floor = float(analysis.get("z_floor", 0.0) or 0.0)
    if extract.front:
        out_interval = ds.attrs.get("out")
        picks, _missing = frames_at(times, extract.front,
                                    float(out_interval) if out_interval
                                    else None)
        for t in extract.front:
            i = int(np.argmin(np.abs(times - t))) if len(times) else -1
            if i < 0 or i not in picks:
                continue
            x = np.asarray(ds["x"].values[i])
            sel = fluid & active[i]
            if extract.front_below is not None:
                sel &= np.asarray(ds["z"].values[i]) < extract.front_below
            out[f"front@{t:g}"] = float(x[sel].max()) if sel.any() else math.nan
    if extract.runout or extract.final_height:
        i = len(times) - 1
        x, z = np.asarray(ds["x"].values[i]), np.asarray(ds["z"].values[i])
        sel = fluid & active[i]
        if extract.runout:
            side = {"left": "left", "right": "right"}.get(
                str(analysis.get("released", "both")), "both")
            out["runout"] = runout(x, z, sel, x_centre=x_centre,
                                   z_floor=z_floor, min_height=0.5 * dx,
                                   max_gap=3 * dx if dx else None, side=side)
        if extract.final_height:
            length = analysis.get("length")
            if not length:
                x0 = np.asarray(ds["x"].values[0])[fluid]
                length = float(np.max(np.abs(x0 - x_centre))) if len(x0) else 0
            out["final_height"] = deposit_height(
                x, z, sel, x_centre=x_centre, z_floor=z_floor,
                half_width=0.25 * float(length), top_offset=0.5 * dx)
    if extract.energy:
        if "energy_time" in ds.coords and "KE_fluid" in ds:
            et = np.asarray(ds["energy_time"].values, dtype=float)
            # past the last line (or before the first) by at most the
            # spacing of the lines: that line
            reach = float(np.median(np.diff(et))) if len(et) > 1 else 0.0
            for t in extract.energy:
                if not len(et) or not (et[0] - reach <= t <= et[-1] + reach):
                    continue
                for col in ("KE_fluid", "PE_fluid"):
                    out[f"{col}@{t:g}"] = float(np.interp(
                        t, et, np.asarray(ds[col].values, dtype=float)))
        else:
            problems.append("the run has no ENERGY series")
    for col, spec in extract.functions.items():
        try:
            fn = _import_function(spec, folder)
            value = fn(ds)
        except Exception as err:  # noqa: BLE001 -- the user's function
            problems.append(f"quantity {col!r} ({spec}): "
                            f"{type(err).__name__}: {err}")
            continue
        if isinstance(value, Mapping):
            out.pop(col, None)
            for k, v in value.items():
                out[f"{col}.{k}"] = _scalar(v, col, spec, problems)
        else:
            out[col] = _scalar(value, col, spec, problems)
    return out, problems


def _scalar(value, col, spec, problems):
    if isinstance(value, (bool, np.bool_, str)):
        return value if not isinstance(value, np.bool_) else bool(value)
    try:
        arr = np.asarray(value, dtype=float)
        if arr.ndim == 0:
            return float(arr)
    except (TypeError, ValueError):
        pass
    problems.append(f"quantity {col!r} ({spec}) gave {type(value).__name__}, "
                    "not a number")
    return math.nan


# ------------------------------------------------------------- the cluster

def _need(module: str):
    try:
        return importlib.import_module(module)
    except ImportError as err:
        raise SweepDependencyError(
            f"sphysics2d sweep needs {module.split('.')[0]} ({err}): "
            f"{EXTRA_HINT}") from None


def local_cluster_size(threads: int = 1) -> int:
    """Workers of the default cluster: one per core (of those this process
    may use), each running one run of ``threads`` threads."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:
        cores = os.cpu_count() or 1
    return max(1, cores // max(threads, 1))


def _connect(scheduler: str | None, workers: int, threads: int,
             timeout: float, where: str, processes: bool = True):
    """A Dask client (and the LocalCluster it owns, or None).  The
    LocalCluster's workers are processes (``processes``: the tasks run the
    core themselves) or threads of this process (the tasks of a sweep,
    each of which runs its run in a process of its own)."""
    distributed = _need("distributed")
    _need("pandas")
    if scheduler:
        try:
            client = distributed.Client(scheduler, timeout=timeout,
                                        set_as_default=False)
        except Exception as err:  # noqa: BLE001 -- refused, timed out, bad address
            text = str(err).strip() or type(err).__name__
            raise SweepError(f"{where} {scheduler!r}: no Dask scheduler "
                             f"answered within {timeout:g} s ({text})"
                             ) from None
        return client, None
    import dask

    # one task at a time on each single-threaded worker, so that the count
    # of tasks in progress is the count of runs running.  A sweep's workers
    # are threads of this process: its task only starts its run's own
    # process and waits for it, and worker processes would take a second to
    # start, a tenth of a short ladder's time on two cores (docs/design.md,
    # "Sweeps")
    extra = ({"env": {"OMP_NUM_THREADS": str(threads)}} if processes
             else {})
    with dask.config.set({"distributed.scheduler.worker-saturation": 1.0}):
        cluster = distributed.LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=processes,
            dashboard_address=None, silence_logs=logging.ERROR, **extra)
        client = distributed.Client(cluster, set_as_default=False)
    return client, cluster


class _Reporter:
    """Runs done / running / failed with an ETA, to the log (the terminal
    through the ``sphysics2d`` logger, and the sweep's ``sweep.log``)."""

    def __init__(self, total: int, reused: int, every: float):
        self.total, self.reused, self.every = total, reused, every
        self.start = self.last = time.monotonic()
        self.done = reused
        self.failed = 0
        self.done_here = 0      # runs finished by this sweep process

    def line(self, running: int) -> str:
        left = self.total - self.done
        elapsed = time.monotonic() - self.start
        if left == 0:
            eta = f"all done in {elapsed:.0f} s"
        elif self.done_here:
            eta = (f"about {elapsed / self.done_here * left:.0f} s to go")
        else:
            eta = "time to go not known yet"
        failed = f", {self.failed} failed" if self.failed else ""
        waiting = max(left - running, 0)
        return (f"sweep: {self.done} of {self.total} runs done{failed}, "
                f"{running} running, {waiting} waiting; {eta}")

    def finished(self, row: dict, running: int) -> None:
        self.done += 1
        self.done_here += 1
        if row.get("status") not in ("finished",):
            self.failed += 1
        wall = row.get("wall_time_s")
        wall = (f" in {wall:.1f} s" if isinstance(wall, float)
                and math.isfinite(wall) else "")
        why = f" ({row['reason']})" if row.get("reason") else ""
        log.info(f"{row['run']}: {row['status']}{wall}{why}")
        log.info(self.line(running))
        self.last = time.monotonic()

    def tick(self, running: int) -> None:
        if time.monotonic() - self.last >= self.every:
            self.last = time.monotonic()
            log.info(self.line(running))


def _running(client, keys: set) -> int:
    try:
        processing = client.processing()
    except Exception:  # noqa: BLE001 -- a scheduler gone: none known
        return 0
    return sum(1 for tasks in processing.values() for k in tasks if k in keys)


def _failed_row(job: dict, err: BaseException, status: str = "failed"
                ) -> dict:
    rundir = Path(job["rundir"])
    record = _read_json(rundir / RUN_RECORD)
    summary = _read_json(rundir / "run_summary.json")
    name = type(err).__name__
    if name == "KilledWorker":
        reason = ("the worker running it died (each time it was tried): "
                  f"{err}")
    elif isinstance(err, RunCrashed):
        reason = str(err).split(": ", 1)[-1]
    else:
        reason = f"{name}: {err}"
    row = _row(job, status, reason[:1000], summary, record)
    if status == "failed":
        record.update({"outcome": "failed", "reason": row["reason"]})
        try:
            _write_record(rundir, record)
        except OSError:
            pass
    return row


def _pending_row(job: dict, status: str) -> dict:
    rundir = Path(job["rundir"])
    return _row(job, status, "the sweep was stopped before it ended",
                _read_json(rundir / "run_summary.json"),
                _read_json(rundir / RUN_RECORD))


def _table(rows: list[dict], sweep: Sweep):
    pd = _need("pandas")
    cols = (["run", *sweep.parameters, *STATUS_COLUMNS,
             *sweep.extract.columns()])
    extra = [c for r in rows for c in r if c not in cols
             and c not in RUN_COLUMNS]
    cols += list(dict.fromkeys(extra)) + list(RUN_COLUMNS)
    df = pd.DataFrame(rows, columns=cols)
    for c in ("steps", "particles"):
        df[c] = pd.to_numeric(df[c], errors="coerce").astype("Int64")
    df["attempts"] = df["attempts"].fillna(0).astype(int)
    df["reused"] = df["reused"].fillna(False).astype(bool)
    for c in ("reason", "guard"):
        df[c] = df[c].fillna("").astype(str)
    return df


def write_results(df, outdir: str | Path) -> list[Path]:
    """``results.csv`` and ``results.parquet`` in ``outdir`` (each written
    whole through a temporary file); the Parquet file is left out, with a
    warning, when pyarrow is missing."""
    from .io.sphysics_io import atomic_write_text

    outdir = Path(outdir)
    written = [atomic_write_text(outdir / f"{RESULTS_NAME}.csv",
                                 df.to_csv(index=False))]
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        log.warning(f"pyarrow is missing: no {RESULTS_NAME}.parquet "
                    f"({EXTRA_HINT})")
        return written
    tmp = outdir / f".{RESULTS_NAME}.parquet.tmp"
    df.to_parquet(tmp, index=False)
    tmp.replace(outdir / f"{RESULTS_NAME}.parquet")
    written.append(outdir / f"{RESULTS_NAME}.parquet")
    return written


def _prepare(outdir: Path) -> Path:
    try:
        if outdir.exists() and not outdir.is_dir():
            raise SweepError(f"{outdir}: exists and is not a folder")
        outdir.mkdir(parents=True, exist_ok=True)
        probe = outdir / f".sphysics2d-sweep-{uuid.uuid4().hex[:8]}.probe"
        probe.write_text("")
        probe.unlink()
    except OSError as err:
        raise SweepError(f"{outdir}: cannot write the sweep's outputs there: "
                         f"{err.strerror or err}") from None
    return outdir.resolve()


def _with_sets(sweep: Sweep, sets: Sequence[str] | None) -> Sweep:
    """The sweep with ``NAME=VALUE`` settings (the command's ``--set``)
    added to every run."""
    if not sets:
        return sweep
    case = None
    if sweep.is_toml:
        from .input.case import load_case

        case = load_case(sweep.case_path)
    settings = dict(sweep.settings)
    for item in sets:
        name, sep, text = item.partition("=")
        name = name.strip()
        where = f"--set {item}"
        if not sep or not name:
            raise SweepError(f"{where}: expected NAME=VALUE")
        _check_name(name, case, where)
        if name in sweep.parameters:
            raise SweepError(f"{where}: {name!r} is varied by {sweep.source}")
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text
        settings[name] = value
    import dataclasses

    return dataclasses.replace(sweep, settings=settings)


def run(sweep: str | os.PathLike | Mapping | Sweep, *,
        output: str | os.PathLike | None = None,
        scheduler: str | None = None, workers: int | None = None,
        retries: int | None = None, connect_timeout: float | None = None,
        sets: Sequence[str] | None = None, progress: bool = True,
        progress_every: float = 30.0, client=None):
    """Run a sweep; return its table (a :class:`pandas.DataFrame`, one row a
    run, in the order of the sweep file), also written as ``results.csv``
    and ``results.parquet`` in the output folder.

    ``output``: the folder of the runs and the table (default: the file's
    ``output``, else ``runs/NAME``); ``scheduler``: the address of a running
    Dask scheduler (default: the file's, else a LocalCluster of ``workers``
    workers, default one per core); ``retries``: re-attempts of a
    run whose process crashed or whose worker died (default: the file's,
    else 1); ``connect_timeout``: seconds to wait for the scheduler;
    ``sets``: ``NAME=VALUE`` settings added to every run; ``client``: a
    :class:`distributed.Client` to use instead.

    Runs that finished (or were refused, or stopped by a guard) in an
    earlier call with the same settings are not run again; the others
    continue from their checkpoints.  A run that fails does not stop the
    others: its row says why.  Raises :class:`SweepError` for a sweep that
    cannot be run, :class:`SweepDependencyError` without dask or pandas;
    a KeyboardInterrupt stops the runs (their checkpoints stay) after
    writing the table so far."""
    sw = sweep if isinstance(sweep, Sweep) else load(sweep)
    sw = _with_sets(sw, sets)
    _need("distributed")
    _need("pandas")
    retries = sw.retries if retries is None else int(retries)
    address = scheduler or sw.scheduler
    timeout = connect_timeout or sw.connect_timeout
    where = ("--scheduler" if scheduler
             else f"{sw.source}: [sweep] key 'scheduler' =")
    owned = None
    if address and client is None:
        # a scheduler that does not answer is an error before anything is
        # written
        client, _ = _connect(address, 0, sw.threads, timeout, where)
        owned = client
    try:
        return _logged(sw, output, client, address, workers, retries,
                       progress, progress_every)
    finally:
        if owned is not None:
            owned.close()


def _logged(sw, output, client, address, workers, retries, progress,
            progress_every):
    outdir = _prepare(Path(output) if output is not None else
                      sw.output if sw.output is not None else
                      Path("runs") / sw.name)
    jobs = _jobs(sw, outdir)
    handler = logging.FileHandler(outdir / SWEEP_LOG, encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(asctime)s %(message)s",
                                           "%Y-%m-%d %H:%M:%S"))
    log.addHandler(handler)
    log.setLevel(logging.INFO)
    stream = None
    parent = logging.getLogger("sphysics2d")
    if progress and not parent.handlers:
        stream = logging.StreamHandler(sys.stderr)
        stream.setFormatter(logging.Formatter("sphysics2d: %(message)s"))
        log.addHandler(stream)
    if not progress:
        log.propagate = False
    try:
        return _run(sw, jobs, outdir, address, workers, retries,
                    progress_every, client)
    finally:
        log.removeHandler(handler)
        handler.close()
        if stream is not None:
            log.removeHandler(stream)
        log.propagate = True


def _run(sw: Sweep, jobs: list[dict], outdir: Path, address, workers,
         retries, progress_every, client):
    from .io.sphysics_io import atomic_write_text

    rows: dict[int, dict] = {}
    todo = []
    for k, job in enumerate(jobs):
        row = _final_row(job)
        if row is not None:
            rows[k] = dict(row, reused=True)
        else:
            todo.append(k)
    # the sweep file as run, for the record
    copy = outdir / "sweep.toml"
    if Path(sw.source).is_file() and not (
            copy.exists() and copy.samefile(sw.source)):
        atomic_write_text(copy, Path(sw.source).read_text(encoding="utf-8"))
    log.info(f"sweep {sw.name}: {len(jobs)} run(s) of {sw.case_path.name} "
             f"into {outdir}; {len(rows)} done earlier, {len(todo)} to run")
    reporter = _Reporter(len(jobs), len(rows), progress_every)
    owned = cluster = None
    if address and todo:
        log.info(f"on the Dask scheduler at {address}")
    elif todo and client is None:
        n = min(workers or sw.workers or local_cluster_size(sw.threads),
                len(todo))
        client, cluster = _connect(None, n, sw.threads, 0, "",
                                   processes=False)
        owned = client
        log.info(f"on a LocalCluster of {n} worker(s), "
                 f"{sw.threads} solver thread(s) each")
    interrupted = False
    futures = {}
    event_name = None
    quiet = _DistributedCancelNoise()
    logging.getLogger("tornado.application").addFilter(quiet)
    stop = _StopRequest()
    try:
        stop.install()
        if todo:
            distributed = _need("distributed")
            token = uuid.uuid4().hex[:8]
            event_name = f"sphysics2d-sweep-stop-{token}"
            for k in todo:
                fut = client.submit(run_task, jobs[k], event_name,
                                    key=f"sweep-{token}-{jobs[k]['name']}",
                                    retries=retries, pure=False)
                futures[fut] = k
            keys = {f.key for f in futures}
            queue = distributed.as_completed(list(futures), loop=client.loop)
            last_write = time.monotonic()
            while not queue.is_empty():
                stop.check()
                done = queue.next_batch(block=False)
                if not done:
                    time.sleep(0.25)
                    reporter.tick(_running(client, keys))
                    continue
                for fut in done:
                    k = futures[fut]
                    if fut.status == "error":
                        row = _failed_row(jobs[k], fut.exception())
                    elif fut.status == "cancelled":
                        row = _pending_row(jobs[k], "failed")
                        row["reason"] = "the task was cancelled"
                    else:
                        row = fut.result()
                    rows[k] = row
                    reporter.finished(row, _running(client, keys))
                if time.monotonic() - last_write > 10:
                    _save(rows, jobs, sw, outdir, partial=True)
                    last_write = time.monotonic()
    except KeyboardInterrupt:
        interrupted = True
        log.warning("sweep stopped: the runs in progress end here and "
                    "continue from their checkpoints when the sweep is run "
                    "again")
        if client is not None and event_name:
            try:
                from distributed import Event

                Event(event_name, client=client).set()
            except Exception:  # noqa: BLE001
                pass
            # the tasks see the request within two seconds and end their runs
            deadline = time.monotonic() + 15
            live = [f for f in futures if futures[f] not in rows]
            while live and time.monotonic() < deadline:
                live = [f for f in live if not f.done()]
                time.sleep(0.2)
            for fut, k in futures.items():
                if k not in rows and fut.done() and fut.status == "finished":
                    row = fut.result()
                    if row["status"] != "interrupted":
                        rows[k] = row
            for fut in futures:
                fut.cancel()
    finally:
        stop.uninstall()
        try:
            if owned is not None:
                try:
                    owned.close()
                finally:
                    if cluster is not None:
                        cluster.close()
        finally:
            logging.getLogger("tornado.application").removeFilter(quiet)
    df = _save(rows, jobs, sw, outdir, partial=interrupted)
    df.attrs["output"] = str(outdir)
    failed = int((df["status"] != "finished").sum())
    log.info(f"sweep {sw.name}: {int((df['status'] == 'finished').sum())} "
             f"finished, {failed} not; table {outdir / RESULTS_NAME}.csv")
    if interrupted:
        raise KeyboardInterrupt
    return df


class _StopRequest:
    """Ctrl-C (SIGINT) or SIGTERM while the sweep waits on its runs sets a
    flag that the loop reads between its own calls (`check`), so the
    interrupt never lands inside a call of the Dask client, whose ``sync``
    can take it for its own (the sweep then went on to the end as if never
    stopped).  Only in the main thread, where Python delivers signals."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.requested = False
        self._previous: dict = {}

    def _handler(self, signum, frame):
        self.requested = True

    def install(self) -> None:
        import threading

        if threading.current_thread() is threading.main_thread():
            for sig in self.SIGNALS:
                self._previous[sig] = signal.signal(sig, self._handler)

    def uninstall(self) -> None:
        for sig, previous in self._previous.items():
            signal.signal(sig, previous)
        self._previous = {}

    def check(self) -> None:
        """Raise KeyboardInterrupt here if Ctrl-C came since."""
        if self.requested:
            raise KeyboardInterrupt


class _DistributedCancelNoise(logging.Filter):
    """Drops the traceback that an interrupt can leave on the event loop's
    log: when Ctrl-C reaches a blocking call of the Dask client before that
    call has made its future, distributed's ``sync`` schedules a ``cancel``
    that fails on the unset future (NameError in ``distributed/utils.py``)
    and tornado logs it.  The sweep has stopped as asked; the traceback
    would only tell the user of a fault that is not theirs."""

    def filter(self, record: logging.LogRecord) -> bool:
        exc = record.exc_info[1] if record.exc_info else None
        if not isinstance(exc, NameError):
            return True
        import traceback

        frames = traceback.extract_tb(exc.__traceback__)
        last = frames[-1] if frames else None
        return not (last is not None and last.name == "cancel"
                    and Path(last.filename).parent.name == "distributed")


def _save(rows: dict, jobs: list[dict], sw: Sweep, outdir: Path,
          partial: bool):
    full = []
    for k, job in enumerate(jobs):
        if k in rows:
            full.append(rows[k])
        else:
            status = "interrupted" if (Path(job["rundir"])
                                       / "checkpoint.npz").exists() \
                else "pending"
            full.append(_pending_row(job, status))
    df = _table(full, sw)
    write_results(df, outdir)
    return df


# ------------------------------------------------------- any list of tasks

def map_tasks(fn: Callable, items: Sequence, *, scheduler: str | None = None,
              workers: int | None = None, connect_timeout: float = 10.0,
              progress: Callable | None = None, label: Callable = str,
              where: str = "--scheduler") -> list:
    """``[fn(item) for item in items]`` on a Dask cluster (a LocalCluster of
    one single-threaded worker process per core, or the scheduler at
    ``scheduler``), in the order of ``items``; ``progress(result)`` is
    called in that order as results come in.  Each worker runs one task at
    a time on one solver thread.  A task that raises makes its result the
    exception (the others go on)."""
    distributed = _need("distributed")
    n = workers or local_cluster_size(1)
    client, cluster = _connect(scheduler, min(n, max(len(items), 1)), 1,
                               connect_timeout, where)
    try:
        futures = client.map(_single_threaded, [fn] * len(items), items,
                             pure=False)
        out: list = [None] * len(items)
        ready = [False] * len(items)
        given = 0
        index = {f.key: i for i, f in enumerate(futures)}
        for fut in distributed.as_completed(futures, loop=client.loop):
            i = index[fut.key]
            try:
                out[i] = fut.result()
            except Exception as err:  # noqa: BLE001 -- recorded, not raised
                out[i] = err
            ready[i] = True
            while given < len(items) and ready[given]:
                if progress:
                    progress(out[given])
                given += 1
        return out
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _single_threaded(fn: Callable, item):
    from .core import set_threads

    set_threads(1)
    return fn(item)


# ------------------------------------------------------------------ plots

def plot_results(table, x: str | Sequence[str], y: str, out: str | Path, *,
                 hue: str | None = None, status: str | None = "finished",
                 title: str | None = None) -> Path:
    """A figure of a sweep's table (a DataFrame, or the path of its CSV or
    Parquet file): ``y`` against parameter ``x``, one line per value of
    ``hue``; or, for two parameters ``x = (P1, P2)``, a map of ``y`` over
    them.  Only the rows of ``status`` (None: all) are drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pd = _need("pandas")
    source = "the table"
    if not isinstance(table, pd.DataFrame):
        source = str(table)
        table = read_results(table)
    xs = [x] if isinstance(x, str) else list(x)
    if not 1 <= len(xs) <= 2:
        raise SweepError(f"--x {','.join(xs)}: give one or two columns")
    for flag, col in [("--x", c) for c in xs] + [("--y", y)] + (
            [("--hue", hue)] if hue else []):
        if col not in table.columns:
            raise SweepError(f"{source}: {flag} {col}: no such column (the "
                             f"columns: {', '.join(map(str, table.columns))})")
    if len(xs) == 2 and hue:
        raise SweepError(f"--hue {hue}: a map of two parameters has no lines;"
                         " give one --x to draw lines")
    df = table
    if status is not None and "status" in df.columns:
        df = df[df["status"] == status]
    if df.empty:
        raise SweepError(f"{source}: no row with status {status!r} to draw")
    yv = pd.to_numeric(df[y], errors="coerce")
    if yv.isna().all():
        raise SweepError(f"{source}: --y {y}: no numeric value to draw")
    fig, ax = plt.subplots(figsize=(6.5, 4.5), dpi=110)
    if len(xs) == 1:
        groups = [(None, df)] if not hue else list(df.groupby(hue, sort=True))
        for value, g in groups:
            g = g.sort_values(xs[0])
            ax.plot(g[xs[0]], pd.to_numeric(g[y], errors="coerce"), "o-",
                    label=None if value is None else f"{hue} = {value}")
        ax.set_xlabel(xs[0])
        ax.set_ylabel(y)
        if hue:
            ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
    else:
        grid = (df.assign(_y=yv).pivot_table(index=xs[1], columns=xs[0],
                                             values="_y", aggfunc="mean"))
        im = ax.imshow(grid.values, origin="lower", aspect="auto",
                       cmap="viridis")
        ax.set_xticks(range(len(grid.columns)),
                      [f"{v:.4g}" if isinstance(v, float) else str(v)
                       for v in grid.columns])
        ax.set_yticks(range(len(grid.index)),
                      [f"{v:.4g}" if isinstance(v, float) else str(v)
                       for v in grid.index])
        ax.set_xlabel(xs[0])
        ax.set_ylabel(xs[1])
        fig.colorbar(im, ax=ax, label=y)
        for (r, c), v in np.ndenumerate(grid.values):
            if np.isfinite(v):
                light = im.norm(v) > 0.5       # dark text on the light cells
                ax.text(c, r, f"{v:.3g}", ha="center", va="center",
                        fontsize=8, color="k" if light else "w")
    ax.set_title(title or f"{y} against {' and '.join(xs)}"
                 + (f", by {hue}" if hue else ""), fontsize=10)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.stem}.tmp{out.suffix or '.png'}")
    fig.savefig(tmp)
    plt.close(fig)
    tmp.replace(out)
    return out


def read_results(path: str | Path):
    """A sweep's table from its ``results.csv`` or ``results.parquet`` (or
    the sweep's folder)."""
    pd = _need("pandas")
    path = Path(path)
    if path.is_dir():
        path = path / f"{RESULTS_NAME}.csv"
    try:
        if path.suffix == ".parquet":
            return pd.read_parquet(path)
        return pd.read_csv(path, keep_default_na=True)
    except FileNotFoundError:
        raise SweepError(f"{path}: no such results table") from None
    except (OSError, ValueError, ImportError) as err:
        raise SweepError(f"{path}: cannot read it as a table: {err}") from None
