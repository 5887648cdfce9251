"""Finite-amplitude models against the leading order, and quadrature against time integration."""

from __future__ import annotations

import numpy as np
import pytest
from reference import random_stroke

from optstroke import ContactError, Swimmer, harmonic_stroke
from optstroke.physics.line.exact import MODELS, exact, trajectories
from optstroke.physics.line.leading_order import leading_order

UNEQUAL = ((1.0, 2.0, 0.7, 1.3), (1.0, 1.4, 0.8))


def _ratios(model: str, eps: float, delta: float, stroke):
    sw = Swimmer(*UNEQUAL, eps, delta)
    lo = leading_order(sw, stroke)
    r = exact(sw, stroke, model)
    return r.velocity / lo.velocity, r.power / lo.power, r.efficiency / lo.efficiency


@pytest.mark.parametrize("model", MODELS)
def test_models_tend_to_leading_order_at_first_order(model):
    stroke = random_stroke(np.random.default_rng(1), 3, 2).scaled(0.3)
    errors = []
    for h in (4e-3, 2e-3, 1e-3):
        errors.append(max(abs(x - 1) for x in _ratios(model, h, h, stroke)))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    # measured 2.7e-3 (friction) and 4.2e-4 (oseen, rpy) at h = 1e-3, orders 1.002-1.005
    assert errors[-1] < (6e-3 if model == "friction" else 1e-3)
    assert np.all(np.abs(orders - 1) < 0.02), orders  # relative error O(eps) + O(delta)


def test_power_weights_each_sphere_by_its_radius():
    # unequal radii: the exact dissipation <f . x_t> -> eps^2 <x1_tau^T diag(R) x1_tau>
    stroke = random_stroke(np.random.default_rng(2), 3, 2)
    sw = Swimmer(*UNEQUAL, 1e-4, 1e-4)
    r = exact(sw, stroke, "friction")
    lo = leading_order(sw, stroke)
    assert r.power / lo.power == pytest.approx(1.0, abs=3e-5)  # measured 1.2e-5: O(eps) + O(delta) at 1e-4
    b = sw.oscillation_map
    from optstroke.physics.stroke import sample_times

    _, dlt = stroke.evaluate(sample_times(64))
    unweighted = 1e-8 * np.mean(np.sum((b @ dlt) ** 2, axis=0))
    assert abs(r.power / unweighted - 1) > 0.01  # the unweighted B^T B form misses by about 2 %


def test_friction_and_oseen_differ_by_relative_order_delta():
    stroke = harmonic_stroke([np.pi / 2, 0.0, 0.0])
    diffs = []
    for delta in (0.02, 0.01, 0.005):
        sw = Swimmer(*UNEQUAL, 1e-3, delta)
        vf, vo = exact(sw, stroke, "friction").velocity, exact(sw, stroke, "oseen").velocity
        diffs.append(abs(vf - vo) / abs(vo))
    ratios = np.array(diffs[:-1]) / np.array(diffs[1:])
    np.testing.assert_allclose(ratios, 2.0, rtol=0.1)


def test_rpy_tends_to_oseen_as_radii_shrink():
    stroke = random_stroke(np.random.default_rng(4), 3, 2).scaled(0.5)
    gaps = []
    for delta in (0.2, 0.1, 0.05):
        sw = Swimmer(*UNEQUAL, 0.1, delta)
        vr, vo = exact(sw, stroke, "rpy").velocity, exact(sw, stroke, "oseen").velocity
        gaps.append(abs(vr - vo) / abs(vo))
    orders = np.log2(np.array(gaps[:-1]) / np.array(gaps[1:]))
    assert np.all(orders > 1.8), orders  # the RPY correction is relative O(delta^2)
    assert gaps[2] < 2e-2


@pytest.mark.parametrize("model", MODELS)
def test_quadrature_equals_net_displacement_by_time_integration(model):
    stroke = random_stroke(np.random.default_rng(5), 3, 2).scaled(0.4)
    sw = Swimmer(*UNEQUAL, 0.2, 0.2)
    _tau, x = trajectories(sw, stroke, periods=1.0, model=model, points=50)
    v = exact(sw, stroke, model).velocity
    assert x[0, -1] / (2 * np.pi) == pytest.approx(v, rel=1e-8)


def test_contact_is_refused_naming_arm():
    sw = Swimmer.equal(3, eps=0.9, delta=0.3)
    with pytest.raises(ContactError, match="arm 1"):
        exact(sw, harmonic_stroke([0.0, 1.0]))


@pytest.mark.parametrize("model", MODELS)
def test_batched_parameters_equal_one_by_one(model):
    from optstroke.physics.line.exact import mean_velocity_and_power

    stroke = random_stroke(np.random.default_rng(9), 3, 2).scaled(0.4)
    eps = np.array([0.01, 0.1, 0.2])
    delta = np.array([0.3, 0.05, 0.2])
    v, p = mean_velocity_and_power(Swimmer(*UNEQUAL), stroke, eps, delta, model)
    for g in range(3):
        r = exact(Swimmer(*UNEQUAL, eps[g], delta[g]), stroke, model)
        assert v[g] == pytest.approx(r.velocity, rel=1e-12)
        assert p[g] == pytest.approx(r.power, rel=1e-12)
