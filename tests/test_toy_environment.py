"""The seam for the wall: a toy environment (tests/toy_environment.py) whose self blocks depend on the positions,
passed to the tree's connection with no edit to the package, checked against a force and torque balance solved
by hand, against free space far from the plane, and by the conformance check (docs/contributing.md)."""

from __future__ import annotations

import numpy as np
import pytest
from toy_environment import SelfTermsPlane

from optstroke.errors import ProblemError
from optstroke.physics.hydro import registry
from optstroke.physics.hydro.conformance import ConformanceError, check_model
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.tree.balance import body_twist
from optstroke.physics.tree.geometry import TreeSwimmer
from optstroke.physics.tree.mobility import mobility_matrices

TREE = TreeSwimmer(
    radii=(1.0, 0.8, 1.2, 1.0),
    arms=(1.0, 0.9, 1.1),
    parents=(0, 1, 1),
    directions=((1.0, 0.0, 0.0), (0.0, 0.6, 0.8), (0.5, -0.5, 0.7071)),
    eps=0.1,
    delta=0.1,
)
LENGTHS = np.array([1.03, 0.88, 1.12])
RATES = np.array([0.3, -0.5, 0.2])


def by_hand(plane: SelfTermsPlane) -> np.ndarray:
    """(U, Omega) from u_i = U + Omega x r_i + shape rate, f = M^-1 u, sum f = 0, sum r x f = 0, M written out."""
    r = TREE.sphere_positions(LENGTHS)  # relative to the reference point, body frame
    radii = np.asarray(TREE.sphere_radii)
    a = 2 * TREE.delta / 3 * radii
    s = r.shape[0]
    mob = mobility_matrices(r, radii, TREE.delta, "rpy")  # free space
    n = np.asarray(plane.normal)
    for i in range(s):
        h = plane.height + r[i] @ n
        c = 9 * a[i] / (16 * h)
        mob[3 * i : 3 * i + 3, 3 * i : 3 * i + 3] = (np.eye(3) - c * (np.eye(3) + np.outer(n, n))) / radii[i]
    res = np.linalg.inv(mob)
    shape = (np.swapaxes(TREE.arm_displacements, 1, 2) @ RATES).reshape(3 * s)  # dX_i/dt

    def cross(v):
        return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])

    k = np.vstack([np.hstack([np.eye(3), -cross(r[i])]) for i in range(s)])  # u_i = U + Omega x r_i
    total = np.vstack([np.hstack([np.eye(3)] * s), np.hstack([cross(r[i]) for i in range(s)])])  # (sum f, sum r x f)
    return np.linalg.solve(total @ res @ k, -total @ res @ shape)


@pytest.mark.parametrize("height", [0.6, 1.5])
def test_the_connection_near_the_toy_plane_is_the_balance_solved_by_hand(height):
    plane = SelfTermsPlane(height)
    twist, _ = body_twist(TREE, LENGTHS, RATES, "rpy", environment=plane)
    free, _ = body_twist(TREE, LENGTHS, RATES, "rpy")
    expected = by_hand(plane)
    assert np.abs(twist - expected).max() < 1e-14 * np.abs(expected).max()
    assert np.abs(twist - free).max() > 1e-4 * np.abs(free).max()  # the plane changes the motion visibly


def test_far_from_the_toy_plane_the_motion_tends_to_free_space_as_one_over_the_height():
    free, _ = body_twist(TREE, LENGTHS, RATES, "rpy")
    gaps = [
        np.abs(body_twist(TREE, LENGTHS, RATES, "rpy", environment=SelfTermsPlane(h))[0] - free).max()
        for h in (1e3, 1e4, 1e5)
    ]
    assert gaps[0] < 1e-4 * np.abs(free).max()
    assert gaps[0] / gaps[1] == pytest.approx(10, rel=1e-3)  # the self terms fall as a / h
    assert gaps[1] / gaps[2] == pytest.approx(10, rel=1e-4)


def test_the_toy_plane_passes_the_conformance_check_and_refuses_a_resistance():
    for name in ("oseen", "rpy"):
        check_model(registry.lookup(name), environment=SelfTermsPlane(2.0))
    with pytest.raises(ConformanceError, match="in toy plane"):
        check_model(registry.lookup("friction"), environment=SelfTermsPlane(2.0))
    line = TreeSwimmer.from_swimmer(Swimmer((1.0, 1.0, 1.0), (1.0, 1.0), 0.1, 0.1))
    with pytest.raises(ProblemError, match="friction is a resistance model; the toy plane needs a mobility"):
        body_twist(line, line.arm_array, np.ones(2), "friction", environment=SelfTermsPlane(2.0))
