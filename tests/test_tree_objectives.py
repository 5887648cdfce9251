"""Tree objectives on forms: a synthetic provider (random curvature, random PD power) and the line's forms as a
chain's twist forms. Least power for a twist reaches the target and never beats the eigen bound; refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optstroke import Swimmer
from optstroke.errors import IllPosedError, ProblemError
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.leading.fourier import optimise_fourier
from optstroke.optimise.twist.objectives import optimise_twist
from optstroke.optimise.twist.reach import eigen_power_bound, reachable_twists, twist_coefficient, twist_forms
from optstroke.physics.forms import StrokeForms
from optstroke.physics.line.leading_order import from_vector, power_coefficient, power_form, to_vector

RATE = 4 / math.pi
# Collocation points of the least-power solves below: what they check does not depend on the grid (the fine-grid
# check and tightening still hold the limits between points), and IPOPT's iterations cost about 10x more with
# the default 128 points per period (2 x 4 arms x 128 limit rows); the same optima to 1e-15
GRID = 32


def synthetic(m: int, seed: int, planar: bool = False) -> StrokeForms:
    """Random antisymmetric curvature (6, m, m) and a random positive-definite power Gram matrix."""
    rng = np.random.default_rng(seed)
    f = rng.normal(size=(6, m, m))
    f = f - np.swapaxes(f, 1, 2)
    if planar:  # a swimmer in the xy-plane: no Uz, Wx, Wy
        f[[2, 3, 4]] = 0.0
    h = rng.normal(size=(m, m))
    return StrokeForms(np.zeros((m, m)), h @ h.T + m * np.eye(m), float(m + 1), twist_couplings=f)


def chain_forms(sw: Swimmer, delta: float) -> StrokeForms:
    """The line's triplet theory as the twist forms of a chain along x: Ux = delta v, nothing else."""
    f = np.zeros((6, sw.n_arms, sw.n_arms))
    f[0] = delta * (sw.coupling_matrix - sw.coupling_matrix.T)
    return StrokeForms(np.zeros_like(f[0]), sw.gram_matrix, sw.rho, twist_couplings=f)


def test_translation_of_a_chain_is_the_line_velocity_times_delta():
    sw = Swimmer((1.0, 0.8, 1.2, 1.0), (1.0, 1.1, 0.9))
    settings = OptimiseSettings(harmonics=3, amplitude=(1.0,) * 3, rate=(RATE,) * 3, starts=3)
    line = optimise_fourier(sw, settings, workers=1)
    tree = optimise_twist(
        chain_forms(sw, 0.1),
        OptimiseSettings(**{**settings.__dict__, "objective": "translation", "direction": (2.0, 0.0, 0.0)}),
        workers=1,
    )
    assert tree.status.success and tree.objective == "translation"
    assert tree.value == pytest.approx(0.1 * line.value, rel=1e-9)
    assert tree.extra["twist_coefficient"][0] == pytest.approx(tree.value, rel=1e-12)
    eff = optimise_twist(
        chain_forms(sw, 0.1),
        OptimiseSettings(objective="efficiency", harmonics=1, amplitude=(1.0,) * 3, direction=(1, 0, 0), starts=3),
        workers=1,
    )
    line_eff = optimise_fourier(
        sw, OptimiseSettings(objective="efficiency", harmonics=1, amplitude=(1.0,) * 3, starts=3), workers=1
    )
    assert eff.value == pytest.approx(0.01 * line_eff.value, rel=1e-7)


def test_rotation_value_is_the_twist_component_about_the_axis():
    forms = synthetic(3, 1)
    settings = OptimiseSettings(
        objective="rotation", axis=(0.0, 0.0, 3.0), harmonics=2, amplitude=(1.0,) * 3, rate=(RATE,) * 3, starts=3
    )
    r = optimise_twist(forms, settings, workers=1)
    assert r.status.success and r.value > 0
    assert float(twist_coefficient(forms, r.stroke)[5]) == pytest.approx(r.value, rel=1e-10)
    assert r.check["largest_violation"] <= 1e-9
    # reversing the axis reverses time: the same speed the other way round
    back = optimise_twist(forms, OptimiseSettings(**{**settings.__dict__, "axis": (0.0, 0.0, -1.0)}), workers=1)
    assert back.value == pytest.approx(r.value, rel=1e-6)


def test_velocity_pitfall_applies_to_twist_objectives():
    with pytest.raises(IllPosedError):
        optimise_twist(
            synthetic(3, 1),
            OptimiseSettings(objective="translation", direction=(1, 0, 0), harmonics=2, amplitude=(1.0,) * 3),
            workers=1,
        )


def test_least_power_of_an_eigen_twist_is_the_eigen_stroke():
    """For t* the twist of the top eigenvector of (Q_u, Q_p), the bound along u is attained: min p = p(x_u)."""
    forms = synthetic(4, 2)
    rng = np.random.default_rng(5)
    u = rng.normal(size=6)
    u /= np.linalg.norm(u)
    q, qp = twist_forms(forms, 1), power_form(forms, 1)
    import scipy.linalg

    _, vectors = scipy.linalg.eigh(np.einsum("j,jab->ab", u, q), qp)
    x = vectors[:, -1]
    target = np.array([x @ qj @ x for qj in q])
    p_star = float(x @ qp @ x)
    bound = eigen_power_bound(forms, target)
    assert bound.power == pytest.approx(p_star, rel=1e-6)
    settings = OptimiseSettings(
        objective="power", target_twist=tuple(target), harmonics=2, amplitude=(50.0,) * 4, starts=2, collocation=GRID
    )
    r = optimise_twist(forms, settings)
    assert r.status.success and r.feasible
    assert r.value == pytest.approx(p_star, rel=1e-6)
    np.testing.assert_allclose(twist_coefficient(forms, r.stroke), target, rtol=0, atol=1e-7 * np.linalg.norm(target))


