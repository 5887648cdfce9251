"""Tree swimmers in problem files: the new keys, ``evaluate`` and its JSON, and one-line refusals (exit 2)."""

from __future__ import annotations

import contextlib
import copy
import io
import json

import numpy as np
import pytest
from clihelp import ROOT, assert_refused, run_cli

from optstroke import cli
from optstroke.io.problem import problem_from_dict
from optstroke.physics.stroke import FourierStroke
from optstroke.physics.tree.exact import tree_exact
from optstroke.physics.tree.geometry import TreeSwimmer

TETRA = [[0.9428, 0.0, -0.3333], [-0.4714, -0.8165, -0.3333], [-0.4714, 0.8165, -0.3333], [0.0, 0.0, 1.0]]
TREE = {
    "title": "tetrahedral",
    "swimmer": {
        "radii": [0.0, 1.0, 1.0, 1.0, 1.0],
        "arms": [1.0, 1.0, 1.0, 1.0],
        "parents": [0, 0, 0, 0],
        "directions": TETRA,
        "delta": 0.05,
        "eps": 0.05,
    },
    "stroke": {
        "cos": [[0.5, 0.1], [0.0, 0.2], [-0.4, 0.0], [0.3, -0.1]],
        "sin": [[0.0, 0.3], [0.6, 0.0], [0.1, 0.2], [-0.2, 0.1]],
    },
}
LINE = {
    "swimmer": {"radii": [0.7, 1.4, 0.9, 1.0], "arms": [1.2, 0.8, 1.0], "eps": 0.15, "delta": 0.15},
    "stroke": {"cos": [[0.5, 0.1], [0.0, 0.2], [-0.4, 0.0]], "sin": [[0.0, 0.3], [0.6, 0.0], [0.1, 0.2]]},
}


