"""Tree swimmers in 3D: the chain reproduces the line, the curvature and the integrated motion agree, symmetries hold.

Independent checks: the line's finite-amplitude models and triplet theory, the 3D tensors of test_mobility_3d,
a central-difference loop of the connection with 4 x 4 matrix commutators, and scipy's DOP853 on quaternions.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_mobility_3d import LENGTH, MU, mobility_3d

from optstroke import Swimmer
from optstroke.errors import ContactError, ProblemError
from optstroke.physics.line.exact import exact
from optstroke.physics.line.leading_order import leading_order, to_vector
from optstroke.physics.stroke import FourierStroke
from optstroke.physics.tree.balance import body_twist, connection
from optstroke.physics.tree.curvature import curvature, tree_forms, tree_leading_order
from optstroke.physics.tree.exact import check_tree_no_contact, tree_exact
from optstroke.physics.tree.geometry import TreeSwimmer
from optstroke.physics.tree.mobility import mobility_matrices

TETRA = [[0.9428, 0.0, -0.3333], [-0.4714, -0.8165, -0.3333], [-0.4714, 0.8165, -0.3333], [0.0, 0.0, 1.0]]


def tetrahedral(eps: float | None = 0.05, delta: float | None = 0.1) -> TreeSwimmer:
    """Four equal spheres on four arms from a massless hub (the issue's example)."""
    return TreeSwimmer((0.0, 1.0, 1.0, 1.0, 1.0), (1.0,) * 4, (0, 0, 0, 0), TETRA, eps, delta)


def v_shape(theta: float = 2.0, eps: float | None = 0.05, delta: float | None = 0.1) -> TreeSwimmer:
    """Three spheres, a chain bent at the middle sphere by the angle theta, in the xy plane."""
    d1 = (1.0, 0.0, 0.0)
    d2 = (-np.cos(theta), np.sin(theta), 0.0)
    return TreeSwimmer((1.0, 1.2, 0.8), (1.0, 1.1), (0, 1), (d1, d2), eps, delta)


def random_stroke(arms: int, harmonics: int = 2, seed: int = 3, scale: float = 0.5) -> FourierStroke:
    rng = np.random.default_rng(seed)
    return FourierStroke(scale * rng.normal(size=(arms, harmonics)), scale * rng.normal(size=(arms, harmonics)))


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(angle * np.asarray(axis) / np.linalg.norm(axis)).as_matrix()


# ----- the chain is the line swimmer ------------------------------------------------------------------------------
LINE = Swimmer((0.7, 1.4, 0.9, 1.0), (1.2, 0.8, 1.0), 0.2, 0.2)


@pytest.mark.parametrize("model", ["friction", "oseen", "rpy"])
def test_chain_given_as_a_tree_equals_the_line_swimmer(model):
    stroke = random_stroke(3)
    line = exact(LINE, stroke, model)
    for direction in ((1.0, 0.0, 0.0), (0.48, -0.6, 0.64)):
        tree = TreeSwimmer.from_swimmer(LINE, direction)
        ours = tree_exact(tree, stroke, model)
        along = ours.mean_twist[:3] @ np.asarray(direction)
        assert along == pytest.approx(line.velocity, rel=1e-10, abs=0)
        assert ours.power == pytest.approx(line.power, rel=1e-10, abs=0)
        sideways = ours.mean_twist[:3] - along * np.asarray(direction)
        assert np.abs(sideways).max() < 1e-10 * abs(line.velocity)
        assert np.abs(ours.mean_twist[3:]).max() < 1e-14  # no rotation, spin set to zero


def test_chain_reports_its_line_swimmer_and_triplet_velocity():
    tree = TreeSwimmer.from_swimmer(LINE)
    assert tree.line_swimmer() == LINE
    assert TreeSwimmer.from_swimmer(LINE, (0.0, 0.0, -1.0)).chain_direction.tolist() == [0.0, 0.0, -1.0]
    assert tetrahedral().line_swimmer() is None and v_shape().line_swimmer() is None


def test_chain_curvature_tends_to_the_triplet_theory_at_order_delta():
    stroke = random_stroke(3)
    v = float(leading_order(Swimmer(LINE.radii, LINE.arms), stroke).velocity_coefficient)
    tree = TreeSwimmer.from_swimmer(Swimmer(LINE.radii, LINE.arms))
    deltas = np.array([0.004, 0.002, 0.001])
    errors = []
    for d in deltas:
        twist = tree_forms(tree, "rpy", d).twist_coefficient(stroke)
        assert np.abs(twist[1:]).max() < 1e-12 * abs(twist[0])
        errors.append(abs(twist[0] / d - v))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - 1.0) < 0.1), orders  # difference O(delta)
    assert errors[-1] < 2e-3 * abs(v)


