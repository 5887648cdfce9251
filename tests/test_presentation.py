"""Outputs that describe themselves (issue 10, item 4): the words that go into figure titles, captions,
reports and the console name the swimmer, model, objective, K, active limits and the value with its meaning."""

from __future__ import annotations

import json

import numpy as np
import pytest

from optstroke import harmonic_stroke
from optstroke.app.solve import format_solution, solve_problem, write_solution
from optstroke.app.sweep_report import sweep_problem, write_sweep
from optstroke.io.describe import (
    formula_html,
    inline_html,
    limits_text,
    solve_caption,
    sweep_caption,
    swimmer_text,
    value_text,
)
from optstroke.io.plots.figures import display_model, loop_axes, loop_caption
from optstroke.io.problem import problem_from_dict
from optstroke.physics.line.leading_order import velocity_coefficient
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke

TWO_OVER_PI_K3 = {
    "swimmer": {"radii": [1.0, 1.0, 1.0], "arms": [1.0, 1.0]},
    "optimise": {"objective": "velocity", "harmonics": 3, "amplitude": 1.0, "rate": 4 / np.pi, "starts": 1},
}


@pytest.fixture(scope="module")
def two_over_pi_k3():
    problem = problem_from_dict(TWO_OVER_PI_K3)
    data, result = solve_problem(problem)
    return problem, data, result


def test_swimmer_text_names_n_and_unequal_radii_and_arms():
    assert swimmer_text({"radii": [1.0] * 3, "arms": [1.0] * 2}) == "N = 3 equal spheres, equal arms"
    text = swimmer_text({"radii": [1.4, 0.8, 1.0, 0.8], "arms": [1.0, 0.8, 1.2], "eps": 0.3, "delta": 0.2})
    assert text == "N = 4 spheres, radii 1.4, 0.8, 1, 0.8, arms 1, 0.8, 1.2, eps = 0.3, delta = 0.2"
    many = swimmer_text({"radii": list(np.linspace(0.5, 1.5, 20)), "arms": [1.0] * 19})
    assert "radii 0.5 to 1.5 (20 values)" in many


def test_limits_text_marks_only_active_limits():
    limits = {"amplitude": [1.0, 1.0], "rate": [1.5, 1.2], "power": 2.0, "no_contact_lowest_lt": [-2.0, -2.0]}
    check = {"amplitude_ratio": 0.9999999, "rate_ratio": 0.95, "power_ratio": 1.0}
    text = limits_text(limits, check, contact_active=False)
    assert text == "|lt| <= 1 (active), |dlt/dtau| <= (1.5, 1.2), p <= 2 (active), no contact"


@pytest.mark.parametrize(
    ("objective", "model", "fragments"),
    [
        ("velocity", "leading", ["v = 0.25", "velocity coefficient", "V0 = eps^2 delta v", "= 0.0005"]),
        ("efficiency", "leading", ["e = 0.25", "efficiency coefficient", "E = eps^2 delta^2 e", "= 0.0001"]),
        ("power", "leading", ["p = 0.25", "power coefficient", "mean power eps^2 p"]),
        ("velocity", "rpy", ["V / (eps^2 delta) = 0.25", "RPY model"]),
        ("efficiency", "oseen", ["E / (eps^2 delta^2) = 0.25", "Oseen model"]),
    ],
)
def test_value_text_gives_the_meaning(objective, model, fragments):
    text = value_text(objective, model, 0.25, {"radii": [1.0] * 3, "arms": [1.0] * 2, "eps": 0.1, "delta": 0.2})
    for fragment in fragments:
        assert fragment in text, (fragment, text)


def test_solve_caption_names_everything(two_over_pi_k3):
    _, data, _ = two_over_pi_k3
    swimmer, problem, value = solve_caption(data)
    assert swimmer == "N = 3 equal spheres, equal arms"
    assert problem.startswith("leading order: maximise velocity over strokes of K = 3 harmonics")
    assert "|lt| <= 1 (active)" in problem and "|dlt/dtau| <= 1.273 (active)" in problem
    assert value.startswith(f"v = {data['value']:.6g}: velocity coefficient") and "status optimal" in value


