"""The SE(3) integrator of optstroke.physics.tree.motion against scipy's solve_ivp on the full rigid-body equations."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from optstroke.physics.tree.motion import integrate, path, se3_exp, skew

AXIS = np.array([0.3, -0.4, 0.866]) / np.linalg.norm([0.3, -0.4, 0.866])  # fixed in space
SWIRL = np.array([0.0, 0.2, 0.1])  # the space velocity has a part SWIRL x c: it depends on the position too
PERIOD = 2.0 * np.pi


def rate(t: float) -> float:
    return 1.0 + 0.5 * np.cos(t)


def drift(t: float) -> np.ndarray:
    return np.array([np.cos(t), 0.2 * np.sin(2 * t), 0.3])


def pose_twist(t: float, g: np.ndarray) -> np.ndarray:
    """Body twist of a rotation about AXIS (fixed in space) at rate(t), moving at SWIRL x c + drift(t) in space."""
    q, c = g[..., :3, :3], g[..., :3, 3]
    u = np.einsum("...ji,...j->...i", q, np.cross(SWIRL, c) + drift(t))
    w = np.einsum("...ji,...j->...i", q, np.broadcast_to(rate(t) * AXIS, c.shape))
    return np.concatenate([u, w], axis=-1)


def time_twist(t: np.ndarray) -> np.ndarray:
    """A body twist of time alone, (M, 6)."""
    t = np.atleast_1d(t)
    return np.stack(
        [np.cos(t), 0.5 * np.sin(2 * t), 0.2 + 0 * t, 0.7 * np.sin(t), 0.3 + 0.4 * np.cos(3 * t), 0 * t + 0.5], -1
    )


def reference(twist_of, t1: float = PERIOD) -> np.ndarray:
    """g(t1) from solve_ivp (DOP853, rtol = atol = 1e-13) on dQ/dt = Q [Omega]x, dc/dt = Q U (12 unknowns)."""

    def rhs(t, y):
        q, c = y[:9].reshape(3, 3), y[9:]
        g = np.eye(4)
        g[:3, :3], g[:3, 3] = q, c
        xi = twist_of(t, g)
        return np.concatenate([(q @ skew(xi[3:])).ravel(), q @ xi[:3]])

    y0 = np.concatenate([np.eye(3).ravel(), np.zeros(3)])
    sol = solve_ivp(rhs, (0.0, t1), y0, method="DOP853", rtol=1e-13, atol=1e-13)
    g = np.eye(4)
    g[:3, :3], g[:3, 3] = sol.y[:9, -1].reshape(3, 3), sol.y[9:, -1]
    return g


def errors(g_of_steps, ref: np.ndarray, steps: tuple[int, ...]) -> np.ndarray:
    return np.array([np.max(np.abs(g_of_steps(n)[:3] - ref[:3])) for n in steps])


def test_a_twist_that_depends_on_the_pose_converges_at_fourth_order_to_solve_ivp():
    ref = reference(pose_twist)
    # the rotation about an axis fixed in space has a closed form: Q(t) = rotation by int rate about AXIS
    closed = Rotation.from_rotvec((PERIOD + 0.5 * np.sin(PERIOD)) * AXIS).as_matrix()
    assert np.max(np.abs(ref[:3, :3] - closed)) < 1e-12  # measured 7e-14: the reference is good to here
    steps = (16, 32, 64, 128, 256)
    err = errors(lambda n: integrate(pose_twist, 0.0, PERIOD, n, pose_dependent=True), ref, steps)
    order = np.log2(err[:-1] / err[1:])
    assert np.all((order > 3.95) & (order < 4.35)), order  # measured 4.28, 4.22, 4.13, 4.07
    assert err[-1] < 2.5e-9  # measured 1.9e-9 at 256 steps
    g = integrate(pose_twist, 0.0, PERIOD, 64, pose_dependent=True)
    assert np.max(np.abs(g[:3, :3].T @ g[:3, :3] - np.eye(3))) < 1e-14  # stays on SE(3)
    assert np.array_equal(g[3], [0.0, 0.0, 0.0, 1.0])


def test_a_twist_of_time_alone_converges_at_fourth_order_by_both_schemes():
    ref = reference(lambda t, g: time_twist(np.array([t]))[0])
    steps = (32, 64, 128, 256)
    magnus = errors(lambda n: integrate(time_twist, 0.0, PERIOD, n), ref, steps)
    pose = errors(
        lambda n: integrate(lambda t, g: time_twist(np.array([t]))[0], 0.0, PERIOD, n, pose_dependent=True), ref, steps
    )
    for err in (magnus, pose):
        order = np.log2(err[:-1] / err[1:])
        assert np.all((order > 3.9) & (order < 4.1)), order  # measured 3.99-4.00 and 3.97-4.00
    assert magnus[-1] < 6e-9 and pose[-1] < 8e-10  # measured 5.0e-9 and 6.9e-10 at 256 steps


def test_batches_start_and_path_agree_with_single_runs():
    scales = np.array([1.0, 0.5, -0.3])

    def batch(t):
        return scales[:, None, None] * time_twist(t)[None]

    g = integrate(batch, 0.0, PERIOD, 40)
    for i, s in enumerate(scales):
        one = integrate(lambda t, s=s: s * time_twist(t), 0.0, PERIOD, 40)
        assert np.allclose(g[i], one, rtol=0, atol=1e-15)
    start = integrate(time_twist, 0.0, 1.0, 8)
    assert np.allclose(integrate(time_twist, 0.0, PERIOD, 40, start=start), start @ g[0], rtol=0, atol=1e-14)
    p = path(time_twist, 0.0, PERIOD, 40)
    assert p.shape == (41, 4, 4) and np.allclose(p[-1], g[0], rtol=0, atol=1e-14)
    q = path(pose_twist, 0.0, PERIOD, 40, pose_dependent=True)
    assert q.shape == (41, 4, 4)
    assert np.array_equal(q[-1], integrate(pose_twist, 0.0, PERIOD, 40, pose_dependent=True))
    # a batch of starting poses through the pose-dependent scheme, one call per stage for all of them
    starts = np.stack([np.eye(4), start])
    both = integrate(pose_twist, 0.0, 1.0, 16, start=starts, pose_dependent=True)
    assert np.allclose(both[1], integrate(pose_twist, 0.0, 1.0, 16, start=start, pose_dependent=True), atol=1e-14)


@pytest.mark.parametrize("steps", [8, 64])
def test_the_magnus_step_is_exact_for_a_constant_twist(steps):
    xi = np.array([0.3, -0.2, 0.5, 0.4, 0.1, -0.7])
    g = integrate(lambda t: np.broadcast_to(xi, (t.size, 6)), 0.0, 2.0, steps)
    from optstroke.physics.tree.motion import se3_exp

    assert np.allclose(g, se3_exp(2.0 * xi), rtol=0, atol=1e-13)


def _exact_exponential(xi: np.ndarray, terms: int) -> np.ndarray:
    """``exp(xi^)`` by its Taylor series in exact rational arithmetic (the entries of xi are binary fractions)."""
    from fractions import Fraction

    m = np.zeros((4, 4))
    m[:3, :3], m[:3, 3] = skew(xi[3:]), xi[:3]
    big = [[Fraction(float(x)) for x in row] for row in m]
    total = [[Fraction(int(i == j)) for j in range(4)] for i in range(4)]
    term = [row[:] for row in total]
    for k in range(1, terms):
        term = [[sum(term[i][n] * big[n][j] for n in range(4)) / k for j in range(4)] for i in range(4)]
        total = [[total[i][j] + term[i][j] for j in range(4)] for i in range(4)]
    return np.array([[float(x) for x in row] for row in total])


@pytest.mark.parametrize("angle", [2.0, 1.01, 0.99, 0.3, 1e-2, 1e-3, 5e-4, 1.01e-4, 9.9e-5, 1e-6])
def test_the_exponential_is_exact_to_rounding_at_every_angle(angle):
    """Against the exact Taylor series: the closed forms (1 - cos t)/t^2 and (t - sin t)/t^3 cancelled to 3e-14 of
    the translation at t = 1e-4, which the rotations of a Magnus step (1e-4 to 1e-3) meet."""
    w = np.array([0.3, -0.4, 0.87]) / np.linalg.norm([0.3, -0.4, 0.87])
    xi = np.concatenate([[0.3, -0.2, 0.5], angle * w])
    exact = _exact_exponential(xi, 40 if angle > 0.3 else 16)
    np.testing.assert_allclose(se3_exp(xi), exact, rtol=0, atol=2.5e-16)
