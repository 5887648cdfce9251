"""solve for tree swimmers: result.json, figures and cross-checks; one answer for a chain given either way; the
RPY finite-amplitude translation; one-line refusals of tree objectives."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
from test_fuzz import check_refused, run_main

from optstroke import Swimmer
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.finite.tree import optimise_tree_exact
from optstroke.optimise.leading.fourier import optimise_fourier
from optstroke.optimise.twist.objectives import optimise_twist, tree_stroke_forms
from optstroke.physics.stroke import FourierStroke
from optstroke.physics.tree.exact import tree_exact
from optstroke.physics.tree.geometry import TreeSwimmer

S3 = 0.816496580927726
TETRAHEDRAL = f"""
[swimmer]
radii = [0.0, 1.0, 1.0, 1.0, 1.0]
arms = [1.0, 1.0, 1.0, 1.0]
parents = [0, 0, 0, 0]
directions = [[0.9428090415820634, 0.0, -0.3333333333333333], [-0.4714045207910317, -{S3}, -0.3333333333333333],
              [-0.4714045207910317, {S3}, -0.3333333333333333], [0.0, 0.0, 1.0]]
delta = 0.05
eps = 0.05
"""
V_SHAPE = """
[swimmer]
radii = [1.0, 1.0, 1.0]
arms = [1.0, 1.0]
parents = [0, 0]
directions = [[0.5, 0.8660254037844386, 0.0], [0.5, -0.8660254037844386, 0.0]]
delta = 0.1
eps = 0.1
"""


def test_solve_a_tree_writes_twists_checks_and_figures(tmp_path):
    problem = tmp_path / "p.toml"
    problem.write_text(
        TETRAHEDRAL
        + '[optimise]\nobjective = "rotation"\naxis = [0, 0, 2]\nharmonics = 1\namplitude = 1.0\nstarts = 2\n'
    )
    t0 = time.perf_counter()
    code, stdout, stderr = run_main(["solve", str(problem), "--out", str(tmp_path / "out"), "--workers", "1"])
    elapsed = time.perf_counter() - t0
    assert code == 0, stderr
    data = json.loads((tmp_path / "out" / "result.json").read_text())
    assert data["objective"] == "rotation" and data["status"] == "optimal" and data["version"]
    t = data["asymptotic"]["twist_coefficient"]
    assert data["value"] == pytest.approx(t[5], rel=1e-9)
    # the leading order is the limit of the finite-amplitude integration of the written stroke: mean twist / eps^2
    # at eps = 0.01 and 0.005, extrapolated (O(eps^2) left, measured 6e-6 of the largest component)
    sw, stroke = data["swimmer"], FourierStroke(np.array(data["stroke"]["cos"]), np.array(data["stroke"]["sin"]))
    f = {}
    for eps in (0.01, 0.005):
        directions = tuple(map(tuple, sw["directions"]))
        tree = TreeSwimmer(tuple(sw["radii"]), tuple(sw["arms"]), tuple(sw["parents"]), directions, eps, 0.05)
        f[eps] = tree_exact(tree, stroke).mean_twist
    limit = 2 * f[0.005] / 0.005**2 - f[0.01] / 0.01**2
    np.testing.assert_allclose(t, limit, rtol=0, atol=1.5e-5 * np.abs(limit).max())
    np.testing.assert_allclose(data["asymptotic"]["mean_twist"], 0.05**2 * limit, rtol=0, atol=4e-8 * np.abs(t).max())
    assert data["cross_checks"]["agrees"] and data["cross_checks"]["bound_holds"]
    # the solver's seconds hold its recorded parts and lie within the run's, which lies within this call's
    s = data["solver"]
    parts = sum(x["seconds"] for x in s["starts"]) + sum(r["refine_seconds"] or 0 for r in s["ladder"])
    assert 0 < parts + s["method_check"]["seconds"] <= s["seconds"]
    assert s["seconds"] + s["build_seconds"] <= data["seconds_total"] <= elapsed
    # the finite-amplitude rotation at eps = 0.05 is within O(eps) of the leading order (measured 4.5e-4); the
    # translation of the rotation optimum is 3e-6 of its rotation at leading order, and its O(eps^3) corrections
    # make 5200 times it: reported apart, not hidden in one norm of the twist
    diff = data["exact"]["rpy"]["relative_difference_to_leading_order"]
    assert diff["rotation"] < 1e-3 and diff["translation"] > 1e3
    assert "rpy: relative difference to leading order: translation 5.2" in stdout
    for name in ("swimmer.png", "path.png", "arms.png", "stroke.csv"):
        assert (tmp_path / "out" / name).stat().st_size > 0, name
    assert "rotation optimum" in stdout
    gif = tmp_path / "swim.gif"
    code, _, stderr = run_main(
        ["animate", str(tmp_path / "out" / "result.json"), "--out", str(gif), "--periods", "0.3"]
    )
    assert code == 0, stderr
    from PIL import Image

    with Image.open(gif) as im:
        assert im.n_frames == round(0.3 * 24) + 1


def test_chain_as_a_tree_translates_at_delta_times_the_line_velocity():
    """One question, one answer: the chain's translation optimum is delta v_line, to O(delta)."""
    sw = Swimmer((1.0, 1.0, 1.0), (1.0, 1.0), eps=0.1, delta=0.01)
    settings = OptimiseSettings(harmonics=1, amplitude=(1.0,) * 2, starts=2)
    line = optimise_fourier(sw, settings, workers=1)
    tree = optimise_twist(
        tree_stroke_forms(TreeSwimmer.from_swimmer(sw)),
        OptimiseSettings(**{**settings.__dict__, "objective": "translation", "direction": (1.0, 0.0, 0.0)}),
        workers=1,
    )
    assert tree.value / 0.01 == pytest.approx(line.value, rel=1e-2)  # measured 0.47 delta
    assert tree.value / 0.01 != pytest.approx(line.value, rel=1e-4)  # the finite-delta curvature, not the limit


