"""Stroke limits: amplitude, actuator rate, power budget and no-contact, on a collocation grid.

The limits are linear in the Fourier coefficients (amplitude, rate, no-contact) or a
convex quadratic (power). They are imposed on ``M`` collocation points and checked on a
grid ten times finer; a stroke that overshoots between points is scaled down until it
holds everywhere on the fine grid (all limits are satisfied by any smaller multiple).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from optstroke.physics.forms import Forms
from optstroke.physics.fourier_basis import grid_arm_basis, grid_trig, sample_times
from optstroke.physics.line.leading_order import power_coefficient
from optstroke.physics.stroke import FourierStroke


@dataclass(frozen=True)
class Limits:
    """Limits on a stroke of an (N-1)-arm swimmer.

    Attributes
    ----------
    amplitude
        ``|lt_alpha(tau)| <= amplitude[alpha]``.
    rate
        ``|d lt_alpha/d tau| <= rate[alpha]``, or None.
    power
        ``p <= power``, or None.
    lowest
        ``lt_alpha(tau) >= lowest[alpha]`` so that neighbouring spheres never touch
        (``L_alpha + eps lt_alpha > a_alpha + a_{alpha+1}``), or None.
    """

    amplitude: np.ndarray
    rate: np.ndarray | None = None
    power: float | None = None
    lowest: np.ndarray | None = None

    @classmethod
    def for_swimmer(
        cls,
        swimmer: Forms,
        amplitude: tuple[float, ...],
        rate: tuple[float, ...] | None = None,
        power: float | None = None,
        contact_margin: float = 1e-3,
    ) -> Limits:
        """Limits of a swimmer, with the no-contact bound when eps and delta are known."""
        lowest = swimmer.contact_lowest(contact_margin)
        return cls(
            np.asarray(amplitude, float),
            None if rate is None else np.asarray(rate, float),
            power,
            lowest,
        )

    def amplitude_interval(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds on ``lt_alpha``, each (N-1,)."""
        low = -self.amplitude
        if self.lowest is not None:
            low = np.maximum(low, self.lowest)
        return low, self.amplitude.copy()

    def to_dict(self) -> dict[str, object]:
        """Plain-data form."""
        return {
            "amplitude": self.amplitude.tolist(),
            "rate": None if self.rate is None else self.rate.tolist(),
            "power": self.power,
            "no_contact_lowest_lt": None if self.lowest is None else self.lowest.tolist(),
        }


def linear_constraints(limits: Limits, harmonics: int, points: int) -> tuple[sp.csc_matrix, np.ndarray, np.ndarray]:
    """Sparse rows ``lb <= A x <= ub`` for amplitude, no-contact and rate limits (block per arm)."""
    e, d = grid_arm_basis(harmonics, points)
    low, high = limits.amplitude_interval()
    blocks, lbs, ubs = [], [], []
    for alpha in range(limits.amplitude.size):
        rows = [e]
        lb = [np.full(points, low[alpha])]
        ub = [np.full(points, high[alpha])]
        if limits.rate is not None:
            rows.append(d)
            lb.append(np.full(points, -limits.rate[alpha]))
            ub.append(np.full(points, limits.rate[alpha]))
        blocks.append(np.vstack(rows))
        lbs.append(np.concatenate(lb))
        ubs.append(np.concatenate(ub))
    return sp.block_diag(blocks, format="csc"), np.concatenate(lbs), np.concatenate(ubs)


@dataclass(frozen=True)
class LimitCheck:
    """Limits evaluated on a fine grid.

    Attributes
    ----------
    points
        Fine-grid size.
    amplitude_ratio, rate_ratio, power_ratio
        Largest ``|lt|/amplitude``, ``|dlt|/rate`` and ``p/power`` (None when unlimited).
    contact_ok
        True when no two neighbouring spheres touch on the fine grid.
    largest_violation
        Largest relative excess over any limit (0 when all hold).
    """

    points: int
    amplitude_ratio: float
    rate_ratio: float | None
    power_ratio: float | None
    contact_ok: bool
    largest_violation: float

    def to_dict(self) -> dict[str, object]:
        """Plain-data form."""
        return dict(self.__dict__)


