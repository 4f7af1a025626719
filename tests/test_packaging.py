"""What the wheel holds: every bundled case and every module of the package.

The meson build lists its files one by one; a file added to ``cases/`` or
to the package but not to a list would be missing from an installed copy.
"""

import re

from conftest import REPO


def listed(meson_file):
    return set(re.findall(r"'([^']+)'", (REPO / meson_file).read_text()))


def test_every_bundled_case_is_installed():
    names = listed("meson.build")
    for path in sorted((REPO / "cases").iterdir()):
        if path.is_file():
            assert f"cases/{path.name}" in names, f"{path.name} is not installed"


def test_every_module_is_installed():
    names = listed("python/sphysics2d/meson.build")
    for path in sorted((REPO / "python" / "sphysics2d").glob("*.py")):
        assert path.name in names, f"{path.name} is not in the wheel"