def test_square_loop_ratio_and_console_words(two_over_pi_k3, tmp_path):
    _, data, _ = two_over_pi_k3
    # for three equal spheres with unit arms v = (7/18) <lt_1 dlt_2/dtau> (paper, eq. 3-vel)
    v = data["asymptotic"]["velocity_coefficient"]
    sq = data["square_loop"]
    assert sq["correlation"] == pytest.approx(18 * v / 7, rel=1e-12)
    assert sq["ratio"] == pytest.approx(18 * v / 7 / (2 / np.pi), rel=1e-12)
    assert 0.5 / (2 / np.pi) < sq["ratio"] < 1.0  # better than harmonic, below the square loop
    text = format_solution(data, tmp_path)
    assert "x 2 A^2/pi" in text and "square loop" in text
    assert "collocation optimum" in text and "upper bound" in text
    if data["collocation_value"] != data["value"]:
        assert "until they hold on the" in text and "scaled" in text
    assert "scaled into the limits at every time" in text  # the block ascent compared within the limits


def test_no_square_loop_for_other_limits():
    spec = json.loads(json.dumps(TWO_OVER_PI_K3))
    spec["optimise"]["rate"] = 1.5
    data, _ = solve_problem(problem_from_dict(spec), cross_check=False)
    assert "square_loop" not in data


def test_loop_caption_defines_the_principal_directions():
    rng = np.random.default_rng(3)
    stroke = FourierStroke(rng.normal(size=(4, 3)), rng.normal(size=(4, 3)))
    axes = loop_axes(stroke)
    d = axes.directions
    np.testing.assert_allclose(d @ d.T, np.eye(2), atol=1e-12)  # orthonormal
    lt, _ = stroke.evaluate(np.linspace(0, 2 * np.pi, 721, endpoint=False))
    centred = lt - lt.mean(axis=1, keepdims=True)
    # the directions carry the largest variance: no other unit vector pair does better (random trials)
    best = float(np.sum((d @ centred) ** 2))
    for _ in range(200):
        q, _ = np.linalg.qr(rng.normal(size=(4, 2)))
        assert float(np.sum((q.T @ centred) ** 2)) <= best + 1e-9
    text = loop_caption(stroke)
    assert "principal directions" in text and "d1 = (" in text and "d2 = (" in text and "arrow" in text
    assert f"{d[0][0]:+.2f}" in text
    three = loop_caption(harmonic_stroke([1.0, 0.0]))
    assert "arms 1 and 2" in three


def test_positions_use_the_solved_model():
    assert display_model("leading", has_scales=True) == "rpy"
    assert display_model("leading", has_scales=False) == "leading"
    assert display_model("oseen", has_scales=True) == "oseen"


def test_written_solve_records_the_positions_model(tmp_path):
    spec = json.loads(json.dumps(TWO_OVER_PI_K3))
    spec["swimmer"].update(eps=0.1, delta=0.1)
    spec["optimise"]["harmonics"] = 1
    problem = problem_from_dict(spec)
    data, result = solve_problem(problem, cross_check=False)
    write_solution(problem, data, result, tmp_path / "out", force=False)
    saved = json.loads((tmp_path / "out" / "result.json").read_text())
    assert saved["positions_model"] == "rpy"
    from optstroke.io.plots.animation import animation_caption, positions

    _, _, note = positions(Swimmer([1.0] * 3, [1.0] * 2, 0.1, 0.1), result.stroke, 1.0, 20, "leading")
    assert note.startswith("RPY model")
    assert "drawn on the RPY model" in animation_caption(saved, note)[-1]


def test_formulas_render_as_html():
    assert formula_html("V0 = eps^2 delta v") == "<i>V</i><sub>0</sub> = ε<sup>2</sup> δ <i>v</i>"
    assert formula_html("phi = phi_1 - phi_2") == "φ = φ<sub>1</sub> − φ<sub>2</sub>"
    assert "`" not in inline_html("a `x^2` b") and "<sup>2</sup>" in inline_html("a `x^2` b")


