"""Optimisation: analytic optima, IPOPT against cvxpy and scipy, monotonicity in K, limits."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from reference import random_swimmer

from optstroke import IllPosedError, Swimmer
from optstroke.optimise import optimise
from optstroke.optimise.core.limits import Limits, check_limits, continuous_scale, feasible_scale, peak_values
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.core.status import Status
from optstroke.optimise.leading.convex import ArmSubproblem, block_ascent
from optstroke.optimise.leading.eigen import min_power_stroke, velocity_per_power_bound
from optstroke.physics.line.leading_order import (
    correlation_matrix,
    efficiency_coefficient,
    power_coefficient,
    power_form,
    to_vector,
    velocity_coefficient,
)
from optstroke.physics.stroke import FourierStroke, sample_times

RATE = 4 / math.pi


def _settings(n_arms: int, **kw) -> OptimiseSettings:
    kw.setdefault("amplitude", (1.0,) * n_arms)
    if isinstance(kw.get("rate"), float):
        kw["rate"] = (kw["rate"],) * n_arms
    return OptimiseSettings(**kw)


def test_k1_with_rate_gives_harmonic_correlation_one_half():
    sw = Swimmer.equal(3)
    r = optimise(sw, _settings(2, harmonics=1, rate=RATE, starts=3))
    assert r.status == Status.OPTIMAL
    assert correlation_matrix(r.stroke)[0, 1] == pytest.approx(0.5, abs=1e-7)
    assert r.value == pytest.approx(7 / 36, abs=1e-7)


def test_phase_only_velocity_maximum_at_quarter_period():
    r = optimise(Swimmer.equal(3), _settings(2, phase_only=True, starts=4))
    assert r.phase_differences[0] == pytest.approx(math.pi / 2, abs=1e-6)
    assert r.value == pytest.approx(7 / 36, rel=1e-9)


def test_phase_only_efficiency_maximum_matches_analytic():
    # d/dphi [sin^2 phi / (2 + cos phi)] = sin phi (cos^2 phi + 4 cos phi + 1) / (2 + cos phi)^2 = 0
    # => cos phi* = sqrt(3) - 2
    phi_star = math.acos(math.sqrt(3) - 2)
    e_star = (7 / 12) ** 2 * math.sin(phi_star) ** 2 / (2 + math.cos(phi_star))
    r = optimise(Swimmer.equal(3), _settings(2, objective="efficiency", phase_only=True, starts=4))
    assert r.phase_differences[0] == pytest.approx(phi_star, abs=1e-5)
    assert r.value == pytest.approx(e_star, rel=1e-9)
    assert abs(phi_star - 1.80) > 0.04  # the paper prints 1.80; the analytic maximum is 1.8420


def test_two_over_pi_limit_is_approached_from_below():
    r = optimise(Swimmer.equal(3), _settings(2, harmonics=15, rate=RATE, starts=1))
    corr = correlation_matrix(r.stroke)[0, 1]
    assert 0.985 * 2 / math.pi < corr <= 2 / math.pi
    values = [rung["value"] for rung in r.ladder]
    assert values == sorted(values)  # never decreases as K grows
    assert [rung["harmonics"] for rung in r.ladder] == [1, 3, 7, 15]


def test_optimum_never_decreases_with_k_for_unequal_swimmer():
    sw = random_swimmer(np.random.default_rng(3), 4)
    r = optimise(sw, _settings(3, harmonics=6, rate=1.5, starts=2))
    values = [rung["value"] for rung in r.ladder]
    assert all(b >= a - 1e-12 for a, b in itertools.pairwise(values))


@pytest.mark.parametrize("seed", [0, 1])
def test_ipopt_and_block_ascent_agree(seed):
    rng = np.random.default_rng(seed)
    sw = random_swimmer(rng, 4)
    settings = _settings(3, harmonics=3, rate=1.5, starts=4, seed=seed)
    r = optimise(sw, settings)
    points = settings.collocation_points_for(3)
    start = r.extra["collocation_optimum"]

    def within(stroke):  # a stroke scaled to hold the limits at every time, and its velocity
        return float(velocity_coefficient(sw, stroke.scaled(continuous_scale(stroke, r.limits))))

    polished = block_ascent(sw, r.limits, start, points)
    assert polished.status == Status.OPTIMAL
    # the solver holds the limits at every time, cvxpy on the collocation grid: within the limits it finds no more
    assert polished.value >= float(velocity_coefficient(sw, start)) * (1 - 1e-9)
    assert within(polished.stroke) <= r.value * (1 + 1e-6)
    # block ascent from random feasible starts never beats the multistart optimum within the limits
    for _ in range(3):
        s = FourierStroke(rng.normal(size=(3, 3)), rng.normal(size=(3, 3)))
        s = s.scaled(0.5 * feasible_scale(sw, s, r.limits, 10 * points))
        assert within(block_ascent(sw, r.limits, s, points).stroke) <= r.value * (1 + 1e-6)


def test_power_budget_alone_reaches_the_eigenvalue_bound():
    sw = Swimmer((1.0, 2.0, 1.0, 0.5), (1.0, 1.5, 0.7))
    budget = 2.0
    r = optimise(sw, _settings(3, harmonics=3, amplitude=(50.0,) * 3, power=budget, starts=3))
    bound = velocity_per_power_bound(sw).velocity_per_power
    assert r.value == pytest.approx(bound * budget, rel=1e-7)
    # and every random stroke obeys v <= lambda p
    rng = np.random.default_rng(0)
    s = FourierStroke(rng.normal(size=(100, 3, 4)), rng.normal(size=(100, 3, 4)))
    assert np.all(velocity_coefficient(sw, s) <= bound * power_coefficient(sw, s) * (1 + 1e-12))


def test_min_power_stroke_is_exact_and_blockwise_optimal():
    sw = random_swimmer(np.random.default_rng(8), 5)
    target = 0.3
    stroke, p_min = min_power_stroke(sw, target)
    assert float(velocity_coefficient(sw, stroke)) == pytest.approx(target, rel=1e-10)
    assert float(power_coefficient(sw, stroke)) == pytest.approx(p_min, rel=1e-10)
    # cvxpy: with the other arms fixed, the least-power arm for the same velocity is this arm
    from optstroke.physics.line.leading_order import velocity_form

    qv, qp = velocity_form(sw, 1), power_form(sw, 1)
    x = to_vector(stroke)
    sub = ArmSubproblem(1, 16, with_power=False, sense="power")
    arm = slice(2, 4)
    rest = x.copy()
    rest[arm] = 0.0
    sub.c.value = 2 * qv[arm] @ rest
    sub.target.value = target - rest @ qv @ rest
    sub.low.value = np.full(16, -1e3)
    sub.high.value = np.full(16, 1e3)
    sub.rate.value = 1e3
    sub.power_scale.value = math.sqrt(qp[2, 2])
    sub.power_linear.value = 2 * qp[arm] @ rest
    sub.power_budget.value = 0.0
    y, status = sub.solve()
    assert status == Status.OPTIMAL
    np.testing.assert_allclose(y, x[arm], atol=1e-5)


def test_efficiency_optimum_is_at_least_best_harmonic():
    sw = Swimmer.equal(4)
    harmonic = optimise(sw, _settings(3, objective="efficiency", harmonics=1, starts=4))
    fourier = optimise(sw, _settings(3, objective="efficiency", harmonics=3, starts=3))
    assert fourier.value >= harmonic.value - 1e-9
    assert float(efficiency_coefficient(sw, fourier.stroke)) == pytest.approx(fourier.value, rel=1e-9)


def test_limits_hold_on_fine_grid_after_solve():
    sw = Swimmer.equal(4, eps=0.3, delta=0.3)
    settings = _settings(3, harmonics=4, rate=1.3, starts=2)
    r = optimise(sw, settings)
    lt, dlt = r.stroke.evaluate(sample_times(10 * settings.collocation_points_for(4)))
    assert np.abs(lt).max() <= 1.0 + 1e-9
    assert np.abs(dlt).max() <= 1.3 * (1 + 1e-9)
    a = sw.sphere_radii_in_arm_units()
    assert np.min(sw.arm_array[:, None] + 0.3 * lt - (a[:-1] + a[1:])[:, None]) > 0
    # an independent, 100x finer grid and the exact peaks between its points hold the promised 1e-9 (docs/outputs.md)
    check = check_limits(sw, r.stroke, r.limits, 100 * settings.collocation_points_for(4))
    assert check.largest_violation <= 1e-9
    lt_peak, dlt_peak = peak_values(r.stroke, points=8192)
    assert lt_peak.max() <= 1.0 + 1e-9 and dlt_peak.max() <= 1.3 * (1 + 1e-9)


def test_velocity_under_amplitude_only_is_refused():
    with pytest.raises(IllPosedError, match=r"optimise\.rate.*optimise\.power"):
        optimise(Swimmer.equal(3), _settings(2, harmonics=5))


@pytest.mark.parametrize("method", ["ipopt", "slp"])
def test_iteration_limit_gives_not_converged_status(method):
    settings = _settings(2, harmonics=5, rate=RATE, starts=1, max_iter=2, continuation=False, method=method)
    r = optimise(Swimmer.equal(3), settings)
    assert r.status == Status.NOT_CONVERGED
    if method == "ipopt":
        assert all(s.return_status == "Maximum_Iterations_Exceeded" for s in r.starts)
    else:  # two LPs do not converge, nor does the IPOPT polish with two iterations
        assert all(s.return_status.startswith("frank-wolfe gap") and s.iterations == 2 for s in r.starts)
        assert r.method_check is not None and r.method_check["status"] == "not_converged"
    assert check_limits(Swimmer.equal(3), r.stroke, r.limits, 800).largest_violation <= 1e-12


def test_infeasible_power_budget_is_a_status():
    # phase-only strokes of amplitude 1 have p >= 1/3 for N = 3; a budget of 0.01 cannot be met
    r = optimise(Swimmer.equal(3), _settings(2, phase_only=True, power=0.01, starts=2))
    assert r.status == Status.INFEASIBLE


def test_limits_for_swimmer_includes_no_contact():
    sw = Swimmer.equal(3, eps=0.5, delta=0.6)
    lim = Limits.for_swimmer(sw, (1.0, 1.0))
    assert lim.lowest is not None and np.all(lim.lowest > -1.0)


def test_min_power_without_active_limits_is_the_exact_eigen_stroke():
    sw = Swimmer((1.0, 1.5, 0.8, 1.2), (1.0, 1.2, 0.9))
    r = optimise(sw, _settings(3, objective="power", harmonics=2, amplitude=(10.0,) * 3, target_velocity=0.3))
    lam = velocity_per_power_bound(sw).velocity_per_power
    assert r.status == Status.OPTIMAL and "eigenvalue" in r.extra["method"]
    assert r.value == pytest.approx(0.3 / lam, rel=1e-12)
    assert float(velocity_coefficient(sw, r.stroke)) == pytest.approx(0.3, rel=1e-12)


def test_min_power_with_active_limits_ipopt_and_cvxpy_agree():
    from optstroke.optimise.leading.convex import block_power_descent

    sw = Swimmer((1.0, 1.5, 0.8, 1.2), (1.0, 1.2, 0.9))
    values = {}
    for k in (1, 3):
        settings = _settings(3, objective="power", harmonics=k, amplitude=(0.9,) * 3, target_velocity=0.3, starts=4)
        r = optimise(sw, settings)
        assert r.status == Status.OPTIMAL
        assert float(velocity_coefficient(sw, r.stroke)) >= 0.3 * (1 - 1e-7)
        assert check_limits(sw, r.stroke, r.limits, 10 * settings.collocation_points_for(k)).largest_violation <= 1e-9
        assert r.value > r.extra["unconstrained_minimum_power"]  # the limits are active
        polish = block_power_descent(
            sw, r.extra["collocation_limits"], r.stroke, settings.collocation_points_for(k), 0.3
        )
        assert polish.value >= r.value * (1 - 1e-6)
        values[k] = r.value
    assert values[3] <= values[1] * (1 + 1e-6)  # more harmonics never need more power


def test_min_power_unreachable_target_is_infeasible():
    sw = Swimmer((1.0, 1.5, 0.8, 1.2), (1.0, 1.2, 0.9))
    r = optimise(sw, _settings(3, objective="power", harmonics=1, amplitude=(0.6,) * 3, target_velocity=0.3, starts=2))
    assert r.status == Status.INFEASIBLE


@pytest.mark.parametrize(
    ("table", "fragment"),
    [
        ({"objective": "power"}, "optimise.target_velocity"),
        ({"objective": "velocity", "target_velocity": 0.2, "rate": 1.0}, "optimise.target_velocity"),
        ({"objective": "power", "target_velocity": -1.0}, "optimise.target_velocity"),
        ({"objective": "power", "target_velocity": 0.1, "power": 1.0}, "optimise.power"),
    ],
)
def test_min_power_settings_are_validated(table, fragment):
    from optstroke.errors import ProblemError
    from optstroke.io.problem import parse_optimise

    with pytest.raises(ProblemError, match=fragment.replace(".", r"\.")):
        parse_optimise(table, 3)


@pytest.mark.parametrize("method", ["ipopt", "slp"])
def test_no_contact_conflicting_with_zero_mean_is_infeasible(method):
    # spheres 5e-4 L apart at rest, inside the 1e-3 contact margin: lt >= 0.005 has no zero-mean solution
    sw = Swimmer((1.0, 1.0, 1.0), (1.0, 1.0), 0.1, 0.749625)
    r = optimise(sw, _settings(2, harmonics=2, rate=1.3, starts=2, method=method))
    assert r.status == Status.INFEASIBLE
    expected = "Infeasible_Problem_Detected" if method == "ipopt" else "highs: infeasible LP"
    assert all(s.return_status == expected for s in r.starts)
    assert np.abs(r.stroke.cos).max() == 0 and r.value == 0.0  # nothing spurious is reported
