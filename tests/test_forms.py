"""The leading-order optimisers read only forms: the line swimmer's forms given as a StrokeForms give the same
optima (velocity by the sequential LP, efficiency, least power), and arbitrary forms plug in without the line."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optstroke import Swimmer
from optstroke.optimise.core.limits import Limits
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.dispatch import optimise
from optstroke.optimise.leading.eigen import velocity_per_power_bound
from optstroke.physics.forms import StrokeForms
from optstroke.physics.line.leading_order import power_coefficient, velocity_coefficient

RATE = 4 / math.pi


@pytest.fixture(scope="module")
def line():
    sw = Swimmer((1.0, 0.7, 1.3, 1.0), (1.0, 1.2, 0.8), eps=0.2, delta=0.1)
    return sw, StrokeForms.of(sw, "line")


def test_forms_of_the_line_reproduce_its_coefficients_and_limits(line):
    sw, forms = line
    assert forms.n_arms == sw.n_arms and forms.rho == sw.rho
    assert np.array_equal(forms.coupling_matrix, sw.coupling_matrix)
    a, b = Limits.for_swimmer(sw, (1.0,) * 3, (RATE,) * 3), Limits.for_swimmer(forms, (1.0,) * 3, (RATE,) * 3)
    assert a.lowest is not None and b.lowest is not None
    np.testing.assert_allclose(b.lowest, a.lowest, rtol=1e-12)


@pytest.mark.parametrize(
    "kw",
    [
        {"objective": "velocity", "harmonics": 2, "rate": (RATE,) * 3},
        {"objective": "efficiency", "harmonics": 1},
        {"objective": "velocity", "harmonics": 1, "power": 0.5, "method": "ipopt"},
    ],
    ids=["velocity-slp", "efficiency", "power-budget"],
)
def test_line_and_its_forms_give_one_optimum(line, kw):
    sw, forms = line
    settings = OptimiseSettings(amplitude=(1.0,) * 3, starts=3, **kw)
    a, b = optimise(sw, settings, workers=1), optimise(forms, settings, workers=1)
    assert a.status.success and b.status.success
    assert b.value == pytest.approx(a.value, rel=1e-9)
    assert b.value > 0


def test_synthetic_forms_reach_the_eigen_bound_under_a_power_budget():
    rng = np.random.default_rng(3)
    m = 4
    w = np.triu(rng.normal(size=(m, m)), 1)
    h = rng.normal(size=(m, m))
    forms = StrokeForms(w, h @ h.T + m * np.eye(m), 3.0)
    bound = velocity_per_power_bound(forms).velocity_per_power
    settings = OptimiseSettings(amplitude=(100.0,) * m, power=2.0, harmonics=1, starts=3, method="ipopt")
    r = optimise(forms, settings, workers=1)
    assert r.status.success
    assert r.value == pytest.approx(2.0 * bound, rel=1e-6)
    assert float(velocity_coefficient(forms, r.stroke)) == pytest.approx(r.value, rel=1e-12)
    assert float(power_coefficient(forms, r.stroke)) == pytest.approx(2.0, rel=1e-6)
