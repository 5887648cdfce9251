"""The motion per period as a screw: a rotation by ``theta`` about an axis, a drift along it, circles around it.

The net motion over a period ``g = (Q, c)`` maps the body frame at the start of a period to the body frame at
its end (both in the initial body frame, which is the world frame). After ``n`` periods the reference point is at
``p_n = sum_{k<n} Q^k c``. With ``Q`` the rotation by ``theta`` in ``[0, pi]`` about the unit axis ``w``,
``h = w . c`` and ``c_perp = c - h w``::

    p_n = n h w + sin(n theta / 2) / sin(theta / 2) R_w((n - 1) theta / 2) c_perp

so the reference point goes round circles of radius ``|c_perp| / (2 sin(theta/2))`` about the axis through
``a = (c_perp + cot(theta/2) w x c_perp) / 2`` (the axis's point nearest the start), drifting ``h w`` a period
along it: a helix of pitch ``2 pi h / theta``. The long-time velocity along a unit direction ``d`` is
``h (w . d) / period``, which jumps at ``theta = 0`` (there it is ``c . d / period``).

A rotation or drift below the accuracy of the per-period motion counts as zero: rounding, ``ROUNDING`` times the
size of the per-period twist ``|(c / L, theta)|`` in natural units, or a larger error the caller states (an
integration's). The axis of a rotation by ``theta`` is known to about ``error / theta``, so a part of ``c`` is
zero when it is below ``error + |c| error / theta``. The formula for ``p_n`` has no division by a small number,
so the path is continuous as ``theta -> 0``; the classification (and the long-time velocity) is not.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from optstroke.physics.tree.motion import rotation_vector, se3_exp

#: Relative rounding of a per-period motion computed in double precision (a few thousand roundings of 1.1e-16).
ROUNDING = 2.0**-40

#: Kinds of motion, as result.json names them.
STRAIGHT, CIRCLE, HELIX = "straight line", "circle", "helix"

#: A long-time progress along the objective's direction below this fraction of the mean velocity along it is
#: reported in words (``progress_note``).
PROGRESS_NOTED = 0.5


def _rotate(w: np.ndarray, angle: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rodrigues: ``v`` (3,) perpendicular to the unit ``w`` rotated by each ``angle`` (M,) -> (M, 3)."""
    return np.cos(angle)[:, None] * v + np.sin(angle)[:, None] * np.cross(w, v)