def check_limits(swimmer: Forms, stroke: FourierStroke, limits: Limits, points: int) -> LimitCheck:
    """Evaluate every limit of ``stroke`` on ``points`` equally spaced times."""
    lt, dlt = stroke.evaluate_on_grid(points)
    amp = float(np.max(np.abs(lt) / limits.amplitude[:, None]))
    rate = None if limits.rate is None else float(np.max(np.abs(dlt) / limits.rate[:, None]))
    power = None
    if limits.power is not None:
        power = float(power_coefficient(swimmer, stroke)) / limits.power
    contact_ok = True
    excess = [amp - 1.0]
    if limits.lowest is not None:
        below = np.max(limits.lowest[:, None] - lt)
        contact_ok = bool(below <= 0.0)
        excess.append(float(below))
    if rate is not None:
        excess.append(rate - 1.0)
    if power is not None:
        excess.append(power - 1.0)
    return LimitCheck(points, amp, rate, power, contact_ok, max(0.0, *excess))


def feasible_scale(swimmer: Forms, stroke: FourierStroke, limits: Limits, points: int) -> float:
    """Largest factor ``0 <= s <= 1`` such that ``s * stroke`` satisfies all limits on the fine grid.

    Returns 0 when the no-contact bound excludes every zero-mean stroke (spheres within the
    contact margin at rest).
    """
    lt, dlt = stroke.evaluate_on_grid(points)
    scale = 1.0
    scale = min(scale, 1.0 / max(float(np.max(np.abs(lt) / limits.amplitude[:, None])), 1e-300))
    if limits.rate is not None:
        scale = min(scale, 1.0 / max(float(np.max(np.abs(dlt) / limits.rate[:, None])), 1e-300))
    if limits.power is not None:
        p = float(power_coefficient(swimmer, stroke))
        if p > limits.power:
            scale = min(scale, float(np.sqrt(limits.power / p)))
    if limits.lowest is not None:
        if np.any(limits.lowest >= 0):
            return 0.0  # no zero-mean stroke keeps these spheres apart: nothing but rest is near feasible
        # lowest < 0: s * lt >= lowest wherever lt < 0
        neg = lt < 0
        if np.any(neg):
            ratio = np.where(neg, (limits.lowest[:, None]) / np.where(neg, lt, -1.0), np.inf)
            scale = min(scale, float(np.min(ratio)))
    return max(0.0, scale)


def peak_values(stroke: FourierStroke, points: int = 4096) -> tuple[np.ndarray, np.ndarray]:
    """Largest ``|lt_alpha|`` and ``|d lt_alpha/d tau|`` over all times, per arm (N-1,), to rounding.

    Every discrete local maximum of ``|f|`` on ``points`` times that comes within 1e-3 of its arm's grid
    maximum is refined by Newton steps on the derivative, so the peaks between grid points count too.
    """
    k = np.arange(1, stroke.harmonics + 1, dtype=float)
    tau = sample_times(points)
    c, s = grid_trig(stroke.harmonics, points)
    out = []
    for order in (0, 1):  # lt, then dlt: the coefficients of the derivative are (k b, -k a)
        a, b = (stroke.cos, stroke.sin) if order == 0 else (stroke.sin * k, -stroke.cos * k)
        values = np.abs(c.T @ a.T + s.T @ b.T)  # (points, N-1)
        peaks = np.max(values, axis=0)
        top = (values >= np.roll(values, 1, axis=0)) & (values >= np.roll(values, -1, axis=0))
        j, arm = np.nonzero(top & (values >= peaks[None, :] * (1 - 1e-3)))
        refined = np.abs(newton_extrema(tau[j], a[arm] - 1j * b[arm], k, np.pi / points)[1])
        np.maximum.at(peaks, arm, refined)
        out.append(peaks)
    return out[0], out[1]


