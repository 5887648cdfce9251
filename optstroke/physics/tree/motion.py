"""Rigid motion on SE(3): exponential, rotation vector, and the fourth-order integrator of ``dg/dt = g xi^``.

``g = (Q, c)`` as a 4 x 4 matrix; ``dc/dt = Q U``, ``dQ/dt = Q [Omega]x`` for the body twist ``xi = (U, Omega)``.
A twist of time alone (free space) is integrated by the Gauss-Legendre Magnus method, all its times in one batch;
a twist that depends on the pose as well (near a wall) by the Runge-Kutta-Munthe-Kaas method, step by step. Both
are of fourth order and keep ``g`` on SE(3); every finite-amplitude computation of a tree goes through here.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

#: Gauss-Legendre nodes of the two-point rule on [0, 1].
GAUSS_NODES = np.array([0.5 - np.sqrt(3.0) / 6.0, 0.5 + np.sqrt(3.0) / 6.0])

#: A body twist: of time alone, times (M,) to twists (..., M, 6); or of time and pose, ``(t, g)`` with g
#: (..., 4, 4) to twists (..., 6).
Twist = Callable[..., np.ndarray]


def bracket(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Lie bracket of twists ``[(U1, W1), (U2, W2)] = (W1 x U2 - W2 x U1, W1 x W2)``, over the last axis."""
    u1, w1, u2, w2 = x[..., :3], x[..., 3:], y[..., :3], y[..., 3:]
    return np.concatenate([np.cross(w1, u2) - np.cross(w2, u1), np.cross(w1, w2)], axis=-1)


def skew(w: np.ndarray) -> np.ndarray:
    """``[w]x`` (..., 3, 3) with ``[w]x v = w x v``."""
    z = np.zeros_like(w[..., 0])
    return np.stack(
        [
            np.stack([z, -w[..., 2], w[..., 1]], axis=-1),
            np.stack([w[..., 2], z, -w[..., 0]], axis=-1),
            np.stack([-w[..., 1], w[..., 0], z], axis=-1),
        ],
        axis=-2,
    )


#: ``(t - sin t) / t^3 = sum_k (-t^2)^k / (2k + 3)!``: the series for ``t < 1`` (next term below 5e-17 of it).
_C_SERIES = np.array([1.0 / math.factorial(2 * k + 3) for k in range(8)])


def se3_exp(xi: np.ndarray) -> np.ndarray:
    """``exp(xi^)`` (..., 4, 4) for twists ``xi = (u, w)`` (..., 6), closed form (Rodrigues), series near 0.

    Accurate to rounding at every angle: ``(1 - cos t) / t^2`` as ``(sin(t/2) / (t/2))^2 / 2``, and ``(t - sin t) /
    t^3``, which cancels, by its series below ``t = 1`` (the plain closed forms lose ``1e-16 / t^2`` of themselves,
    3e-14 of the translation at ``t = 1e-4``). Complex-safe (complex-step derivatives): each branch is chosen on
    the real part.
    """
    u, w = xi[..., :3], xi[..., 3:]
    t2 = np.einsum("...d,...d->...", w, w)
    t = np.sqrt(t2)
    small = t2.real < 1e-8
    ts = np.where(small, 1.0, t)
    a = np.where(small, 1 - t2 / 6 + t2**2 / 120, np.sin(ts) / ts)
    b = np.where(small, 0.5 - t2 / 24 + t2**2 / 720, 0.5 * (np.sin(0.5 * ts) / (0.5 * ts)) ** 2)
    below_one = t2.real < 1.0
    tc = np.where(below_one, 1.0, t)
    series = sum(((-1) ** k * coefficient) * t2**k for k, coefficient in enumerate(_C_SERIES))
    c = np.where(below_one, series, (tc - np.sin(tc)) / tc**3)
    k = skew(w)
    k2 = k @ k
    eye = np.eye(3)
    rot = eye + a[..., None, None] * k + b[..., None, None] * k2
    v = eye + b[..., None, None] * k + c[..., None, None] * k2
    g = np.zeros(xi.shape[:-1] + (4, 4), dtype=np.result_type(xi, float))
    g[..., :3, :3] = rot
    g[..., :3, 3] = np.einsum("...ij,...j->...i", v, u)
    g[..., 3, 3] = 1.0
    return g