@pytest.mark.parametrize("scales", [False, True], ids=["no-eps", "eps-delta"])
def test_sweep_report_is_a_page_that_says_what_it_shows(tmp_path, scales):
    swimmer = {"radii": [1.2, 0.8, 1.0, 1.0], "arms": [1.0, 1.1, 0.9]}
    if scales:
        swimmer.update(eps=0.1, delta=0.2)
    problem = problem_from_dict({"swimmer": swimmer, "sweep": {"resolution": 12}})
    data, result = sweep_problem(problem)
    write_sweep(problem, data, result, tmp_path / "out", force=False)
    page = (tmp_path / "out" / "report.html").read_text()
    assert "`" not in page  # no markdown backticks left as literal text
    for tag in ("<style>", "<table>", "<th>", "<figure>", "<figcaption>", "<sub>0</sub>", "ε<sup>2</sup>"):
        assert tag in page, tag
    assert page.count("<figcaption>") == 2
    assert "N = 4 spheres, radii 1.2, 0.8, 1, 1, arms 1, 1.1, 0.9" in page
    if scales:
        assert "only scale the values" in page and "physical value" in page
        v = data["maxima"]["velocity"]["value"]
        assert f"{0.1**2 * 0.2 * v:.4g}" in page
    else:
        assert "uses no eps or delta" in page


def test_sweep_caption_names_swimmer_strokes_and_maximum():
    problem = problem_from_dict(
        {
            "swimmer": {"radii": [1.0] * 4, "arms": [1.0] * 3},
            "sweep": {"resolution": 10, "ratio_arm": 2, "ratios": [0.5, 1.0, 1.5]},
        }
    )
    data, _ = sweep_problem(problem)
    swimmer, strokes, value = sweep_caption(data, "velocity")
    assert swimmer == "N = 4 equal spheres, equal arms"
    assert "leading order, harmonic strokes lt_a = A_a cos(tau + phi_a)" in strokes
    assert "arm 2's amplitude scaled by 0.5, 1, 1.5" in strokes and "maximum's ratio" in strokes
    best = data["maxima"]["velocity"]
    assert f"maximum v = {best['value']:.6g}" in value and "V0 = eps^2 delta v" in value and "phi = " in value
    # the maximum in the caption is the velocity of that stroke
    phases = np.concatenate([np.cumsum(best["phase_differences"][::-1])[::-1], [0.0]])
    amps = [1.0, best["ratio"], 1.0]
    v = float(velocity_coefficient(Swimmer([1.0] * 4, [1.0] * 3), harmonic_stroke(phases, amps)))
    assert v == pytest.approx(best["value"], rel=1e-9)


@pytest.mark.parametrize("model", ["friction", "oseen", "rpy"])
def test_trajectories_match_an_ode_solver(model):
    """The spectral time integral of x_1t against scipy's DOP853 on the same right-hand side."""
    from scipy.integrate import solve_ivp

    from optstroke.physics.line.exact import sphere_rates, trajectories

    swimmer = Swimmer([1.2, 0.8, 1.0, 1.0], [1.0, 1.1, 0.9], 0.25, 0.2)
    rng = np.random.default_rng(5)
    stroke = FourierStroke(0.4 * rng.normal(size=(3, 3)), 0.4 * rng.normal(size=(3, 3)))
    tau, x = trajectories(swimmer, stroke, 1.0, model, 9)

    def rhs(t, _y):
        return sphere_rates(swimmer, stroke, np.array([t]), 0.25, 0.2, model)[0][0, 0]

    ref = solve_ivp(rhs, (0.0, tau[-1]), [0.0], t_eval=tau, method="DOP853", rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(x[0], ref.y[0], rtol=0, atol=1e-9)
    assert abs(x[0, -1]) > 1e-3  # the swimmer does move
