"""Kernels of the core (fortran/models/kernels.f90) through the api."""

import numpy as np
import pytest

from sphysics2d import _core
from sphysics2d.core import _message

KERNELS = {1: "gaussian", 2: "quadratic", 3: "cubic", 5: "wendland"}


def values(kid, h, r):
    w, f, w0, stat, errmsg = _core.testing.kernel_values(kid, h, np.asarray(r, float))
    assert stat == 0, errmsg
    return w, f, w0


@pytest.mark.parametrize("kid", KERNELS)
def test_normalisation(kid):
    h = 0.013
    r = np.linspace(0.0, 2 * h, 200001)[1:]
    w, _, _ = values(kid, h, r)
    integral = np.sum(0.5 * (w[1:] * r[1:] + w[:-1] * r[:-1]) * np.diff(r)) * 2 * np.pi
    expected = {1: 1 - np.exp(-4.0),        # Gaussian cut at 2h
                2: 1.0, 3: 1.0,
                5: 0.557 / (7 / (4 * np.pi))}   # SPHysics' rounded constant
    assert integral == pytest.approx(expected[kid], rel=2e-5)


@pytest.mark.parametrize("kid", KERNELS)
def test_gradient_is_derivative_over_r(kid):
    h = 0.05
    r = np.linspace(0.02 * h, 1.98 * h, 400)
    eps = 1e-7 * h
    wp_, _, _ = values(kid, h, r + eps)
    wm, _, _ = values(kid, h, r - eps)
    _, f, _ = values(kid, h, r)
    dwdr = (wp_ - wm) / (2 * eps)
    if kid == 5:
        # SPHysics' Wendland gradient constant 2.7852 is not 5 x 0.557
        dwdr *= 2.7852 / (5 * 0.557)
    np.testing.assert_allclose(f * r, dwdr, rtol=2e-5, atol=1e-6 * abs(dwdr).max())


@pytest.mark.parametrize("kid", KERNELS)
def test_compact_support_and_self_value(kid):
    h = 0.1
    w, f, w0 = values(kid, h, [0.0, 2 * h, 2.5 * h])
    assert w[0] == w0 > 0
    assert w[1] == 0 and w[2] == 0 and f[1] == 0 and f[2] == 0


def test_bad_kernel_is_refused():
    *_, stat, errmsg = _core.testing.kernel_values(4, 0.1, np.array([0.1]))
    assert stat != 0
    assert "kernel" in _message(errmsg)