def test_finite_amplitude_translation_of_a_v_shape_on_rpy():
    tree = TreeSwimmer(
        (1.0, 1.0, 1.0), (1.0, 1.0), (0, 0), ((0.5, 0.8660254037844386, 0.0), (0.5, -0.8660254037844386, 0.0)), 0.1, 0.1
    )
    forms = tree_stroke_forms(tree, "rpy")
    settings = OptimiseSettings(
        objective="translation", direction=(0.0, 1.0, 0.0), harmonics=1, amplitude=(1.0,) * 2, starts=1, model="rpy"
    )
    r = optimise_tree_exact(tree, forms, settings, workers=1)
    assert r.status.success and r.value > 0
    lo = r.extra["leading_order"]
    assert r.value >= lo["value_on_model"] * (1 - 1e-9)  # never below its start
    assert abs(r.value / lo["value"] - 1) < 0.01  # eps = 0.1: within O(eps) of the leading order (measured 0.0044)
    assert float(tree_exact(tree, r.stroke, "rpy").mean_twist[1]) / 0.01 == pytest.approx(r.value, rel=1e-9)


def test_finite_amplitude_optimisation_takes_more_than_six_spheres_and_five_harmonics():
    """The limits N <= 6 and K <= 5 of the central-difference optimiser are gone (exact gradients, bounded memory)."""
    dirs = [[np.cos(a), np.sin(a), 0.1 * (-1) ** i] for i, a in enumerate(np.linspace(0, 2 * np.pi, 7)[:-1])]
    tree = TreeSwimmer((0.0,) + (1.0,) * 7, (1.0,) * 7, (0,) * 6 + (1,), [*dirs, dirs[0]], 0.05, 0.05)
    assert tree.n_spheres == 7
    forms = tree_stroke_forms(tree, "rpy")
    settings = OptimiseSettings(
        objective="rotation",
        axis=(0.0, 0.0, 1.0),
        harmonics=6,
        amplitude=(1.0,) * 7,
        rate=(4 / np.pi,) * 7,
        starts=1,
        model="rpy",
    )
    r = optimise_tree_exact(tree, forms, settings, workers=1)
    assert r.status.success and r.value >= r.extra["leading_order"]["value_on_model"] * (1 - 1e-12)
    assert r.check["largest_violation"] == 0.0


