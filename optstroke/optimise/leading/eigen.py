"""The exact generalised-eigenvalue results: the maximum of ``v / p`` and the least-power stroke.

Maximising ``v`` at fixed power is a generalised eigenvalue problem whose optimum lies in the
first harmonic (physics notes, "Structure": ``v`` scales like k, ``p`` like k^2); it bounds
``v / p`` for every stroke and gives the least-power stroke when no limit is active.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from optstroke.physics.forms import Forms
from optstroke.physics.line.leading_order import from_vector, power_form, velocity_form
from optstroke.physics.stroke import FourierStroke


@dataclass(frozen=True)
class EigenBound:
    """Exact maximum of ``v / p`` over all strokes, and the stroke that attains it.

    Attributes
    ----------
    velocity_per_power
        ``lambda_max``: ``v <= lambda_max p`` for every stroke of any K.
    stroke
        First-harmonic stroke with ``p = 1`` and ``v = lambda_max``.
    """

    velocity_per_power: float
    stroke: FourierStroke


def velocity_per_power_bound(swimmer: Forms) -> EigenBound:
    """Largest generalised eigenvalue of ``(Q_v, Q_p)`` at K = 1 (scipy ``eigh``)."""
    qv, qp = velocity_form(swimmer, 1), power_form(swimmer, 1)
    values, vectors = scipy.linalg.eigh(qv, qp)
    x = vectors[:, -1]
    x = x / np.sqrt(x @ qp @ x)
    return EigenBound(float(values[-1]), from_vector(x, swimmer.n_arms))


def min_power_stroke(swimmer: Forms, target_velocity: float) -> tuple[FourierStroke, float]:
    """Stroke of least power with ``v = target_velocity`` (no other limits): exact, ``p = v / lambda_max``."""
    bound = velocity_per_power_bound(swimmer)
    stroke = bound.stroke.scaled(np.sqrt(abs(target_velocity) / bound.velocity_per_power))
    if target_velocity < 0:
        stroke = FourierStroke(stroke.cos, -stroke.sin)
    return stroke, abs(target_velocity) / bound.velocity_per_power
