"""The exact peak search behind the limits at every time (issue 17): against brute force on a dense grid."""

from __future__ import annotations

import numpy as np
import pytest

from optstroke.optimise.core.limits import newton_extrema, peak_values
from optstroke.physics.stroke import FourierStroke, grid_trig, sample_times

DENSE = 2**17  # grid spacing h = 2 pi / DENSE: a grid maximum is within (h K)^2 / 8 (6e-8 at K = 15) of the peak


def _dense_peaks(stroke: FourierStroke) -> tuple[np.ndarray, np.ndarray]:
    lt_peak = np.zeros(stroke.cos.shape[0])
    dlt_peak = np.zeros(stroke.cos.shape[0])
    for chunk in np.array_split(sample_times(DENSE), 16):
        lt, dlt = stroke.evaluate(chunk)
        lt_peak = np.maximum(lt_peak, np.abs(lt).max(axis=1))
        dlt_peak = np.maximum(dlt_peak, np.abs(dlt).max(axis=1))
    return lt_peak, dlt_peak


def _square_wave(harmonics: int, arms: int) -> FourierStroke:
    """Truncated square waves (flat tops: many grid points near the maximum), shifted per arm."""
    k = np.arange(1, harmonics + 1)
    b = np.where(k % 2 == 1, 4 / (np.pi * k), 0.0)
    shift = np.linspace(0.0, 1.0, arms)[:, None] * k
    return FourierStroke(-b * np.sin(shift), b * np.cos(shift))


@pytest.mark.parametrize("case", range(6))
def test_peak_values_reach_the_dense_grid_maximum_and_no_more(case):
    rng = np.random.default_rng(case)
    harmonics = [1, 3, 7, 15, 15, 32][case]
    if case == 4:
        stroke = _square_wave(harmonics, 3)
    else:
        stroke = FourierStroke(rng.normal(size=(3, harmonics)), rng.normal(size=(3, harmonics)))
    found = peak_values(stroke)
    dense = _dense_peaks(stroke)
    slack = (2 * np.pi / DENSE * harmonics) ** 2 / 8  # the dense grid's own shortfall, relative
    for ours, grid in zip(found, dense, strict=True):
        assert np.all(ours >= grid * (1 - 1e-14))  # a peak is at least every grid value near it
        assert np.all(ours <= grid * (1 + slack) + 1e-14)  # and not above the function's maximum


def test_newton_extrema_lands_on_the_stationary_points_to_rounding():
    rng = np.random.default_rng(7)
    harmonics = 9
    k = np.arange(1.0, harmonics + 1)
    a, b = rng.normal(size=(2, harmonics)), rng.normal(size=(2, harmonics))
    c, s = grid_trig(harmonics, 16 * harmonics)
    f = c.T @ a.T + s.T @ b.T
    j, arm = np.nonzero((f >= np.roll(f, 1, axis=0)) & (f >= np.roll(f, -1, axis=0)))  # every discrete maximum
    tau = sample_times(16 * harmonics)
    t, value = newton_extrema(tau[j], a[arm] - 1j * b[arm], k, np.pi / (16 * harmonics))
    phase = np.outer(t, k)
    slope = np.sum((-np.sin(phase) * a[arm] + np.cos(phase) * b[arm]) * k, axis=1)
    exact = np.sum(np.cos(phase) * a[arm] + np.sin(phase) * b[arm], axis=1)
    assert np.max(np.abs(slope)) <= 1e-12 * np.abs(a).sum()
    assert value == pytest.approx(exact, abs=1e-14)
    assert np.all(value >= f[j, arm] - 1e-15)  # each maximum is at least its grid point