@pytest.mark.parametrize(
    ("optimise", "key"),
    [
        ('objective = "power"\ntarget_twist = [1, 0, 0.1, 0, 0, 0]', "optimise.target_twist"),  # planar: no Uz
        ('objective = "translation"', "optimise.direction"),
        ('objective = "velocity"', "optimise.objective"),
        ('objective = "rotation"\naxis = [0, 0, 0]', "optimise.axis"),
        ('objective = "efficiency"\ndirection = [1, 0, 0]\nmodel = "rpy"', "optimise.objective"),
        ('objective = "power"\ntarget_velocity = 1.0', "optimise.target_velocity"),
        ('objective = "power"\ntarget_twist = [1, 0, 0, 0, 0, 0]\nmodel = "rpy"', "optimise.objective"),
    ],
)
def test_tree_objective_refusals(tmp_path, optimise, key):
    problem = tmp_path / "p.toml"
    problem.write_text(V_SHAPE + "[optimise]\n" + optimise + "\n")
    check_refused(*run_main(["solve", str(problem), "--out", str(tmp_path / "out")]), key)
    assert not (tmp_path / "out").exists()


def test_planar_reach_is_three_components():
    tree = TreeSwimmer(
        (1.0, 1.0, 1.0), (1.0, 1.0), (0, 0), ((0.5, 0.8660254037844386, 0.0), (0.5, -0.8660254037844386, 0.0)), 0.1, 0.1
    )
    from optstroke.optimise.twist.reach import reachable_twists

    reach = reachable_twists(tree_stroke_forms(tree))
    assert reach.rank <= 3
    outside = np.abs(reach.basis[[2, 3, 4]])
    assert np.all(outside < 1e-9)  # Uz, Wx, Wy unreachable in the plane


def test_the_no_contact_limit_of_each_arm_is_set_by_the_spheres_it_joins():
    """A hub with three leaves of radii 0.6, 1.0, 1.4 (not a chain: every arm starts at node 0). At eps = 0.9 each
    arm could close to ``L - 0.9``, closer than its end spheres allow; the optimum keeps each arm's own gap
    ``L + eps lt - a_hub - a_leaf`` (by hand, a = 2 delta R / 3, the hub's 0) positive, and presses against it."""
    c, s = np.cos(2 * np.pi / 3), np.sin(2 * np.pi / 3)
    tree = TreeSwimmer((0.0, 0.6, 1.0, 1.4), (1.0,) * 3, (0, 0, 0), ((1, 0, 0), (c, s, 0), (c, -s, 0)), 0.9, 0.3)
    settings = OptimiseSettings(
        objective="translation", direction=(1, 0, 0), harmonics=1, amplitude=(1.0,) * 3, starts=2
    )
    r = optimise_twist(tree_stroke_forms(tree), settings, workers=1)
    assert r.status.success
    lt, _ = r.stroke.evaluate(np.linspace(0, 2 * np.pi, 4001))
    gap = (1.0 + 0.9 * lt).min(axis=1) - 2 * 0.3 / 3 * np.array([0.6, 1.0, 1.4])
    assert np.all(gap > 0) and np.all(gap < 1e-2), gap  # measured 1.0e-3 on every arm: the limit is active


def test_contact_between_arms_is_an_infeasible_status_not_a_stroke(tmp_path):
    """The limits keep each arm's end spheres apart; a narrow V whose outer spheres meet is reported infeasible."""
    problem = tmp_path / "p.toml"
    problem.write_text(
        "[swimmer]\nradii = [1.0, 1.0, 1.0]\narms = [1.0, 1.0]\nparents = [0, 0]\n"
        "directions = [[0.9659258262890683, 0.25881904510252074, 0.0], [0.9659258262890683, -0.25881904510252074, 0.0]]"
        '\ndelta = 0.35\neps = 0.3\n[optimise]\nobjective = "translation"\ndirection = [0, 1, 0]\nharmonics = 1\n'
        "amplitude = 1.0\nstarts = 1\n"
    )
    code, _, stderr = run_main(["solve", str(problem), "--out", str(tmp_path / "out")])
    assert code == 3 and "nodes 1 and 2 touch" in stderr
    data = json.loads((tmp_path / "out" / "result.json").read_text())
    assert data["stroke"] is None and data["status"] == "infeasible"
    check_refused(*run_main(["solve", str(problem), "--out", str(tmp_path / "o2"), "--certify"]), "certify")
