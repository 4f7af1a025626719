"""Pictures of one particle state: a PNG of hand-made particles and of a PART
file, and the times ``sphysics2d plot --times`` takes."""

from __future__ import annotations

import numpy as np
import pytest

from sphysics2d.io.sphysics_io import atomic_write_text, format_e16_8
from sphysics2d.plotting.pictures import (parse_times, particle_picture,
                                          picture_of_part_file)

pytest.importorskip("matplotlib")


def test_a_picture_of_particles(tmp_path):
    x, z = np.meshgrid(np.linspace(0, 1, 20), np.linspace(0, 0.5, 10))
    kind = np.where(z.ravel() < 0.05, 0, 2)
    out = particle_picture(x.ravel(), z.ravel(), x.ravel(), kind,
                           tmp_path / "p.png", title="grid")
    assert out == tmp_path / "p.png" and out.stat().st_size > 1000


def test_a_picture_of_a_part_file(tmp_path):
    rows = np.column_stack([np.linspace(0, 1, 30), np.linspace(0, 1, 30),
                            np.ones(30), np.zeros(30), np.full(30, 1000.0),
                            np.zeros(30), np.full(30, 0.1)])
    part = atomic_write_text(tmp_path / "PART_0001", format_e16_8(rows))
    out = picture_of_part_file(part, 5, tmp_path / "part.png", "PART_0001")
    assert out.stat().st_size > 1000


def test_times_are_read_or_refused():
    assert parse_times("0.1, 0.2,0.5") == [0.1, 0.2, 0.5]
    for bad in ("abc", "nan", ","):
        with pytest.raises(ValueError, match="--times"):
            parse_times(bad)
