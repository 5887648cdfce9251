"""Leading-order theory: closed forms of the paper, and independent routes to each quantity."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reference import (
    closed_form_n3,
    closed_form_n4,
    closed_form_n5,
    golestanian_ajdari_velocity,
    random_stroke,
    random_swimmer,
)

from optstroke import FourierStroke, Swimmer, harmonic_stroke
from optstroke.physics.line.leading_order import (
    correlation_matrix,
    efficiency_coefficient,
    from_vector,
    harmonic_coefficients,
    power_coefficient,
    power_coefficient_sampled,
    power_form,
    to_vector,
    velocity_coefficient,
    velocity_coefficient_matrix,
    velocity_coefficient_triplet,
    velocity_form,
)
from optstroke.physics.stroke import phases_from_differences, sample_times

RTOL = 1e-12


def _grid(dim: int, n: int = 13) -> np.ndarray:
    axes = np.meshgrid(*[np.linspace(0.0, 2 * np.pi, n)] * dim, indexing="ij")
    return np.stack([a.ravel() for a in axes], axis=-1)


@pytest.mark.parametrize(("n", "closed_form"), [(3, closed_form_n3), (4, closed_form_n4), (5, closed_form_n5)])
def test_paper_closed_forms_at_many_phases(n, closed_form):
    diffs = _grid(n - 2, 13 if n < 5 else 9)
    swimmer = Swimmer.equal(n)
    stroke = harmonic_stroke(phases_from_differences(diffs))
    v_ref, e_ref = closed_form(*diffs.T)
    np.testing.assert_allclose(velocity_coefficient(swimmer, stroke), v_ref, rtol=0, atol=1e-13)
    np.testing.assert_allclose(efficiency_coefficient(swimmer, stroke), e_ref, rtol=0, atol=1e-13)


def test_three_sphere_power_closed_form():
    phi = np.linspace(0, 2 * np.pi, 50)
    p = power_coefficient(Swimmer.equal(3), harmonic_stroke(phases_from_differences(phi[:, None])))
    np.testing.assert_allclose(p, (2 + np.cos(phi)) / 3, rtol=RTOL)


@pytest.mark.parametrize("n", range(3, 13))
def test_triplet_matrix_and_coupling_agree_for_unequal_swimmers(n):
    rng = np.random.default_rng(100 + n)
    swimmer = random_swimmer(rng, n)
    stroke = random_stroke(rng, n - 1, int(rng.integers(1, 7)), batch=(4,))
    v_w = velocity_coefficient(swimmer, stroke)
    v_t = velocity_coefficient_triplet(swimmer, stroke)
    v_m = velocity_coefficient_matrix(swimmer, stroke)
    scale = np.abs(v_t).max()
    assert scale > 1e-3
    np.testing.assert_allclose(v_w, v_t, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(v_m, v_t, rtol=0, atol=1e-12 * scale)


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(3, 8),
    k=st.integers(1, 5),
    seed=st.integers(0, 2**31 - 1),
)
def test_triplet_against_matrix_property(n, k, seed):
    rng = np.random.default_rng(seed)
    swimmer = random_swimmer(rng, n)
    stroke = random_stroke(rng, n - 1, k)
    v_t = velocity_coefficient_triplet(swimmer, stroke)
    v_m = velocity_coefficient_matrix(swimmer, stroke, samples=2 * k + 1 + int(rng.integers(0, 5)))
    assert abs(v_t - v_m) <= 1e-11 * (1 + abs(v_t))


def test_golestanian_ajdari_three_sphere_formula():
    rng = np.random.default_rng(7)
    for _ in range(20):
        radii_dim = rng.uniform(0.1, 3.0, 3)  # dimensional radii a_i
        arms_dim = rng.uniform(5.0, 20.0, 2)  # dimensional mean arms L_1, L_2
        lam = 0.3  # dimensional amplitude scale
        omega = 2.7
        stroke = random_stroke(rng, 2, 3)
        # dimensional <u1 du2/dt> = lam^2 omega <lt1 dlt2/dtau>
        corr = lam**2 * omega * correlation_matrix(stroke)[0, 1]
        v_ga = golestanian_ajdari_velocity(radii_dim, arms_dim, corr)
        r_mean, l_mean = radii_dim.mean(), arms_dim.mean()
        eps, delta = lam / l_mean, 1.5 * r_mean / l_mean
        swimmer = Swimmer(tuple(radii_dim / r_mean), tuple(arms_dim / l_mean))
        v_ours = eps**2 * delta * velocity_coefficient(swimmer, stroke) * omega * l_mean
        assert v_ours == pytest.approx(v_ga, rel=1e-12)


@pytest.mark.parametrize("k", [1, 3, 8])
def test_sampled_averages_equal_closed_form(k):
    rng = np.random.default_rng(k)
    swimmer = random_swimmer(rng, 5)
    stroke = random_stroke(rng, 4, k)
    m = 2 * k + 1
    lt, dlt = stroke.evaluate(sample_times(m))
    sampled = lt @ dlt.T / m
    np.testing.assert_allclose(sampled, correlation_matrix(stroke), atol=1e-12)
    assert power_coefficient_sampled(swimmer, stroke, m) == pytest.approx(power_coefficient(swimmer, stroke), rel=1e-12)
    # and the bound is sharp: 2K points alias the top harmonic
    top = np.zeros((4, k))
    top[3, k - 1] = 1.0
    lt2, _ = FourierStroke(top, np.zeros((4, k))).evaluate(sample_times(2 * k))
    assert np.mean(lt2[3] ** 2) == pytest.approx(1.0)  # exact average is 1/2


def test_stroke_derivative_matches_finite_difference():
    rng = np.random.default_rng(3)
    stroke = random_stroke(rng, 3, 5)
    tau = np.linspace(0, 6, 40)
    h = 1e-6
    _, dlt = stroke.evaluate(tau)
    fd = (stroke.evaluate(tau + h)[0] - stroke.evaluate(tau - h)[0]) / (2 * h)
    np.testing.assert_allclose(dlt, fd, atol=1e-7)


def test_harmonic_stroke_matches_cosine():
    tau = np.linspace(0, 2 * np.pi, 17)
    lt, _ = harmonic_stroke([0.3, -1.2], [0.5, 2.0]).evaluate(tau)
    np.testing.assert_allclose(lt[0], 0.5 * np.cos(tau + 0.3), atol=1e-14)
    np.testing.assert_allclose(lt[1], 2.0 * np.cos(tau - 1.2), atol=1e-14)


def test_constraint_inverse_matches_paper_matrix_without_sign_factor():
    rng = np.random.default_rng(5)
    for n in (3, 4, 5, 6):
        swimmer = random_swimmer(rng, n)
        r = swimmer.radius_array
        rho_k = np.cumsum(r)
        rho = rho_k[-1]
        i = np.arange(n)[:, None]
        alpha = np.arange(n - 1)[None, :]
        closed = np.where(alpha >= i, rho_k[:-1] - rho, rho_k[:-1])  # eq. (M-1), first N-1 columns
        full = np.hstack([closed, np.ones((n, 1))]) / rho
        np.testing.assert_allclose(np.linalg.inv(swimmer.constraint_matrix), full, atol=1e-13)


def test_quadratic_forms_and_vector_layout():
    rng = np.random.default_rng(11)
    swimmer = random_swimmer(rng, 6)
    stroke = random_stroke(rng, 5, 4, batch=(7,))
    x = to_vector(stroke)
    back = from_vector(x, 5)
    np.testing.assert_array_equal(back.cos, stroke.cos)
    qv, qp = velocity_form(swimmer, 4), power_form(swimmer, 4)
    np.testing.assert_allclose(np.einsum("si,ij,sj->s", x, qv, x), velocity_coefficient(swimmer, stroke), atol=1e-12)
    np.testing.assert_allclose(np.einsum("si,ij,sj->s", x, qp, x), power_coefficient(swimmer, stroke), rtol=1e-12)
    assert np.linalg.eigvalsh(qp).min() > 0


def test_harmonic_fast_path_matches_general():
    rng = np.random.default_rng(13)
    swimmer = random_swimmer(rng, 7)
    phases = rng.uniform(0, 2 * np.pi, (50, 6))
    amps = rng.uniform(0.2, 1.5, 6)
    v, p = harmonic_coefficients(swimmer, phases, amps)
    stroke = harmonic_stroke(phases, amps)
    np.testing.assert_allclose(v, velocity_coefficient_triplet(swimmer, stroke), atol=1e-12)
    np.testing.assert_allclose(p, power_coefficient_sampled(swimmer, stroke), rtol=1e-12)


def test_batch_equals_one_by_one():
    rng = np.random.default_rng(17)
    swimmer = random_swimmer(rng, 5)
    stroke = random_stroke(rng, 4, 3, batch=(3, 2))
    v = velocity_coefficient(swimmer, stroke)
    e = efficiency_coefficient(swimmer, stroke)
    assert v.shape == (3, 2)
    for idx in np.ndindex(3, 2):
        assert v[idx] == pytest.approx(float(velocity_coefficient_triplet(swimmer, stroke[idx])), rel=1e-12)
        one = stroke[idx]
        expected = swimmer.rho * velocity_coefficient(swimmer, one) ** 2 / power_coefficient(swimmer, one)
        assert e[idx] == pytest.approx(float(expected), rel=1e-12)


def test_sign_convention_positive_towards_last_sphere():
    # arm 1 leads arm 2 by a quarter period: the swimmer moves towards sphere N (positive x)
    swimmer = Swimmer.equal(3)
    assert velocity_coefficient(swimmer, harmonic_stroke([np.pi / 2, 0.0])) > 0
    assert velocity_coefficient(swimmer, harmonic_stroke([0.0, np.pi / 2])) < 0