def toml(problem: dict) -> str:
    lines = []
    for key, value in problem.items():
        if not isinstance(value, dict):
            lines.append(f"{key} = {json.dumps(value)}")
    for name, table in problem.items():
        if isinstance(table, dict):
            lines.append(f"[{name}]")
            lines += [f"{k} = {json.dumps(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def run_main(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(argv)
    return code, out.getvalue(), err.getvalue()


def evaluate_json(tmp_path, problem: dict, name: str = "p.toml") -> dict:
    path = tmp_path / name
    path.write_text(toml(problem))
    code, out, err = run_main(["evaluate", str(path), "--json"])
    assert code == 0, err
    return json.loads(out)


def test_evaluate_reports_the_mean_twist_and_power_of_a_tree(tmp_path):
    data = evaluate_json(tmp_path, TREE)
    a = data["asymptotic"]
    sw, st = TREE["swimmer"], TREE["stroke"]
    assert a["model"] == "rpy" and a["delta"] == 0.05
    assert len(a["twist_coefficient"]) == 6 and len(a["mean_twist"]) == 6
    # the leading order is what the finite-amplitude integration tends to: f(eps) = mean twist / eps^2 at eps = 0.01
    # and 0.005, extrapolated to 2 f(0.005) - f(0.01) (O(eps^2) left: measured 6.2e-6 of the largest component; the
    # power's 5.3e-7)
    twist, power = {}, {}
    for eps in (0.01, 0.005):
        tree = TreeSwimmer(
            tuple(sw["radii"]), tuple(sw["arms"]), tuple(sw["parents"]), tuple(map(tuple, sw["directions"])), eps, 0.05
        )
        exact = tree_exact(tree, FourierStroke(np.array(st["cos"]), np.array(st["sin"])), "rpy")
        twist[eps], power[eps] = exact.mean_twist / eps**2, exact.power / eps**2
    limit = 2 * twist[0.005] - twist[0.01]
    np.testing.assert_allclose(a["twist_coefficient"], limit, rtol=0, atol=1.5e-5 * np.abs(limit).max())
    np.testing.assert_allclose(a["mean_twist"], 0.05**2 * limit, rtol=0, atol=1.5e-5 * 0.05**2 * np.abs(limit).max())
    assert a["power_coefficient"] == pytest.approx(2 * power[0.005] - power[0.01], rel=1.5e-6)
    assert a["power"] == pytest.approx(0.05**2 * (2 * power[0.005] - power[0.01]), rel=1.5e-6)
    assert a["reachable_rank"] == 6  # the tetrahedral swimmer reaches every twist
    assert data["exact"]["friction"]["applies"] is False
    for model in ("oseen", "rpy"):
        block = data["exact"][model]
        assert len(block["mean_twist"]) == 6 and block["power"] > 0 and block["model_valid"] is True
        # small eps: the rotation is near the leading order (O(eps), measured 0.0094); the translation of this hub
        # swimmer is O(delta) small, so the O(eps) corrections of the rotation's terms make 1.75 of it, which one
        # norm of the whole twist showed as 0.0133
        diff = block["relative_difference_to_leading_order"]
        assert diff["rotation"] < 0.012 and 1.5 < diff["translation"] < 2.0
        lo = np.asarray(a["mean_twist"])
        assert np.linalg.norm(np.asarray(block["mean_twist"]) - lo) / np.linalg.norm(lo) < 0.02
        translation = np.subtract(block["mean_twist"][:3], lo[:3])
        assert diff["translation_absolute"] == pytest.approx(np.linalg.norm(translation), rel=1e-15)
    assert "velocity_coefficient" not in a  # not a line swimmer
    assert data["swimmer"]["parents"] == [0, 0, 0, 0]
    assert data["normalisation"]["direction_norms_as_given"][3] == 1.0


def test_chain_given_as_a_tree_reports_the_line_numbers(tmp_path):
    line = evaluate_json(tmp_path, LINE, "line.toml")
    chain = copy.deepcopy(LINE)
    chain["swimmer"]["parents"] = [0, 1, 2]
    chain["swimmer"]["directions"] = [[1.0, 0.0, 0.0]] * 3
    tree = evaluate_json(tmp_path, chain, "chain.toml")
    assert tree["asymptotic"]["velocity_coefficient"] == pytest.approx(
        line["asymptotic"]["velocity_coefficient"], rel=1e-12
    )
    assert tree["asymptotic"]["triplet"]["power_coefficient"] == line["asymptotic"]["power_coefficient"]
    for model in ("friction", "oseen", "rpy"):
        twist = tree["exact"][model]["mean_twist"]
        assert twist[0] == pytest.approx(line["exact"][model]["velocity"], rel=1e-10, abs=0)
        assert tree["exact"][model]["power"] == pytest.approx(line["exact"][model]["power"], rel=1e-10, abs=0)
        assert max(abs(x) for x in twist[1:]) < 1e-10 * abs(twist[0])
    assert "twist_coefficient" not in line["asymptotic"]  # the line's output is unchanged


def test_units_are_normalised_as_on_the_line():
    raw = copy.deepcopy(TREE)
    raw["swimmer"]["radii"] = [0.0, 2.0, 2.0, 2.0, 2.0]
    raw["swimmer"]["arms"] = [3.0] * 4
    p = problem_from_dict(raw)
    assert isinstance(p.geometry, TreeSwimmer) and p.is_tree
    assert p.geometry.radii == (0.0, 1.0, 1.0, 1.0, 1.0) and p.geometry.arms == (1.0,) * 4
    assert p.normalisation.radius_scale == 2.0 and p.normalisation.arm_scale == 3.0
    assert "directions" in p.normalisation.note()


def test_text_output_of_a_tree_names_the_twist(tmp_path):
    path = tmp_path / "t.toml"
    path.write_text(toml(TREE))
    code, out, _ = run_main(["evaluate", str(path)])
    assert code == 0
    assert "twist coefficient" in out and "[Ux, Uy, Uz, Wx, Wy, Wz]" in out and "does not apply" in out


def test_the_shipped_tetrahedral_problem_evaluates():
    code, out, _ = run_main(["evaluate", str(ROOT / "problems" / "tree-tetrahedral-hub.toml"), "--json"])
    assert code == 0 and len(json.loads(out)["exact"]["rpy"]["mean_twist"]) == 6


BAD = [
    ({"directions": [[0.0, 0.0, 0.0]] + TETRA[1:]}, "swimmer.directions[0]"),
    ({"directions": [[1.0, "x", 0.0]] + TETRA[1:]}, "swimmer.directions[0][1]"),
    ({"directions": TETRA[:3]}, "swimmer.directions"),
    ({"directions": [1.0, 0.0, 0.0, 1.0]}, "swimmer.directions[0]"),
    ({"parents": [0, 0, 0, 4]}, "swimmer.parents[3]"),
    ({"parents": [0, 3, 2, 0]}, "swimmer.parents"),
    ({"parents": [0, 0, -1, 0]}, "swimmer.parents[2]"),
    ({"parents": [0, 0, 0.5, 0]}, "swimmer.parents[2]"),
    ({"parents": "0 0 0 0"}, "swimmer.parents"),
    ({"radii": [0.0, 1.0, 1.0, 0.0, 0.0]}, "swimmer.radii"),
    ({"radii": [0.0, 1.0, 1.0, 1.0]}, "swimmer.radii"),
    ({"radii": [0.0, 1.0, -1.0, 1.0, 1.0]}, "swimmer.radii[2]"),
    ({"delta": 1.4}, "swimmer.delta"),
    ({"eps": 0.9, "delta": 0.3}, "stroke"),  # spheres touch during the stroke
]


@pytest.mark.parametrize("change,key", BAD)
def test_bad_tree_input_is_refused_in_one_line(tmp_path, change, key):
    raw = copy.deepcopy(TREE)
    raw["swimmer"].update(change)
    if "eps" in change:
        raw["stroke"] = {"cos": [[-1.0], [-1.0], [-1.0], [-1.0]], "sin": [[0.0], [0.0], [0.0], [0.0]]}
    path = tmp_path / "bad.toml"
    path.write_text(toml(raw))
    code, out, err = run_main(["evaluate", str(path)])
    lines = err.strip().splitlines()
    assert code == 2 and out == "" and len(lines) == 1, err
    assert lines[0].startswith(f"error: {key}") or f" {key}:" in lines[0] or key in lines[0].split(":")[1], lines[0]


@pytest.mark.parametrize(
    "extra,key",
    [
        ({"sweep": {"resolution": 8}}, "sweep"),
        ({"stroke": {"phases": [0.0, 1.0, 2.0]}}, "stroke.phases"),
    ],
)
def test_tree_problems_refuse_what_only_lines_have(tmp_path, extra, key):
    raw = copy.deepcopy(TREE)
    raw.update(extra)
    path = tmp_path / "bad.toml"
    path.write_text(toml(raw))
    code, out, err = run_main(["evaluate", str(path)])
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and key in err, err


def test_solve_of_a_tree_needs_the_objective_direction(tmp_path):
    raw = copy.deepcopy(TREE)
    raw["optimise"] = {"objective": "efficiency", "harmonics": 1}
    path = tmp_path / "solve.toml"
    path.write_text(toml(raw))
    proc = run_cli("solve", str(path), "--out", str(tmp_path / "run"))
    assert_refused(proc, "optimise.direction")  # tree objectives: docs/tree-optimisation.md
    assert not (tmp_path / "run").exists()


def test_frontier_refuses_a_tree_in_one_line(tmp_path):
    raw = copy.deepcopy(TREE)
    raw["optimise"] = {"objective": "translation", "harmonics": 1, "rate": 1.3, "direction": [1.0, 0.0, 0.0]}
    path = tmp_path / "frontier.toml"
    path.write_text(toml(raw))
    code, out, err = run_main(["frontier", str(path), "--out", str(tmp_path / "run")])
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and "swimmer.parents" in err, err
    assert not (tmp_path / "run").exists()
