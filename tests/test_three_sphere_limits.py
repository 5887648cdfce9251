"""The three-sphere supremum over every K (optstroke.physics.line.three_sphere_limits) checked independently.

Each closed form is compared with a value found another way: polygons optimised by SLSQP (velocity)
and L-BFGS-B (Cheeger ratio), the engine's eigen bound, the engine's own optima (never above), and
Jackson-kernel approximants of the optimal loop (K = 25 strokes that reach 99 %, a lower bound).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import LinearConstraint, minimize

from optstroke.optimise.core.limits import Limits, continuous_scale
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.dispatch import optimise
from optstroke.optimise.leading.eigen import velocity_per_power_bound
from optstroke.physics.line.leading_order import efficiency_coefficient, velocity_coefficient
from optstroke.physics.line.plane_loops import best_loops, clipped_diamond_area
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.line.three_sphere_limits import (
    curve_rates,
    efficiency_supremum,
    power_per_velocity_bound,
    velocity_supremum,
)
from optstroke.physics.stroke import FourierStroke


def shoelace(curve: np.ndarray) -> float:
    """Signed area of a closed polygon (2, M), counter-clockwise positive (numpy only)."""
    x, y = curve
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def polygon_power(g: np.ndarray, curve: np.ndarray) -> float:
    """``<dlt^T G dlt>`` of a polygon run at constant speed on each of its M equal time steps (numpy only)."""
    d = (np.roll(curve, -1, axis=1) - curve) * (curve.shape[1] / (2 * np.pi))
    return float(np.mean(np.einsum("im,ij,jm->m", d, g, d)))


def cut_box(rate: float) -> float:
    """Closed form of the equal three-sphere supremum under ``|lt| <= 1``, ``|dlt/dtau| <= rate < 4/pi``: the square
    cut by the diamond ``|lt_1| + |lt_2| <= rate pi / 2`` (its max-norm perimeter 4 c in time units is the period)
    run once, area ``4 - 2 (2 - rate pi / 2)^2``, times ``W_12 / (2 pi)`` with ``W_12 = 2 (1 + 1 - 1/4) / 9 = 7/18``."""
    return 7 / 18 * (4 - 2 * (2 - rate * np.pi / 2) ** 2) / (2 * np.pi)


def random_case(rng: np.random.Generator) -> tuple[Swimmer, np.ndarray, np.ndarray]:
    sw = Swimmer(tuple(rng.uniform(0.3, 2.0, 3)), tuple(rng.uniform(0.4, 2.0, 2)))
    amp = rng.uniform(0.3, 1.5, 2)
    rate = amp * rng.uniform(0.4, 2.5, 2)
    return sw, amp, rate


def polygon_area(h: np.ndarray, r: np.ndarray, m: int, per_loop: int = 10) -> float:
    """Largest shoelace area of a closed n-gon with vertex times: box ``|x_a| <= h_a``, ``|dx_a| <= r_a dt``.

    The durations ``dt_j >= 0`` sum to 2 pi; the piecewise-linear curve meets both limits exactly, so the
    optimum is a lower bound on the supremum, equal to it once the polygon has enough vertices. Started
    from a circle run ``m`` times.
    """
    n = per_loop * m
    th = 2 * np.pi * m * np.arange(n) / n
    x0 = np.concatenate([0.5 * h[0] * np.cos(th), 0.5 * h[1] * np.sin(th), np.full(n, 2 * np.pi / n)])

    def neg_area(z: np.ndarray) -> tuple[float, np.ndarray]:
        x, y = z[:n], z[n : 2 * n]
        val = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
        gx = 0.5 * (np.roll(y, -1) - np.roll(y, 1))
        gy = 0.5 * (np.roll(x, 1) - np.roll(x, -1))
        return -val, -np.concatenate([gx, gy, np.zeros(n)])

    eye = np.eye(n)
    d = np.roll(eye, -1, axis=1) - eye
    z = np.zeros((n, n))
    rows = np.block([[d, z, r[0] * eye], [-d, z, r[0] * eye], [z, d, r[1] * eye], [z, -d, r[1] * eye]])
    total = np.concatenate([np.zeros(2 * n), np.ones(n)])[None]
    cons = [LinearConstraint(rows, 0, np.inf), LinearConstraint(total, 2 * np.pi, 2 * np.pi)]
    bounds = [(-h[0], h[0])] * n + [(-h[1], h[1])] * n + [(0, 2 * np.pi)] * n
    res = minimize(
        neg_area,
        x0,
        jac=True,
        method="SLSQP",
        bounds=bounds,
        constraints=cons,
        options={"maxiter": 1000, "ftol": 1e-14},
    )
    return -float(res.fun)


def polar_cheeger_ratio(h: np.ndarray, g: np.ndarray, n: int) -> float:
    """Largest area / G-length of a star-shaped n-gon in the box ``|lt_a| <= h_a`` (vertices at fixed angles)."""
    th = 2 * np.pi * np.arange(n) / n
    c, s = np.cos(th), np.sin(th)
    with np.errstate(divide="ignore"):
        cap = np.minimum(h[0] / np.abs(c), h[1] / np.abs(s))

    def f(rho: np.ndarray) -> tuple[float, np.ndarray]:
        x, y = rho * c, rho * s
        xn, yn = np.roll(x, -1), np.roll(y, -1)
        area = 0.5 * np.sum(x * yn - xn * y)
        dx, dy = xn - x, yn - y
        ell = np.sqrt(g[0, 0] * dx * dx + 2 * g[0, 1] * dx * dy + g[1, 1] * dy * dy)
        length = ell.sum()
        ga_x, ga_y = 0.5 * (yn - np.roll(y, 1)), 0.5 * (np.roll(x, 1) - xn)
        ux, uy = (g[0, 0] * dx + g[0, 1] * dy) / ell, (g[0, 1] * dx + g[1, 1] * dy) / ell
        gx = (ga_x * length - area * (np.roll(ux, 1) - ux)) / length**2
        gy = (ga_y * length - area * (np.roll(uy, 1) - uy)) / length**2
        return -area / length, -(gx * c + gy * s)

    res = minimize(
        f,
        0.5 * cap,
        jac=True,
        method="L-BFGS-B",
        bounds=list(zip(np.zeros(n), cap, strict=True)),
        options={"maxiter": 20000, "ftol": 1e-15, "gtol": 1e-12, "maxcor": 30},
    )
    return -float(res.fun)


@pytest.mark.parametrize(
    "amp, rate, starts",
    [
        ((1.0, 1.0), (1.0, 1.0), (1,)),  # octagon
        ((1.0, 0.6), (0.5, 1.5), (1,)),  # unequal: hexagon
        ((1.0, 1.0), (3.0, 3.0), (1, 2, 3)),  # above 4A/pi: the loop runs round three times
    ],
)
def test_velocity_supremum_matches_polygon_optimum(amp, rate, starts):
    sw = Swimmer((0.7, 1.3, 1.0), (1.2, 0.8))
    amp, rate = np.array(amp), np.array(rate)
    sup = velocity_supremum(sw, amp, rate)
    polygon = max(polygon_area(amp, rate, m) for m in starts)
    value = sw.coupling_matrix[0, 1] * polygon / (2 * np.pi)
    assert sup.exact and sup.limited_by == "rate"
    assert value == pytest.approx(sup.value, rel=1e-4)
    assert value <= sup.value * (1 + 1e-9)


def test_two_over_pi_at_the_critical_rate():
    rng = np.random.default_rng(3)
    for _ in range(5):
        sw, amp, _ = random_case(rng)
        sup = velocity_supremum(sw, amp, 4 * amp / np.pi)
        assert sup.value == pytest.approx(sw.coupling_matrix[0, 1] * 2 * amp[0] * amp[1] / np.pi, rel=1e-12)
        assert sup.loops == 1 and "whole amplitude box" in sup.loop


def test_a_no_contact_bound_above_minus_a_gives_an_upper_bound_over_the_narrower_box():
    """``lt >= -0.6`` with ``|lt| <= 1``: the box is ``[-0.6, 1]^2``, half-width 0.8; at the rate 4 (0.8) / pi its
    whole box run once bounds v by ``W_12 2 (0.8)^2 / pi`` (the 2/pi closed form), only an upper bound since zero-mean
    strokes cannot fill an off-centre box. A bound at -1 changes nothing."""
    sw, amp = Swimmer((0.7, 1.3, 1.0), (1.2, 0.8)), np.ones(2)
    for low, h, exact in ((-1.0, 1.0, True), (-0.6, 0.8, False)):
        sup = velocity_supremum(sw, amp, np.full(2, 4 * 0.8 / np.pi), lowest=np.full(2, low))
        if exact:  # the full box is not reachable at this rate: the value is the cut box's, above the 0.8 box's
            assert sup.exact and sup.note == "" and sup.value > sw.coupling_matrix[0, 1] * 2 * 0.8**2 / np.pi
        else:
            assert sup.value == pytest.approx(sw.coupling_matrix[0, 1] * 2 * h**2 / np.pi, rel=1e-12)
            assert not sup.exact and "no-contact limit makes the box asymmetric" in sup.note


def test_loop_of_the_supremum_meets_the_limits_and_has_its_value():
    rng = np.random.default_rng(5)
    for _ in range(20):
        sw, amp, rate = random_case(rng)
        sup = velocity_supremum(sw, amp, rate)
        curve = sup.curve
        assert np.all(np.abs(curve) <= amp[:, None] * (1 + 1e-12))
        assert np.all(curve_rates(curve) <= rate * (1 + 1e-9))
        assert np.allclose(curve.mean(axis=1), 0.0, atol=1e-12)
        v = sw.coupling_matrix[0, 1] * shoelace(curve) / (2 * np.pi)
        # the 720 samples inscribe the loop: below it by the corners cut between samples (measured up to 1.24e-4)
        assert sup.value * (1 - 3e-4) <= v <= sup.value * (1 + 1e-12)


def test_multi_loop_split_against_dynamic_programming():
    """``best_loops`` against the best split of the period between any number of loops, on a grid."""
    rng = np.random.default_rng(11)
    for _ in range(6):
        b = rng.uniform(0.1, 1.0)
        a = b * rng.uniform(1.0, 3.0)
        length = rng.uniform(1.0, 20.0)
        grid = np.linspace(0.0, length, 801)
        f = clipped_diamond_area(grid, a, b)
        best = f.copy()
        for _ in range(int(length / (4 * b)) + 2):
            best = np.array([np.max(best[: j + 1] + f[j::-1]) for j in range(grid.size)])
        plan = best_loops(length, a, b)
        assert best[-1] <= plan.area * (1 + 1e-12)
        assert best[-1] >= plan.area * (1 - 5e-3)  # grid resolution


def test_power_bound_is_the_engine_eigen_bound():
    rng = np.random.default_rng(7)
    for _ in range(5):
        sw, amp, _ = random_case(rng)
        assert power_per_velocity_bound(sw) == pytest.approx(velocity_per_power_bound(sw).velocity_per_power, rel=1e-10)
        sup = velocity_supremum(sw, amp, None, 0.05)
        assert sup.value == pytest.approx(0.05 * power_per_velocity_bound(sw), rel=1e-12)
        # the ellipse sampled on M points at constant speed: finite differences scale its speed by sin(h/2)/(h/2)
        h = 2 * np.pi / sup.curve.shape[1]
        assert polygon_power(sw.gram_matrix, sup.curve) == pytest.approx(
            0.05 * (np.sin(h / 2) / (h / 2)) ** 2, rel=1e-10
        )


@pytest.mark.parametrize("broken", ["amplitude", "rate"])
def test_a_power_limited_loop_that_breaks_another_limit_is_only_an_upper_bound(broken):
    """Power binds: the optimum is the ellipse ``lt = sqrt(P) M^-1 (cos, sin)``, ``M^T M = G``, whose peaks of
    ``|lt_a|`` and ``|dlt_a/dtau|`` are both ``sqrt(P (G^-1)_aa)`` (closed form). Limits at that peak hold; 5e-5
    below it (above the 720 samples' 1e-5 error), the other limit breaks and the supremum is an upper bound only."""
    sw, power = Swimmer((0.7, 1.3, 1.0), (1.2, 0.8)), 0.05
    peak = np.sqrt(power * np.diag(np.linalg.inv(sw.gram_matrix)))
    for factor, holds in ((1.0, True), (1 - 5e-5, False)):
        amp, rate = (factor * peak, 3 * peak) if broken == "amplitude" else (3 * peak, factor * peak)
        sup = velocity_supremum(sw, amp, rate, power)
        assert sup.limited_by == "power" and sup.value == pytest.approx(power_per_velocity_bound(sw) * power, rel=1e-12)
        assert sup.exact is holds, (factor, sup.note)
        assert ("breaks the amplitude and rate limits" in sup.note) is not holds


def test_a_rate_limited_loop_beyond_the_power_budget_is_only_an_upper_bound():
    """Rate binds at ``r = 4A/pi``: the optimum is the whole box run once, one arm at a time at full speed for a
    quarter period each, so its power is ``(G_11 r_1^2 + G_22 r_2^2) / 2`` (closed form). A budget of exactly that
    holds; 1e-8 below it (the check allows 1e-9 for rounding) the loop breaks it."""
    sw, amp = Swimmer((0.7, 1.3, 1.0), (1.2, 0.8)), np.array([1.0, 0.6])
    rate = 4 * amp / np.pi
    g = sw.gram_matrix
    p_box = (g[0, 0] * rate[0] ** 2 + g[1, 1] * rate[1] ** 2) / 2
    for factor, holds in ((1.0, True), (1 - 1e-8, False)):
        sup = velocity_supremum(sw, amp, rate, p_box * factor)
        assert sup.limited_by == "rate" and "whole amplitude box" in sup.loop
        assert sup.value == pytest.approx(sw.coupling_matrix[0, 1] * 2 * amp[0] * amp[1] / np.pi, rel=1e-12)
        assert sup.exact is holds, (factor, sup.note)
        assert ("breaks the power budget" in sup.note) is not holds


def test_a_cheeger_loop_that_breaks_a_rate_power_or_contact_limit_is_only_an_upper_bound():
    """The efficiency's loop is the inner box ``|lt_a| <= i_a`` plus the ellipse ``lt^T G lt = r^2``, run once at
    constant speed ``L_G / 2 pi`` in the power metric, ``L_G = 4 (i_1 sqrt(G_11) + i_2 sqrt(G_22)) + 2 pi r``. So its
    power is ``(L_G / 2 pi)^2`` and, since its arcs make the whole ellipse, its peak rates
    ``L_G / 2 pi sqrt((G^-1)_aa)`` (closed forms). Limits 1e-4 above them hold, 1e-4 below break (the 720 samples
    are 1e-5 short); a no-contact bound above -A makes the box asymmetric."""
    sw, amp = Swimmer((0.5, 1.5, 1.0), (1.4, 0.6)), np.array([1.0, 0.4])
    g = sw.gram_matrix
    free = efficiency_supremum(sw, amp)
    assert free.exact
    inner, r = np.array(free.details["inner_box_half_widths"]), free.details["cheeger_radius"]
    speed = (4 * (inner[0] * np.sqrt(g[0, 0]) + inner[1] * np.sqrt(g[1, 1])) + 2 * np.pi * r) / (2 * np.pi)
    power, rate = speed**2, speed * np.sqrt(np.diag(np.linalg.inv(g)))
    for factor, holds in ((1 + 1e-4, True), (1 - 1e-4, False)):
        by_rate = efficiency_supremum(sw, amp, rate=rate * factor)
        by_power = efficiency_supremum(sw, amp, power=power * factor)
        assert by_rate.exact is holds and ("breaks the rate limit" in by_rate.note) is not holds
        assert by_power.exact is holds and ("breaks the power budget" in by_power.note) is not holds
        assert by_rate.value == by_power.value == free.value
    for lowest, holds in ((-amp, True), (-0.9 * amp, False)):
        sup = efficiency_supremum(sw, amp, lowest=lowest)
        assert sup.exact is holds and ("no-contact limit makes the box asymmetric" in sup.note) is not holds


def test_velocity_under_amplitude_alone_is_unbounded():
    sup = velocity_supremum(Swimmer.equal(3), np.ones(2))
    assert sup.value is None and sup.ratio(0.2) is None and "rate" in sup.note


CHEEGER_CASES = [((1, 1, 1), (1, 1), (1.0, 1.0)), ((0.5, 1.5, 1.0), (1.4, 0.6), (1.0, 0.4))]


@pytest.mark.parametrize("radii, arms, amp", CHEEGER_CASES)
def test_efficiency_supremum_matches_polygon_cheeger_ratio(radii, arms, amp):
    sw, amp = Swimmer(radii, arms), np.array(amp)
    sup = efficiency_supremum(sw, amp)
    g = sw.gram_matrix
    coarse, fine = polar_cheeger_ratio(amp, g, 128), polar_cheeger_ratio(amp, g, 256)
    ratio = sup.details["cheeger_radius"] / np.sqrt(np.linalg.det(g))  # the closed form of area / G-length
    assert coarse <= fine <= ratio * (1 + 1e-9)  # polygons are lower bounds
    assert (4 * fine - coarse) / 3 == pytest.approx(ratio, rel=1e-5)  # O(1/n^2) error, Richardson (measured 2.8e-6)
    assert sw.rho * sw.coupling_matrix[0, 1] ** 2 * ratio**2 == pytest.approx(sup.value, rel=1e-12)
    curve = sup.curve  # its loop, sampled, gives e within the sampling error (measured 1.6e-5), numpy only
    e = sw.rho * (sw.coupling_matrix[0, 1] * shoelace(curve) / (2 * np.pi)) ** 2 / polygon_power(g, curve)
    assert e == pytest.approx(sup.value, rel=4e-5) and e <= sup.value
    # and the polygons' ratio, extrapolated, gives e too (measured 5.6e-6)
    assert sw.rho * (sw.coupling_matrix[0, 1] * (4 * fine - coarse) / 3) ** 2 == pytest.approx(sup.value, rel=1.5e-5)


def jackson(curve: np.ndarray, harmonics: int) -> FourierStroke:
    """Jackson-kernel mean of degree ``harmonics`` of a sampled loop: a positive kernel, so the limits still hold."""
    m = harmonics // 2 + 1  # kernel (F_m)^2, degree 2 (m - 1) <= harmonics
    tri = 1.0 - np.abs(np.arange(-(m - 1), m)) / m
    weights = np.convolve(tri, tri)
    weights = weights[weights.size // 2 :] / weights[weights.size // 2]
    coef = np.fft.rfft(curve, axis=1) / curve.shape[1]
    k = np.arange(1, weights.size)
    a = 2 * coef[:, k].real * weights[k]
    b = -2 * coef[:, k].imag * weights[k]
    pad = harmonics - a.shape[1]
    return FourierStroke(np.pad(a, ((0, 0), (0, pad))), np.pad(b, ((0, 0), (0, pad))))


def test_k25_jackson_means_approach_the_supremum():
    """A K = 25 stroke built from the optimal loop alone (its Jackson mean) reaches 97 %: the supremum is approached."""
    rng = np.random.default_rng(13)
    for i in range(6):
        sw, amp, _ = random_case(rng)
        rate = amp * 4 / np.pi * (rng.uniform(0.35, 1.0) if i else 1.0)  # up to 4A/pi
        sup = velocity_supremum(sw, amp, rate)
        stroke = jackson(sup.curve, 25)
        stroke = stroke.scaled(continuous_scale(stroke, Limits(amp, rate)))  # rounding of the sampled loop only
        assert 0.97 * sup.value <= float(velocity_coefficient(sw, stroke)) <= sup.value
        eff = efficiency_supremum(sw, amp)
        stroke = jackson(eff.curve, 25)
        stroke = stroke.scaled(continuous_scale(stroke, Limits(amp)))
        assert 0.99 * eff.value <= float(efficiency_coefficient(sw, stroke)) <= eff.value


@pytest.mark.parametrize("objective, ladder, rate", [("velocity", (5, 25), 0.6), ("efficiency", (2, 25), None)])
def test_k25_optimum_reaches_99_percent(objective, ladder, rate):
    """The engine's K = 25 optimum (cheap settings: one start, a short ladder, fewer points) reaches 99 %."""
    sw, amp = Swimmer((0.7, 1.3, 1.0), (1.2, 0.8)), np.array([1.0, 0.6])
    rates = None if rate is None else tuple(rate * amp)
    settings = OptimiseSettings(
        objective=objective,
        harmonics=25,
        amplitude=tuple(amp),
        rate=rates,
        starts=1,
        ladder=ladder,
        collocation=128 if rate else 104,
    )
    result = optimise(sw, settings, workers=1)
    sup = velocity_supremum(sw, amp, np.array(rates)) if rates else efficiency_supremum(sw, amp)
    assert result.status.success
    assert 0.99 * sup.value <= result.value <= sup.value


@pytest.mark.parametrize("objective, k", [("velocity", 3), ("efficiency", 2)])
def test_no_engine_optimum_exceeds_the_supremum(objective, k):
    rng = np.random.default_rng(17 + k)
    for _ in range(2):
        sw, amp, rate = random_case(rng)
        rates = tuple(rate) if objective == "velocity" else None
        settings = OptimiseSettings(objective=objective, harmonics=k, amplitude=tuple(amp), rate=rates, starts=2)
        result = optimise(sw, settings, workers=1)
        sup = velocity_supremum(sw, amp, rate) if rates else efficiency_supremum(sw, amp)
        assert result.status.success
        assert result.value <= sup.value * (1 + 1e-9)
        # and it is a meaningful bound, not a loose one: measured 0.774 and 0.809 (velocity, K = 3), 0.891 and 0.876
        # (efficiency, K = 2) of it
        assert result.value >= (0.76 if objective == "velocity" else 0.86) * sup.value


def test_solve_evaluate_and_certificate_report_the_supremum(tmp_path):
    from optstroke.app.evaluation import evaluate_problem, format_evaluation
    from optstroke.app.solve import format_solution, solve_problem
    from optstroke.io.problem import problem_from_dict

    raw = {
        "swimmer": {"radii": [1.0, 1.0, 1.0], "arms": [1.0, 1.0]},
        "optimise": {
            "objective": "velocity",
            "harmonics": 3,
            "amplitude": 1.0,
            "rate": 0.9,
            "starts": 1,
            "certify": True,
            "certify_nodes": 3,
        },
    }
    data, _ = solve_problem(problem_from_dict(raw), cross_check=False)
    sup = cut_box(0.9)  # closed form
    block = data["supremum"]
    assert block["value"] == pytest.approx(sup, rel=1e-12) and block["exact"]
    assert block["ratio"] == pytest.approx(data["value"] / sup, rel=1e-12)
    cert = data["certificate"]
    assert cert["all_k_upper_bound"] == pytest.approx(sup, rel=1e-12)
    assert cert["tighter_bound"] == ("supremum" if sup < cert["upper_bound"] else "k_harmonic")
    text = format_solution(data, tmp_path)
    assert "supremum of the velocity over every K" in text and "all-K upper bound" in text
    stroke = {"cos": data["stroke"]["cos"], "sin": data["stroke"]["sin"]}
    evaluated = evaluate_problem(problem_from_dict({**raw, "stroke": stroke}))
    assert evaluated["supremum"]["velocity"]["ratio"] == pytest.approx(block["ratio"], rel=1e-9)
    assert "of the efficiency under the [optimise] limits over every K" in format_evaluation(evaluated)


def test_reproduction_logic_on_cheap_settings(tmp_path):
    """``reproduce three-sphere-limits`` at small K: data, README from the data, figures, no optimum above 1."""
    import json

    from optstroke.reproductions.three_sphere_study import EFFICIENCY_SWIMMERS, readme, three_sphere_limits

    out = tmp_path / "tsl"
    summary = three_sphere_limits(
        tmp_path,
        out,
        False,
        rates=(1.0,),
        velocity_k=3,
        efficiency_k=1,
        swimmers=EFFICIENCY_SWIMMERS[1:2],
        extra=(),
        starts=1,
    )
    assert {p.name for p in out.iterdir()} >= {"result.json", "README.md", "velocity-vs-rate.png", "gap-vs-K.png"}
    data = json.loads((out / "result.json").read_text())
    velocity, efficiency = data["cases"]
    assert velocity["supremum"]["value"] == pytest.approx(cut_box(1.0), rel=1e-12)  # closed form
    assert [o["harmonics"] for o in velocity["optima"]] == [1, 3] and [
        o["harmonics"] for o in efficiency["optima"]
    ] == [1]
    assert all(0.5 < o["ratio"] <= 1 + 1e-9 for case in data["cases"] for o in case["optima"])
    assert (out / "README.md").read_text() == "\n".join(readme(data, [velocity], [efficiency])) + "\n"
    assert summary["status"] == "optimal"


def test_committed_results_readme_is_generated_from_its_data():
    import json

    from clihelp import ROOT

    from optstroke.reproductions.three_sphere_study import readme

    folder = ROOT / "results" / "three-sphere-limits"
    if not (folder / "result.json").exists():
        pytest.skip("results/three-sphere-limits not generated yet")
    data = json.loads((folder / "result.json").read_text())
    velocity = [c for c in data["cases"] if c["objective"] == "velocity"]
    efficiency = [c for c in data["cases"] if c["objective"] == "efficiency"]
    assert (folder / "README.md").read_text() == "\n".join(readme(data, velocity, efficiency)) + "\n"
    for case in data["cases"]:
        assert all(o["ratio"] <= 1 + 1e-9 for o in case["optima"])  # no optimum above the supremum
        problem = case["problem"]
        sw = Swimmer(tuple(problem["swimmer"]["radii"]), tuple(problem["swimmer"]["arms"]))
        amp = np.asarray(problem["optimise"]["amplitude"], float)
        if case["objective"] == "velocity":
            rate = np.asarray(problem["optimise"]["rate"], float)
            sup = velocity_supremum(sw, amp, rate)
            if np.allclose(rate, 4 * amp / np.pi):  # the 2/pi case: W_12 2 A_1 A_2 / pi
                assert sup.value == pytest.approx(sw.coupling_matrix[0, 1] * 2 * amp[0] * amp[1] / np.pi, rel=1e-12)
        else:
            sup = efficiency_supremum(sw, amp)
        assert case["supremum"]["value"] == pytest.approx(sup.value, rel=1e-12)