def test_chain_power_tends_to_the_line_power_coefficient():
    stroke = random_stroke(3)
    p = float(leading_order(Swimmer(LINE.radii, LINE.arms), stroke).power_coefficient)
    tree = TreeSwimmer.from_swimmer(Swimmer(LINE.radii, LINE.arms))
    assert tree_forms(tree, "rpy", 0.0).power_coefficient(stroke) == pytest.approx(p, rel=1e-12)
    assert tree_forms(tree, "rpy", 1e-4).power_coefficient(stroke) == pytest.approx(p, rel=1.5e-4)  # measured 4.8e-5


# ----- hydrodynamics ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("model", ["oseen", "rpy"])
def test_mobility_matches_the_dimensional_3d_tensors(model):
    rng = np.random.default_rng(0)
    radii = np.array([0.7, 1.3, 1.0, 1.0])
    delta = 0.2
    pos = 2.0 * rng.normal(size=(5, 4, 3))
    ours = mobility_matrices(pos, radii, delta, model)
    rref = 2 * delta * LENGTH / 3
    ref = mobility_3d(LENGTH * pos, rref * radii, model) * (6 * np.pi * MU * rref)
    assert np.allclose(ours, ref, rtol=1e-12, atol=0)


def test_free_swimming_force_and_torque_vanish_and_hubs_carry_nothing():
    tree = tetrahedral()
    lengths = tree.arm_array + 0.1 * np.array([0.3, -0.2, 0.5, 0.1])
    c = connection(tree, lengths, "rpy")
    f = c.force.reshape(tree.n_spheres, 3, tree.n_arms)
    r = tree.sphere_positions(lengths)
    assert np.abs(f.sum(axis=0)).max() < 1e-13
    levi = np.zeros((3, 3, 3))
    levi[0, 1, 2] = levi[1, 2, 0] = levi[2, 0, 1] = 1.0
    levi[0, 2, 1] = levi[2, 1, 0] = levi[1, 0, 2] = -1.0
    torque = np.einsum("ijk,sj,skm->im", levi, r, f)  # sum_s r_s x f_s, per arm rate
    assert np.abs(torque).max() < 1e-13
    g = c.power_matrix()
    assert np.linalg.eigvalsh(g).min() > 0  # every arm rate costs power
    assert tree.n_spheres == 4 and tree.n_nodes == 5


def test_power_form_is_positive_definite():
    for tree in (tetrahedral(), v_shape(), TreeSwimmer.from_swimmer(LINE)):
        q = tree_forms(tree).power_form(3)
        assert np.allclose(q, q.T)
        assert np.linalg.eigvalsh(q).min() > 1e-6
        stroke = random_stroke(tree.n_arms, 3, seed=5)
        x = to_vector(stroke)
        assert x @ q @ x == pytest.approx(float(tree_forms(tree).power_coefficient(stroke)), rel=1e-12)


def test_twist_forms_agree_with_the_correlations():
    tree = tetrahedral()
    forms = tree_forms(tree)
    stroke = random_stroke(4, 3, seed=8)
    x = to_vector(stroke)
    q = forms.twist_forms(3)
    assert np.allclose(np.einsum("i,jik,k->j", x, q, x), forms.twist_coefficient(stroke), rtol=1e-12, atol=1e-15)


