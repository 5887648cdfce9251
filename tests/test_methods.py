"""Each problem reports the method that solved it and its whole time, as docs/solver.md's table says (16.9)."""

from __future__ import annotations

import pytest
from clihelp import ROOT

from optstroke import IgnoredSettingWarning, OptimiseSettings, Swimmer, optimise
from optstroke.app.solve import format_solution

SW = Swimmer((1.0, 1.3, 0.8, 1.1), (1.0, 0.9, 1.2))
CASES = {
    "velocity, auto": ({"amplitude": 0.8, "rate": 1.0, "harmonics": 2}, ("slp", "slp+ipopt")),
    "efficiency, auto": ({"objective": "efficiency", "amplitude": 0.8}, ("ipm",)),
    "velocity, ipopt": ({"amplitude": 0.8, "method": "ipopt"}, ("ipopt",)),
    "power budget": ({"amplitude": 0.8, "power": 0.3}, ("ipopt",)),
    "phase-only": ({"amplitude": 0.8, "phase_only": True}, ("ipopt",)),
    "least power, no limit active": ({"objective": "power", "amplitude": 0.8, "target_velocity": 0.01}, ("eigen",)),
    "least power, a limit active": ({"objective": "power", "amplitude": 0.8, "target_velocity": 0.25}, ("ipm",)),
    "least power, ipopt": (
        {"objective": "power", "amplitude": 0.8, "target_velocity": 0.25, "method": "ipopt"},
        ("ipopt",),
    ),
}


@pytest.mark.parametrize("name", list(CASES))
def test_reported_method_is_the_one_that_solved(name):
    given, methods = CASES[name]
    result = optimise(SW, OptimiseSettings(starts=2, **given), workers=1)
    assert result.status.success, result.status
    assert result.method in methods
    block = result.solver_block()
    assert block["seconds"] > 0
    if name == "least power, a limit active":  # the reachability search is part of the solve
        assert 0 < result.extra["reachability_seconds"] < block["seconds"]
    if result.method == "eigen":
        data = {
            "objective": "power",
            "value": result.value,
            "status": "optimal",
            "stroke": {},
            "solver": block,
            "asymptotic": {"velocity_coefficient": 0.01, "power_coefficient": 1, "efficiency_coefficient": 1},
            "constraint_check": {"points": 10, "largest_violation": 0.0},
        }
        text = format_solution(data, ROOT)
        assert "generalised eigenvalue" in text and "0 iterations" not in text


def test_docs_table_names_every_reported_method():
    table = (ROOT / "docs" / "solver.md").read_text().split("Which method serves which problem")[1].split("\n\n")[1]
    for _, methods in CASES.values():
        for method in methods:
            assert f"`{method}`" in table


def test_method_ipopt_on_a_finite_model_is_noted():
    swimmer = Swimmer.equal(3, 0.1, 0.1)
    with pytest.warns(IgnoredSettingWarning, match="ignored on a finite-amplitude model"):
        optimise(swimmer, OptimiseSettings(model="rpy", method="ipopt", starts=1, samples=16), workers=1)
