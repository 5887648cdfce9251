"""Least power reaches every target up to the velocity optimum that `solve` reports (issue 16, items 1 and 2)."""

from __future__ import annotations

import dataclasses

import pytest

from optstroke.io.problem import problem_from_dict
from optstroke.optimise import optimise
from optstroke.optimise.core.limits import continuous_scale
from optstroke.optimise.core.status import Status
from optstroke.physics.line.leading_order import velocity_coefficient

CASES = {
    # the case: v = 0.3312306 by `solve`, and 0.3311 was refused
    "issue-four-spheres": {
        "swimmer": {"radii": [1, 0.6, 0.6, 1], "arms": [1.2, 0.8, 1.2]},
        "optimise": {"objective": "velocity", "harmonics": 7, "amplitude": 0.8, "rate": 1.0},
    },
    # another swimmer and other limits, amplitude only (the velocity is finite at a fixed K)
    "three-unequal-amplitude-only": {
        "swimmer": {"radii": [1.3, 0.7, 1.0], "arms": [0.9, 1.1]},
        "optimise": {"objective": "velocity", "harmonics": 1, "amplitude": [0.5, 0.7], "starts": 4},
    },
    "five-spheres-rate": {
        "swimmer": {"radii": [1, 1.2, 0.8, 1, 1], "arms": [1, 1.1, 0.9, 1]},
        "optimise": {"objective": "velocity", "harmonics": 3, "amplitude": 0.6, "rate": 0.9, "starts": 4},
    },
}


@pytest.mark.parametrize("name", list(CASES))
def test_every_target_up_to_the_velocity_optimum_is_reached_and_one_above_refused(name):
    problem = problem_from_dict(CASES[name])
    settings = problem.require_optimise()
    fast = optimise(problem.swimmer, settings, workers=1)
    assert fast.status.success
    v = fast.value
    def power(target: float):  # objective and target together: settings are validated whole
        return dataclasses.replace(settings, objective="power", target_velocity=target)

    for target in (0.999 * v, v):
        r = optimise(problem.swimmer, power(target), workers=1)
        assert r.status.success and r.feasible, (target, r.status)
        assert r.extra["largest_reachable_velocity"] == pytest.approx(v, rel=1e-12)
        assert float(velocity_coefficient(problem.swimmer, r.stroke)) >= target * (1 - 1e-8)
        assert continuous_scale(r.stroke, r.limits) >= 1 - 1e-12  # the limits hold at every time
        reach = r.extra["reachability_seconds"]  # the reachability search is counted in solver.seconds (no timing race)
        assert reach > 0 and r.seconds >= reach
    above = optimise(problem.swimmer, power(v * (1 + 1e-5)), workers=1)
    assert above.status == Status.INFEASIBLE and not above.stroke_found
    assert above.extra["largest_reachable_velocity"] == pytest.approx(v, rel=1e-12)
    assert f"{v:.6g}" in above.extra["hint"]


def test_the_velocity_optimum_given_as_the_start_is_reached():
    problem = problem_from_dict(CASES["issue-four-spheres"])
    settings = problem.require_optimise()
    fast = optimise(problem.swimmer, settings, workers=1)
    power = dataclasses.replace(settings, objective="power", target_velocity=fast.value)
    r = optimise(problem.swimmer, power, initial=fast.stroke, workers=1)
    assert r.status.success and r.extra["largest_reachable_velocity"] >= fast.value * (1 - 1e-12)
