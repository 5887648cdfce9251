"""The cross-checks made cheaper at large K (issue 17): the IPOPT polish skipped for size, one block-ascent sweep.

The size thresholds are lowered here so that a four-sphere, K = 3 problem (18 coefficients) takes the large-K
route; the routes are compared with the full ones on the same problem, and the one-sweep check must still flag
deliberately worse strokes.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from optstroke.app import solve as solve_module
from optstroke.io.problem import problem_from_dict
from optstroke.optimise.core.limits import continuous_scale, feasible_scale
from optstroke.optimise.dispatch import optimise
from optstroke.optimise.leading import convex, fourier
from optstroke.physics.line.leading_order import velocity_coefficient
from optstroke.physics.stroke import FourierStroke

RAW = {
    "swimmer": {"radii": [1.0, 1.3, 0.8, 1.1], "arms": [1.0, 1.2, 0.9]},
    "optimise": {"objective": "velocity", "harmonics": 3, "amplitude": 1.0, "rate": 1.3, "starts": 3},
}


@pytest.fixture(scope="module")
def problem():
    return problem_from_dict(RAW)


@pytest.fixture(scope="module")
def full(problem):
    """The solve with the IPOPT polish (18 coefficients: below the size limit)."""
    return optimise(problem.swimmer, problem.require_optimise(), workers=1)


def test_a_polish_skipped_for_size_reports_the_kkt_residual_and_changes_no_value(problem, full, monkeypatch):
    monkeypatch.setattr(fourier, "POLISH_COEFFICIENTS", 10)
    skipped = optimise(problem.swimmer, problem.require_optimise(), workers=1)
    assert full.method_check is not None and "skipped" not in full.method_check
    assert full.method_check["agrees"] and not full.method_check["improves"]
    # IPOPT from the LP's vertex and duals, on the LP's own rows, stays within 1e-6 of it (within the limits)
    assert abs(full.method_check["relative_difference"]) <= 1e-6 and full.method_check["iterations"] <= 5
    check = skipped.method_check
    assert check is not None and "18 coefficients, above 10" in check["skipped"]
    assert check["kkt_point"] is True and check["kkt_residual"] <= 1e-8 and check["iterations"] == 0
    # the polish never improved here, so skipping it leaves the optimum and the stroke as they were
    assert skipped.value == pytest.approx(full.value, rel=1e-12, abs=0.0)
    assert np.allclose(skipped.stroke.cos, full.stroke.cos, atol=1e-12)
    assert skipped.method == "slp" and str(skipped.status) == "optimal"


def test_the_summary_and_the_verdicts_name_a_skipped_polish(problem, monkeypatch):
    monkeypatch.setattr(fourier, "POLISH_COEFFICIENTS", 10)
    monkeypatch.setattr(convex, "ONE_SWEEP_ABOVE", 10)
    data, _ = solve_module.solve_problem(problem, workers=1)
    assert data["status"] == "optimal" and data["cross_checks"]["block_ascent"]["max_sweeps"] == 1
    assert data["cross_checks"]["block_ascent"]["status"] == "optimal"  # one sweep is the plan, not a limit hit
    text = solve_module.format_solution(data, solve_module.Path("out"))
    assert "ipopt cross-check skipped (18 coefficients, above 10" in text and "a KKT point = True" in text
    # a point that is not a KKT point, with the polish skipped, is named and makes the status inaccurate
    data["solver"]["method_check"] = {**data["solver"]["method_check"], "kkt_point": False, "kkt_residual": 3e-3}
    (verdict,) = solve_module.disagreements(data)
    assert "not a confirmed KKT point" in verdict and "0.003" in verdict


def worse(result, stroke: FourierStroke, swimmer):
    """``result`` as if the solver had stopped at ``stroke`` (inside the limits at every time)."""
    stroke = stroke.scaled(min(1.0, continuous_scale(stroke, result.limits)))
    value = float(velocity_coefficient(swimmer, stroke))
    return replace(result, stroke=stroke, value=value, extra={**result.extra, "collocation_optimum": stroke}), value


@pytest.mark.parametrize("case", ["scaled", "phase", "random"])
def test_one_sweep_of_the_block_ascent_flags_a_worse_stroke(problem, full, monkeypatch, case):
    monkeypatch.setattr(convex, "ONE_SWEEP_ABOVE", 10)
    sw = problem.swimmer
    good = solve_module.cross_checks(problem, full)["block_ascent"]
    assert good["max_sweeps"] == 1 and good["sweeps"] == 1 and good["solves"] == 3
    assert good["agrees"] and good["gain_over_reported"] <= 1e-6
    s = full.stroke
    if case == "scaled":  # 3 % inside the limits: v 6 % lower
        bad = s.scaled(0.97)
    elif case == "phase":  # the middle arm 0.2 (of 2 pi) late: a non-stationary point, the same limits
        k = np.arange(1, s.harmonics + 1)
        c, si = s.cos.copy(), s.sin.copy()
        c[1] = s.cos[1] * np.cos(0.2 * k) + s.sin[1] * np.sin(0.2 * k)
        si[1] = s.sin[1] * np.cos(0.2 * k) - s.cos[1] * np.sin(0.2 * k)
        bad = FourierStroke(c, si)
    else:  # a random stroke inside the limits
        rng = np.random.default_rng(5)
        bad = FourierStroke(rng.normal(size=s.cos.shape), rng.normal(size=s.cos.shape))
        bad = bad.scaled(0.8 * feasible_scale(sw, bad, full.limits, 4000))
        if velocity_coefficient(sw, bad) < 0:
            bad = FourierStroke(bad.cos, -bad.sin)
    result, value = worse(full, bad, sw)
    assert value < full.value * (1 - 1e-2)
    check = solve_module.cross_checks(problem, result)["block_ascent"]
    assert check["sweeps"] == 1 and not check["agrees"]
    # one sweep, scaled into the limits at every time, never passes the optimum (confirmed by IPOPT above) and from
    # near it ends near it: measured 2.4e-3 and 3.7e-3 below (the collocation grid's overshoot scaled away), 23 % from
    # the random stroke. So this check resolves shortfalls of about 1e-2 here, not its 1e-6 (see the test below).
    assert check["value_within_limits"] <= full.value * (1 + 1e-9)
    assert check["value_within_limits"] >= full.value * (1 - (0.5 if case == "random" else 1e-2))


@pytest.mark.parametrize("short, agrees", [(5e-7, True), (2e-6, False)])
def test_one_sweep_flags_a_reported_stroke_2e_6_short_of_its_collocation_optimum(monkeypatch, short, agrees):
    """Three spheres, K = 2, rate-limited: one sweep from the solver's collocation optimum ends on the optimum to
    1e-15 (measured), so a reported stroke ``short`` of it (scaled by ``sqrt(1 - short)``) straddles the 1e-6 edge."""
    monkeypatch.setattr(convex, "ONE_SWEEP_ABOVE", 4)
    raw = {
        "swimmer": {"radii": [1.0, 1.4, 0.8], "arms": [1.0, 1.2]},
        "optimise": {"objective": "velocity", "harmonics": 2, "amplitude": 1.0, "rate": 1.0, "starts": 2},
    }
    problem = problem_from_dict(raw)
    full = optimise(problem.swimmer, problem.require_optimise(), workers=1)
    stroke = full.stroke.scaled(np.sqrt(1 - short))
    result = replace(full, stroke=stroke, value=float(velocity_coefficient(problem.swimmer, stroke)))
    check = solve_module.cross_checks(problem, result)["block_ascent"]
    assert check["sweeps"] == 1 and check["agrees"] is agrees
    assert check["gain_over_reported"] == pytest.approx(short / (1 - short), abs=1e-12)
