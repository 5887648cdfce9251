"""The screw of the motion per period (optstroke.physics.tree.screw) against screws built by hand, the positions
of the reference point after many periods (composed by the SE(3) exponential and by matrix powers), and a circle
fitted to those positions by least squares, which knows nothing of the screw's formulas."""

from __future__ import annotations

import numpy as np
import pytest

from optstroke.physics.tree.motion import se3_exp
from optstroke.physics.tree.screw import CIRCLE, HELIX, STRAIGHT, screw_of, screw_of_twist

PERIOD = 2.0 * np.pi


def unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def hand_screw(w, point, theta: float, drift: float) -> np.ndarray:
    """The twist per period of a screw about the axis through ``point`` along the unit ``w``: rotation ``theta``,
    drift ``drift`` along ``w``. The origin moves with the body at ``omega x (0 - point) + drift w``."""
    omega = theta * np.asarray(w)
    return np.concatenate([-np.cross(omega, point) + drift * np.asarray(w), omega])


def positions(xi: np.ndarray, periods: int) -> np.ndarray:
    """The origin after n = 0..periods periods, each ``exp(n xi)`` (the SE(3) exponential, no matrix product)."""
    n = np.arange(periods + 1, dtype=float)
    return se3_exp(n[:, None] * xi)[:, :3, 3]


def fitted_helix(p: np.ndarray) -> dict:
    """Axis, centre, radius, turn per period and drift per period of points on a helix, by least squares.

    The axis is normal to the second differences (they lie in the plane of the circles); the drift is the mean step
    along it; the projections on that plane are fitted by the algebraic circle ``x^2 + y^2 + D x + E y + F = 0``.
    """
    second = np.diff(p, 2, axis=0)
    w = np.linalg.svd(second, full_matrices=False)[2][-1]
    step = np.diff(p, axis=0) @ w
    if step.mean() < 0:
        w, step = -w, -step
    e1 = np.linalg.svd(second, full_matrices=False)[2][0]
    e1 = unit(e1 - (e1 @ w) * w)
    e2 = np.cross(w, e1)
    xy = np.stack([p @ e1, p @ e2], axis=1)
    a = np.column_stack([xy, np.ones(len(xy))])
    d, e, f = np.linalg.lstsq(a, -(xy**2).sum(axis=1), rcond=None)[0]
    centre2 = np.array([-d / 2, -e / 2])
    radius = float(np.sqrt(centre2 @ centre2 - f))
    angles = np.unwrap(np.arctan2(*(xy - centre2).T[::-1]))
    return {
        "axis": w,
        "centre": centre2[0] * e1 + centre2[1] * e2,
        "radius": radius,
        "turn": float(np.mean(np.diff(angles))),
        "drift": float(step.mean()),
    }


CASES = [  # axis, point on it (perpendicular to it), angle, drift per period
    ((0.3, -0.4, 0.87), None, 0.37, 0.021),
    ((0.0, 0.0, 1.0), (0.5, -0.2, 0.0), 1.1, 0.0),  # a circle
    ((1.0, 2.0, -0.5), None, 3.0, -0.3),  # near a half turn, drifting backwards along the axis
    ((-0.2, 0.9, 0.1), None, 2e-3, 4e-5),  # a slow turn
]