def newton_extrema(
    t: np.ndarray, coefficients: np.ndarray, k: np.ndarray, step: float
) -> tuple[np.ndarray, np.ndarray]:
    """Newton steps on ``f' = 0`` from the times ``t``: the nearby extrema of ``f_i = Re sum_k c_ik e^{i k t}``.

    ``coefficients`` is (n, K) complex, ``c = a - i b`` for ``f = sum a cos + b sin``; each step is kept
    within ``step``, at most 8 steps, fewer once no step changes a value by more than 1e-16 of its
    function's size (``sum_k |c_ik|``; near an extremum a step ``s`` changes the value by about ``f' s / 2``).
    Returns the times and values.
    """
    t = np.asarray(t, float).copy()
    if t.size == 0:
        return t, np.zeros(0)
    ik, k2 = 1j * k, -(k**2)
    size = np.sum(np.abs(coefficients), axis=1)
    for _ in range(8):
        w = coefficients * np.exp(1j * np.outer(t, k))
        d1, d2 = (w @ ik).real, (w @ k2).real
        move = np.where(np.abs(d2) > 1e-300, d1 / np.where(np.abs(d2) > 1e-300, d2, 1.0), 0.0)
        move = np.clip(move, -step, step)
        t -= move
        if np.all(np.abs(d1 * move) <= 1e-16 * size):
            break
    return t, np.sum(coefficients * np.exp(1j * np.outer(t, k)), axis=1).real


def continuous_scale(stroke: FourierStroke, limits: Limits) -> float:
    """Largest ``s <= 1`` with ``|s lt| <= amplitude`` and ``|s dlt| <= rate`` at every time, not only on a grid.

    The no-contact and power limits are handled by :func:`feasible_scale` (any smaller multiple keeps them).
    """
    lt_peak, dlt_peak = peak_values(stroke)
    scale = float(np.min(limits.amplitude / np.maximum(lt_peak, 1e-300)))
    if limits.rate is not None:
        scale = min(scale, float(np.min(limits.rate / np.maximum(dlt_peak, 1e-300))))
    return min(1.0, scale)


def lobe_extrema(
    coefficients: np.ndarray, order: int, low: np.ndarray, high: np.ndarray, points: int | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact local maxima and minima of ``lt_alpha`` (``order`` 0) or ``d lt_alpha/d tau`` (1) near a bound.

    ``coefficients`` is (arms, 2K), each row ``[a_1..a_K, b_1..b_K]``. Every discrete local maximum on a
    grid of ``points`` times (default 16 K) that comes within the Bernstein margin ``(h K)^2 / 8 max|f|``
    of ``high``, and every discrete local minimum within it of ``low``, is refined by Newton steps on
    ``f' = 0``: one point per lobe, found to rounding. Returns the arm, time and value of each.
    """
    c = np.atleast_2d(np.asarray(coefficients, float))
    harmonics = c.shape[1] // 2
    k = np.arange(1, harmonics + 1, dtype=float)
    a, b = c[:, :harmonics], c[:, harmonics:]
    if order == 1:  # the derivative's coefficients: (k b, -k a)
        a, b = b * k, -a * k
    points = points or max(16 * harmonics, 32)
    tau = sample_times(points)
    cos_grid, sin_grid = grid_trig(harmonics, points)
    f = cos_grid.T @ a.T + sin_grid.T @ b.T  # (points, arms)
    size = np.max(np.abs(f), axis=0)
    margin = (2 * np.pi / points * harmonics) ** 2 / 8 * size
    before, after = np.roll(f, 1, axis=0), np.roll(f, -1, axis=0)
    peak = (f >= before) & (f >= after) & (f >= high[None, :] - margin[None, :])
    dip = (f <= before) & (f <= after) & (f <= low[None, :] + margin[None, :])
    j, arm = np.nonzero(peak | dip)
    if arm.size == 0:
        return arm, np.zeros(0), np.zeros(0)
    t, value = newton_extrema(tau[j], a[arm] - 1j * b[arm], k, np.pi / points)  # within half a grid spacing
    grid = f[j, arm]
    worse = np.abs(value) < np.abs(grid)  # Newton went astray: keep the grid point
    t, value = np.where(worse, tau[j], t) % (2 * np.pi), np.where(worse, grid, value)
    order_ = np.lexsort((t, arm))  # one point per lobe: grid neighbours that reached the same peak count once
    arm, t, value = arm[order_], t[order_], value[order_]
    keep = np.ones(arm.size, bool)
    keep[1:] = (arm[1:] != arm[:-1]) | (np.diff(t) > 1e-9)
    return arm[keep], t[keep], value[keep]
