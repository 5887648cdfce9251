"""Every tree result states its motion (issue 26, "Motion means what it says"): the motion blocks of solve and
evaluate against positions after many periods (matrix powers of the net motion, a least-squares helix), the
"fastest translation" that swims in a circle, a chain that swims straight, and the translation and rotation
differences to the leading order reported apart."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from clihelp import ROOT
from test_fuzz import run_main
from test_tree_screw import fitted_helix

from optstroke.app.solve import solve_problem
from optstroke.app.tree_motion import part_differences
from optstroke.io.problem import load_problem, problem_from_dict
from optstroke.physics.tree.motion import se3_exp
from optstroke.physics.tree.screw import CIRCLE, HELIX, STRAIGHT
from optstroke.reproductions.tree_checks import problem_variant

EPS = 0.05
X = np.array([1.0, 0.0, 0.0])


def net_motion(block: dict) -> np.ndarray:
    g = np.eye(4)
    g[:3, :3], g[:3, 3] = block["net_rotation"], block["net_translation"]
    return g


def period_ends(g: np.ndarray, periods: int) -> np.ndarray:
    """The reference point at the end of each of ``periods`` periods: ``g^k`` applied to the start, k = 0..periods."""
    out, pose = [np.zeros(3)], np.eye(4)
    for _ in range(periods):
        pose = pose @ g
        out.append(pose[:3, 3])
    return np.array(out)


def check_against_the_path(motion: dict, g: np.ndarray, direction: np.ndarray | None = None) -> dict:
    """The motion block against a helix fitted to the period ends over one and a half turns (and the long-time
    velocity along ``direction``); the fit's rounding grows with the periods (up to 1e5 here)."""
    periods = int(1.5 * motion["periods_per_turn"])
    fit = fitted_helix(period_ends(g, periods))
    sign = np.sign(fit["axis"] @ motion["axis"])
    assert motion["circle_radius"] == pytest.approx(fit["radius"], rel=1e-10)  # measured up to 6e-11
    assert motion["angle_per_period"] == pytest.approx(abs(fit["turn"]), rel=1e-11)
    np.testing.assert_allclose(sign * fit["axis"], motion["axis"], rtol=0, atol=3e-11)
    np.testing.assert_allclose(fit["centre"], motion["axis_point"], rtol=0, atol=5e-10 * motion["circle_radius"])
    fit_rounding = 1e-15 * periods * np.linalg.norm(g[:3, 3])  # measured 1e-17 to 3e-16 of it
    assert motion["drift_along_axis"] == pytest.approx(sign * fit["drift"], rel=0, abs=fit_rounding)
    if direction is not None:
        fitted_progress = sign * fit["drift"] * (motion["axis"] @ direction) / (2 * np.pi)
        assert motion["along"]["long_time_velocity"] == pytest.approx(fitted_progress, rel=2e-9, abs=0)
    return fit


@pytest.fixture(scope="module")
def fastest_x_on_rpy() -> dict:
    """Issue 26's case: the tetrahedral swimmer's RPY translation optimum along x, delta = eps = 0.05, K = 1."""
    base = load_problem(ROOT / "problems" / "tetrahedral-four-sphere.toml")
    settings = {"objective": "translation", "direction": [1, 0, 0], "target_twist": None, "harmonics": 1}
    return solve_problem(problem_variant(base, {**settings, "model": "rpy"}), cross_check=False, workers=1)[0]


def test_the_fastest_translation_of_the_tetrahedral_swimmer_goes_round_a_circle(fastest_x_on_rpy):
    data = fastest_x_on_rpy
    motion = data["exact"]["rpy"]["motion"]
    assert data["status"] == "optimal" and data["value"] > 2 * data["leading_order"]["value"]  # 2.4 x leading order
    assert motion["kind"] in (CIRCLE, HELIX)
    # it turns 0.0035 rad a period about an axis 88.8 degrees from x: one turn in 1780 periods, circles of 0.0245 L
    assert abs(np.array(motion["axis"]) @ X) < 0.05
    fit = check_against_the_path(motion, net_motion(data["exact"]["rpy"]), X)
    assert 0.02 < fit["radius"] < 0.03
    # the long-time progress along x is 8e-7 of the printed speed (4.5e-9 against 0.0055 per eps^2)
    along = motion["along"]
    assert along["mean_velocity"] / EPS**2 == pytest.approx(data["value"], rel=1e-12)
    assert abs(along["long_time_velocity"]) < 1e-5 * along["mean_velocity"]
    assert along["ratio"] == pytest.approx(along["long_time_velocity"] / along["mean_velocity"], rel=1e-12)
    for text in (data["motion_note"], motion["note"]):
        assert text.startswith("Over many periods this stroke does not swim along (1, 0, 0)")
        assert f"{along['long_time_velocity'] / EPS**2:.3g} per eps^2" in text and f"{data['value']:.4g} per" in text