@pytest.mark.parametrize("axis, point, theta, drift", CASES)
def test_a_screw_built_by_hand_is_recovered_and_its_helix_is_the_fitted_one(axis, point, theta, drift):
    w = unit(axis)
    if point is None:
        point = np.cross(w, [0.2, 0.7, -0.4])  # perpendicular to w, so the axis's point nearest the origin
    point = np.asarray(point, float)
    xi = hand_screw(w, point, theta, drift)
    s = screw_of(se3_exp(xi))
    assert s.kind == (CIRCLE if drift == 0 else HELIX)
    assert s.angle == pytest.approx(theta, rel=1e-15)
    np.testing.assert_allclose(s.axis, w, rtol=0, atol=5e-16 / min(theta, 1.0))
    np.testing.assert_allclose(s.axis_point, point, rtol=0, atol=5e-16 * np.linalg.norm(point) / min(theta, 1.0))
    assert s.radius == pytest.approx(np.linalg.norm(point), rel=5e-16 / min(theta, 1.0))
    assert s.along_axis == pytest.approx(drift, abs=1e-16)
    assert s.pitch == pytest.approx(PERIOD * drift / theta, abs=1e-15)
    assert s.velocity_along([0.3, 0.1, 0.2]) == pytest.approx(drift * (w @ unit([0.3, 0.1, 0.2])) / PERIOD, abs=1e-16)
    # the origin after n periods, by the exponential of n xi and by the n-th matrix power of g, lies on the screw's
    # helix, and a circle fitted to it has the screw's axis, centre, radius, turn and drift
    n = int(min(400, 3 * PERIOD / theta))
    p = positions(xi, n)
    power = np.stack([np.linalg.matrix_power(se3_exp(xi), k)[:3, 3] for k in range(n + 1)])
    scale = np.abs(p).max()
    np.testing.assert_allclose(power, p, rtol=0, atol=5e-14 * scale)
    np.testing.assert_allclose(s.position(np.arange(n + 1)), p, rtol=0, atol=5e-14 * scale)
    fit = fitted_helix(p)
    sign = np.sign(fit["axis"] @ s.axis)
    np.testing.assert_allclose(sign * fit["axis"], s.axis, rtol=0, atol=1e-12)  # measured 2e-13
    np.testing.assert_allclose(fit["centre"], s.axis_point, rtol=0, atol=2e-13 * s.radius)
    assert fit["radius"] == pytest.approx(s.radius, rel=5e-14)
    assert abs(fit["turn"]) == pytest.approx(s.angle, rel=2e-14)
    assert sign * fit["drift"] == pytest.approx(s.along_axis, abs=2e-15 * scale)


def test_a_reference_point_on_the_axis_moves_on_a_straight_line_while_the_body_turns():
    w = unit([0.1, 0.2, 0.9])
    s = screw_of(se3_exp(hand_screw(w, np.zeros(3), 0.8, 0.05)))
    assert s.kind == STRAIGHT and s.angle == pytest.approx(0.8) and s.radius == 0.0
    np.testing.assert_allclose(s.drift, 0.05 * w, rtol=0, atol=1e-16)
    np.testing.assert_allclose(s.position([7]), [7 * 0.05 * w], rtol=0, atol=1e-15)


def test_without_rotation_the_motion_is_a_straight_line_of_drift_c():
    g = np.eye(4)
    g[:3, 3] = [0.3, -0.1, 0.2]
    s = screw_of(g)
    assert s.kind == STRAIGHT and s.angle == 0.0 and s.pitch is None and s.turn_periods is None
    np.testing.assert_array_equal(s.drift, g[:3, 3])
    assert s.velocity_along([1.0, 0.0, 0.0]) == pytest.approx(0.3 / PERIOD, rel=1e-15)
    at_rest = screw_of(np.eye(4))
    assert at_rest.kind == STRAIGHT and at_rest.axis is None and not np.any(at_rest.drift)


@pytest.mark.parametrize("scale", [1e-10, 1e10])
def test_lengths_scale_and_angles_do_not(scale):
    """Lengths 1e-10 and 1e10 of the natural size: radius, pitch, axis point and drift scale exactly."""
    w, point = unit([0.3, -0.4, 0.87]), np.array([0.4, 0.3, 0.0])
    point -= (point @ w) * w
    g = se3_exp(hand_screw(w, point, 0.37, 0.021))
    scaled = g.copy()
    scaled[:3, 3] *= scale
    s, t = screw_of(g), screw_of(scaled)
    assert t.kind == s.kind == HELIX and t.angle == s.angle
    np.testing.assert_array_equal(t.axis, s.axis)
    assert t.radius == pytest.approx(scale * s.radius, rel=1e-15)
    assert t.pitch == pytest.approx(scale * s.pitch, rel=1e-15)
    assert t.along_axis == pytest.approx(scale * s.along_axis, rel=1e-15)
    np.testing.assert_allclose(t.axis_point, scale * s.axis_point, rtol=0, atol=1e-15 * scale * s.radius)


