"""Results feed back in (issue 10, item 5): ``evaluate RESULT.json`` and ``[stroke] from = "result.json"``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from test_fuzz import run_main

from optstroke.physics.line.leading_order import velocity_coefficient
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke

SWIMMER = """
[swimmer]
radii = [1.0, 1.5, 0.8, 1.2]
arms = [1.0, 1.2, 0.9]
eps = 0.2
delta = 0.2
"""
OPTIMISE = """
[optimise]
objective = "velocity"
harmonics = 3
amplitude = 1.0
rate = 1.3
starts = 2
"""


@pytest.fixture(scope="module")
def solved(tmp_path_factory) -> tuple[Path, dict]:
    """A solve's result.json, written as solve writes it (the CLI path is tested in test_cli_solve.py)."""
    from optstroke.app.solve import solve_problem
    from optstroke.io.output import to_json
    from optstroke.io.problem import load_problem

    tmp = tmp_path_factory.mktemp("feedback")
    path = tmp / "p.toml"
    path.write_text(SWIMMER + OPTIMISE)
    data, _ = solve_problem(load_problem(path), cross_check=False)
    (tmp / "out").mkdir()
    (tmp / "out" / "result.json").write_text(to_json(data))
    return tmp, json.loads(to_json(data))


def _refused(code: int, stdout: str, stderr: str, *fragments: str) -> None:
    lines = stderr.strip().splitlines()
    assert code == 2 and len(lines) == 1 and stdout == "" and "Traceback" not in stderr, (code, stderr)
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])


def test_evaluate_result_json_in_text(solved):
    tmp, data = solved
    code, stdout, stderr = run_main(["evaluate", str(tmp / "out" / "result.json")])
    assert code == 0, stderr
    assert f"v = {data['asymptotic']['velocity_coefficient']:.10g}" in stdout


def test_stroke_from_result_evaluates_and_restarts_a_solve(solved):
    tmp, data = solved
    sub = tmp / "again"
    sub.mkdir()
    evaluate = sub / "e.toml"  # the path is relative to the problem file's folder
    evaluate.write_text(SWIMMER + '[stroke]\nfrom = "../out/result.json"\n')
    code, stdout, stderr = run_main(["evaluate", str(evaluate), "--json"])
    assert code == 0, stderr
    assert json.loads(stdout)["asymptotic"] == pytest.approx(data["asymptotic"], rel=1e-12)
    # on another swimmer with as many arms, the stored stroke is re-evaluated there (closed form check)
    other = sub / "o.toml"
    other.write_text(
        SWIMMER.replace("[1.0, 1.5, 0.8, 1.2]", "[1.0, 1.0, 1.0, 1.0]") + '[stroke]\nfrom = "../out/result.json"\n'
    )
    code, stdout, stderr = run_main(["evaluate", str(other), "--json"])
    assert code == 0, stderr
    stroke = FourierStroke(data["stroke"]["cos"], data["stroke"]["sin"])
    arms = tuple(a / ((1.0 + 1.2 + 0.9) / 3) for a in (1.0, 1.2, 0.9))  # problem files' arms are divided by their mean
    expected = velocity_coefficient(Swimmer((1.0,) * 4, arms), stroke)
    assert json.loads(stdout)["asymptotic"]["velocity_coefficient"] == pytest.approx(expected, rel=1e-12)
    # a solve started from the stored optimum: the stored stroke is the first start and the optimum keeps it
    warm = sub / "w.toml"
    warm.write_text(
        SWIMMER
        + '[stroke]\nfrom = "../out/result.json"\n'
        + OPTIMISE.replace("starts = 2", "starts = 1")
        + "continuation = false\n"
    )
    from optstroke.app.solve import solve_problem
    from optstroke.io.problem import load_problem

    again, _ = solve_problem(load_problem(warm), cross_check=False)
    starts = again["solver"]["starts"]
    assert starts[0]["kind"] == "initial" and len(starts) == 2
    assert again["value"] >= data["value"] * (1 - 1e-9)


@pytest.mark.parametrize("objective", ["phase_only", "power", "model"])
def test_stored_stroke_starts_every_formulation(solved, objective):
    from optstroke.app.solve import solve_problem
    from optstroke.io.problem import load_problem

    tmp, _ = solved
    table = {
        "phase_only": "objective = 'velocity'\nharmonics = 1\nphase_only = true\nstarts = 1\n",
        # close to the fastest K = 1 stroke, so that the least-power stroke breaks a limit and IPOPT runs
        "power": "objective = 'power'\ntarget_velocity = 0.35\nharmonics = 1\nstarts = 1\n",
        "model": "objective = 'velocity'\nharmonics = 1\nmodel = 'rpy'\nstarts = 1\nsamples = 16\n",
    }[objective]
    path = tmp / f"{objective}.toml"
    path.write_text(SWIMMER + '[stroke]\nfrom = "out/result.json"\n[optimise]\n' + table)
    again, result = solve_problem(load_problem(path), cross_check=False)
    assert again["solver"]["starts"][0]["kind"] == "initial", again["solver"]["starts"]
    assert result.status.success


def test_bad_stored_results_are_refused_in_one_line(tmp_path, solved):
    _, data = solved
    e = tmp_path / "e.toml"
    cases = {
        "missing.json": (None, "no such file"),
        "broken.json": ("{not json", "not a readable JSON result"),
        "foreign.json": ('{"swimmer": {}, "stroke": {}}', "not a result written by optstroke"),
        "sweep.json": (json.dumps({"version": "0.1", "maxima": {}}), "sweep result"),
        "none.json": (json.dumps({**data, "stroke": None, "status": "infeasible"}), "holds no stroke"),
        "ragged.json": (json.dumps({**data, "stroke": {"cos": [[1.0]], "sin": [[0.0]]}}), "for 1 arms"),
    }
    for name, (text, fragment) in cases.items():
        if text is not None:
            (tmp_path / name).write_text(text)
        _refused(*run_main(["evaluate", str(tmp_path / name)]), name, fragment)
        e.write_text(SWIMMER + f'[stroke]\nfrom = "{name}"\n')
        _refused(*run_main(["evaluate", str(e)]), "stroke.from", name, fragment)
    e.write_text(SWIMMER + '[stroke]\nfrom = "x.json"\nphases = [0.0, 1.0, 2.0]\n')
    _refused(*run_main(["evaluate", str(e)]), "stroke.phases", "not both")
    e.write_text(SWIMMER + "[stroke]\nfrom = 3\n")
    _refused(*run_main(["evaluate", str(e)]), "stroke.from", "path of a result.json")
