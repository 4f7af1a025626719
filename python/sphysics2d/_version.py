"""The package's version (the wheel's, ``pyproject.toml``'s and meson's)."""

__version__ = "0.1.0"
