"""Tests that fail on the four mutations the suite used to let through (issue 16.16), and on their like.

Each pins a rule at its edge: a limit excess of one kind only, a line-search step that is neither 1 nor small,
a multiplier of the wrong sign on a slack row, and values just inside and just outside a tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.optimize import linprog

from optstroke import OptimiseSettings, Swimmer, optimise
from optstroke.optimise.certify.branch_and_bound import verified_max
from optstroke.optimise.core.limits import Limits, check_limits
from optstroke.optimise.core.multistart import StartsOutcome
from optstroke.optimise.leading.slp import SequentialLP
from optstroke.physics.line.leading_order import to_vector, velocity_coefficient
from optstroke.physics.stroke import FourierStroke, harmonic_stroke


def dense_peaks(stroke: FourierStroke, points: int = 20_000) -> tuple[np.ndarray, np.ndarray]:
    """Peaks of |lt| and |dlt/dtau| per arm on a dense grid: numpy alone, no optstroke limit code."""
    tau = np.linspace(0, 2 * np.pi, points, endpoint=False)
    k = np.arange(1, stroke.harmonics + 1)
    c, s = np.cos(np.outer(k, tau)), np.sin(np.outer(k, tau))
    lt = stroke.cos @ c + stroke.sin @ s
    dlt = (stroke.sin * k) @ c - (stroke.cos * k) @ s
    return np.abs(lt).max(axis=1), np.abs(dlt).max(axis=1)


@pytest.mark.parametrize("kind", ["amplitude", "rate"])
def test_every_kind_of_excess_counts_in_largest_violation(kind):
    # a K = 2 stroke of two arms: |lt| peaks near 1.1, |dlt| near 1.9
    stroke = FourierStroke(np.array([[1.0, 0.1], [0.3, 0.0]]), np.array([[0.0, 0.0], [0.8, 0.1]]))
    amp_peak, rate_peak = dense_peaks(stroke)
    amplitude = amp_peak * (1.05 if kind == "rate" else 0.95)  # exceeded only when kind == "amplitude"
    rate = rate_peak * (0.93 if kind == "rate" else 1.05)
    check = check_limits(Swimmer.equal(3), stroke, Limits(amplitude, rate), 4096)
    expected = 1 / 0.93 - 1 if kind == "rate" else 1 / 0.95 - 1
    assert check.largest_violation == pytest.approx(expected, rel=1e-4)


def test_least_power_never_returns_a_stroke_that_breaks_a_rate_limit_alone():
    # the eigen stroke of this swimmer at this target peaks at 0.56: it keeps the amplitude 1 but not the rate 0.45
    sw = Swimmer((1.0, 0.7, 1.3, 1.0), (1.1, 0.8, 1.1))
    settings = OptimiseSettings(
        objective="power", harmonics=2, amplitude=1.0, rate=0.45, target_velocity=0.07, starts=2
    )
    result = optimise(sw, settings, workers=1)
    assert result.status.success
    amp_peak, rate_peak = dense_peaks(result.stroke)
    assert np.all(rate_peak <= 0.45 * (1 + 1e-6)) and np.all(amp_peak <= 1 + 1e-6)
    assert result.method != "eigen"  # a limit is active: not the unconstrained eigen stroke
    assert velocity_coefficient(sw, result.stroke) >= 0.07 * (1 - 1e-8)


def test_velocity_line_search_takes_the_exact_maximiser_along_the_line():
    sw = Swimmer((1.0, 1.2, 0.9), (1.0, 1.1))
    slp = SequentialLP(sw, Limits(np.ones(2), np.full(2, 1.5)), 2, 64)
    rng = np.random.default_rng(3)
    seen = []
    for _ in range(40):
        x, d = rng.normal(size=slp.n), rng.normal(size=slp.n)
        gap = float(slp.gradient(x) @ d)
        if gap <= 0:
            d, gap = -d, -gap
        t = slp.step(x, d, gap)
        ts = np.linspace(0, 1, 2001)
        values = [slp.value(x + s * d) for s in ts]
        assert slp.value(x + t * d) >= max(values) - 1e-12 * max(1.0, abs(max(values)))
        seen.append(t)
    interior = [t for t in seen if 0.5 < t < 1.0]
    assert interior, seen  # the steps between a half and a whole were taken, not capped


def test_a_warm_started_ascent_needs_no_more_lps_than_a_fresh_one():
    sw = Swimmer((1.0, 1.2, 0.9), (1.0, 1.1))
    slp = SequentialLP(sw, Limits(np.ones(2), np.full(2, 1.5)), 2, 64)
    start = to_vector(harmonic_stroke([1.0, 0.0], [0.5, 0.5]).with_harmonics(2))
    first = slp.ascend(start)
    again = slp.ascend(first.x)
    assert again.lps == 1  # from its own vertex the first LP returns that vertex
    assert again.value == pytest.approx(first.value, rel=1e-12)


def test_verified_max_is_a_bound_for_any_multipliers():
    # max z1 + z2 s.t. z1 + z2 <= 1 (written -z1 - z2 >= -1), z1 - z2 >= -5 (slack at the optimum), 0 <= z <= 2
    cost = np.array([1.0, 1.0])
    a = sp.csr_matrix(np.array([[-1.0, -1.0], [1.0, -1.0]]))
    row_low = np.array([-1.0, -5.0])
    low, high = np.zeros(2), np.full(2, 2.0)
    true = -linprog(-cost, A_ub=-a.toarray(), b_ub=-row_low, bounds=list(zip(low, high, strict=True))).fun
    rng = np.random.default_rng(0)
    tried = [np.array([-1.0, 0.0]), np.array([-1.0, 3.0]), np.array([0.0, 7.0])]  # the slack row's y > 0 too
    tried += [rng.normal(scale=3.0, size=2) for _ in range(200)]
    for y in tried:
        bound, _ = verified_max(cost, a, row_low, low, high, y)
        assert bound >= true - 1e-12, (y, bound, true)
    assert verified_max(cost, a, row_low, low, high, np.array([-1.0, 0.0]))[0] == pytest.approx(true, abs=1e-9)


@pytest.mark.parametrize("relative, agrees", [(5e-7, True), (9.9e-7, True), (1.01e-6, False), (2e-6, False)])
def test_agreement_tolerance_at_its_edge(relative, agrees):
    # docs/solver.md: starts agree when their values are "within 1e-6" (relative) of the best
    best = 2.7
    out = StartsOutcome(best_value=best, usable_values=[best, best * (1 - relative)])
    assert out.agreeing() == (2 if agrees else 1)
    assert out.distinct_optima == (1 if agrees else 2)
