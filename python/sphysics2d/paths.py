"""Where the bundled cases and the shared validation data are.

The bundled cases (``cases/`` in the source tree) are installed with the
package as ``sphysics2d/cases``; in a source checkout the tree's own folder is
used.  The validation data and the original's outputs live in a ``shared``
folder beside the repository: found from the environment variable
``SPHYSICS2D_SHARED``, else beside the current folder or the source tree.
"""

from __future__ import annotations

import os
from pathlib import Path

_HERE = Path(__file__).resolve().parent


def bundled_cases() -> Path:
    """The folder of the bundled case files."""
    installed = _HERE / "cases"
    if installed.is_dir():
        return installed
    return _HERE.parents[1] / "cases"


def shared_dir() -> Path:
    """The ``shared`` folder (validation data, the original's outputs).

    May not exist: callers check and say what is missing."""
    env = os.environ.get("SPHYSICS2D_SHARED")
    if env:
        return Path(env)
    for base in (Path.cwd(), *Path.cwd().parents[:2], _HERE.parents[1]):
        candidate = base.parent / "shared" if base.name != "shared" else base
        if (candidate / "data").is_dir():
            return candidate
    return _HERE.parents[2] / "shared"


def resolve_case(name: str | os.PathLike) -> Path:
    """A case file by path or by the name of a bundled case (with or
    without its suffix): ``"dambreak_box"`` is ``cases/dambreak_box.txt``."""
    path = Path(name)
    if path.exists():
        return path
    folder = bundled_cases()
    if path.parent == Path("."):
        for candidate in (folder / path.name, folder / f"{path.name}.txt",
                          folder / f"{path.name}.toml"):
            if candidate.is_file():
                return candidate
    raise FileNotFoundError(f"{name}: no such case file (nor a bundled case "
                            f"in {folder}; sphysics2d cases lists them)")
