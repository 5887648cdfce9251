"""A cross-check that disagrees changes the status and says what it means (issue 16.6); co-design never reports
less than a stroke it has found."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from optstroke import OptimiseSettings, Swimmer
from optstroke.app import solve as solve_module
from optstroke.io.problem import problem_from_dict
from optstroke.optimise.design.codesign import objective_value
from optstroke.optimise.design.settings import DesignSettings
from optstroke.optimise.dispatch import optimise_design

SWIMMER = {"radii": [1.0, 1.4, 0.8], "arms": [1.0, 1.2]}
# three spheres, K = 1: from the solver's own collocation optimum the block ascent and the block descent end within
# 1e-15 of the reported optimum (measured), so a reported stroke 5e-7 or 2e-6 short of it straddles the edge (1e-6)
RAW = {
    "velocity": {"swimmer": SWIMMER, "optimise": {"objective": "velocity", "harmonics": 1, "amplitude": 0.7}},
    "power": {
        "swimmer": SWIMMER,
        "optimise": {"objective": "power", "harmonics": 1, "amplitude": 1.0, "target_velocity": 0.17},
    },
}


def stopped_short(real, objective: str, short: float):
    """The real optimiser, its collocation optimum kept, as if the stroke it reports were ``short`` (relative) of
    its optimum: the velocity's stroke scaled by ``sqrt(1 - short)`` (v is quadratic), or the least power reported
    ``short`` above its stroke's."""

    def optimise(*args, **kwargs):
        result = real(*args, **kwargs)
        if objective == "power":
            return replace(result, value=result.value * (1 + short))
        return replace(result, stroke=result.stroke.scaled(np.sqrt(1 - short)), value=result.value * (1 - short))

    return optimise


@pytest.mark.parametrize("objective", ["velocity", "power"])
@pytest.mark.parametrize("short, disagrees", [(0.0, False), (5e-7, False), (2e-6, True)])
def test_a_cross_check_that_improves_on_the_solver_beyond_1e_6_makes_the_status_inaccurate(
    monkeypatch, objective, short, disagrees
):
    monkeypatch.setattr(solve_module, "optimise", stopped_short(solve_module.optimise, objective, short))
    data, result = solve_module.solve_problem(problem_from_dict(RAW[objective]), workers=1)
    check = data["cross_checks"]["block_ascent" if objective == "velocity" else "block_descent"]
    gain = check["gain_over_reported" if objective == "velocity" else "relative_gain"]
    assert gain == pytest.approx(short / (1 - short) if objective == "velocity" else short / (1 + short), abs=1e-12)
    assert check["agrees"] is not disagrees
    assert (data["status"] == "optimal_inaccurate") is disagrees and str(result.status) == data["status"]
    text = solve_module.format_solution(data, solve_module.Path("out"))
    if disagrees:
        (verdict,) = data["cross_check_disagreements"]
        assert "stopped short" in verdict and "optimise.starts" in verdict  # what it means, what to do
        assert "cross-check disagrees (status optimal_inaccurate)" in text
    else:
        assert "cross_check_disagreements" not in data and "disagrees" not in text


def test_a_v_over_p_above_its_eigen_bound_beyond_rounding_is_named_inconsistent():
    """Least power with no active limit is the eigen stroke: its v/p is the bound ``W_12 / (2 sqrt(det G))`` (three
    spheres, closed form) to rounding, and agrees. A ratio 1e-8 above the bound is inconsistent; 1e-10 is rounding."""
    raw = {**RAW["power"], "optimise": {**RAW["power"]["optimise"], "target_velocity": 0.05}}
    data, _ = solve_module.solve_problem(problem_from_dict(raw), workers=1)
    cc = data["cross_checks"]
    sw = Swimmer(tuple(SWIMMER["radii"]), tuple(SWIMMER["arms"]))
    closed = sw.coupling_matrix[0, 1] / (2 * np.sqrt(np.linalg.det(sw.gram_matrix)))
    assert cc["velocity_per_power_bound"] == pytest.approx(closed, rel=1e-12)
    assert cc["velocity_per_power"] == pytest.approx(closed, rel=1e-12)
    assert data["status"] == "optimal" and solve_module.disagreements(data) == []
    for above, inconsistent in ((1e-10, False), (1e-8, True)):
        cc["velocity_per_power"] = closed * (1 + above)
        verdicts = solve_module.disagreements(data)
        assert len(verdicts) == inconsistent and all("v/p exceeds its exact eigenvalue bound" in v for v in verdicts)


def test_an_unconfirmed_sequential_lp_optimum_is_named():
    data = {
        "solver": {
            "method_check": {"agrees": False, "improves": False, "relative_difference": -2.8e-5, "kkt_residual": 1.3e-3}
        }
    }
    (verdict,) = solve_module.disagreements(data)
    assert "not confirmed" in verdict and "KKT residual 0.0013" in verdict
    data["solver"]["method_check"]["improves"] = True  # IPOPT found more and is reported: nothing to confirm
    assert solve_module.disagreements(data) == []


def test_co_design_reports_at_least_the_fixed_geometry_optimum(monkeypatch):
    from dataclasses import replace

    from optstroke.optimise import dispatch
    from optstroke.optimise.core.status import Status

    real, calls = dispatch.optimise, []

    def optimise(*args, **kwargs):  # the fixed-geometry run (second call) ends not converged, its stroke better
        if kwargs.get("design") is not None:  # the co-design itself, which makes the two calls
            return real(*args, **kwargs)
        result = real(*args, **kwargs)
        calls.append(result)
        return replace(result, status=Status.NOT_CONVERGED) if len(calls) == 2 else result

    monkeypatch.setattr(dispatch, "optimise", optimise)
    settings = OptimiseSettings(harmonics=2, amplitude=(1.0, 1.0), rate=(1.25, 1.25), starts=1, max_iter=4)
    design = DesignSettings(radii=((0.6, 1.6),) * 3, arms=((0.6, 1.4),) * 2, starts=1)
    d = optimise_design(Swimmer.equal(3), settings, design)  # a joint NLP stopped after 4 iterations
    assert len(calls) == 2 and d.fixed_geometry["status"] == "not_converged" and calls[1].feasible
    found = objective_value(d.swimmer, calls[1].stroke, settings)  # a feasible stroke it has found
    assert d.result.value >= found * (1 - 1e-12)  # never reported less
    assert d.result.value == pytest.approx(objective_value(d.swimmer, d.result.stroke, settings), rel=1e-12)
