"""Plane-loop extremals behind the three-sphere supremum: loops of greatest area in a box (docs/three-sphere-limits.md).

Velocity: the largest area, counted with winding multiplicity, of a closed curve of given
``max(|dx|, |dy|)``-length in a rectangle. Efficiency: the Cheeger radius of a parallelogram.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Relative tolerance within which two loop configurations are taken as equally good (the simpler wins).
TIE = 1e-12


def clipped_diamond_area(perimeter: float | np.ndarray, a: float, b: float) -> np.ndarray:
    """Largest area of a convex set in ``[-a, a] x [-b, b]`` (``a >= b``) of ``max``-norm perimeter ``P``.

    The set is the box clipped by the diamond ``|x| + |y| <= P / 4``: a diamond (``P <= 4 b``), a
    hexagon (``4 b <= P <= 4 a``), an octagon (``4 a <= P <= 4 (a + b)``) or the whole box.
    """
    p = np.asarray(perimeter, dtype=float)
    c = p / 4.0
    diamond = 2.0 * c**2
    hexagon = 4.0 * b * c - 2.0 * b**2
    t = a + b - c
    octagon = 4.0 * a * b - 2.0 * t**2
    return np.where(c <= b, diamond, np.where(c <= a, hexagon, np.where(c <= a + b, octagon, 4.0 * a * b)))


@dataclass(frozen=True)
class LoopPlan:
    """How the period is shared between loops in the best configuration.

    Attributes
    ----------
    area
        Largest area with multiplicity, ``sum_k |{winding >= k}|``.
    loops
        Number of equal clipped-diamond loops (each of perimeter ``perimeter``).
    perimeter
        Perimeter of each of those loops, in the ``max`` norm.
    extra_diamond
        True when one more loop, the diamond ``|x| + |y| <= b`` touching the box's long sides, is run.
    a, b
        Half-widths of the box, ``a >= b``.
    """

    area: float
    loops: int
    perimeter: float
    extra_diamond: bool
    a: float
    b: float

    @property
    def radius(self) -> float:
        """``c = P / 4``: each equal loop is the box clipped by ``|x| + |y| <= c`` (capped at ``a + b``)."""
        return min(self.perimeter / 4.0, self.a + self.b)

    @property
    def used_length(self) -> float:
        """``max``-length of the loops actually traversed (less than the budget once the box is full)."""
        own = self.loops * 4.0 * self.radius
        return own + (4.0 * self.b if self.extra_diamond else 0.0)


def best_loops(length: float, a: float, b: float) -> LoopPlan:
    """Largest area with winding multiplicity of a closed curve of ``max``-length ``length`` in the box.

    Parameters
    ----------
    length
        ``T``: the budget of ``int max(|x'|, |y'|) dt`` (2 pi for a unit speed limit over one period).
    a, b
        Half-widths of the box ``[-a, a] x [-b, b]``, ``a >= b > 0``.

    Notes
    -----
    By the coarea formula the area with multiplicity is ``sum_k |E_k|`` with ``sum_k P(E_k) <= T``, and
    each ``|E_k| <= F(P(E_k))`` with ``F`` :func:`clipped_diamond_area`. ``F`` is convex on ``[0, 4 b]``
    and concave beyond, so an optimal split has equal pieces on the concave part and at most one piece,
    of perimeter 0 or ``4 b``, on the convex part: ``max_m max(m F(T/m), F(4 b) + m F((T - 4 b)/m))``.
    """
    if a < b:
        raise ValueError("best_loops needs a >= b")
    most = int(np.floor(length / (4.0 * b))) + 2
    m = np.arange(1, most + 1, dtype=float)
    equal = m * clipped_diamond_area(length / m, a, b)
    rest = length - 4.0 * b
    with_diamond = 2.0 * b**2 + m * clipped_diamond_area(rest / m, a, b) if rest > 0 else np.full(m.shape, -np.inf)
    best = max(float(equal.max()), float(with_diamond.max()))
    floor = best * (1.0 - TIE)
    i_eq = int(np.flatnonzero(equal >= floor)[0]) if np.any(equal >= floor) else None
    i_dm = int(np.flatnonzero(with_diamond >= floor)[0]) if np.any(with_diamond >= floor) else None
    if i_eq is not None and (i_dm is None or i_eq <= i_dm):
        return LoopPlan(best, i_eq + 1, length / (i_eq + 1), False, a, b)
    assert i_dm is not None
    return LoopPlan(best, i_dm + 1, rest / (i_dm + 1), True, a, b)


def clipped_diamond_vertices(c: float, a: float, b: float) -> np.ndarray:
    """Vertices, counter-clockwise from ``(0, min(c, b))``, of the box ``|x| <= a, |y| <= b`` cut by ``|x|+|y|<=c``."""
    c = min(c, a + b)
    top, side = min(c, b), min(c, a)
    u, w = max(c - b, 0.0), max(c - a, 0.0)  # half-lengths of the top and side edges
    verts = [(0.0, top), (-u, top), (-side, w), (-side, -w), (-u, -top), (u, -top), (side, -w), (side, w), (u, top)]
    out = [verts[0]]
    for v in verts[1:]:
        if abs(v[0] - out[-1][0]) + abs(v[1] - out[-1][1]) > 1e-14 * (a + b):
            out.append(v)
    if abs(out[-1][0] - out[0][0]) + abs(out[-1][1] - out[0][1]) <= 1e-14 * (a + b):
        out.pop()
    return np.array(out)


def sample_polygon(vertices: np.ndarray, times: np.ndarray, norm: str = "max") -> np.ndarray:
    """Points of the closed polygon at ``times`` in [0, 1), at constant speed in the ``max`` (or ``euclid``) norm."""
    closed = np.vstack([vertices, vertices[:1]])
    steps = np.diff(closed, axis=0)
    lengths = np.max(np.abs(steps), axis=1) if norm == "max" else np.hypot(steps[:, 0], steps[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(lengths)])
    s = (np.asarray(times) % 1.0) * cum[-1]
    i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(steps) - 1)
    frac = (s - cum[i]) / np.where(lengths[i] > 0, lengths[i], 1.0)
    return closed[i] + frac[:, None] * steps[i]


def plan_curve(plan: LoopPlan, samples: int) -> np.ndarray:
    """The plan's closed curve ``(x, y)`` on ``samples`` equally spaced times of one period, shape (2, samples).

    Every loop starts and ends at ``(0, b)``; each is run at constant ``max``-speed, the unused length
    (once the box is full) spread uniformly, so every loop is centrally symmetric in time: zero mean.
    """
    segments: list[tuple[np.ndarray, float]] = []
    if plan.extra_diamond:
        segments.append((clipped_diamond_vertices(plan.b, plan.a, plan.b), 4.0 * plan.b))
    loop = clipped_diamond_vertices(plan.radius, plan.a, plan.b)
    segments += [(loop, plan.perimeter)] * plan.loops
    total = sum(d for _, d in segments)
    t = np.arange(samples) / samples * total
    out = np.empty((samples, 2))
    start = 0.0
    for verts, duration in segments:
        inside = (t >= start) & (t < start + duration)
        out[inside] = sample_polygon(verts, (t[inside] - start) / duration)
        start += duration
    return out.T


def cheeger_radius(heights: tuple[float, float], sin_angle: float) -> float:
    """Cheeger radius ``r`` of a parallelogram: ``|Omega_r| = pi r^2`` (Kawohl and Lachand-Robert 2006).

    ``Omega_r``, the points at distance at least ``r`` from the boundary, is the parallelogram with
    heights ``H_i - 2 r`` and the same angle: ``(H_1 - 2 r)(H_2 - 2 r) / sin(theta) = pi r^2``, whose
    root below ``min(H) / 2`` is ``r``. The largest ratio area / perimeter of a subset is ``r``.
    """
    h1, h2 = heights
    q = 4.0 - np.pi * sin_angle  # > 0
    s = h1 + h2
    return float(h1 * h2 / (s + np.sqrt(s * s - q * h1 * h2)))  # the smaller root, rationalised


def cheeger_curve(corners: np.ndarray, r: float, samples: int) -> np.ndarray:
    """Boundary of ``Omega_r + r B`` for the convex polygon ``corners`` (counter-clockwise), at constant speed.

    ``corners`` are the vertices of the inner parallel set ``Omega_r``; the boundary runs along its edges
    shifted outwards by ``r`` and round a circular arc of radius ``r`` at each vertex. Shape (2, samples).
    """
    n = len(corners)
    edges = np.roll(corners, -1, axis=0) - corners
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    normals = np.column_stack([edges[:, 1], -edges[:, 0]]) / lengths[:, None]  # outward for ccw
    angle_n = np.arctan2(normals[:, 1], normals[:, 0])
    turn = (np.roll(angle_n, -1) - angle_n) % (2 * np.pi)  # arc at vertex i+1 from normal i to normal i+1
    pieces = []  # (kind, start point or centre, direction or start angle, length)
    for i in range(n):
        pieces.append(("edge", corners[i] + r * normals[i], edges[i] / lengths[i], lengths[i]))
        pieces.append(("arc", corners[(i + 1) % n], angle_n[i], r * turn[i]))
    cum = np.concatenate([[0.0], np.cumsum([p[3] for p in pieces])])
    s = np.arange(samples) / samples * cum[-1]
    out = np.empty((samples, 2))
    for j, (kind, base, how, _) in enumerate(pieces):
        inside = (s >= cum[j]) & (s < cum[j + 1])
        u = s[inside] - cum[j]
        if kind == "edge":
            out[inside] = base + u[:, None] * how
        else:
            ang = how + u / r
            out[inside] = base + r * np.column_stack([np.cos(ang), np.sin(ang)])
    return out.T


def signed_area(curve: np.ndarray) -> float:
    """Shoelace area of the closed polyline ``curve`` (2, M), counted with winding multiplicity."""
    x, y = curve
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
