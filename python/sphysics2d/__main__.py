"""``python -m sphysics2d`` is the ``sphysics2d`` command."""

import sys

from .cli import main

sys.exit(main())
