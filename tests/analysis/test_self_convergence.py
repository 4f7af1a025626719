"""The self-convergence of the report's traced curves, on made-up curves
whose error is known."""

import math

import numpy as np

from sphysics2d.analysis.reports import (Result, self_convergence,
                                         self_convergence_orders)


def made_up(dx: float, order: float) -> Result:
    t = np.linspace(0.0, 3.0, 301)
    front = 1.0 + t**2 * (1 + 0.5 * dx**order)
    return Result("front", dx, 1, 1, 1.0, 0.0,
                  curve=(tuple(t), tuple(front)))


def test_differences_fall_at_the_order_of_the_error():
    for order in (1.0, 2.0):
        rungs = [made_up(dx, order) for dx in (0.08, 0.04, 0.02, 0.01)]
        steps = self_convergence(rungs)["front"]
        assert [(a, b) for a, b, _ in steps] == [(0.08, 0.04), (0.04, 0.02),
                                                 (0.02, 0.01)]
        d = [diff for _, _, diff in steps]
        assert d[0] > d[1] > d[2] > 0
        got = self_convergence_orders({"front": steps})["front"]
        assert math.isclose(got, order, rel_tol=0.02), (order, got)


def test_runs_without_a_curve_are_left_out():
    plain = Result("tank", 0.04, 1, 1, 1.0, 0.01)
    assert self_convergence([plain, Result("tank", 0.02, 1, 1, 1.0, 0.01)]) == {}
