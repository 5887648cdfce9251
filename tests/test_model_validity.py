"""Finite-amplitude models are used only where their matrices stay well away from singular."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_mobility_3d import MU, mobility_3d

from optstroke import ProblemError, Swimmer
from optstroke.app.evaluation import evaluation_block
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.finite.line import optimise_exact
from optstroke.physics.line.exact import (
    VALIDITY_THRESHOLD,
    friction_matrices,
    model_validity,
    normalised_matrices,
)
from optstroke.physics.stroke import FourierStroke, harmonic_stroke, sample_times


def test_rpy_is_positive_definite_for_spheres_that_do_not_overlap():
    rng = np.random.default_rng(7)
    smallest_collinear, smallest_3d = np.inf, np.inf
    for _ in range(200):
        n = int(rng.integers(3, 9))
        radii = rng.uniform(0.3, 2.0, n)
        delta = rng.uniform(0.05, 0.7)
        a = 2 * delta / 3 * radii
        gaps = rng.choice([1e-9, 1e-3, 0.1, 1.0], n - 1) * rng.uniform(0.5, 1.5, n - 1)
        arms = (a[:-1] + a[1:]) + gaps  # nearly touching to far apart
        lam = np.linalg.eigvalsh(normalised_matrices(radii, arms[:, None], delta, "rpy"))[0, 0]
        smallest_collinear = min(smallest_collinear, lam)
        # the textbook 3D tensor for spheres placed anywhere without overlap (units of L, mu irrelevant)
        centres = np.zeros((n, 3))
        for i in range(1, n):
            direction = rng.normal(size=3)
            centres[i] = centres[i - 1] + (a[i - 1] + a[i] + gaps[i - 1]) * direction / np.linalg.norm(direction)
        dist = np.linalg.norm(centres[:, None] - centres[None, :], axis=-1) + np.eye(n) * 1e9
        if np.all(dist - (a[:, None] + a[None, :]) > 0):
            smallest_3d = min(smallest_3d, np.linalg.eigvalsh(mobility_3d(centres[None], a, "rpy")[0])[0])
    assert smallest_collinear > 0.0
    assert smallest_3d > 0.0


def test_friction_resistance_loses_definiteness_at_finite_delta():
    # four equal spheres at delta = 0.3: two arms compressed to 0.5 make the resistance matrix indefinite
    lengths = np.array([[0.5], [1.0], [0.5]])
    raw = np.linalg.eigvalsh(friction_matrices(np.ones(4), lengths, 0.3, "friction"))[0, 0]
    assert raw < 0
    assert np.linalg.eigvalsh(normalised_matrices(np.ones(4), lengths, 0.3, "friction"))[0, 0] == pytest.approx(raw)


def test_evaluate_flags_a_model_outside_its_valid_region():
    sw = Swimmer.equal(4, 0.3, 0.3)
    stroke = harmonic_stroke([0.0, math.pi, 0.0])  # arms 1 and 3 compress together, to 0.7
    block = evaluation_block(sw, stroke)["exact"]
    # independent: the smallest eigenvalue of the unnormalised friction matrix (equal radii) at every sample
    lt, _ = stroke.evaluate(sample_times(1024))
    lam = np.linalg.eigvalsh(friction_matrices(sw.radius_array, 1.0 + 0.3 * lt, 0.3, "friction"))[:, 0]
    assert block["friction"]["model_valid"] is False
    assert block["friction"]["smallest_eigenvalue"] == pytest.approx(lam.min(), abs=1e-12)
    assert block["friction"]["smallest_eigenvalue"] < VALIDITY_THRESHOLD["friction"]
    assert block["oseen"]["model_valid"] is True and block["rpy"]["model_valid"] is True
    # rest is valid: the flag depends on the stroke, not only on delta
    rest = FourierStroke(np.zeros((3, 1)), np.zeros((3, 1)))
    assert model_validity(Swimmer.equal(4, 0.3, 0.2), rest, "friction").valid


def test_a_tree_reports_the_smallest_eigenvalue_of_its_normalised_3d_mobility_along_the_stroke():
    """A V of three spheres at delta = 0.45, arms from 0.7 to 1.3 (gaps down to 0.1 L): its reported smallest
    eigenvalue is the textbook 3D tensors' (``D^1/2 M D^1/2``, ``D = 6 pi mu a``), minimised over the same times."""
    from optstroke.app.evaluation import evaluate_problem
    from optstroke.io.problem import problem_from_dict

    directions = np.array([[0.5, 0.8660254037844386, 0.0], [0.5, -0.8660254037844386, 0.0]])
    raw = {
        "swimmer": {
            "radii": [1.0, 1.0, 1.0],
            "arms": [1.0, 1.0],
            "parents": [0, 0],
            "directions": directions.tolist(),
            "delta": 0.45,
            "eps": 0.3,
        },
        "stroke": {"cos": [[1.0], [0.0]], "sin": [[0.0], [1.0]]},
    }
    data = evaluate_problem(problem_from_dict(raw))["exact"]
    tau = sample_times(data["samples"])
    lengths = 1.0 + 0.3 * np.array([np.cos(tau), np.sin(tau)])
    centres = np.zeros((tau.size, 3, 3))  # node 0 at the origin, node i at l_i d_i
    centres[:, 1], centres[:, 2] = lengths[0][:, None] * directions[0], lengths[1][:, None] * directions[1]
    a = np.full(3, 2 * 0.45 / 3)
    root = np.repeat(np.sqrt(6 * np.pi * MU * a), 3)
    for model in ("oseen", "rpy"):
        lam = np.linalg.eigvalsh(root[:, None] * mobility_3d(centres, a, model) * root[None, :])[:, 0]
        block = data[model]
        assert block["smallest_eigenvalue"] == pytest.approx(lam.min(), rel=1e-12)
        assert lam.min() < 0.5  # far from 1: the interactions matter here
        assert block["model_valid"] is bool(lam.min() > VALIDITY_THRESHOLD[model])
    # the V is symmetric (arm 1 shortest at tau = pi, arm 2 at 3 pi / 2): the smallest eigenvalue is attained at
    # two times that tie to rounding, so the reported time is checked as one where the minimum is attained
    at = int(np.argmin(np.abs(tau - data["rpy"]["at_tau"])))
    assert tau[at] == pytest.approx(data["rpy"]["at_tau"], abs=1e-12)
    assert lam[at] == pytest.approx(lam.min(), rel=1e-12)


