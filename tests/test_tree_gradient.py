"""The exact gradient of a tree's finite-amplitude mean twist (reverse mode) and the optimiser that uses it."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from optstroke.optimise.finite.tree import TreeModelObjective, cubic_maximum
from optstroke.physics.line.leading_order import from_vector, to_vector
from optstroke.physics.tree import balance
from optstroke.physics.tree.exact import tree_exact
from optstroke.physics.tree.geometry import TreeSwimmer
from optstroke.physics.tree.sensitivity import PeriodTwist, tree_exact_gradient

TETRA = [[0.9428, 0.0, -0.3333], [-0.4714, -0.8165, -0.3333], [-0.4714, 0.8165, -0.3333], [0.0, 0.0, 1.0]]


def tetrahedral(eps: float = 0.2, delta: float = 0.1) -> TreeSwimmer:
    return TreeSwimmer((0.0, 1.0, 1.0, 1.0, 1.0), (1.0,) * 4, (0, 0, 0, 0), TETRA, eps, delta)


def branched() -> TreeSwimmer:
    """Five unequal spheres: a chain of two from a hub, a bent arm and a side arm (no symmetry)."""
    dirs = [[1.0, 0.0, 0.0], [0.6, 0.8, 0.0], [0.0, -0.6, 0.8], [-0.8, 0.0, 0.6], [0.0, 0.0, -1.0]]
    return TreeSwimmer((0.0, 1.2, 0.8, 1.0, 1.1, 0.9), (1.0, 0.9, 1.1, 1.0, 0.8), (0, 1, 0, 0, 4), dirs, 0.15, 0.1)


def hub_chain() -> TreeSwimmer:
    """Spheres on one line with a hub between two of them (the spin about the line is left out)."""
    return TreeSwimmer((1.0, 0.0, 1.0, 1.0), (0.5, 0.5, 1.0), None, None, 0.2, 0.2)


CASES = [(tetrahedral, "rpy", 2), (tetrahedral, "oseen", 2), (branched, "rpy", 3), (hub_chain, "friction", 2)]


def directional(period: PeriodTwist, x: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The derivative of the mean twist along v by complex step through the forward code (exact to rounding)."""
    return period.mean_twists(x + 1j * 1e-30 * v).imag / 1e-30


@pytest.mark.parametrize(("make", "model", "harmonics"), CASES)
def test_the_gradient_is_the_complex_step_derivative_to_rounding(make, model, harmonics):
    tree = make()
    period = PeriodTwist(tree, model, harmonics, 64)
    rng = np.random.default_rng(7)
    for _ in range(3):
        x, v = 0.4 * rng.normal(size=period.size), rng.normal(size=period.size)
        mean, jacobian = period.gradient(x)
        assert np.array_equal(mean, period.mean_twists(x))  # the same forward pass
        exact = directional(period, x, v)
        assert np.max(np.abs(jacobian @ v - exact)) <= 1e-12 * np.max(np.abs(exact))  # measured 2e-15 to 2e-14


@pytest.mark.parametrize(("make", "model", "harmonics"), CASES)
def test_three_complex_steps_of_the_mobility_serve_every_arm(make, model, harmonics):
    """The free-space shortcut (pair blocks of the separation) against one complex step of the mobility per arm."""
    tree = make()
    fast, general = PeriodTwist(tree, model, harmonics, 32), PeriodTwist(tree, model, harmonics, 32)
    general.translation_invariant = False
    x = 0.4 * np.random.default_rng(1).normal(size=fast.size)
    a, b = fast.gradient(x)[1], general.gradient(x)[1]
    assert np.max(np.abs(a - b)) <= 1e-14 * np.max(np.abs(b))  # measured 4e-17 to 3e-16


@pytest.mark.parametrize(("make", "model", "harmonics"), CASES)
def test_the_gradient_matches_central_differences_at_random_points(make, model, harmonics):
    tree = make()
    period = PeriodTwist(tree, model, harmonics, 64)
    rng = np.random.default_rng(11)
    h = 1e-5
    for _ in range(3):
        x = 0.4 * rng.normal(size=period.size)
        _, jacobian = period.gradient(x)
        steps = h * np.eye(period.size)
        fd = ((period.mean_twists(x + steps) - period.mean_twists(x - steps)) / (2 * h)).T  # (6, n)
        # measured 1e-10 to 2.7e-8: the differences' own truncation error, h^2 f'''/6
        assert np.max(np.abs(jacobian - fd)) <= 6e-8 * np.max(np.abs(jacobian))