def rotation_vector(q: np.ndarray) -> np.ndarray:
    """Rotation vector (axis times angle in [0, pi]) of rotation matrices (..., 3, 3).

    Real input: scipy's robust conversion. Complex input (complex step): ``theta / sin(theta) * vee(Q - Q^T) / 2``,
    analytic for angles below 0.9 pi (a larger net rotation per period raises ValueError).
    """
    if not np.iscomplexobj(q):
        from scipy.spatial.transform import Rotation

        flat = q.reshape(-1, 3, 3)
        return Rotation.from_matrix(flat).as_rotvec().reshape(q.shape[:-2] + (3,))
    half = 0.5 * np.stack([q[..., 2, 1] - q[..., 1, 2], q[..., 0, 2] - q[..., 2, 0], q[..., 1, 0] - q[..., 0, 1]], -1)
    cos = 0.5 * (np.trace(q, axis1=-2, axis2=-1) - 1.0)
    if np.any(cos.real < np.cos(0.9 * np.pi)):
        raise ValueError("net rotation near pi: its rotation vector has no complex-step derivative here")
    s2 = np.einsum("...d,...d->...", half, half)
    s = np.sqrt(s2)
    small = s2.real < 1e-6
    ss = np.where(small, 0.5, s)
    theta = np.where(cos.real > 0, np.arcsin(ss), np.arccos(np.where(small, 0.5, cos)))
    ratio = np.where(small, 1.0 + s2 / 6.0 + 3.0 * s2**2 / 40.0, theta / ss)  # theta / sin(theta)
    return ratio[..., None] * half


def product(g: np.ndarray) -> np.ndarray:
    """Ordered product ``g[..., 0, :, :] g[..., 1, :, :] ...`` of (..., N, 4, 4), by pairwise (vectorised) reduction."""
    while g.shape[-3] > 1:
        if g.shape[-3] % 2:
            g = np.concatenate([g, np.broadcast_to(np.eye(4), g.shape[:-3] + (1, 4, 4))], axis=-3)
        g = g[..., 0::2, :, :] @ g[..., 1::2, :, :]
    return g[..., 0, :, :]


def magnus_exponents(xi: np.ndarray, h: float) -> np.ndarray:
    """Fourth-order Magnus exponents (..., N, 6) from twists at the two Gauss points of N steps, (..., N, 2, 6).

    ``Omega_n = h/2 (xi_1 + xi_2) + sqrt(3)/12 h^2 [xi_1, xi_2]``.
    """
    x1, x2 = xi[..., 0, :], xi[..., 1, :]
    return 0.5 * h * (x1 + x2) + (np.sqrt(3.0) / 12.0) * h**2 * bracket(x1, x2)


def step_exponentials(xi: np.ndarray, h: float) -> np.ndarray:
    """``exp(Omega_n)`` (..., N, 4, 4) of :func:`magnus_exponents`."""
    return se3_exp(magnus_exponents(xi, h))


def gauss_times(t0: float, t1: float, steps: int) -> np.ndarray:
    """The two Gauss-Legendre times of each of ``steps`` equal steps, flattened (2 steps,)."""
    h = (t1 - t0) / steps
    return (t0 + h * np.arange(steps)[:, None] + h * GAUSS_NODES[None, :]).ravel()


def magnus_steps(twist: Twist, t0: float, t1: float, steps: int) -> np.ndarray:
    """Fourth-order Magnus step exponentials ``exp(Omega_n)`` (..., steps, 4, 4) of ``dg/dt = g xi(t)^``.

    ``Omega_n = h/2 (xi_1 + xi_2) + sqrt(3)/12 h^2 [xi_1, xi_2]`` with ``xi_j`` at the two Gauss-Legendre
    points of step n; ``twist`` maps times (M,) to twists (..., M, 6) (leading dimensions: a batch, e.g. of
    strokes) and is called once, on all 2 N points.
    """
    xi = np.asarray(twist(gauss_times(t0, t1, steps)))
    return step_exponentials(xi.reshape(xi.shape[:-2] + (steps, 2, 6)), (t1 - t0) / steps)


