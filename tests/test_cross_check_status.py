"""A cross-check that disagrees changes the status and says what it means (issue 16.6); co-design never reports
less than a stroke it has found."""

from __future__ import annotations

import pytest

from optstroke import OptimiseSettings, Swimmer
from optstroke.app import solve as solve_module
from optstroke.io.problem import problem_from_dict
from optstroke.optimise.design.codesign import objective_value
from optstroke.optimise.design.settings import DesignSettings
from optstroke.optimise.dispatch import optimise_design

RAW = {
    "swimmer": {"radii": [1.0, 1.4, 0.8, 1.1], "arms": [1.0, 1.2, 0.9]},
    "optimise": {"objective": "velocity", "harmonics": 1, "amplitude": 0.7, "starts": 1},
}


@pytest.mark.parametrize("gain, disagrees", [(5e-7, False), (2e-6, True), (3e-3, True)])
def test_a_block_ascent_that_gains_beyond_its_tolerance_makes_the_status_inaccurate(monkeypatch, gain, disagrees):
    real = solve_module.cross_checks

    def checks(problem, result):  # the real checks, with the block ascent's gain set at the tolerance's edge
        out = real(problem, result)
        out["block_ascent"] = {**out["block_ascent"], "relative_gain": gain, "agrees": bool(gain <= 1e-6)}
        return out

    monkeypatch.setattr(solve_module, "cross_checks", checks)
    data, result = solve_module.solve_problem(problem_from_dict(RAW), workers=1)
    assert (data["status"] == "optimal_inaccurate") is disagrees and str(result.status) == data["status"]
    text = solve_module.format_solution(data, solve_module.Path("out"))
    if disagrees:
        (verdict,) = data["cross_check_disagreements"]
        assert "stopped short" in verdict and "optimise.starts" in verdict  # what it means, what to do
        assert "cross-check disagrees (status optimal_inaccurate)" in text
    else:
        assert "cross_check_disagreements" not in data and "disagrees" not in text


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