@pytest.mark.parametrize("scale", [1e-14, 1e-10, 1e-5])
def test_a_small_motion_is_the_same_screw_traversed_slowly(scale):
    """The per-period twist 1e-10 of the natural size (as at a small eps): the same axis, circles and pitch,
    angle and drift 1e-10 of the natural one. Zero is relative: at 1e-14 the turn of 4e-15 rad a period is far
    below rounding of 1 but not of the motion."""
    w, point = unit([0.3, -0.4, 0.87]), np.cross(unit([0.3, -0.4, 0.87]), [0.2, 0.7, -0.4])
    xi = hand_screw(w, point, 0.37, 0.021)
    s, t = screw_of_twist(xi / PERIOD), screw_of_twist(scale * xi / PERIOD)
    assert t.kind == s.kind == HELIX
    assert t.angle == pytest.approx(scale * s.angle, rel=1e-15)
    np.testing.assert_allclose(t.axis, s.axis, rtol=0, atol=2e-16)
    np.testing.assert_allclose(t.axis_point, point, rtol=0, atol=5e-16)
    assert t.radius == pytest.approx(np.linalg.norm(point), rel=1e-15)
    assert t.pitch == pytest.approx(PERIOD * 0.021 / 0.37, rel=1e-15)
    assert t.along_axis == pytest.approx(scale * 0.021, rel=2e-15)


def test_as_the_rotation_vanishes_the_path_tends_continuously_to_the_straight_line():
    """theta -> 0 at a fixed translation: the circles grow like 1/theta, the positions after n periods (closed form,
    against matrix powers) tend to n c, by O(n^2 theta |c|), on both sides of the point where the kind turns to a
    straight line; the long-time velocity jumps there (it is (w . c) w, then c)."""
    v, w = np.array([0.02, 0.01, -0.005]), unit([0.3, -0.4, 0.87])
    n = np.arange(0, 1001, 50)
    kinds, gaps = [], []
    for theta in 10.0 ** -np.arange(1.0, 17.0):
        g = se3_exp(np.concatenate([v, theta * w]))
        s = screw_of(g)
        kinds.append(s.kind)
        exact = np.stack([np.linalg.matrix_power(g, int(k))[:3, 3] for k in n])
        np.testing.assert_allclose(s.position(n), exact, rtol=0, atol=2e-13 * np.abs(exact).max())
        line = n[:, None] * g[:3, 3]
        gap = float(np.abs(exact - line).max())
        assert gap <= 0.6 * n[-1] ** 2 * theta * np.linalg.norm(v)
        gaps.append(gap)
        if s.kind == HELIX:  # the classical axis of a constant twist (v, omega): through omega x v / |omega|^2
            np.testing.assert_allclose(s.axis_point, np.cross(w, v) / theta, rtol=0, atol=1e-15 / theta)
            assert s.radius * theta == pytest.approx(np.linalg.norm(np.cross(w, v)), rel=1e-15)
            assert s.pitch * theta == pytest.approx(PERIOD * (w @ v), rel=1e-14)
    assert kinds[0] == HELIX and kinds[-1] == STRAIGHT and STRAIGHT not in kinds[:8]  # theta 1e-8: still a helix
    assert kinds == sorted(kinds, key=lambda k: k == STRAIGHT)  # turns once, and stays
    slopes = np.array(gaps[5:10]) / 10.0 ** -np.arange(6.0, 11.0)  # theta 1e-6 to 1e-10: the gap is linear in theta
    assert slopes.max() == pytest.approx(slopes.min(), rel=2e-4), slopes  # measured 1.6e-4: O(n theta)


def test_an_error_in_the_rotation_tilts_the_axis_and_a_circle_stays_a_circle():
    """A rotation known to ``error`` has its axis known to ``error / theta``: a circle (radius 1000, turn 1e-5 a
    period) whose rotation carries an error of 1e-13 about another axis has a drift along the computed axis of
    1e-10, which is not a drift (the stated error of the motion is 4e-13); without an error it is one."""
    w = unit([0.0, 0.0, 1.0])
    g = se3_exp(hand_screw(w, np.array([1000.0, 0.0, 0.0]), 1e-5, 0.0))
    tilted = g.copy()
    tilted[:3, :3] = g[:3, :3] @ se3_exp(np.array([0, 0, 0, 0, 1e-13, 0]))[:3, :3]  # towards c
    s = screw_of(tilted, error=4e-13)
    assert s.kind == CIRCLE and s.radius == pytest.approx(1000.0, rel=1e-7)
    assert abs(s.axis @ tilted[:3, 3]) > 100 * 4e-13  # the computed axis is tilted by 1e-8: 1e-10 along it
    assert screw_of(tilted).kind == HELIX  # at rounding only, the 1e-10 is resolved