@dataclass(frozen=True)
class Screw:
    """The motion of the reference point over whole periods.

    Attributes
    ----------
    kind
        ``straight line``, ``circle`` or ``helix``. A reference point on the axis (``c_perp = 0``) moves on a
        straight line while the body turns about it; without rotation the line is along ``c``.
    angle
        ``theta``, the rotation per period in ``[0, pi]`` (0 when it is below the accuracy).
    axis
        The unit axis ``w``; for a straight line without rotation the unit direction of ``c`` (None when ``c = 0``).
    axis_point
        The axis's point nearest the start (0 for a straight line: the line passes through the start).
    drift
        Drift per period along the axis, ``(w . c) w``; ``c`` without rotation; 0 for a circle.
    along_axis
        ``w . c`` (signed, along ``axis``); ``|c|`` without rotation.
    radius
        ``|c_perp| / (2 sin(theta/2))``; 0 for a straight line.
    pitch
        ``2 pi (w . c) / theta``, the drift per turn; None without rotation; 0 for a circle.
    period
        The period of ``g`` (2 pi in code units).
    c, rotation
        The translation and the rotation vector of ``g`` as computed (before any part counts as zero), kept for
        :meth:`position`.
    """

    kind: str
    angle: float
    axis: np.ndarray | None
    axis_point: np.ndarray
    drift: np.ndarray
    along_axis: float
    radius: float
    pitch: float | None
    period: float
    c: np.ndarray
    rotation: np.ndarray

    @property
    def velocity(self) -> np.ndarray:
        """Long-time velocity of the reference point (3,): the drift per period over the period."""
        return self.drift / self.period

    def velocity_along(self, direction: Any) -> float:
        """Long-time velocity along a direction (normalised here): ``(w . c)(w . d) / period``."""
        d = np.asarray(direction, float)
        return float(self.velocity @ d) / float(np.linalg.norm(d))

    @property
    def turn_periods(self) -> float | None:
        """Periods per full turn, ``2 pi / theta`` (None without rotation)."""
        return 2.0 * np.pi / self.angle if self.angle > 0 else None

    def position(self, n: Any) -> np.ndarray:
        """The reference point after ``n`` periods (M, 3): the closed form of ``sum_{k<n} Q^k c`` with the rotation
        as computed (exact on both sides of the straight-line threshold; no small divisor as theta -> 0)."""
        n = np.atleast_1d(np.asarray(n, float))
        theta = float(np.linalg.norm(self.rotation))
        if theta == 0.0:
            return n[:, None] * self.c
        w = self.rotation / theta
        h = float(w @ self.c)
        perp = self.c - h * w
        half = 0.5 * theta
        gain = np.sin(n * half) / np.sin(half)
        return n[:, None] * h * w + gain[:, None] * _rotate(w, (n - 1.0) * half, perp)

    def to_dict(self) -> dict[str, Any]:
        """JSON form (the ``motion`` block without its direction; docs/outputs.md)."""
        return {
            "kind": self.kind,
            "angle_per_period": self.angle,
            "periods_per_turn": self.turn_periods,
            "axis": None if self.axis is None else [float(x) for x in self.axis],
            "axis_point": [float(x) for x in self.axis_point],
            "drift_per_period": [float(x) for x in self.drift],
            "drift_along_axis": self.along_axis,
            "circle_radius": self.radius,
            "pitch": self.pitch,
            "long_time_velocity": [float(x) for x in self.velocity],
        }


def screw_of(g: Any, period: float = 2.0 * np.pi, error: float | None = None) -> Screw:
    """The screw of a net motion per period ``g`` (4, 4).

    Parameters
    ----------
    g
        ``(Q, c)`` as a 4 x 4 matrix.
    period
        Its period (for the velocities).
    error
        Absolute accuracy of the per-period twist ``(c, theta w)`` in natural units; at least (and by default)
        ``ROUNDING |(c, theta)|``.
    """
    g = np.asarray(g, float)
    c = g[:3, 3].copy()
    rotvec = rotation_vector(g[:3, :3])
    theta = float(np.linalg.norm(rotvec))
    size = float(np.hypot(np.linalg.norm(c), theta))
    err = max(ROUNDING * size, 0.0 if error is None else float(error))
    norm_c = float(np.linalg.norm(c))
    zero = np.zeros(3)
    if theta <= err or theta == 0.0:
        axis = c / norm_c if norm_c > 0 else None
        return Screw(STRAIGHT, 0.0, axis, zero, c, norm_c, 0.0, None, period, c, rotvec)
    w = rotvec / theta
    h = float(w @ c)
    perp = c - h * w
    tol = err + norm_c * err / theta
    if float(np.linalg.norm(perp)) <= tol:
        return Screw(STRAIGHT, theta, w, zero, h * w, h, 0.0, None, period, c, rotvec)
    half = 0.5 * theta
    point = 0.5 * (perp + np.cross(w, perp) * (np.cos(half) / np.sin(half)))
    radius = float(np.linalg.norm(perp)) / (2.0 * np.sin(half))
    if abs(h) <= tol:
        return Screw(CIRCLE, theta, w, point, zero, 0.0, radius, 0.0, period, c, rotvec)
    return Screw(HELIX, theta, w, point, h * w, h, radius, 2.0 * np.pi * h / theta, period, c, rotvec)


def screw_of_twist(xi: Any, period: float = 2.0 * np.pi, error: float | None = None) -> Screw:
    """The screw of a constant twist ``xi`` (6,) run for a period: ``g = exp(period xi)`` (the leading order's,
    with ``xi`` the mean twist)."""
    return screw_of(se3_exp(period * np.asarray(xi, float)), period, error)