# ----- curvature and integration ----------------------------------------------------------------------------------
def hat(xi: np.ndarray) -> np.ndarray:
    u, w = xi[:3], xi[3:]
    m = np.zeros((4, 4))
    m[:3, :3] = [[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]
    m[:3, 3] = u
    return m


def vee(m: np.ndarray) -> np.ndarray:
    return np.array([m[0, 3], m[1, 3], m[2, 3], m[2, 1], m[0, 2], m[1, 0]])


@pytest.mark.parametrize("make", [tetrahedral, v_shape])
def test_curvature_against_a_central_difference_loop_of_the_connection(make):
    tree = make()
    rest = tree.arm_array
    a0 = connection(tree, rest, "rpy").twist
    h = 1e-5
    m = tree.n_arms
    da = []
    for a in range(m):
        e = np.zeros(m)
        e[a] = h
        da.append((connection(tree, rest + e, "rpy").twist - connection(tree, rest - e, "rpy").twist) / (2 * h))
    ours = curvature(tree, "rpy")
    for a in range(m):
        for b in range(m):
            comm = hat(a0[:, a]) @ hat(a0[:, b]) - hat(a0[:, b]) @ hat(a0[:, a])
            ref = da[a][:, b] - da[b][:, a] + vee(comm)
            assert np.allclose(ours[a, b], ref, rtol=1e-7, atol=1e-9 * np.abs(ours).max())


def test_small_eps_integration_tends_to_the_leading_order_for_a_rotating_swimmer():
    stroke = random_stroke(4)
    errors = []
    for eps in (0.02, 0.01, 0.005):
        tree = tetrahedral(eps, 0.1)
        lo = tree_leading_order(tree, stroke).mean_twist
        ex = tree_exact(tree, stroke, "rpy", steps=256).mean_twist
        assert np.linalg.norm(lo[3:]) > 1e-3 * eps**2 and np.linalg.norm(lo[:3]) > 1e-4 * eps**2  # it rotates
        # translation and rotation separately: each part's sign and size is checked
        errors.append([np.linalg.norm(ex[p] - lo[p]) / np.linalg.norm(lo[p]) for p in (slice(0, 3), slice(3, 6))])
    errors = np.array(errors)
    orders = np.log2(errors[:-1] / errors[1:])
    assert np.all(np.abs(orders - 1.0) < 0.15), (errors, orders)  # relative difference O(eps)
    assert np.all(errors[-1] < [0.05, 5e-3])


def quaternion_reference(tree: TreeSwimmer, stroke: FourierStroke, model: str) -> np.ndarray:
    """Mean twist by DOP853 on (c, unit quaternion), an independent integrator."""
    from scipy.integrate import solve_ivp
    from scipy.spatial.transform import Rotation

    def rhs(t, y):
        lt, dlt = stroke.evaluate(np.array([t]))
        xi, _ = body_twist(tree, tree.arm_array + tree.eps * lt[:, 0], tree.eps * dlt[:, 0], model)
        w, x, yq, z = y[3:]
        qmat = Rotation.from_quat([x, yq, z, w]).as_matrix()  # scipy order (x, y, z, w)
        ox, oy, oz = xi[3:]
        dq = 0.5 * np.array(
            [-x * ox - yq * oy - z * oz, w * ox + yq * oz - z * oy, w * oy + z * ox - x * oz, w * oz + x * oy - yq * ox]
        )
        return np.concatenate([qmat @ xi[:3], dq])

    sol = solve_ivp(rhs, (0, 2 * np.pi), [0, 0, 0, 1, 0, 0, 0], method="DOP853", rtol=1e-11, atol=1e-14)
    w, x, yq, z = sol.y[3:, -1]
    rotvec = Rotation.from_quat([x, yq, z, w]).as_rotvec()
    return np.concatenate([sol.y[:3, -1], rotvec]) / (2 * np.pi)


@pytest.fixture(scope="module")
def large_amplitude() -> tuple[TreeSwimmer, FourierStroke, np.ndarray]:
    """A rotating tetrahedral swimmer at eps = 0.3, its stroke and the DOP853 reference of its mean twist."""
    tree = tetrahedral(0.3, 0.2)
    stroke = random_stroke(4, 1, seed=2, scale=0.6)
    return tree, stroke, quaternion_reference(tree, stroke, "rpy")


def test_magnus_integration_matches_dop853_on_quaternions_at_large_amplitude(large_amplitude):
    tree, stroke, ref = large_amplitude
    ours = tree_exact(tree, stroke, "rpy")
    assert np.linalg.norm(ref[3:]) > 1e-3  # a real rotation
    # measured 1.2e-12 of the largest component: DOP853's own error at rtol 1e-11
    assert np.allclose(ours.mean_twist, ref, rtol=0, atol=4e-12 * np.abs(ref).max())
    assert ours.integration_error < 4e-12 * np.abs(ref).max()


def test_integration_error_estimate_is_the_true_error_against_dop853(large_amplitude):
    """At 32 and 64 Magnus steps the Richardson estimate of the fourth-order error is the difference from the
    DOP853 reference: measured within 0.3 % and 0.07 %."""
    tree, stroke, ref = large_amplitude
    for steps in (32, 64):
        coarse = tree_exact(tree, stroke, "rpy", steps=steps)
        true = np.abs(coarse.mean_twist - ref).max()
        assert true > 1e-9 * np.abs(ref).max()  # a thousand times the reference's own error (above)
        assert coarse.integration_error == pytest.approx(true, rel=1e-2)


# ----- symmetries -------------------------------------------------------------------------------------------------
def test_rotating_the_geometry_rotates_the_twist():
    base = tetrahedral(0.1, 0.1)
    rot = rotation([0.3, -1.0, 0.5], 0.9)
    turned = TreeSwimmer(base.radii, base.arms, base.parents, [tuple(rot @ d) for d in base.direction_array], 0.1, 0.1)
    stroke = random_stroke(4)
    for f in (lambda t: tree_leading_order(t, stroke).twist_coefficient, lambda t: tree_exact(t, stroke).mean_twist):
        a, b = f(base), f(turned)
        assert np.allclose(b[:3], rot @ a[:3], rtol=0, atol=1e-10 * np.abs(a).max())
        assert np.allclose(b[3:], rot @ a[3:], rtol=0, atol=1e-10 * np.abs(a).max())


def test_planar_swimmer_stays_in_its_plane():
    tree = v_shape(2.0, 0.1, 0.1)
    stroke = random_stroke(2)
    lo = tree_leading_order(tree, stroke).twist_coefficient
    ex = tree_exact(tree, stroke, "rpy").mean_twist
    for twist in (lo, ex):
        scale = np.abs(twist).max()
        assert abs(twist[2]) < 1e-12 * scale and np.abs(twist[3:5]).max() < 1e-12 * scale  # Uz, Wx, Wy
        assert abs(twist[5]) > 1e-3 * scale and np.abs(twist[:2]).max() > 1e-3 * scale


def test_mirror_images_swim_mirrored():
    base = tetrahedral(0.1, 0.1)
    mirror = np.diag([1.0, -1.0, 1.0]) @ rotation([1.0, 1.0, 0.0], 0.4)  # a reflection, det = -1
    dirs = [tuple(mirror @ d) for d in base.direction_array]
    image = TreeSwimmer(base.radii, base.arms, base.parents, dirs, 0.1, 0.1)
    stroke = random_stroke(4)
    for f in (lambda t: tree_leading_order(t, stroke).twist_coefficient, lambda t: tree_exact(t, stroke).mean_twist):
        a, b = f(base), f(image)
        tol = 1e-10 * np.abs(a).max()
        assert np.allclose(b[:3], mirror @ a[:3], rtol=0, atol=tol)  # a vector
        assert np.allclose(b[3:], -mirror @ a[3:], rtol=0, atol=tol)  # a pseudo-vector: det(mirror) = -1


# ----- bad geometry -----------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs,key,fragment",
    [
        ({"directions": [[0.0, 0.0, 0.0]] + TETRA[1:]}, "swimmer.directions[0]", "zero vector"),
        ({"directions": [[1.0, 0.0]] + TETRA[1:]}, "swimmer.directions[0]", "three numbers"),
        ({"directions": TETRA[:3]}, "swimmer.directions", "one [x, y, z] direction per arm"),
        ({"parents": [0, 0, 0, 4]}, "swimmer.parents[3]", "to itself"),
        ({"parents": [0, 3, 2, 0]}, "swimmer.parents", "cycle"),
        ({"parents": [0, 0, 9, 0]}, "swimmer.parents[2]", "node number"),
        ({"parents": [0, 0, 0]}, "swimmer.parents", "one parent node per arm"),
        ({"radii": (0.0, 1.0, 1.0, 0.0, 0.0)}, "swimmer.radii", "at least 3 spheres"),
        ({"radii": (0.0, 1.0, 1.0, 1.0)}, "swimmer.radii", "one entry per node"),
        ({"radii": (0.0, 1.0, -1.0, 1.0, 1.0)}, "swimmer.radii[2]", ">= 0"),
        ({"delta": 1.4}, "swimmer.delta", "overlap at rest"),
    ],
)
def test_bad_geometry_is_refused_naming_the_key(kwargs, key, fragment):
    args = {"radii": (0.0, 1.0, 1.0, 1.0, 1.0), "arms": (1.0,) * 4, "parents": (0, 0, 0, 0), "directions": TETRA}
    args.update({"delta": 0.1, **kwargs})
    with pytest.raises(ProblemError) as info:
        TreeSwimmer(**args)
    assert info.value.key == key and fragment in info.value.message


