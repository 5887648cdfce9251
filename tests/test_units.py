"""Radii and arms have one meaning: units of the mean radius and the mean arm, whatever the file says."""

from __future__ import annotations

import json

import pytest
from test_fuzz import run_main

from optstroke.app.evaluation import evaluate_problem
from optstroke.app.solve import solve_problem
from optstroke.io.problem import problem_from_dict
from optstroke.physics.line.exact import exact

STROKE = {"phases": [1.5708, 0.0]}
OPTIMISE = {"objective": "velocity", "harmonics": 2, "rate": 1.3, "starts": 1}


def _problem(radii, arms, eps=0.1, delta=0.3, **tables):
    return {"swimmer": {"radii": radii, "arms": arms, "eps": eps, "delta": delta}, **tables}


def _toml(radii, arms) -> str:
    return (
        f"[swimmer]\nradii = {radii}\narms = {arms}\neps = 0.1\ndelta = 0.3\n"
        "[stroke]\nphases = [1.5708, 0.0]\n[optimise]\nobjective = 'velocity'\nharmonics = 1\nstarts = 1\n"
    )


def test_scaled_radii_and_arms_evaluate_identically():
    unit = evaluate_problem(problem_from_dict(_problem([1.0, 1.0, 1.0], [1.0, 1.0], stroke=STROKE)))
    scaled = evaluate_problem(problem_from_dict(_problem([2.0, 2.0, 2.0], [1.5, 1.5], stroke=STROKE)))
    assert scaled["asymptotic"] == unit["asymptotic"]
    assert scaled["exact"] == unit["exact"]
    assert scaled["swimmer"] == unit["swimmer"]
    assert scaled["normalisation"]["radius_scale"] == 2.0 and scaled["normalisation"]["arm_scale"] == 1.5
    assert scaled["normalisation"]["radii_as_given"] == [2.0, 2.0, 2.0]
    assert unit["normalisation"]["radius_scale"] == 1.0 and unit["normalisation"]["arm_scale"] == 1.0


def test_unequal_scaled_swimmer_matches_its_normalised_form():
    # radii of mean 1.25 and arms of mean 1.2: the same swimmer as the radii / 1.25 and arms / 1.2
    given = problem_from_dict(_problem([1.0, 2.0, 0.75], [1.2, 1.2], stroke=STROKE))
    normal = problem_from_dict(_problem([0.8, 1.6, 0.6], [1.0, 1.0], stroke=STROKE))
    assert given.swimmer.radii == pytest.approx(normal.swimmer.radii, rel=1e-15)
    a, b = exact(given.swimmer, given.stroke, "rpy"), exact(normal.swimmer, normal.stroke, "rpy")
    assert a.velocity == pytest.approx(b.velocity, rel=1e-13) and a.power == pytest.approx(b.power, rel=1e-13)


def test_solve_is_identical_for_scaled_radii():
    unit, _ = solve_problem(problem_from_dict(_problem([1.0, 1.0, 1.0], [1.0, 1.0], optimise=OPTIMISE)), False)
    scaled, _ = solve_problem(problem_from_dict(_problem([2.0, 2.0, 2.0], [1.0, 1.0], optimise=OPTIMISE)), False)
    assert scaled["value"] == unit["value"]
    assert scaled["stroke"] == unit["stroke"]
    assert scaled["exact"] == unit["exact"]
    assert scaled["normalisation"]["radii_as_given"] == [2.0, 2.0, 2.0]


def test_delta_and_no_contact_refer_to_the_normalised_radii():
    # delta = 0.7: a_i = 2 delta / 3 = 0.467 in units of the mean arm, so neighbours do not overlap;
    # read in the file's units (radii 2) they would, and the problem would be refused
    scaled = problem_from_dict(_problem([2.0, 2.0, 2.0], [1.0, 1.0], eps=0.05, delta=0.7, stroke=STROKE))
    assert scaled.swimmer.sphere_radii_in_arm_units() == pytest.approx([0.7 * 2 / 3] * 3)


