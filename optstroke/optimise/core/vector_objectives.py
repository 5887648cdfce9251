"""Objectives on the coefficient vector, given the forms ``Q_v``, ``Q_p`` and ``rho``: what the sequential LP ascends.

The value and gradient of ``f(x^T Q_v x, x^T Q_p x, rho)``, and for the two shapes with one the exact line search
along a direction (:meth:`optstroke.optimise.core.objectives.Objective.on_forms` builds them).
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np


class Combined(Protocol):
    """What a vector objective reads of its objective: the value from ``(v, p, rho)`` and its partials."""

    def combine(self, v: Any, p: Any, rho: Any) -> Any:
        """The value."""
        ...

    def partials(self, v: float, p: float, rho: float) -> tuple[float, float]:
        """``(df/dv, df/dp)``."""
        ...


class VectorObjective:
    """An objective on the coefficient vector given ``Q_v``, ``Q_p`` and ``rho``: what the sequential LP ascends.

    ``line_maximum`` is None here (a bounded scalar search is used); the built-in shapes give it in closed form.
    """

    #: The sequential LP's IPOPT fallback always finishes the ascent (its optima lie on faces, where it zigzags).
    finish_with_fallback = False

    def __init__(self, objective: Combined, q: Any, qp: Any, rho: float) -> None:
        self.objective, self.q, self.qp, self.rho = objective, q, qp, rho

    def value(self, x: np.ndarray) -> float:
        """``f(x^T Q_v x, x^T Q_p x, rho)``."""
        return float(self.objective.combine(float(x @ (self.q @ x)), float(x @ (self.qp @ x)), self.rho))

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """Its gradient."""
        gv, gp = 2.0 * (self.q @ x), 2.0 * (self.qp @ x)
        dv, dp = self.objective.partials(0.5 * float(x @ gv), 0.5 * float(x @ gp), self.rho)
        return np.asarray(dv * gv + dp * gp, float)

    def line_maximum(self, x: np.ndarray, d: np.ndarray, gap: float) -> float | None:
        """The ``t`` in [0, 1] that maximises the objective along ``x + t d``, if known in closed form."""
        return None


class QuadraticObjective(VectorObjective):
    """``v = x^T Q_v x``, with the exact line search of the quadratic."""

    def value(self, x: np.ndarray) -> float:
        """``x^T Q_v x``."""
        return float(x @ (self.q @ x))

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """``2 Q_v x``."""
        return np.asarray(2.0 * (self.q @ x))

    def line_maximum(self, x: np.ndarray, d: np.ndarray, gap: float) -> float | None:
        """``v(t) = v + t gap + t^2 cv``: 1 if convex along ``d``, else the vertex, at most 1."""
        cv = float(d @ (self.q @ d))
        return 1.0 if cv >= 0 else min(1.0, gap / (-2.0 * cv))


class RatioObjective(VectorObjective):
    """``e = rho v^2 / p``, with the exact line search of the rational function."""

    finish_with_fallback = True

    def value(self, x: np.ndarray) -> float:
        """``rho v^2 / p`` (0 at rest)."""
        v = float(x @ (self.q @ x))
        p = float(x @ (self.qp @ x))
        return self.rho * v * v / p if p > 0 else 0.0

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """``rho (2 v grad v / p - v^2 grad p / p^2)``."""
        gv = 2.0 * (self.q @ x)
        v, p = float(x @ (self.q @ x)), float(x @ (self.qp @ x))
        return np.asarray(self.rho * (2.0 * v * gv / p - v * v * 2.0 * (self.qp @ x) / p**2))

    def line_maximum(self, x: np.ndarray, d: np.ndarray, gap: float) -> float | None:
        """The best of the ends of [0, 1] and the real roots of ``e'(t) = 0`` (a cubic) and of ``v(t) = 0``."""
        cv = float(d @ (self.q @ d))  # v(t) = v0 + t bv + t^2 cv
        v0, bv = float(x @ (self.q @ x)), 2.0 * float(x @ (self.q @ d))
        p0, bp, cp = float(x @ (self.qp @ x)), 2.0 * float(x @ (self.qp @ d)), float(d @ (self.qp @ d))
        vpoly, ppoly = np.array([cv, bv, v0]), np.array([cp, bp, p0])
        cubic = np.polysub(2.0 * np.polymul(np.polyder(vpoly), ppoly), np.polymul(vpoly, np.polyder(ppoly)))
        roots = np.concatenate([np.roots(cubic), np.roots(vpoly)]) if np.any(cubic) else np.roots(vpoly)
        ts = [0.0, 1.0] + [float(r.real) for r in roots if abs(r.imag) < 1e-12 and 0.0 < r.real < 1.0]
        values = [self.value(x + t * d) for t in ts]
        return ts[int(np.argmax(values))]
