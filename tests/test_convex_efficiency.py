"""The cvxpy block method for the efficiency: exact per arm, and a cross-check of IPOPT's optimum."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optstroke import Swimmer
from optstroke.app.solve import solve_problem
from optstroke.io.problem import problem_from_dict
from optstroke.optimise.core.limits import Limits, feasible_scale
from optstroke.optimise.leading.convex import EfficiencySubproblem, block_efficiency_ascent, velocity_per_root_power
from optstroke.physics.fourier_basis import grid_arm_basis
from optstroke.physics.line.leading_order import efficiency_coefficient, power_form, to_vector, velocity_form
from optstroke.physics.stroke import FourierStroke


@pytest.mark.parametrize("rate", [None, 0.8])
def test_one_arm_maximum_matches_a_brute_force_grid(rate):
    # N = 3, K = 1: arm 2 fixed, arm 1 = a cos + b sin free; v/sqrt(p) on a dense grid of (a, b)
    sw = Swimmer((1.0, 1.3, 0.7), (1.1, 0.9))
    limits = Limits(np.array([0.9, 1.0]), None if rate is None else np.array([rate, rate]))
    qv, qp = velocity_form(sw, 1), power_form(sw, 1)
    x = to_vector(FourierStroke(np.array([[0.2], [0.7]]), np.array([[0.1], [-0.4]])))
    sub = EfficiencySubproblem(1, 64, with_power=False)
    best, _, status = sub.maximise(limits, 0, slice(0, 2), qv, qp, x)
    assert status.success
    assert np.allclose(best[2:], x[2:])  # the other arm is untouched
    # brute force in polar form: along each direction of (a, b), radii up to the exact edge of the limits
    e, d = grid_arm_basis(1, 64)
    theta = np.linspace(0, 2 * np.pi, 4000, endpoint=False)
    u = np.stack([np.cos(theta), np.sin(theta)], -1)
    edge = 0.9 / np.abs(u @ e.T).max(axis=1)
    if rate is not None:
        edge = np.minimum(edge, rate / np.abs(u @ d.T).max(axis=1))
    y = (u * edge[:, None])[:, None, :] * np.linspace(0, 1, 1001)[None, 1:, None]  # (angle, radius, 2)
    z = np.concatenate([y, np.broadcast_to(x[2:], y.shape)], axis=-1).reshape(-1, 4)
    grid = np.einsum("ni,ij,nj->n", z, qv, z) / np.sqrt(np.einsum("ni,ij,nj->n", z, qp, z))
    ours = velocity_per_root_power(best, qv, qp)
    assert ours >= grid.max() * (1 - 1e-9)  # never below the grid's best ...
    assert ours <= grid.max() * (1 + 1e-5)  # ... and the grid comes close to it
    # the point is inside the arm's limits
    assert np.abs(e @ best[:2]).max() <= 0.9 * (1 + 1e-7)


def test_block_method_reaches_the_closed_form_optimum_from_random_starts():
    # N = 3, K = 1 under |lt| <= 1: the best stroke is the harmonic one of unit amplitudes at
    # cos(phi) = sqrt(3) - 2, e = (7/12)^2 sin^2(phi) / (2 + cos(phi)) (eq. 3-vel-phase, maximised)
    phi = math.acos(math.sqrt(3) - 2)
    e_star = (7 / 12) ** 2 * math.sin(phi) ** 2 / (2 + math.cos(phi))
    sw = Swimmer.equal(3)
    limits = Limits(np.ones(2))
    points = 1024  # between 1024 points a harmonic overshoots its bound by at most 4.7e-6
    rng = np.random.default_rng(3)
    values = []
    for _ in range(2):
        s = FourierStroke(rng.normal(size=(2, 1)), rng.normal(size=(2, 1)))
        s = s.scaled(feasible_scale(sw, s, limits, points))
        out = block_efficiency_ascent(sw, limits, s, points)
        assert out.value == pytest.approx(float(efficiency_coefficient(sw, out.stroke)), rel=1e-12)
        assert out.history[-1] >= out.history[0]
        values.append(out.value)
    assert max(values) == pytest.approx(e_star, rel=2e-5)
    assert max(values) <= e_star * (1 + 2e-5)


def test_efficiency_solve_is_cross_checked_by_the_block_method():
    problem = problem_from_dict(
        {
            "swimmer": {"radii": [1.0, 1.4, 0.8, 1.0], "arms": [1.0, 0.8, 1.2]},
            "optimise": {"objective": "efficiency", "harmonics": 3, "amplitude": 1.0, "rate": 1.5, "starts": 2},
        }
    )
    data, _ = solve_problem(problem)
    check = data["cross_checks"]["block_efficiency_ascent"]
    assert check["status"] == "optimal" and check["agrees"] is True
    assert check["relative_gain"] >= -1e-9  # cvxpy on the collocation grid never loses from the solver's point
    assert check["gain_over_reported"] <= 1e-6  # and within the limits at every time it finds no better stroke
    assert check["start_value"] == pytest.approx(data["collocation_value"], rel=1e-12)
    assert "block_ascent" not in data["cross_checks"]
