"""sphysics2d: a modern port of SPHysics2D v2.2 with a two-phase mu(I) extension.

The public API, importable from here:

* :func:`run`: a case file run to its end with its outputs in a folder (what
  ``sphysics2d run`` does), returning the finished
  :class:`~sphysics2d.simulation.Simulation`;
* :class:`~sphysics2d.simulation.Simulation`: one run, stepped from Python;
* :func:`load`: a run (ours or the original's) as an xarray Dataset;
* the cases: :class:`~sphysics2d.input.case.Case` (our TOML cases,
  :func:`~sphysics2d.input.case.load_case`,
  :class:`~sphysics2d.input.case.CaseError`),
  :class:`~sphysics2d.input.casefile.SphysicsCase` (an original ``CaseN.txt``,
  :func:`~sphysics2d.input.casefile.read_case_file`,
  :class:`~sphysics2d.input.casefile.CaseFileError`), and what either gives
  the solver, :class:`~sphysics2d.input.spec.CaseSpec` and
  :class:`~sphysics2d.input.spec.GateSpec`.

The rest is in the subpackages: :mod:`sphysics2d.input` (case readers),
:mod:`sphysics2d.io` (files), :mod:`sphysics2d.analysis`,
:mod:`sphysics2d.plotting` and the command line :mod:`sphysics2d.cli`.

numpy is the only import-time dependency: each name above is imported from
its module when first used, and the compiled core is loaded with
:mod:`sphysics2d.simulation`, so the case readers and the generator work
without it.
"""

from __future__ import annotations

import importlib

from ._version import __version__

#: Each public name and the module that defines it.
_PUBLIC = {
    "run": "sphysics2d.runner",
    "Simulation": "sphysics2d.simulation",
    "load": "sphysics2d.io.dataset",
    "Case": "sphysics2d.input.case",
    "load_case": "sphysics2d.input.case",
    "CaseError": "sphysics2d.input.case",
    "SphysicsCase": "sphysics2d.input.casefile",
    "read_case_file": "sphysics2d.input.casefile",
    "CaseFileError": "sphysics2d.input.casefile",
    "CaseSpec": "sphysics2d.input.spec",
    "GateSpec": "sphysics2d.input.spec",
}

__all__ = ["__version__", *_PUBLIC]


def __getattr__(name: str):
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'sphysics2d' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))