@pytest.mark.parametrize("seed", [4])
def test_least_power_for_a_twist_reaches_it_above_the_eigen_bound(seed):
    forms = synthetic(4, seed)
    target = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.5])
    settings = OptimiseSettings(
        objective="power",
        target_twist=tuple(target),
        harmonics=2,
        amplitude=(3.0,) * 4,
        rate=(6.0,) * 4,
        starts=3,
        seed=seed,
        collocation=GRID,
    )
    r = optimise_twist(forms, settings)
    assert r.status.success and r.feasible
    np.testing.assert_allclose(twist_coefficient(forms, r.stroke), target, atol=1e-7)
    assert r.value >= r.extra["eigen_power_bound"] * (1 - 1e-9)
    assert float(power_coefficient(forms, r.stroke)) == pytest.approx(r.value, rel=1e-12)
    # any direction gives a bound no larger than the maximised one
    q, qp = twist_forms(forms, 1), power_form(forms, 1)
    import scipy.linalg

    u = target / np.linalg.norm(target)
    lam = scipy.linalg.eigh(np.einsum("j,jab->ab", u, q), qp, eigvals_only=True)[-1]
    assert r.value >= (u @ target) / lam * (1 - 1e-9)
    assert r.extra["eigen_power_bound"] >= (u @ target) / lam * (1 - 1e-9)
    assert to_vector(r.stroke).size == 2 * 4 * 2


def test_planar_swimmer_spans_three_twists_and_refuses_the_others():
    forms = synthetic(3, 6, planar=True)
    reach = reachable_twists(forms)
    assert reach.rank == 3
    with pytest.raises(ProblemError, match=r"target_twist.*spans only 3 of the 6.*Uz"):
        optimise_twist(
            forms,
            OptimiseSettings(objective="power", target_twist=(1, 0, 0.1, 0, 0, 0), harmonics=1, amplitude=(1.0,) * 3),
        )
    with pytest.raises(ProblemError, match=r"target_twist.*zero"):
        optimise_twist(
            forms, OptimiseSettings(objective="power", target_twist=(0,) * 6, harmonics=1, amplitude=(1.0,) * 3)
        )
    with pytest.raises(ProblemError, match=r"optimise\.axis"):
        optimise_twist(forms, OptimiseSettings(objective="rotation", harmonics=1, amplitude=(1.0,) * 3))


def test_a_target_beyond_the_limits_is_reported_infeasible_with_a_hint():
    forms = synthetic(4, 7)
    settings = OptimiseSettings(
        objective="power",
        target_twist=(1e3, 0, 0, 0, 0, 0),
        harmonics=2,
        amplitude=(0.1,) * 4,
        starts=2,
        max_iter=150,
        collocation=GRID,
    )
    r = optimise_twist(forms, settings)
    assert not r.status.success and not r.feasible
    assert "target_twist" in r.extra["hint"]


def test_one_harmonic_of_four_arms_closed_form_and_refusal():
    """Four arms, rank 6: the correlation reaching a target is unique; K = 1 reaches it only when it has rank 2."""
    forms = synthetic(4, 8)
    target = twist_coefficient(forms, from_vector(np.random.default_rng(1).normal(size=8), 4))  # a K = 1 twist
    one = optimise_twist(
        forms,
        OptimiseSettings(
            objective="power", target_twist=tuple(target), amplitude=(1e3,) * 4, starts=2, collocation=GRID
        ),
    )
    assert one.status.success and one.extra["method"].startswith("closed form")
    np.testing.assert_allclose(twist_coefficient(forms, one.stroke), target, atol=1e-9 * np.linalg.norm(target))
    assert one.value >= one.extra["eigen_power_bound"] * (1 - 1e-9)
    ab = to_vector(one.stroke).reshape(4, 2)
    rng = np.random.default_rng(2)
    for _ in range(50):  # every other one-harmonic stroke with this twist is (a, b) M, det M = 1: more power
        m = np.eye(2) + 0.3 * rng.normal(size=(2, 2))
        if np.linalg.det(m) <= 0:
            continue
        other = from_vector((ab @ (m / np.sqrt(np.linalg.det(m)))).ravel(), 4)
        np.testing.assert_allclose(twist_coefficient(forms, other), target, atol=1e-9 * np.linalg.norm(target))
        assert float(power_coefficient(forms, other)) >= one.value * (1 - 1e-12)
    two = optimise_twist(
        forms,
        OptimiseSettings(
            objective="power", target_twist=tuple(target), harmonics=2, amplitude=(1e3,) * 4, starts=2, collocation=GRID
        ),
    )
    assert two.status.success and two.value <= one.value * (1 + 1e-7)
    with pytest.raises(ProblemError, match=r"harmonics.*rank 4"):
        optimise_twist(
            forms, OptimiseSettings(objective="power", target_twist=(1, 0, 0, 0, 0, 1), amplitude=(1.0,) * 4)
        )
