"""``evaluate result.json`` reproduces every value ``solve`` stored, to 1e-12 (issue 16.7), co-design included."""

from __future__ import annotations

import json
import math

import pytest

from optstroke.app.evaluation import evaluate_problem
from optstroke.app.solve import solve_problem, write_solution
from optstroke.io.problem import load_problem, problem_from_dict

CHEAP = {"objective": "velocity", "harmonics": 1, "amplitude": 0.6, "starts": 1}
CASES = {
    # a co-design whose arms sum to N - 1 only to solver accuracy, in file units (radii of mean 1.5)
    "co-design": {
        "swimmer": {"radii": [1.5, 1.5, 1.5], "arms": [1.0, 1.0]},
        "optimise": CHEAP,
        "design": {"radii": [[0.9, 2.4], 1.5, [0.9, 2.4]], "arms": [[0.6, 1.4], [0.6, 1.4]], "starts": 1},
    },
    # volume-normalised radii have a mean other than 1: a reload that divides by the mean would move them
    "co-design, volume, free length": {
        "swimmer": {"radii": [1.0, 1.0, 1.0, 1.0], "arms": [1.0, 1.0, 1.0], "eps": 0.1, "delta": 0.1},
        "optimise": {**CHEAP, "objective": "efficiency"},
        "design": {
            "radii": [[0.5, 1.6]] * 4,
            "arms": [[0.7, 1.5]] * 3,
            "size": "volume",
            "total_length": "free",
            "starts": 1,
        },
    },
    "unequal swimmer with eps and delta": {
        "swimmer": {"radii": [1.0, 2.0, 0.7, 1.3], "arms": [1.0, 1.4, 0.8], "eps": 0.15, "delta": 0.1},
        "optimise": {**CHEAP, "harmonics": 2, "rate": 1.0},
    },
}


def close(stored, again, path=""):
    """Every number of ``stored`` equals the one in ``again`` to 1e-12 (relative), recursively."""
    if isinstance(stored, dict):
        assert set(stored) == set(again), path
        for key in stored:
            close(stored[key], again[key], f"{path}.{key}")
    elif isinstance(stored, list):
        assert len(stored) == len(again), path
        for i, (a, b) in enumerate(zip(stored, again, strict=True)):
            close(a, b, f"{path}[{i}]")
    elif isinstance(stored, float) and not isinstance(stored, bool):
        assert math.isclose(stored, again, rel_tol=1e-12, abs_tol=1e-300), (path, stored, again)
    else:
        assert stored == again, path


@pytest.mark.parametrize("name", list(CASES))
def test_evaluate_result_json_reproduces_every_stored_value(tmp_path, name):
    problem = problem_from_dict(CASES[name])
    data, result = solve_problem(problem, cross_check=False, workers=1)
    assert data["stroke"] is not None, data["status"]
    write_solution(problem, data, result, tmp_path / "out", force=False, figures=False)
    stored = json.loads((tmp_path / "out" / "result.json").read_text())
    again = evaluate_problem(load_problem(tmp_path / "out" / "result.json"))
    assert again["swimmer"] == stored["swimmer"]
    assert again["stroke"] == stored["stroke"]
    for block in ("asymptotic", "exact"):
        if block in stored:
            close(stored[block], again[block], block)
    if stored["model"] == "leading":
        coefficient = {"velocity": "velocity_coefficient", "efficiency": "efficiency_coefficient"}[stored["objective"]]
        assert math.isclose(stored["value"], again["asymptotic"][coefficient], rel_tol=1e-12)
    if "design" in stored:
        assert stored["design"]["radii"] == again["swimmer"]["radii"]
        assert stored["design"]["arms"] == again["swimmer"]["arms"]
