"""Every kind of limit counts wherever a stroke's limits are checked: on the check grid (``check_limits``) and at the
exact peaks before a stroke is written (``peak_excess``). Each kind is exceeded alone, by an amount known by hand.
"""

from __future__ import annotations

import numpy as np
import pytest

from optstroke import Swimmer
from optstroke.app.solve import peak_excess
from optstroke.optimise.core.limits import Limits, check_limits
from optstroke.physics.stroke import FourierStroke, harmonic_stroke

PHI = 1.1  # phase difference of the equal three-sphere harmonic stroke
# its peaks |lt_a| = |dlt_a/dtau| = 1, its lowest lt_a = -1, and its power p = (2 + cos phi) / 3: the paper's
# v = (7/36) sin phi and e = (7/12)^2 sin^2 phi / (2 + cos phi) with e = rho v^2 / p, rho = 3
POWER = (2 + np.cos(PHI)) / 3


def one_exceeded(kind: str, over: float) -> Limits:
    """Limits of which only ``kind`` is exceeded, by ``over`` (relative), the others held with 5 % to spare."""
    amp, rate, power, lowest = 1.05, 1.05, POWER * 1.05, -1.05
    if kind == "amplitude":
        amp = 1 / (1 + over)
    elif kind == "rate":
        rate = 1 / (1 + over)
    elif kind == "power":
        power = POWER / (1 + over)
    else:  # the no-contact bound lt >= lowest, in units of lt
        lowest = -1 + over
    return Limits(np.full(2, amp), np.full(2, rate), power, np.full(2, lowest))


@pytest.mark.parametrize("kind", ["amplitude", "rate", "power", "contact"])
def test_each_kind_of_limit_counts_on_the_check_grid(kind):
    stroke = harmonic_stroke([PHI, 0.0])
    held = check_limits(Swimmer.equal(3), stroke, one_exceeded(kind, 0.0), 360)  # at the edge: holds, to rounding
    assert held.largest_violation <= 1e-12 and held.contact_ok
    check = check_limits(Swimmer.equal(3), stroke, one_exceeded(kind, 0.03), 360)  # the peaks fall on the grid
    assert check.largest_violation == pytest.approx(0.03, rel=1e-9)
    assert check.contact_ok is (kind != "contact")


@pytest.mark.parametrize("kind", ["amplitude", "rate", "power"])
def test_each_kind_of_limit_counts_at_the_exact_peaks_before_writing(kind):
    """A K = 2 stroke whose peaks lie between grid points: its peaks from a dense grid (numpy only)."""
    stroke = FourierStroke(np.array([[1.0, 0.1], [0.3, 0.0]]), np.array([[0.0, 0.0], [0.8, 0.1]]))
    tau = np.linspace(0, 2 * np.pi, 200_000, endpoint=False)
    k = np.arange(1, 3)
    lt = stroke.cos @ np.cos(np.outer(k, tau)) + stroke.sin @ np.sin(np.outer(k, tau))
    dlt = (stroke.sin * k) @ np.cos(np.outer(k, tau)) - (stroke.cos * k) @ np.sin(np.outer(k, tau))
    sw = Swimmer.equal(3)
    g = sw.gram_matrix  # p = <dlt^T G dlt>, the mean over the dense grid (exact for trigonometric polynomials)
    power = float(np.mean(np.einsum("it,ij,jt->t", dlt, g, dlt)))
    peaks = {"amplitude": np.abs(lt).max(axis=1), "rate": np.abs(dlt).max(axis=1)}
    spare = {"amplitude": peaks["amplitude"] * 1.05, "rate": peaks["rate"] * 1.05, "power": power * 1.05}
    spare[kind] = spare[kind] / 1.05 / (1 + 2e-5)  # exceeded by 2e-5, above the recheck's 1e-5 tolerance
    limits = Limits(spare["amplitude"], spare["rate"], spare["power"])
    assert peak_excess(sw, stroke, limits) == pytest.approx(2e-5, rel=1e-4)  # the dense grid: 1e-9 of the peaks


def test_the_amplitude_counts_the_deepest_excursion_below_zero():
    """``lt_1 = -(cos tau + cos 2 tau / 2)`` rises to 0.75 only but falls to -1.5 (at tau = 0, a grid point)."""
    stroke = FourierStroke(np.array([[-1.0, -0.5], [0.0, 0.0]]), np.array([[0.0, 0.0], [1.0, 0.0]]))
    check = check_limits(Swimmer.equal(3), stroke, Limits(np.array([1.5 / 1.03, 2.0])), 360)
    assert check.largest_violation == pytest.approx(0.03, rel=1e-9)