def test_finite_amplitude_solve_stays_inside_the_valid_region():
    sw = Swimmer.equal(4, 0.2, 0.2)
    settings = OptimiseSettings(
        objective="velocity", harmonics=1, amplitude=(1.0,) * 3, starts=1, samples=32, model="friction"
    )
    r = optimise_exact(sw, settings)
    # the leading-order optimum leaves the region, so the limit is active ...
    assert r.extra["leading_order"]["valid_on_model"] is False
    assert r.extra["leading_order"]["smallest_eigenvalue_on_model"] < 0.5
    # ... and the reported stroke is inside it, checked on 1024 samples independently of the solver
    validity = model_validity(sw, r.stroke, "friction", 4096)
    assert validity.valid and validity.smallest_eigenvalue == pytest.approx(0.5, abs=2e-3)
    assert r.extra["model_validity"]["model_valid"] is True
    assert r.value < r.extra["leading_order"]["value_on_model"]


def test_finite_amplitude_solve_refuses_a_model_invalid_at_rest():
    sw = Swimmer.equal(4, 0.3, 0.3)  # friction at rest: smallest eigenvalue 0.339
    settings = OptimiseSettings(objective="efficiency", harmonics=1, amplitude=(1.0,) * 3, starts=1, model="friction")
    with pytest.raises(ProblemError, match=r"swimmer\.delta"):
        optimise_exact(sw, settings)


def test_codesign_on_a_model_stays_inside_the_valid_region():
    # free radii and arms: bigger spheres on shorter arms raise the friction form's velocity without
    # limit as its resistance matrix approaches singular; the co-design must stop at the threshold
    from optstroke.optimise.design.settings import DesignSettings
    from optstroke.optimise.dispatch import optimise_design

    design = DesignSettings(radii=((0.5, 2.0),) * 3, arms=((0.5, 1.5),) * 2, starts=2)
    settings = OptimiseSettings(
        objective="velocity", harmonics=1, amplitude=(1.0, 1.0), starts=1, samples=16, model="friction"
    )
    out = optimise_design(Swimmer.equal(3, 0.2, 0.2), settings, design)
    validity = model_validity(out.swimmer, out.result.stroke, "friction", 4096)
    assert validity.valid, validity
    assert out.result.extra["model_validity"]["model_valid"] is True
    assert validity.smallest_eigenvalue == pytest.approx(0.5, abs=1e-3)  # held on the edge (0.22 without it)
    assert out.fixed_geometry["agrees"]  # the fixed-geometry optimiser, constrained alike, finds the same value