def dexp_inverse(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``dexp^-1`` of the body-frame flow to the order a fourth-order method needs: ``v + [u, v]/2 + [u, [u, v]]/12``.

    With ``g(t) = g_n exp(u(t))``, ``dg/dt = g xi^`` holds when ``du/dt = dexp^-1_u(xi)``.
    """
    uv = bracket(u, v)
    return v + 0.5 * uv + bracket(u, uv) / 12.0


def _pose_steps(twist: Twist, t0: float, t1: float, steps: int, start: np.ndarray | None) -> list[np.ndarray]:
    """``g`` at the step ends of ``dg/dt = g xi(t, g)^`` by the fourth-order Runge-Kutta-Munthe-Kaas method.

    Each step evaluates the twist at four poses ``g_n exp(u_i)`` (the classical Runge-Kutta stages, taken in the
    Lie algebra with :func:`dexp_inverse`) and moves to ``g_n exp(u)``, so ``g`` stays on SE(3) to rounding.
    """
    h = (t1 - t0) / steps
    g = np.eye(4) if start is None else np.asarray(start)
    out = [g]
    for n in range(steps):
        t = t0 + n * h
        k1 = h * np.asarray(twist(t, g))
        k2 = h * dexp_inverse(0.5 * k1, np.asarray(twist(t + 0.5 * h, g @ se3_exp(0.5 * k1))))
        k3 = h * dexp_inverse(0.5 * k2, np.asarray(twist(t + 0.5 * h, g @ se3_exp(0.5 * k2))))
        k4 = h * dexp_inverse(k3, np.asarray(twist(t + h, g @ se3_exp(k3))))
        g = g @ se3_exp((k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0)
        out.append(g)
    return out


def integrate(
    twist: Twist,
    t0: float,
    t1: float,
    steps: int,
    start: np.ndarray | None = None,
    pose_dependent: bool = False,
) -> np.ndarray:
    """``g(t1)`` (..., 4, 4) of ``dg/dt = g xi^`` from ``g(t0) = start`` (default the identity); global error O(h^4).

    Parameters
    ----------
    twist
        The body twist: ``twist(times)`` -> (..., M, 6) for a twist of time alone (:func:`magnus_steps`, every
        time in one call), or, with ``pose_dependent``, ``twist(t, g)`` -> (..., 6) for a twist that depends on
        the pose ``g`` (..., 4, 4) too (near a wall; four calls a step, :func:`_pose_steps`).
    t0, t1, steps
        The interval and the number of equal steps.
    start
        ``g(t0)`` (..., 4, 4).
    pose_dependent
        Whether ``twist`` takes the pose.
    """
    if pose_dependent:
        return _pose_steps(twist, t0, t1, steps, start)[-1]
    g = product(magnus_steps(twist, t0, t1, steps))
    return g if start is None else np.asarray(start) @ g


def path(
    twist: Twist,
    t0: float,
    t1: float,
    steps: int,
    start: np.ndarray | None = None,
    pose_dependent: bool = False,
) -> np.ndarray:
    """``g`` at the step ends (steps + 1, ..., 4, 4) from ``g(t0) = start``, as :func:`integrate`."""
    if pose_dependent:
        return np.stack(np.broadcast_arrays(*_pose_steps(twist, t0, t1, steps, start)))
    e = np.moveaxis(magnus_steps(twist, t0, t1, steps), -3, 0)
    out = np.empty((steps + 1, *e.shape[1:]), dtype=e.dtype)
    out[0] = np.eye(4) if start is None else start
    for n in range(steps):
        out[n + 1] = out[n] @ e[n]
    return out


def mean_twist_of(g: np.ndarray, period: float = 2.0 * np.pi) -> np.ndarray:
    """Mean twist ``(c, rotation vector of Q) / period`` (..., 6) of net motions ``g = (Q, c)`` (..., 4, 4)."""
    return np.concatenate([g[..., :3, 3], rotation_vector(g[..., :3, :3])], axis=-1) / period
