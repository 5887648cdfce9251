"""The three-sphere swimmer's supremum over all periodic strokes (every K), in closed form.

Velocity under amplitude and rate limits, efficiency under amplitude limits, velocity under a
power budget; the derivation is in docs/three-sphere-limits.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from optstroke.errors import ProblemError
from optstroke.physics.line.plane_loops import best_loops, cheeger_curve, cheeger_radius, plan_curve
from optstroke.physics.line.swimmer import Swimmer

#: Samples of the optimal loop kept in :attr:`Supremum.curve` (one period, equally spaced times).
CURVE_SAMPLES = 720


@dataclass(frozen=True)
class Supremum:
    """The supremum of an objective over all periodic strokes of a three-sphere swimmer.

    Attributes
    ----------
    objective
        ``velocity`` or ``efficiency``.
    value
        The supremum of ``v`` or ``e`` over strokes of any K that meet the limits at every time; None
        when it is infinite (velocity under amplitude limits alone).
    exact
        True when ``value`` is the supremum itself (approached by K-harmonic strokes as K grows, never
        exceeded); False when it is only an upper bound (see ``note``).
    limited_by
        ``rate``, ``power``, ``amplitude`` or ``nothing`` (unbounded).
    loop
        Words for the optimal loop in the shape plane ``(lt_1, lt_2)``.
    loops
        How many times the optimal curve runs round per period (0 if unbounded).
    curve
        ``(lt_1, lt_2)`` of the optimal loop on :data:`CURVE_SAMPLES` equal times of one period, shape (2, M),
        or None.
    note
        Why ``exact`` is False, or why the value is infinite; empty otherwise.
    details
        Numbers of the construction (box in time units, loop radius, Cheeger radius, ...).
    summary
        A few words for the loop, for consoles and legends.
    """

    objective: str
    value: float | None
    exact: bool
    limited_by: str
    loop: str
    loops: int
    curve: np.ndarray | None = field(default=None, repr=False)
    note: str = ""
    details: dict[str, Any] = field(default_factory=dict)
    summary: str = ""

    def ratio(self, value: float) -> float | None:
        """``value / supremum``, or None when the supremum is infinite or zero."""
        return None if not self.value else float(value) / self.value

    def to_dict(self, reported: float | None = None) -> dict[str, Any]:
        """The ``supremum`` block of result.json; with ``reported``, also its ratio to the supremum."""
        out: dict[str, Any] = {
            "objective": self.objective,
            "value": self.value,
            "exact": self.exact,
            "limited_by": self.limited_by,
            "loop": self.loop,
            "summary": self.summary or self.loop,
            "loops": self.loops,
            "holds_for": "every periodic stroke (any number of harmonics) meeting the limits at every time",
            "derivation": "docs/three-sphere-limits.md",
        }
        if self.note:
            out["note"] = self.note
        out["details"] = dict(self.details)
        if reported is not None:
            out["reported"] = float(reported)
            out["ratio"] = self.ratio(reported)
        return out


def _check_three(swimmer: Swimmer) -> None:
    if swimmer.n_spheres != 3:
        raise ProblemError("swimmer.radii", f"the closed-form supremum is for N = 3 spheres, got {swimmer.n_spheres}")


def half_widths(amplitude: np.ndarray, lowest: np.ndarray | None) -> tuple[np.ndarray, bool]:
    """Half-widths of the box ``max(-A, lowest) <= lt <= A``, and whether it is centred at 0."""
    amp = np.asarray(amplitude, dtype=float)
    low = -amp if lowest is None else np.maximum(-amp, np.asarray(lowest, dtype=float))
    return (amp - low) / 2.0, bool(np.all(low <= -amp))


def power_per_velocity_bound(swimmer: Swimmer) -> float:
    """``lambda = W_12 / (2 sqrt(det G))``: ``v <= lambda p`` for every stroke (the engine's eigen bound, N = 3)."""
    _check_three(swimmer)
    return float(swimmer.coupling_matrix[0, 1] / (2.0 * np.sqrt(np.linalg.det(swimmer.gram_matrix))))


def stroke_power(swimmer: Swimmer, curve: np.ndarray) -> float:
    """``p = <dlt^T G dlt>`` of a sampled closed curve (2, M), from its finite differences (exact for polygons)."""
    d = (np.roll(curve, -1, axis=1) - curve) * (curve.shape[1] / (2 * np.pi))
    return float(np.mean(np.einsum("im,ij,jm->m", d, swimmer.gram_matrix, d)))


def curve_rates(curve: np.ndarray) -> np.ndarray:
    """Largest ``|d lt_alpha / d tau|`` of a sampled closed curve (2, M), per arm."""
    d = (np.roll(curve, -1, axis=1) - curve) * (curve.shape[1] / (2 * np.pi))
    return np.max(np.abs(d), axis=1)


def rate_velocity_supremum(
    swimmer: Swimmer, amplitude: np.ndarray, rate: np.ndarray, lowest: np.ndarray | None = None
) -> Supremum:
    """Supremum of ``v`` under ``|lt_alpha| <= A_alpha`` and ``|dlt_alpha/dtau| <= r_alpha`` (no power budget).

    In time units ``x = lt_1 / r_1``, ``y = lt_2 / r_2`` the box is ``[-A_1/r_1, A_1/r_1] x [-A_2/r_2, A_2/r_2]``
    and a stroke is a closed curve of ``max(|x'|, |y'|)``-length at most ``2 pi``; ``v = W_12 r_1 r_2 S / (2 pi)``
    with ``S`` the largest area with multiplicity (:func:`optstroke.physics.line.plane_loops.best_loops`).
    """
    _check_three(swimmer)
    h, centred = half_widths(amplitude, lowest)
    r = np.asarray(rate, dtype=float)
    span = h / r  # half-widths in time units
    swap = bool(span[1] > span[0])  # best_loops wants the longer side first
    a, b = (float(span[1]), float(span[0])) if swap else (float(span[0]), float(span[1]))
    plan = best_loops(2 * np.pi, a, b)
    w12 = float(swimmer.coupling_matrix[0, 1])
    value = w12 * float(r[0] * r[1]) * plan.area / (2 * np.pi)
    xy = plan_curve(plan, CURVE_SAMPLES)
    if swap:
        xy = np.array([xy[1], -xy[0]])  # rotate back by -90 degrees: keeps the orientation (area > 0)
    curve = xy * r[:, None]
    c = plan.radius
    full = c >= a + b
    shape = (
        "the whole amplitude box"
        if full
        else "the Wulff diamond |lt_1|/r_1 + |lt_2|/r_2 <= c"
        if c <= b
        else "the amplitude box clipped by the diamond |lt_1|/r_1 + |lt_2|/r_2 <= c"
    )
    runs = f"run {plan.loops} times" if plan.loops > 1 else "run once"
    words = f"{shape} (c = {c:.6g} in time units), {runs}"
    if plan.extra_diamond:
        words += f", plus the diamond |lt_1|/r_1 + |lt_2|/r_2 <= {b:.6g} (touching the box's nearer sides) run once"
    if full and plan.used_length < 2 * np.pi * (1 - 1e-9):
        words += " at less than full speed (the period is longer than the loops need)"
    words += "; counter-clockwise in (lt_1, lt_2), both actuators at full speed on the diagonal edges"
    details = {
        "box_in_time_units": [float(span[0]), float(span[1])],
        "loop_radius_c": c,
        "loop_perimeter": plan.perimeter,
        "area_with_multiplicity": plan.area,
        "extra_diamond": plan.extra_diamond,
        "w12": w12,
        "full_box_reachable_once": bool(a + b <= np.pi / 2),  # box perimeter 4 (a + b) within 2 pi
    }
    note = "" if centred else "upper bound only: the no-contact limit makes the box asymmetric, strokes have zero mean"
    loops = plan.loops + (1 if plan.extra_diamond else 0)
    short = {"the whole amplitude box": "box", "the Wulff diamond": "diamond"}.get(shape.split(" |")[0], "cut box")
    summary = (
        f"{short} " + (f"x{plan.loops}" if plan.loops > 1 else "once") + (" + diamond" if plan.extra_diamond else "")
    )
    return Supremum("velocity", value, centred, "rate", words, loops, curve, note, details, summary)


def power_velocity_supremum(swimmer: Swimmer, power: float) -> Supremum:
    """Supremum of ``v`` under a power budget ``p <= P`` alone: ``lambda P`` (the eigen bound).

    The optimum is the first-harmonic loop that is a circle in ``z = M lt`` (``M^T M = G``), run at constant speed.
    """
    lam = power_per_velocity_bound(swimmer)
    m = np.linalg.cholesky(swimmer.gram_matrix).T
    tau = 2 * np.pi * np.arange(CURVE_SAMPLES) / CURVE_SAMPLES
    z = np.sqrt(power) * np.array([np.cos(tau), np.sin(tau)])  # p = <|z'|^2> = P
    curve = np.linalg.solve(m, z)
    if np.sign(float(np.linalg.det(m))) < 0:
        curve = curve[:, ::-1]
    words = "the ellipse lt^T G lt = P (a circle in the power metric), run once at constant speed: a harmonic stroke"
    details = {"velocity_per_power": lam}
    return Supremum("velocity", lam * power, True, "power", words, 1, curve, "", details, "power-metric circle once")


def velocity_supremum(
    swimmer: Swimmer,
    amplitude: np.ndarray,
    rate: np.ndarray | None = None,
    power: float | None = None,
    lowest: np.ndarray | None = None,
) -> Supremum:
    """Supremum of the velocity coefficient ``v`` over all periodic strokes under the given limits.

    Parameters
    ----------
    swimmer
        A three-sphere swimmer.
    amplitude, rate, lowest
        Per-arm limits ``|lt_alpha| <= amplitude``, ``|dlt_alpha/dtau| <= rate``, ``lt_alpha >= lowest``.
    power
        Power budget ``p <= power``.

    Returns
    -------
    Supremum
        Infinite (``value`` None) under amplitude limits alone; the smaller of the rate and power
        suprema otherwise, exact when its loop also meets the other limits.
    """
    _check_three(swimmer)
    amplitude = np.asarray(amplitude, dtype=float)
    if rate is None and power is None:
        return Supremum(
            "velocity",
            None,
            True,
            "nothing",
            "none: a loop run k times per period has k times the velocity",
            0,
            note="amplitude limits alone do not bound the velocity (physics notes, 'Pitfall'): add a rate or power",
        )
    candidates = []
    if rate is not None:
        candidates.append(rate_velocity_supremum(swimmer, amplitude, np.asarray(rate, dtype=float), lowest))
    if power is not None:
        candidates.append(power_velocity_supremum(swimmer, float(power)))
    best = min(candidates, key=lambda s: float(s.value or 0.0))
    if len(candidates) == 1 and best.limited_by == "rate":
        return best
    h, centred = half_widths(amplitude, lowest)
    assert best.curve is not None
    if best.limited_by == "rate":
        meets = power is None or stroke_power(swimmer, best.curve) <= float(power) * (1 + 1e-9)
    else:
        peak = np.max(np.abs(best.curve), axis=1)
        meets = bool(np.all(peak <= h * (1 + 1e-9))) and centred
        meets = meets and (rate is None or bool(np.all(curve_rates(best.curve) <= np.asarray(rate) * (1 + 1e-6))))
    if meets:
        return best
    other = "power budget" if best.limited_by == "rate" else "amplitude and rate limits"
    return Supremum(
        best.objective,
        best.value,
        False,
        best.limited_by,
        best.loop,
        best.loops,
        best.curve,
        f"upper bound only: the optimal loop under the {best.limited_by} limit breaks the {other}",
        best.details,
        best.summary,
    )


def efficiency_supremum(
    swimmer: Swimmer,
    amplitude: np.ndarray,
    rate: np.ndarray | None = None,
    power: float | None = None,
    lowest: np.ndarray | None = None,
) -> Supremum:
    """Supremum of the efficiency coefficient ``e = rho v^2 / p`` over all periodic strokes.

    By Cauchy-Schwarz ``p >= L_G^2 / (4 pi^2)`` (``L_G`` the loop's length in the power metric), so
    ``e <= rho W_12^2 (area / L_G)^2``. In ``z = M lt`` (``M^T M = G``) the box becomes a parallelogram ``Omega``
    and the largest area / length is its Cheeger radius ``r``: ``e_sup = rho W_12^2 r^2 / det G``, attained by the
    boundary of ``Omega_r + r B`` (:func:`~optstroke.physics.line.plane_loops.cheeger_radius`) run once at constant
    speed.
    Rate and power limits only cut the supremum if that loop breaks them (then it is an upper bound).
    """
    _check_three(swimmer)
    h, centred = half_widths(amplitude, lowest)
    g = swimmer.gram_matrix
    det = float(np.linalg.det(g))
    m = np.linalg.cholesky(g).T  # upper triangular, M^T M = G
    sin_angle = float(np.sqrt(det / (g[0, 0] * g[1, 1])))
    heights = (2 * h[1] * np.sqrt(det / g[0, 0]), 2 * h[0] * np.sqrt(det / g[1, 1]))  # across sides along e1, e2
    r = cheeger_radius((float(heights[0]), float(heights[1])), sin_angle)
    w12 = float(swimmer.coupling_matrix[0, 1])
    value = swimmer.rho * w12**2 * r**2 / det
    inner = h - r * np.sqrt(np.array([g[1, 1], g[0, 0]]) / det)  # half-widths of Omega_r pulled back to lt
    box = np.array([[inner[0], inner[1]], [-inner[0], inner[1]], [-inner[0], -inner[1]], [inner[0], -inner[1]]])
    corners = box @ m.T  # z = M lt
    e0, e1 = corners[1] - corners[0], corners[2] - corners[1]
    if e0[0] * e1[1] - e0[1] * e1[0] < 0:
        corners = corners[::-1]
    z = cheeger_curve(corners, r, CURVE_SAMPLES)
    curve = np.linalg.solve(m, z)
    if np.linalg.det(m) < 0:
        curve = curve[:, ::-1]
    words = (
        f"the amplitude box with its corners rounded by arcs of the ellipse lt^T G lt = r^2 (r = {r:.6g}; the inner"
        f" box |lt_alpha| <= {inner[0]:.6g}, {inner[1]:.6g} plus that ellipse), run once at constant speed in the"
        " power metric"
    )
    details = {
        "cheeger_radius": r,
        "parallelogram_heights": [float(heights[0]), float(heights[1])],
        "parallelogram_sin_angle": sin_angle,
        "inner_box_half_widths": [float(inner[0]), float(inner[1])],
        "w12": w12,
        "det_gram": det,
    }
    notes = []
    if not centred:
        notes.append("the no-contact limit makes the box asymmetric while strokes have zero mean")
    if rate is not None and np.any(curve_rates(curve) > np.asarray(rate, dtype=float) * (1 + 1e-6)):
        notes.append("the Cheeger loop run once breaks the rate limit")
    if power is not None and stroke_power(swimmer, curve) > float(power) * (1 + 1e-9):
        notes.append("the Cheeger loop run once breaks the power budget")
    note = "upper bound only: " + "; ".join(notes) if notes else ""
    summary = "Cheeger loop once (box with elliptic corners)"
    return Supremum("efficiency", float(value), not notes, "amplitude", words, 1, curve, note, details, summary)


def three_sphere_supremum(
    swimmer: Swimmer,
    objective: str,
    amplitude: np.ndarray,
    rate: np.ndarray | None = None,
    power: float | None = None,
    lowest: np.ndarray | None = None,
) -> Supremum:
    """The supremum of ``objective`` (a name of :data:`SUPREMA`), or a refusal naming those it covers."""
    if objective not in SUPREMA:
        raise ProblemError("optimise.objective", f"the supremum covers {' and '.join(SUPREMA)}, not {objective!r}")
    return SUPREMA[objective](swimmer, amplitude, rate, power, lowest)


#: The objectives whose supremum over every K is known in closed form, and its function.
SUPREMA = {"velocity": velocity_supremum, "efficiency": efficiency_supremum}