def test_directions_are_normalised_and_the_lengths_kept():
    tree = tetrahedral()
    assert np.allclose(np.linalg.norm(tree.direction_array, axis=1), 1.0, rtol=1e-15)
    assert tree.direction_norms[3] == 1.0 and tree.direction_norms[0] != 1.0


def test_spheres_on_a_line_that_leave_it_are_refused():
    # spheres at x = 0, 1, 2 at rest, the middle one reached through a hub off the line
    s = 1 / np.sqrt(2)
    with pytest.raises(ProblemError, match="spin about that line"):
        TreeSwimmer((1.0, 0.0, 1.0, 1.0), (s, s, 2.0), (0, 1, 0), [(s, s, 0.0), (s, -s, 0.0), (1.0, 0.0, 0.0)])


def test_friction_is_refused_off_the_line_and_contact_is_caught():
    with pytest.raises(ProblemError, match="friction"):
        tree_exact(tetrahedral(), random_stroke(4), "friction")
    tree = tetrahedral(0.9, 0.3)
    with pytest.raises(ContactError, match="touch"):
        check_tree_no_contact(tree, FourierStroke(-np.ones((4, 1)), np.zeros((4, 1))))


def test_finite_amplitude_gradient_matches_central_differences():
    from optstroke.physics.line.leading_order import from_vector
    from optstroke.physics.tree.sensitivity import tree_exact_gradient

    tree = tetrahedral(0.2, 0.1)
    stroke = random_stroke(4, 1, seed=6)
    ours = tree_exact_gradient(tree, stroke, steps=128, samples=64)
    value = tree_exact(tree, stroke, steps=128, samples=64)
    assert np.allclose(ours.mean_twist, value.mean_twist, rtol=0, atol=1e-15)
    assert ours.power == pytest.approx(value.power, rel=1e-14)
    x, h = to_vector(stroke), 1e-5
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = h
        up = tree_exact(tree, from_vector(x + e, 4), steps=128, samples=64)
        down = tree_exact(tree, from_vector(x - e, 4), steps=128, samples=64)
        fd = (up.mean_twist - down.mean_twist) / (2 * h)
        assert np.allclose(ours.twist_gradient[:, j], fd, rtol=0, atol=1e-7 * np.abs(ours.twist_gradient).max())
        assert ours.power_gradient[j] == pytest.approx((up.power - down.power) / (2 * h), rel=1e-7)


