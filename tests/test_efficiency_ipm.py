"""The interior-point method for the efficiency: against the closed form, against IPOPT, and within the limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optstroke import OptimiseSettings, Swimmer, optimise
from optstroke.optimise.core.limits import Limits, continuous_scale, lobe_extrema
from optstroke.optimise.leading.fourier import FourierNLP, random_start, scale_into
from optstroke.optimise.leading.interior_point import EfficiencyIPM, PeakRows
from optstroke.physics.line.leading_order import efficiency_coefficient, from_vector

# Collocation points of two IPOPT comparisons below: 16 K per period (the default's rule above K = 8) instead of
# the default 128. Both methods solve the same problem either way, and IPOPT's iterations cost several times more
# on 2 x 128 limit rows per arm.
PER_HARMONIC = 16


def test_three_spheres_k1_reach_the_closed_form_at_every_time():
    # N = 3, K = 1 under |lt| <= 1 at every time: unit amplitudes at cos(phi) = sqrt(3) - 2 (eq. 3-vel-phase),
    # e = (7/12)^2 sin^2(phi) / (2 + cos(phi)); the grid optimum scaled into the limits is 6e-4 lower
    phi = math.acos(math.sqrt(3) - 2)
    e_star = (7 / 12) ** 2 * math.sin(phi) ** 2 / (2 + math.cos(phi))
    sw, limits = Swimmer.equal(3), Limits(np.ones(2))
    rng = np.random.default_rng(5)
    for _ in range(2):
        ipm = EfficiencyIPM(sw, limits, 1, 128)
        x, status, _, _, _ = ipm.solve(random_start(sw, limits, 1, 128, rng))
        assert status.success
        assert ipm.value(x) > e_star  # the grid relaxes the limits between its points
        refined = ipm.refine(x, scale_into(sw, limits, 128))
        stroke = from_vector(refined.x, 2)
        assert continuous_scale(stroke, limits) >= 1 - 1e-12  # within the limits at every time
        assert refined.value == pytest.approx(e_star, rel=1e-9)
        assert float(efficiency_coefficient(sw, stroke)) == pytest.approx(refined.value, rel=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_grid_optimum_is_as_good_as_ipopts_on_random_swimmers(seed):
    # the same collocation problem, the same starts: the best IPM optimum is at least IPOPT's best (1e-7)
    rng = np.random.default_rng(seed)
    n = 3 + seed % 2
    sw = Swimmer(tuple(rng.uniform(0.6, 1.4, n)), tuple(rng.uniform(0.8, 1.5, n - 1)))
    harmonics = 2 + seed % 2
    rate = None if seed == 0 else tuple(rng.uniform(1.0, 2.0, n - 1))
    settings = OptimiseSettings(
        objective="efficiency",
        harmonics=harmonics,
        amplitude=0.8,
        rate=rate,
        method="ipopt",
        collocation=PER_HARMONIC * harmonics,
    )
    settings = settings.for_arms(n - 1)
    limits = Limits.for_swimmer(sw, settings.amplitude, settings.rate)
    points = settings.collocation_points_for(harmonics)
    ipm, nlp = EfficiencyIPM(sw, limits, harmonics, points), FourierNLP(sw, settings, limits, harmonics)
    ours, theirs = [], []
    for _ in range(6):
        x0 = random_start(sw, limits, harmonics, points, rng)
        x, status, _, _, _ = ipm.solve(x0)
        assert status.success
        ours.append(ipm.value(x))
        y, st, _, _, _ = nlp.solve(x0)
        if st.success:
            theirs.append(ipm.value(y))
    assert theirs
    assert max(ours) >= max(theirs) * (1 - 1e-7)
    assert max(ours) <= max(theirs) * (1 + 1e-3)  # the same problem: no value from outside its limits


def test_tracked_peak_moves_to_the_exact_maximum():
    rng = np.random.default_rng(4)
    harmonics = 5
    y = rng.normal(size=2 * harmonics)
    _, t, value = lobe_extrema(y[None, :], 0, np.array([-1e9]), np.array([-1e9]))  # every local maximum
    peaks = PeakRows(1, harmonics)
    peaks.add(np.zeros(t.size, int), 0, 1.0, t + 0.05, np.full(t.size, 10.0))  # started off the peaks
    moved, rows, slack, _, curvature = peaks.at(y[None, :], peaks.tau)
    assert np.allclose(moved, t, atol=1e-9)
    assert np.allclose(rows @ y, value, rtol=1e-12)
    assert np.allclose(slack, 10.0 - value)
    assert np.all(curvature > 0)


def test_solve_holds_the_limits_at_every_time_for_any_worker_count():
    sw = Swimmer((1.0, 1.3, 0.8, 1.1), (1.0, 0.9, 1.2))
    settings = OptimiseSettings(objective="efficiency", harmonics=3, amplitude=0.8, rate=1.5, starts=3)
    one, two = optimise(sw, settings, workers=1), optimise(sw, settings, workers=2)
    assert one.method == "ipm" and one.status.success
    assert one.value == two.value
    assert np.array_equal(one.stroke.cos, two.stroke.cos)
    limits = Limits.for_swimmer(sw, (0.8,) * 3, (1.5,) * 3)
    assert continuous_scale(one.stroke, limits) >= 1 - 1e-12


@pytest.mark.parametrize("seed", [0, 1])
def test_least_power_matches_ipopt_on_random_swimmers(seed):
    # the same problem solved by the interior point (default) and by IPOPT: no more power (1e-7), target reached
    rng = np.random.default_rng(10 + seed)
    n = 4 - seed
    sw = Swimmer(tuple(rng.uniform(0.6, 1.4, n)), tuple(rng.uniform(0.8, 1.5, n - 1)))
    given = {"objective": "power", "harmonics": 3, "amplitude": 0.7, "rate": 1.2, "starts": 3, "collocation": 48}
    fast = optimise(sw, OptimiseSettings(**{**given, "objective": "velocity"}), workers=1)
    target = 0.9 * fast.value  # limits active at 90 % of the fastest stroke
    ours = optimise(sw, OptimiseSettings(**given, target_velocity=target), workers=1)
    theirs = optimise(sw, OptimiseSettings(**given, target_velocity=target, method="ipopt"), workers=1)
    assert ours.method == "ipm" and theirs.method == "ipopt"
    assert ours.status.success and theirs.status.success
    assert ours.value <= theirs.value * (1 + 1e-7)
    assert ours.value >= theirs.value * (1 - 1e-3)  # the same problem: no power from outside its limits
    assert ours.extra["velocity_reached"] >= target * (1 - 1e-8)
    limits = Limits.for_swimmer(sw, (0.7,) * (n - 1), (1.2,) * (n - 1))
    assert continuous_scale(ours.stroke, limits) >= 1 - 1e-9


@pytest.mark.parametrize(
    "radii, arms, amplitude, rate, harmonics",
    [
        (
            (1.374, 0.861, 0.896, 0.976, 0.752),
            (0.904, 1.181, 0.982, 1.336),
            (0.916, 0.902, 0.694, 0.644),
            (1.325, 1.799, 1.64, 1.175),
            4,
        ),  # amplitude and rate peaks at once; a zigzagging re-solve still gains
        ((1.2, 0.7, 1.0), (1.1, 1.3), (0.8, 0.6), None, 5),
    ],
)
def test_solve_is_at_least_ipopts_within_the_limits(radii, arms, amplitude, rate, harmonics):
    # the whole solve (ladder, starts, semi-infinite refinement) against IPOPT's (the fine grid, scaled): at least
    # as efficient (1e-7), within the limits at every time
    sw = Swimmer(radii, arms)
    given = {"objective": "efficiency", "harmonics": harmonics, "amplitude": amplitude, "rate": rate, "starts": 4}
    ours, theirs = optimise(sw, OptimiseSettings(**given)), optimise(sw, OptimiseSettings(**given, method="ipopt"))
    assert ours.method == "ipm" and theirs.method == "ipopt"
    assert ours.value >= theirs.value * (1 - 1e-7)
    assert ours.value <= theirs.value * (1 + 1e-2)
    assert continuous_scale(ours.stroke, Limits.for_swimmer(sw, amplitude, rate)) >= 1 - 1e-12


def test_ipopt_check_confirms_the_optimum_and_flags_a_worse_stroke():
    # IPOPT re-solves from the reported optimum (method_check): it finds nothing better there, and from a stroke
    # 10 % inside the limits (e scales like the square of the amplitude) it finds the better stroke, reported instead
    from dataclasses import replace

    from optstroke.optimise.leading.fourier import objective_function
    from optstroke.optimise.leading.ipm_check import ipopt_check
    from optstroke.physics.line.leading_order import to_vector

    sw = Swimmer([1.0, 0.8, 1.2, 0.9], [1.0, 1.3, 0.9])
    settings = OptimiseSettings(objective="efficiency", harmonics=3, amplitude=0.8, rate=1.5)
    result = optimise(sw, settings, workers=1)
    check = result.method_check
    assert result.method in ("ipm", "ipm+ipopt") and check is not None and check["status"] == "optimal"
    assert check["agrees"] and check["relative_difference"] <= 1e-6
    assert check["interior_point_value"] == pytest.approx(result.value, rel=1e-9)
    limits = result.limits  # in the problem's units, as the stroke
    points = settings.collocation_points_for(3)
    nlp = FourierNLP(sw, replace(settings, max_iter=60), limits, 3)
    worse = to_vector(result.stroke) * 0.9
    flagged = ipopt_check(sw, limits, nlp, worse, objective_function(sw, "efficiency"), 10 * points)
    assert flagged["interior_point_value"] == pytest.approx(0.81 * result.value, rel=1e-9)
    assert not flagged["agrees"] and flagged["improves"]
    # IPOPT's grid optimum scaled into the limits at every time: near the reported optimum, and not above it
    assert result.value * (1 - 1e-3) <= flagged["value"] <= result.value * (1 + 1e-6)
    assert continuous_scale(from_vector(flagged["x"], 3), limits) >= 1 - 1e-12


@pytest.mark.parametrize("scale", [1e-3, 1.0, 1e4])
def test_ipopt_agreement_is_relative_to_the_value_at_any_scale(scale):
    """``agrees``: IPOPT's stroke is no better than the solver's by more than 1e-6 relative, whatever the value's
    scale (a velocity or an efficiency may be 1e-3 or 1e4): 5e-7 better agrees, 2e-6 better does not."""
    from optstroke.optimise.core.status import Status
    from optstroke.optimise.leading.ipm_check import ipopt_verdict

    solved = (np.zeros(2), Status.OPTIMAL, "Solve_Succeeded", 3, 0.01)
    for better, agrees in ((5e-7, True), (2e-6, False), (-0.5, True)):
        verdict = ipopt_verdict(scale * (1 + better), scale, solved, 1e-12)
        assert verdict["relative_difference"] == pytest.approx(better, rel=1e-9)
        assert verdict["agrees"] is agrees and verdict["improves"] is (better > 0)
