"""Tree objectives on forms: a synthetic provider (random curvature, random PD power) and the line's forms as a
chain's twist forms. Least power for a twist reaches the target and never beats the eigen bound; refusals."""

from __future__ import annotations

import math
from dataclasses import replace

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
    with pytest.raises(ProblemError, match=r"target_twist.*rank 3 of 6.*Uz.*reachable components are Ux, Uy, Wz"):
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


@pytest.mark.parametrize("scale", [1e-6, 1e3])
def test_a_target_is_out_of_reach_by_its_relative_excess_over_the_span(scale):
    """A planar swimmer reaches no Uz (by construction). A target whose Uz is 2e-8 of its norm is refused, one at
    5e-9 is reached to that residual: relative to the target (edge 1e-8), whatever its scale."""
    forms = synthetic(3, 6, planar=True)
    inside = np.array([1.0, -0.4, 0.0, 0.0, 0.0, 0.5])
    for excess, refused in ((2e-8, True), (5e-9, False)):
        target = scale * (inside + excess * np.linalg.norm(inside) * np.eye(6)[2])
        settings = OptimiseSettings(
            objective="power", target_twist=tuple(target), harmonics=1, amplitude=(1e3 * np.sqrt(scale),) * 3, starts=1
        )
        if refused:
            with pytest.raises(ProblemError, match=r"out of reach.*rank 3 of 6.*\(in Uz;"):
                optimise_twist(forms, settings)
            continue
        r = optimise_twist(forms, settings)
        assert r.status.success
        miss = np.linalg.norm(twist_coefficient(forms, r.stroke) - target) / np.linalg.norm(target)
        assert miss == pytest.approx(excess, rel=1e-3)  # the in-plane part is reached, the Uz part is what is missed


def test_a_point_off_the_target_twist_by_more_than_1e_7_is_not_reported_as_reaching_it(monkeypatch):
    """IPOPT's points are moved off the target by hand: scaling a stroke by ``sqrt(1 + r)`` scales its twist by
    ``1 + r`` (a quadratic form). Off by 5e-8 (relative) the target counts as reached; off by 2e-7 it does not."""
    from optstroke.optimise.twist import least_power as twist_power

    forms = synthetic(3, 6, planar=True)
    target = np.array([1.0, -0.4, 0.0, 0.0, 0.0, 0.5])
    settings = OptimiseSettings(
        objective="power", target_twist=tuple(target), harmonics=1, amplitude=(1e3,) * 3, starts=2
    )
    exact = optimise_twist(forms, settings)
    assert exact.status.success
    real = twist_power.run_ipopt

    def moved_by(off):
        def moved(solver, x0, bounds):
            x, *rest = real(solver, x0, bounds)  # on the solver's own target to about 1e-10 (relative)
            return (x * np.sqrt(1 + off), *rest)

        return moved

    for off, reached in ((5e-8, True), (2e-7, False)):
        monkeypatch.setattr(twist_power, "run_ipopt", moved_by(off))
        r = optimise_twist(forms, settings)
        assert r.feasible is reached and r.status.success is reached, off
        if reached:
            miss = np.linalg.norm(twist_coefficient(forms, r.stroke) - target) / np.linalg.norm(target)
            assert miss == pytest.approx(off, rel=1e-3)
            assert r.value == pytest.approx(exact.value * (1 + off), rel=1e-9)  # p is quadratic too
        else:
            assert str(r.status) == "not_converged"


def with_singular_values(singular: list[float], seed: int = 3) -> tuple[StrokeForms, np.ndarray]:
    """Forms of four arms whose curvature map (6 x 6 pairs) is ``U diag(singular) V^T`` (random orthogonal U, V),
    and U."""
    rng = np.random.default_rng(seed)
    u, v = np.linalg.qr(rng.normal(size=(6, 6)))[0], np.linalg.qr(rng.normal(size=(6, 6)))[0]
    f = np.zeros((6, 4, 4))
    a, b = np.triu_indices(4, 1)
    f[:, a, b] = u @ np.diag(singular) @ v.T
    f[:, b, a] = -f[:, a, b]
    h = rng.normal(size=(4, 4))
    return StrokeForms(np.zeros((4, 4)), h @ h.T + 4 * np.eye(4), 5.0, twist_couplings=f), u


def test_a_direction_of_the_curvature_map_counts_as_reachable_above_1e_9_of_the_largest():
    """Singular values 2e-9 and 5e-10 of the largest straddle the rank's edge (1e-9): the first direction is
    in the span, the second is not and a target along it is refused. Along a 1e-6 direction a target is reached."""
    for small, rank in ((2e-9, 5), (5e-10, 4)):
        forms, u = with_singular_values([1.0, 0.7, 0.4, 0.2, small, 0.0])
        reach = reachable_twists(forms)
        assert reach.rank == rank and reach.singular_values[4] == pytest.approx(small, rel=1e-6)
    settings = OptimiseSettings(
        objective="power",
        target_twist=tuple(u[:, 4] * 5e-10),
        harmonics=2,
        amplitude=(1e3,) * 4,
        starts=2,  # 5e-10 map
    )
    with pytest.raises(ProblemError, match=r"out of reach.*rank 4 of 6"):
        optimise_twist(forms, settings)
    forms, u = with_singular_values([1.0, 0.7, 0.4, 0.2, 1e-6, 0.0])
    target = u[:, 4] * 1e-6  # reached by a correlation of norm 1
    r = optimise_twist(forms, replace(settings, target_twist=tuple(target)))
    assert r.status.success
    assert np.linalg.norm(twist_coefficient(forms, r.stroke) - target) <= 1e-7 * np.linalg.norm(target)


def test_the_correlation_start_reaches_the_target_when_its_harmonics_suffice():
    """Four arms, rank 6: a generic target needs a rank-4 correlation, two harmonics. The start's twist, from its
    correlations ``<lt_a dlt_b/dtau>`` sampled on a grid (numpy only), is the target."""
    from optstroke.optimise.twist.reach import correlation_start

    forms = synthetic(4, 8)
    target = np.array([0.3, -1.0, 0.2, 0.5, 0.1, -0.4])
    stroke = from_vector(correlation_start(forms, target, 2), 4)
    tau = np.linspace(0, 2 * np.pi, 64, endpoint=False)  # exact for degree 4 products
    k = np.arange(1, 3)
    lt = stroke.cos @ np.cos(np.outer(k, tau)) + stroke.sin @ np.sin(np.outer(k, tau))
    dlt = (stroke.sin * k) @ np.cos(np.outer(k, tau)) - (stroke.cos * k) @ np.sin(np.outer(k, tau))
    corr = lt @ dlt.T / tau.size
    twist = np.einsum("jab,ab->j", np.triu(forms.twist_couplings, 1), corr)
    np.testing.assert_allclose(twist, target, rtol=0, atol=1e-12 * np.linalg.norm(target))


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