@pytest.mark.parametrize("model", ["friction", "rpy"])
def test_a_hub_in_a_chain_carries_no_force(model):
    # spheres at 0, 1, 2 with a massless hub half-way along the first arm: the line swimmer whose first arm
    # is the sum of the tree's first two
    tree = TreeSwimmer((1.0, 0.0, 1.0, 1.0), (0.5, 0.5, 1.0), None, None, 0.2, 0.2)
    line = Swimmer((1.0, 1.0, 1.0), (1.0, 1.0), 0.2, 0.2)
    stroke = random_stroke(3, 2, seed=9, scale=0.3)
    combined = FourierStroke(
        np.stack([stroke.cos[0] + stroke.cos[1], stroke.cos[2]]),
        np.stack([stroke.sin[0] + stroke.sin[1], stroke.sin[2]]),
    )
    ours, ref = tree_exact(tree, stroke, model), exact(line, combined, model)
    assert ours.mean_twist[0] == pytest.approx(ref.velocity, rel=1e-10, abs=0)
    assert ours.power == pytest.approx(ref.power, rel=1e-10, abs=0)
    assert tree.line_swimmer() is None and tree.collinear_axis is not None


def test_without_interactions_a_tree_rotates_but_does_not_translate():
    # delta = 0: the drag-weighted centroid stays put in the world, so the net translation of o is O(eps^3);
    # a wrong bracket sign or reference point would leave an O(eps^2) translation here
    stroke = random_stroke(4)
    tree = TreeSwimmer((0.0, 0.7, 1.3, 1.1, 0.9), (1.0, 1.2, 0.9, 1.0), (0, 0, 0, 0), TETRA)
    free = tree_forms(tree, "rpy", 0.0).twist_coefficient(stroke)
    assert np.abs(free[:3]).max() < 1e-14 * np.abs(free[3:]).max()
    assert np.linalg.norm(free[3:]) > 0.05
    small = [tree_forms(tree, "rpy", d).twist_coefficient(stroke)[:3] for d in (0.01, 0.02)]
    assert np.allclose(small[1], 2 * small[0], rtol=0.05)  # translation grows like delta


def test_motion_over_periods_repeats_the_net_motion_of_one():
    from optstroke.physics.tree.exact import tree_motion

    tree = tetrahedral(0.2, 0.1)
    stroke = random_stroke(4, 1, seed=4)
    tau, g = tree_motion(tree, stroke, "rpy", periods=2, steps_per_period=128)
    one = tree_exact(tree, stroke, "rpy", steps=128).net_motion
    assert tau.shape == (257,) and tau[-1] == pytest.approx(4 * np.pi)
    assert np.allclose(g[0], np.eye(4)) and np.allclose(g[128], one, atol=1e-14)
    assert np.allclose(g[256], one @ one, atol=1e-14)
    assert np.allclose(g[:, :3, :3] @ np.swapaxes(g[:, :3, :3], 1, 2), np.eye(3), atol=1e-13)  # rotations