def test_the_console_says_so(tmp_path):
    """The same solve from the command line prints the motion and the sentence."""
    problem = tmp_path / "why.toml"
    text = (ROOT / "problems" / "tetrahedral-four-sphere.toml").read_text().split("[optimise]")[0]
    problem.write_text(
        text + '[optimise]\nobjective = "translation"\ndirection = [1, 0, 0]\nmodel = "rpy"\nharmonics = 1\n'
        "amplitude = 1.0\nstarts = 2\n"
    )
    code, stdout, stderr = run_main(["solve", str(problem), "--out", str(tmp_path / "out"), "--no-figures"])
    assert code == 0, stderr
    data = json.loads((tmp_path / "out" / "result.json").read_text())
    motion = data["exact"]["rpy"]["motion"]
    assert f"motion (rpy): {motion['kind']}, radius {motion['circle_radius']:.3g} L" in stdout
    assert f"note: {data['motion_note']}" in stdout


def random_tree(seed: int) -> dict:
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(4, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    swimmer = {"radii": [1.0] * 5, "arms": [1.0] * 4, "parents": [0, 0, 1, 2], "directions": d.tolist()}
    return {"swimmer": {**swimmer, "delta": EPS, "eps": EPS}}


@pytest.mark.parametrize(
    "problem, direction",
    [
        (random_tree(3), X),  # a random tree of five spheres: a helix, long-time progress 0.1 of the mean
        (random_tree(0), X),  # another: 0.55 of the mean, no note
        (  # the V-shape at 120 degrees translates along y and turns about z: a circle, no progress at all
            {"swimmer": {"radii": [1.0] * 3, "arms": [1.0] * 2, "parents": [0, 0], "delta": 0.1, "eps": 0.1,
                         "directions": [[0.5, 0.8660254037844386, 0.0], [0.5, -0.8660254037844386, 0.0]]}},
            np.array([0.0, 1.0, 0.0]),
        ),
    ],
)  # fmt: skip
def test_a_leading_order_translation_optimum_states_its_motion(problem, direction):
    raw = {**problem, "optimise": {"objective": "translation", "direction": direction.tolist(), "harmonics": 1,
                                   "amplitude": 0.5, "starts": 2}}  # fmt: skip
    data, _ = solve_problem(problem_from_dict(raw, None), cross_check=False, workers=1)
    eps = raw["swimmer"]["eps"]
    a = data["asymptotic"]
    motion = a["motion"]
    # the leading order's net motion per period is exp(2 pi eps^2 t), whose period ends lie on the block's helix
    g = se3_exp(2 * np.pi * eps**2 * np.array(a["twist_coefficient"]))
    assert np.linalg.norm(a["twist_coefficient"][3:]) > 1e-3  # the optimum rotates
    check_against_the_path(motion, g, direction)
    ratio = motion["along"]["ratio"]
    assert motion["along"]["mean_velocity"] == pytest.approx(eps**2 * data["value"], rel=1e-12)
    assert ("note" in motion) == (ratio < 0.5) == ("motion_note" in data)
    if motion["kind"] == CIRCLE:
        assert motion["drift_along_axis"] == 0.0 and motion["along"]["long_time_velocity"] == 0.0
        assert motion["pitch"] == 0.0 and abs(motion["axis"][2]) == pytest.approx(1.0, abs=1e-12)
    else:
        assert motion["kind"] == HELIX
    for model in ("rpy", "oseen"):  # the models' motion is checked the same way
        check_against_the_path(data["exact"][model]["motion"], net_motion(data["exact"][model]), direction)


def test_a_chain_swims_on_a_straight_line(tmp_path):
    problem = {
        "swimmer": {"radii": [1.0, 0.8, 1.2, 1.0], "arms": [1.0, 1.1, 0.9], "parents": [0, 1, 2],
                    "directions": [[0.6, 0.8, 0.0]] * 3, "delta": 0.1, "eps": 0.1},
        "optimise": {"objective": "translation", "direction": [0.6, 0.8, 0.0], "harmonics": 1, "amplitude": 1.0,
                     "starts": 2},
    }  # fmt: skip
    data, _ = solve_problem(problem_from_dict(problem, None), cross_check=False, workers=1)
    blocks = {"leading order": data["asymptotic"], **{m: data["exact"][m] for m in ("friction", "oseen", "rpy")}}
    for name, block in blocks.items():
        motion = block["motion"]
        assert motion["kind"] == STRAIGHT and motion["angle_per_period"] == 0.0, name
        assert motion["circle_radius"] == 0.0 and motion["pitch"] is None, name
        assert motion["along"]["ratio"] == pytest.approx(1.0, rel=1e-12), name
        assert "note" not in motion
        np.testing.assert_allclose(motion["axis"], [0.6, 0.8, 0.0], rtol=0, atol=1e-14)  # measured 4e-15 on rpy
    c = np.array(data["exact"]["rpy"]["net_translation"])
    np.testing.assert_array_equal(blocks["rpy"]["motion"]["drift_per_period"], c)
    assert "motion_note" not in data


def test_evaluate_states_the_motion_of_every_block(tmp_path):
    code, stdout, stderr = run_main(["evaluate", str(ROOT / "problems" / "tree-tetrahedral-hub.toml"), "--json"])
    assert code == 0, stderr
    data = json.loads(stdout)
    blocks = [data["asymptotic"], data["exact"]["rpy"], data["exact"]["oseen"]]
    for block in blocks:
        assert block["motion"]["kind"] == HELIX and "along" not in block["motion"]  # no [optimise]: no direction
    for block in blocks[1:]:
        check_against_the_path(block["motion"], net_motion(block))
    code, stdout, _ = run_main(["evaluate", str(ROOT / "problems" / "tree-tetrahedral-hub.toml")])
    assert "motion (leading order): helix" in stdout and "motion (rpy): helix" in stdout


def test_translation_and_rotation_differences_are_reported_apart():
    """Issue 26: a translation ten times too large and of the wrong sign showed as 2 % in one norm of the twist."""
    reference = np.array([1e-4, 0.0, 0.0, 0.0, 0.0, 0.05])
    wrong = np.array([-1e-3, 0.0, 0.0, 0.0, 0.0, 0.05])
    assert np.linalg.norm(wrong - reference) / np.linalg.norm(reference) < 0.03  # the one norm hides it
    diff = part_differences(wrong, reference)
    assert diff["translation"] == pytest.approx(11.0, rel=1e-12) and diff["rotation"] == 0.0
    assert diff["translation_absolute"] == pytest.approx(1.1e-3, rel=1e-12)
    # a part that is zero at leading order (a chain's rotation) has no relative difference; its absolute one is kept
    chain = part_differences(np.array([2e-3, 0, 0, 0, 3e-19, 0]), np.array([1e-3, 0, 0, 0, 0, 0]))
    assert chain["rotation"] is None and chain["rotation_absolute"] == 3e-19 and chain["translation"] == 1.0


def test_the_reproductions_compare_translation_and_rotation_apart():
    """The finite-amplitude check of the tree reproductions: each part against its own part of the target, the
    observed order from eps and eps/4, and the absolute difference of a part the target does not have."""
    from optstroke.physics.tree.curvature import tree_forms
    from optstroke.physics.tree.exact import tree_exact
    from optstroke.reproductions.tree_checks import difference_cell, finite_amplitude_check, order_text

    problem = load_problem(ROOT / "problems" / "tree-tetrahedral-hub.toml")
    tree, stroke = problem.geometry, problem.stroke
    target = tree_forms(tree, "rpy").twist_coefficient(stroke)
    check = finite_amplitude_check(tree, stroke, "rpy", target)
    for row in check:
        mean = tree_exact(replace(tree, eps=row["eps"]), stroke, "rpy").mean_twist / row["eps"] ** 2
        for name, part in (("translation", slice(0, 3)), ("rotation", slice(3, 6))):
            expected = np.linalg.norm(mean[part] - target[part]) / np.linalg.norm(target[part])
            assert row["difference"][name] == pytest.approx(expected, rel=1e-12)
    # both fall like a power of eps, so the leading order is their limit: the rotation like eps^2 (symmetry removes
    # its first-order correction); the translation, 1e-7 of the rotation at leading order, like eps
    for name, expected in (("translation", 1.0), ("rotation", 2.0)):
        order = float(order_text(check, name).split("order ")[1].rstrip(")"))
        assert order == pytest.approx(expected, abs=0.02)
    no_rotation = finite_amplitude_check(tree, stroke, "rpy", np.concatenate([target[:3], np.zeros(3)]))
    assert no_rotation[0]["difference"]["rotation"] is None
    assert difference_cell(no_rotation, "rotation").startswith("|.| ")
    assert no_rotation[0]["difference"]["rotation_absolute"] == pytest.approx(np.linalg.norm(
        np.asarray(no_rotation[0]["mean_twist"][3:]) / check[0]["eps"] ** 2), rel=1e-12)  # fmt: skip