def test_weighted_gradient_chunks_and_the_power_gradient(monkeypatch):
    tree = branched()
    period = PeriodTwist(tree, "rpy", 2, 32)
    x = 0.3 * np.random.default_rng(3).normal(size=period.size)
    w = np.array([0.2, -1.0, 0.5, 0.0, 0.3, 1.0])
    mean, full = period.gradient(x)
    _, weighted = period.gradient(x, w[None, :])
    assert np.allclose(weighted[0], w @ full, rtol=0, atol=1e-14 * np.max(np.abs(full)))
    monkeypatch.setattr(balance, "CHUNK_BYTES", 4000)  # a few shapes per batch, and the connection recomputed
    small_mean, small = PeriodTwist(tree, "rpy", 2, 32).gradient(x)
    # batches change the BLAS path, so the gradient moves by rounding: measured 3.6e-15 of its largest entry
    assert np.allclose(small_mean, mean, rtol=0, atol=1e-17)
    assert np.max(np.abs(small - full)) <= 2e-14 * np.max(np.abs(full))
    monkeypatch.undo()
    stroke = from_vector(x, tree.n_arms)
    g = tree_exact_gradient(tree, stroke, steps=32, samples=64)
    assert np.array_equal(g.mean_twist, mean)
    value = tree_exact(tree, stroke, steps=32, samples=64)
    assert np.allclose(g.mean_twist, value.mean_twist, rtol=0, atol=1e-16) and g.power == pytest.approx(value.power)
    v = np.random.default_rng(5).normal(size=x.size)
    up = tree_exact(tree, from_vector(x + 1e-5 * v, tree.n_arms), steps=32, samples=64).power
    down = tree_exact(tree, from_vector(x - 1e-5 * v, tree.n_arms), steps=32, samples=64).power
    assert g.power_gradient @ v == pytest.approx((up - down) / 2e-5, rel=1e-8)


def test_a_stroke_that_closes_an_arm_has_no_twist():
    tree = tetrahedral(eps=0.5)
    period = PeriodTwist(tree, "rpy", 1, 16)
    xs = np.zeros((2, period.size))
    xs[0, 0] = 0.5  # arm 0 oscillates by 0.25 L: fine
    xs[1, 0] = 3.0  # arm 0 reaches 1 - 1.5 < 0
    t = period.mean_twists(xs)
    assert np.all(np.isfinite(t[0])) and np.all(np.isnan(t[1]))
    with pytest.raises(ValueError, match="arm length"):
        period.gradient(xs[1])


def test_cubic_maximum_is_exact_for_a_cubic_and_the_line_search_finds_scipys_maximum():
    def f(t):
        return 1.0 + 2.0 * t - 3.0 * t**2 + 0.5 * t**3

    t_star = (6.0 - np.sqrt(36.0 - 6.0 * 2.0)) / 3.0  # f' = 2 - 6 t + 1.5 t^2 = 0, the root in (0, 1)
    assert cubic_maximum(f(0.0), 2.0, [1.0, 0.5], [f(1.0), f(0.5)]) == pytest.approx(t_star, rel=1e-14)
    assert cubic_maximum(1.0, 1.0, [1.0], [2.5]) == 1.0  # still rising at 1
    tree = tetrahedral(eps=0.1)
    objective = TreeModelObjective(tree, np.array([0, 0, 0, 0, 0, 1.0]), "rpy", 2, steps=64)
    rng = np.random.default_rng(2)
    x = 0.3 * rng.normal(size=objective.period.size)
    g = objective.gradient(x)
    d = 2.0 * g / np.linalg.norm(g)  # far enough that the maximum lies inside [0, 1]
    t = objective.line_search(x, d, float(g @ d))
    ref = minimize_scalar(
        lambda s: -objective.value(x + s * d), bounds=(0, 1), method="bounded", options={"xatol": 1e-12}
    )
    assert 0.0 < t < 1.0 and t == pytest.approx(ref.x, rel=1e-6)  # the values pin t to about 1e-7 only
    assert objective.value(x + t * d) == pytest.approx(-ref.fun, rel=1e-13)


def test_the_objective_is_tree_exact_at_its_steps():
    tree = branched()
    objective = TreeModelObjective(tree, np.array([1.0, 0, 0, 0, 0, 0]), "rpy", 2)
    stroke = from_vector(0.3 * np.random.default_rng(4).normal(size=2 * tree.n_arms * 2), tree.n_arms)
    exact = tree_exact(tree, stroke, "rpy", steps=128)
    assert objective.value(to_vector(stroke)) == pytest.approx(exact.mean_twist[0] / tree.eps**2, rel=1e-13)