def test_cli_says_so_in_one_line_and_records_the_scales(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text(_toml([2.0, 2.0, 2.0], [1.5, 1.5]))
    code, _, stderr = run_main(["solve", str(path), "--out", str(tmp_path / "o"), "--no-cross-check"])
    assert code == 0
    lines = [line for line in stderr.splitlines() if line and "divided" in line]  # (a validity note may follow)
    assert len(lines) == 1 and "swimmer.radii by the mean radius, 2" in lines[0]
    assert "swimmer.arms by the mean arm, 1.5" in lines[0] and "units of the mean radius" in lines[0]
    assert "[design]" not in lines[0]
    data = json.loads((tmp_path / "o" / "result.json").read_text())
    assert data["normalisation"] == {
        "radii_as_given": [2.0, 2.0, 2.0],
        "arms_as_given": [1.5, 1.5],
        "radius_scale": 2.0,
        "arm_scale": 1.5,
        "reference": "mean_radius",
        "design_bounds_rescaled": False,
    }
    assert data["swimmer"]["radii"] == [1.0, 1.0, 1.0] and data["swimmer"]["arms"] == [1.0, 1.0]
    path.write_text(_toml([1.0, 1.0, 1.0], [1.0, 1.0]))
    code, _, stderr = run_main(["evaluate", str(path)])
    assert stderr == ""  # already in the README's units: nothing to say


def test_a_refusal_after_rescaling_is_still_one_line(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text(
        "[swimmer]\nradii = [2.0, 2.0, 2.0]\narms = [1.0, 1.0]\neps = 0.5\ndelta = 0.6\n"
        "[optimise]\nobjective = 'velocity'\nphase_only = true\namplitude = 1.0\nstarts = 1\n"
    )
    code, stdout, stderr = run_main(["solve", str(path), "--out", str(tmp_path / "o")])
    assert code == 2 and stdout == ""
    assert len(stderr.strip().splitlines()) == 1 and "optimise.amplitude" in stderr


def test_volume_note_names_one_reference_radius_and_the_rescaled_design_bounds():
    """One reference radius throughout the note, and [design] bounds rescaled are said, with the factors."""
    raw = {
        "swimmer": {"radii": [2.0, 1.0, 1.0], "arms": [2.0, 2.0]},
        "optimise": {"objective": "velocity", "harmonics": 1, "amplitude": 1.0, "starts": 1},
        "design": {"radii": [[0.5, 3.0], [0.5, 3.0], [0.5, 3.0]], "arms": [[1.0, 3.0], [1.0, 3.0]], "size": "volume"},
    }
    problem = problem_from_dict(raw)
    note = problem.normalisation.note()
    scale = (10 / 3) ** (1 / 3)  # cube root of the mean of R_i^3 = (8 + 1 + 1) / 3
    assert problem.normalisation.radius_scale == pytest.approx(scale, rel=1e-12)
    assert note.count("the radius whose cube is the mean of R_i^3") == 2 and "mean radius" not in note
    assert "[design] bounds were divided by the same scales" in note and f"radii by {scale:.6g}" in note
    assert "arms by 2" in note
    assert problem.normalisation.to_dict()["design_bounds_rescaled"] is True
    assert problem.design.radii[0][0] == pytest.approx(0.5 / scale, rel=1e-12)  # reported in these units


def test_evaluate_prints_the_normalised_swimmer_without_rounding_noise(tmp_path):
    # 0.6 / 0.8 is 0.7499999999999999 in binary: the console shows 0.75, result.json keeps the double
    path = tmp_path / "p.toml"
    path.write_text(
        "[swimmer]\nradii = [1.0, 0.6, 0.6, 1.0]\narms = [1.2, 0.8, 1.2]\n[stroke]\nphases = [0.0, 1.0, 2.0]\n"
    )
    code, stdout, _ = run_main(["evaluate", str(path)])
    assert code == 0
    line = next(x for x in stdout.splitlines() if x.startswith("swimmer"))
    assert "radii = [1.25, 0.75, 0.75, 1.25], arms = [1.125, 0.75, 1.125]" in line and "99999" not in stdout
