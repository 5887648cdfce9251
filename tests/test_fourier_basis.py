"""The one Fourier basis (optstroke.physics.fourier_basis) against the formulas written out here."""

from __future__ import annotations

import numpy as np
import pytest

from optstroke.physics import fourier_basis as fb
from optstroke.physics.stroke import FourierStroke


@pytest.mark.parametrize("harmonics", [1, 3, 7, 64])
def test_arm_rows_are_the_cosines_and_sines_in_c_order(harmonics):
    tau = np.concatenate([fb.sample_times(97), np.random.default_rng(0).uniform(-10, 10, 31)])
    k = np.arange(1, harmonics + 1)
    e, d = fb.arm_basis(harmonics, tau)
    phase = np.outer(tau, k)
    assert np.array_equal(e, np.hstack([np.cos(phase), np.sin(phase)]))
    assert np.array_equal(d, np.hstack([-np.sin(phase) * k, np.cos(phase) * k]))
    # the layout too: an F-ordered copy of the same numbers gave BLAS products another rounding (least power moved
    # by 1e-15)
    assert e.flags["C_CONTIGUOUS"] and d.flags["C_CONTIGUOUS"]
    ge, gd = fb.grid_arm_basis(harmonics, 97)
    assert np.array_equal(ge, e[:97]) and np.array_equal(gd, d[:97]) and ge.flags["C_CONTIGUOUS"]
    assert fb.grid_arm_basis(harmonics, 97)[0] is ge and not ge.flags["WRITEABLE"]
    c, s = fb.grid_trig(harmonics, 97)
    assert np.array_equal(c.T, ge[:, :harmonics]) and np.array_equal(s.T, ge[:, harmonics:])
    assert not c.flags["WRITEABLE"]


def test_derivative_rows_of_every_order():
    k, tau = 5, np.random.default_rng(1).uniform(0, 2 * np.pi, 40)
    e, d = fb.arm_basis(k, tau)
    assert np.max(np.abs(fb.derivative_rows(k, tau, 0) - e)) < 1e-14
    assert np.max(np.abs(fb.derivative_rows(k, tau, 1) - d)) < 1e-13
    h = 1e-4
    for n in range(1, 5):  # each order is the central difference of the one below
        fd = (fb.derivative_rows(k, tau + h, n - 1) - fb.derivative_rows(k, tau - h, n - 1)) / (2 * h)
        assert np.max(np.abs(fb.derivative_rows(k, tau, n) - fd)) < 1e-7 * k ** (n + 2)
    mixed = fb.derivative_rows(k, tau, np.arange(40) % 4)  # one order per time
    for n in range(4):
        assert np.array_equal(mixed[n::4], fb.derivative_rows(k, tau[n::4], n))


def test_combine_is_the_stroke_and_its_rate():
    rng = np.random.default_rng(2)
    stroke = FourierStroke(rng.normal(size=(3, 4)), rng.normal(size=(3, 4)))
    tau = fb.sample_times(50)
    lt, dlt = fb.combine(stroke.cos, stroke.sin, *fb.trig(4, tau))
    e, d = fb.arm_basis(4, tau)
    x = np.concatenate([stroke.cos, stroke.sin], axis=1)  # arm by arm [a_1..a_K, b_1..b_K]
    assert np.allclose(lt, x @ e.T, rtol=0, atol=1e-14) and np.allclose(dlt, x @ d.T, rtol=0, atol=1e-13)
    assert np.array_equal(stroke.evaluate(tau)[0], lt) and np.array_equal(stroke.evaluate_on_grid(50)[1], dlt)
