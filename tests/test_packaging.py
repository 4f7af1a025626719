"""What the wheel holds: every bundled case and every module of the package.

The meson build lists its files one by one; a file added to ``cases/`` or
to the package but not to a list would be missing from an installed copy.
"""

import re

from conftest import REPO


def meson_text(path):
    """A meson.build without its comments."""
    return re.sub(r"#.*", "", path.read_text())


def listed(meson_file):
    return set(re.findall(r"'([^']+)'", meson_text(REPO / meson_file)))


def test_every_bundled_case_is_installed():
    names = listed("meson.build")
    for path in sorted((REPO / "cases").iterdir()):
        if path.is_file():
            assert f"cases/{path.name}" in names, f"{path.name} is not installed"


PACKAGE = REPO / "python" / "sphysics2d"


def test_every_module_is_installed():
    """Each folder of the package is a subpackage whose meson.build lists
    each of its Python files and which the folder above names with
    ``subdir()``."""
    folders = sorted(p.parent for p in PACKAGE.rglob("__init__.py"))
    assert folders[0] == PACKAGE
    for folder in folders:
        where = folder.relative_to(PACKAGE.parent).as_posix()
        build = folder / "meson.build"
        assert build.is_file(), f"{where} has no meson.build"
        text = meson_text(build)
        names = set(re.findall(r"'([^']+)'", text))
        for path in sorted(folder.glob("*.py")):
            assert path.name in names, f"{where}/{path.name} is not in the wheel"
        assert f"subdir: '{where}'" in text, f"{build} installs elsewhere"
        for sub in sorted(p for p in folder.iterdir()
                          if (p / "__init__.py").is_file()):
            assert f"subdir('{sub.name}')" in text, \
                f"{where}/{sub.name} is not built"
    # a folder of Python files that is not a subpackage would not install
    for path in PACKAGE.rglob("*.py"):
        assert path.parent in folders, f"{path} is outside every subpackage"
