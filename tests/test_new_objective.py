"""The change-ease target of an objective (issue 25, item 6): a toy objective in a new module (tests/toy_objectives.py),
added by one registration call and no edit to optstroke, passes the conformance kit and is solved through the API and
the command line to the value of an independent closed form.

The toy is ``f = v - w p`` (w = 0.2) of three equal spheres at K = 1 under |lt_a| <= 1. A one-harmonic stroke is
``lt_a = A_a cos(tau + phi_a)``; with the triplet weight ``W = 2 (1 + 1 - 1/4) / 3^2 = 7/18`` and the Gram matrix
``G = [[2/3, 1/3], [1/3, 2/3]]`` of three unit spheres (their velocities from zero total force),
``v = (W/2) A_1 A_2 sin phi`` and ``p = (G_11 A_1^2 + G_22 A_2^2)/2 + G_12 A_1 A_2 cos phi`` (phi = phi_1 - phi_2).
The best phase gives ``A_1 A_2 R - (w/2)(G_11 A_1^2 + G_22 A_2^2)`` with ``R = sqrt((W/2)^2 + (w G_12)^2)``, whose
maximum over the box ``0 <= A_a <= 1`` is at ``A_1 = A_2 = 1`` (the derivative ``R - (2 w / 3) A`` along each edge
stays positive): ``f* = R - (w/2)(G_11 + G_22)``.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import pytest
from test_fuzz import run_main
from toy_objectives import VELOCITY_LESS_POWER

import optstroke
from optstroke.app.objective_conformance import check_objective
from optstroke.optimise.core import objectives

W12 = 2 * (1 + 1 - 1 / 4) / 3**2  # triplet weight of three unit spheres, unit arms (paper eq. vel-self-prop-final+)
G11, G12, G22 = 2 / 3, 1 / 3, 2 / 3  # p = (2/3)(d1^2 + d1 d2 + d2^2) for three unit spheres
WEIGHT = 0.2
R = math.hypot(W12 / 2, WEIGHT * G12)
CLOSED_FORM = R - WEIGHT / 2 * (G11 + G22)


@pytest.fixture
def toy():
    with objectives.registered(VELOCITY_LESS_POWER) as objective:  # the one line that adds it
        yield objective


def test_the_closed_form_is_the_optimum_of_harmonic_strokes_by_brute_force():
    """The closed form against a grid over (A1, A2, phi) of the physics layer's harmonic v and p."""
    import numpy as np

    from optstroke.physics.line.leading_order import harmonic_coefficients
    from optstroke.physics.line.swimmer import Swimmer

    sw = Swimmer.equal(3)
    a = np.linspace(0.0, 1.0, 41)
    phi = np.linspace(-np.pi, np.pi, 721)
    a1, a2, ph = np.meshgrid(a, a, phi, indexing="ij")
    phases = np.stack([ph, np.zeros_like(ph)], axis=-1)
    v, p = harmonic_coefficients(sw, phases, np.stack([a1, a2], axis=-1))
    best = float(np.max(v - WEIGHT * p))
    assert best == pytest.approx(CLOSED_FORM, rel=2e-5)  # the grid's phase step 2 pi / 720
    assert best <= CLOSED_FORM * (1 + 1e-12)


def test_the_toy_is_the_weight_of_the_closed_form():
    assert VELOCITY_LESS_POWER.weight == WEIGHT


def test_the_toy_objective_conforms(toy):
    passed = check_objective(toy)
    assert "round trip (line)" in passed and "gradient (line)" in passed


def test_the_toy_objective_is_solved_through_the_api(toy):
    """IPOPT solves on collocation points, then the stroke is scaled to hold the limits at every time: the optimum
    lies between the reported value and the collocation value, which close in as the points grow (docs/solver.md)."""
    swimmer = optstroke.Swimmer.equal(3)
    for points, gap in ((None, 1e-3), (1024, 2e-5)):
        settings = optstroke.OptimiseSettings(
            objective=toy.name, harmonics=1, amplitude=1.0, starts=4, collocation=points
        )
        result = optstroke.optimise(swimmer, settings, workers=1)
        assert result.status.success and result.objective == toy.name
        upper = result.extra["collocation_value"]
        assert result.value <= CLOSED_FORM * (1 + 1e-12) <= upper * (1 + 2e-12)
        assert (upper - result.value) / CLOSED_FORM <= gap
    assert result.value == pytest.approx(CLOSED_FORM, rel=2e-6)
    # harmonic strokes of amplitude 1, phases free (the phase-only formulation): the closed form's phi alone
    phases = optstroke.optimise(swimmer, replace(settings, phase_only=True, collocation=None), workers=1)
    assert phases.status.success and phases.value == pytest.approx(CLOSED_FORM, rel=1e-12)
    # at amplitude 2 (solved in units of the amplitude): degree 2, four times the value at amplitude 1
    twice = optstroke.optimise(swimmer, replace(settings, amplitude=(2.0,)), workers=1)
    assert twice.value == pytest.approx(4 * result.value, rel=1e-12)


def test_the_toy_objective_is_solved_through_the_command_line(toy, tmp_path):
    problem = tmp_path / "toy.toml"
    problem.write_text(
        "[swimmer]\nradii = [1, 1, 1]\narms = [1, 1]\n\n"
        f'[optimise]\nobjective = "{toy.name}"\nharmonics = 1\namplitude = 1.0\nstarts = 4\n'
    )
    out = tmp_path / "run"
    code, stdout, stderr = run_main(["solve", str(problem), "--out", str(out), "--no-cross-check", "--json"])
    assert code == 0, stderr
    data = json.loads(stdout)
    assert data["objective"] == toy.name and data["value"] <= CLOSED_FORM <= data["collocation_value"]
    assert data["value_meaning"] == toy.meaning(False)
    code, stdout, stderr = run_main(["evaluate", str(out / "result.json"), "--json"])
    assert code == 0, stderr
    assert json.loads(stdout)["objective"]["value"] == pytest.approx(data["value"], rel=1e-12)
    # a typo is refused in one line with the toy among the names
    problem.write_text(problem.read_text().replace(toy.name, "velocity_less_powr"))
    code, stdout, stderr = run_main(["solve", str(problem), "--out", str(tmp_path / "typo")])
    assert code == 2 and stdout == "" and len(stderr.strip().splitlines()) == 1
    assert f"did you mean {toy.name!r}?" in stderr
