"""The wall's mobility (optstroke/physics/hydro/wall.py) against code nobody here wrote and independent evaluations.

* pystokes' wall-bounded mobility (``pystokes.wallBounded.Rbm.mobilityTT``): the self blocks, and the point-force
  (Blake) part of the pair blocks (pystokes' finite-size pair terms are not Swan and Brady's, and not exactly
  symmetric). Skipped where pystokes is absent; ``.ci/pystokes`` installs it and runs this file (docs/wall.md).
* Blake's tensor, written below in its own index form (Blake 1971), averaged over the two spheres' surfaces by
  quadrature (no Faxen operator, no derivative): the mean-value theorem of Stokes flow makes the Faxen form the
  exact surface average, so this is the whole pair block, unequal radii included.
* The single sphere: Faxen's parallel series and Brenner's exact perpendicular mobility (its infinite sum).
* Far from the wall, free space; the symmetries of a plane; the conformance check, and broken walls it rejects.
* The tree's body twist at a pose near the wall.
"""

from __future__ import annotations

import numpy as np
import pytest

from optstroke.errors import ProblemError
from optstroke.physics.hydro import conformance, registry, wall
from optstroke.physics.hydro.environment import FREE_SPACE
from optstroke.physics.hydro.matrices import normalised_grand
from optstroke.physics.hydro.model import HydroModel, arm_unit_radii
from optstroke.physics.hydro.wall import Wall
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.tree.balance import body_twist, connection
from optstroke.physics.tree.geometry import TreeSwimmer

RPY, OSEEN = registry.lookup("rpy"), registry.lookup("oseen")
EYE = np.eye(3)
Z = np.array([0.0, 0.0, 1.0])


# ----- Blake's tensor, written here (wall z = 0, normal +z, absolute positions, units of 1 / 8 pi mu) -----------
def length(r: np.ndarray) -> np.ndarray:
    """``|r|`` (..., 1, 1), complex-safe."""
    return np.sqrt(np.einsum("...d,...d->...", r, r))[..., None, None]


def oseen_tensor(r: np.ndarray) -> np.ndarray:
    """``S_ij = delta_ij / r + r_i r_j / r^3`` (..., 3, 3)."""
    n = length(r)
    return EYE / n + r[..., :, None] * r[..., None, :] / n**3


def blake_image(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Blake's image system at ``x`` of a unit point force at ``y`` (..., 3, 3): ``-S(R) + 2 h M_jk d/dR_k (h R_i /
    R^3 - S_i3(R))``, ``R = x - y*``, ``h = y_3``, ``M = diag(1, 1, -1)`` (Blake 1971, eq. 11)."""
    h = y[..., 2][..., None, None]
    big_r = x - y * np.array([1.0, 1.0, -1.0])
    n = length(big_r)
    ri, rk = big_r[..., :, None], big_r[..., None, :]
    r3 = big_r[..., 2][..., None, None]
    e3i = np.broadcast_to(Z[:, None], ri.shape)
    e3k = np.broadcast_to(Z[None, :], rk.shape)
    d_dipole = h * (EYE / n**3 - 3 * ri * rk / n**5)  # d/dR_k of h R_i / R^3
    d_stokeslet = -e3i * rk / n**3 + (EYE * r3 + ri * e3k) / n**3 - 3 * ri * r3 * rk / n**5  # of S_i3
    return -oseen_tensor(big_r) + 2 * h * (d_dipole - d_stokeslet) * np.array([1.0, 1.0, -1.0])


def blake(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Blake's tensor: the Oseen tensor and its image system."""
    return oseen_tensor(x - y) + blake_image(x, y)


def sphere_rule(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Points (2 n^2, 3) on the unit sphere and weights summing to 1: Gauss-Legendre in cos(theta) x trapezoid."""
    c, wc = np.polynomial.legendre.leggauss(n)
    phi = np.pi * np.arange(2 * n) / n
    s = np.sqrt(1 - c**2)
    pts = np.stack([np.outer(s, np.cos(phi)), np.outer(s, np.sin(phi)), np.outer(c, np.ones(2 * n))], axis=-1)
    return pts.reshape(-1, 3), np.repeat(wc / 2, 2 * n) / (2 * n)


def surface_average(kernel, xi, ai, xj, aj, n: int = 20) -> np.ndarray:
    """``<kernel(x, y)>`` over x on sphere (xi, ai) and y on sphere (xj, aj) (3, 3)."""
    pts, w = sphere_rule(n)
    out = np.zeros((3, 3))
    y = xj + aj * pts
    for k in range(0, len(pts), 100):  # rows in chunks: bounded memory
        x = xi + ai * pts[k : k + 100]
        out += np.einsum("p,q,pqij->ij", w[k : k + 100], w, kernel(x[:, None, :], y[None, :, :]))
    return out


# ----- helpers --------------------------------------------------------------------------------------------------
def rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def in_wall_frame(wall_: Wall, positions: np.ndarray) -> np.ndarray:
    """Absolute positions over Blake's wall (z = 0, normal +z) of positions relative to the reference point,
    with a rotation taking the wall's normal to +z."""
    n = wall_.unit_normal
    v = np.cross(n, Z)
    c = float(n @ Z)
    if np.linalg.norm(v) < 1e-12:
        q = EYE if c > 0 else np.diag([1.0, -1.0, -1.0])
    else:
        vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
        q = EYE + vx + vx @ vx / (1 + c)
    return positions @ q.T + wall_.height * Z, q


def near_wall(wall_: Wall, close: float = 0.5, s: int = 4):
    """A sampler of the conformance check's configurations (``s`` spheres, half of them chains in near contact)
    moved along the normal so that the lowest sphere nearly touches the wall: gaps from 1e-6 to 0.1 of the
    smallest radius in a fraction ``close`` of them, up to 1 arm otherwise."""
    n = wall_.unit_normal

    def sample(rng: np.random.Generator, count: int) -> tuple[np.ndarray, np.ndarray]:
        radii, xs = conformance.configurations(rng, count, s)
        a = arm_unit_radii(radii, conformance.DELTA)
        near = rng.uniform(size=count) < close
        gap = np.where(near, a.min() * 10 ** rng.uniform(-6, -1, count), rng.uniform(0, 1, count))
        shift = wall_.height + np.min(xs @ n - a, axis=-1) - gap
        return radii, xs - shift[:, None, None] * n

    return sample


def blocks(model: HydroModel, wall_, x: np.ndarray, a: np.ndarray) -> np.ndarray:
    return wall_.blocks(model, x, a)


def fitted_exponent(x: np.ndarray, y: np.ndarray) -> float:
    return float(np.polyfit(np.log(x), np.log(np.abs(y)), 1)[0])


# ----- the test's own Blake tensor ----------------------------------------------------------------------------
def test_the_blake_tensor_written_here_vanishes_on_the_wall_and_is_divergence_free():
    rng = np.random.default_rng(1)
    y = np.column_stack([rng.uniform(-1, 1, (50, 2)), rng.uniform(0.1, 2, 50)])
    on_wall = np.column_stack([y[:, :2] + rng.uniform(-2, 2, (50, 2)), np.zeros(50)])
    scale = np.abs(oseen_tensor(on_wall - y)).max()
    assert np.abs(blake(on_wall, y)).max() < 1e-15 * scale
    x = y + rng.uniform(-1, 1, (50, 3)) + np.array([0.0, 0.0, 0.2])
    x[:, 2] = np.abs(x[:, 2]) + 0.05
    step = 1e-30  # complex step: d G_ij / d x_i summed over i
    div = sum(blake(x + 1j * step * EYE[i], y).imag[:, i, :] / step for i in range(3))
    gradient_scale = np.abs(blake(x, y)).max(axis=(1, 2)) / np.linalg.norm(x - y, axis=1)
    assert np.max(np.abs(div).max(axis=1) / gradient_scale) < 1e-14


# ----- pystokes -----------------------------------------------------------------------------------------------
#: pystokes' own value of pi (``PI`` in pystokes/wallBounded.pyx): its mobilities are divided by it, so the
#: comparison below multiplies by it, and measures the formulas, not a rounding of pi (6.6e-14 relative).
PYSTOKES_PI = 3.14159265359
NEEDS_PYSTOKES = "pystokes (wall-bounded mobility, code nobody here wrote) is not installed; run .ci/pystokes"


def pystokes_mobility(pystokes, x: np.ndarray, radius: float) -> np.ndarray:
    """pystokes' grand mobility (3N, 3N) of equal spheres at absolute positions ``x`` (N, 3) over the wall z = 0,
    viscosity 1, column by column from ``mobilityTT``, in our layout (sphere by sphere)."""
    count = x.shape[0]
    rbm = pystokes.wallBounded.Rbm(radius=radius, particles=count, viscosity=1.0)
    r = np.ascontiguousarray(x.T.reshape(-1))  # pystokes: all x, then all y, then all z
    out = np.zeros((3 * count, 3 * count))
    for k in range(3):
        for i in range(count):
            force, v = np.zeros(3 * count), np.zeros(3 * count)
            force[k * count + i] = 1.0
            rbm.mobilityTT(v, r, force)
            out[:, 3 * i + k] = v.reshape(3, count).T.reshape(-1)
    return out


def as_matrix(b: np.ndarray) -> np.ndarray:
    s = b.shape[-3]
    return np.swapaxes(b, -3, -2).reshape(*b.shape[:-4], 3 * s, 3 * s)


def test_self_blocks_agree_with_pystokes_for_every_radius_and_height():
    pystokes = pytest.importorskip("pystokes", reason=NEEDS_PYSTOKES)
    rng = np.random.default_rng(2)
    worst = 0.0
    for a in (0.05, 0.2, 0.6):
        for gap in (1e-3, 0.1, 1.0, 10.0):
            w = Wall(a * (1 + gap) + 0.3, tuple(rng.normal(size=3)))
            pos = rng.normal(size=(1, 3))
            pos -= (pos @ w.unit_normal - 0.3)[:, None] * w.unit_normal  # the sphere 0.3 above the reference point
            x, q = in_wall_frame(w, pos)
            theirs = pystokes_mobility(pystokes, x, a) * 6 * PYSTOKES_PI * a  # normalised by the free self mobility
            ours = q @ blocks(RPY, w, pos, np.array([a]))[0, 0] @ q.T
            worst = max(worst, np.abs(ours - theirs).max())
    assert worst < 1e-14  # measured 1.3e-15


def test_the_point_force_part_of_the_pair_blocks_agrees_with_pystokes():
    pystokes = pytest.importorskip("pystokes", reason=NEEDS_PYSTOKES)
    rng = np.random.default_rng(3)
    w = Wall(0.7, (0.3, -0.2, 0.9))
    radii, xs = near_wall(w, close=0.5, s=5)(rng, 8)
    worst = 0.0
    for pos in xs:
        x, q = in_wall_frame(w, pos)
        # pystokes' pair blocks are Blake's tensor plus terms in radius^2: at two radii, extrapolate to zero
        b1, b2 = 1e-3, 2e-3
        m1, m2 = (pystokes_mobility(pystokes, x, b) * 8 * PYSTOKES_PI for b in (b1, b2))
        theirs = (b2**2 * m1 - b1**2 * m2) / (b2**2 - b1**2)
        a = arm_unit_radii(radii, conformance.DELTA)
        ours = blocks(OSEEN, w, pos, a) / (0.75 * np.sqrt(a[:, None] * a[None, :]))[:, :, None, None]
        rotated = np.einsum("ab,ijbc,dc->ijad", q, ours, q)  # into Blake's frame
        for i in range(len(a)):
            for j in range(len(a)):
                if i != j:
                    block = theirs[3 * i : 3 * i + 3, 3 * j : 3 * j + 3]
                    worst = max(worst, np.abs(rotated[i, j] - block).max() / np.abs(block).max())
    assert worst < 1e-13  # measured 1.1e-14 (the extrapolation in radius^2 multiplies rounding by 4/3)


def test_pystokes_pair_blocks_differ_in_the_finite_size_terms_and_are_not_symmetric():
    """Why only the point-force part is compared: at equal radii pystokes' full pair blocks are not Swan and
    Brady's (ours, which the surface averages below confirm) and not symmetric."""
    pystokes = pytest.importorskip("pystokes", reason=NEEDS_PYSTOKES)
    w = Wall(0.5)
    pos = np.array([[0.0, 0.0, 0.0], [0.5, 0.1, 0.3]])
    a = 0.3
    x, _ = in_wall_frame(w, pos)
    theirs = pystokes_mobility(pystokes, x, a) * 6 * PYSTOKES_PI * a
    ours = as_matrix(blocks(RPY, w, pos, np.full(2, a)))
    assert np.abs(theirs - theirs.T).max() > 1e-2 * np.abs(theirs).max()  # measured 2.2e-2
    assert np.abs(theirs[:3, 3:] - ours[:3, 3:]).max() > 1e-2 * np.abs(ours[:3, 3:]).max()  # measured 2.1e-2


# ----- the whole pair block: surface averages of Blake's tensor -----------------------------------------------
def placed(w: Wall, rng: np.random.Generator, a: np.ndarray, gaps: np.ndarray) -> np.ndarray:
    """Positions (s, 3) from the reference point of spheres of radii ``a`` whose gaps to the wall are ``gaps``."""
    pos = rng.uniform(-0.4, 0.4, (len(a), 3))
    return pos + (a + gaps - w.heights(pos))[:, None] * w.unit_normal


def pair_at(w: Wall, rng: np.random.Generator, a: np.ndarray, low: float, high: float) -> np.ndarray:
    """Positions (2, 3) from the reference point of two spheres 1 to 2 radii above the wall (the quadrature
    converges quickly), ``low`` to ``high`` times ``a_1 + a_2`` apart."""
    h, d = a, 0.0
    while d <= abs(h[1] - h[0]):
        h = a + rng.uniform(1.0, 2.0, 2) * a
        d = rng.uniform(low, high) * a.sum()
    rho = np.sqrt(d**2 - (h[1] - h[0]) ** 2)
    phi = rng.uniform(0, 2 * np.pi)
    x0 = np.array([*rng.uniform(-0.5, 0.5, 2), h[0]])
    x = np.array([x0, x0 + [rho * np.cos(phi), rho * np.sin(phi), h[1] - h[0]]])
    _, q = in_wall_frame(w, np.zeros((1, 3)))
    return (x - w.height * Z) @ q


@pytest.mark.parametrize("seed", [4, 5])
def test_the_pair_and_self_blocks_are_surface_averages_of_blakes_tensor_for_unequal_radii(seed):
    rng = np.random.default_rng(seed)
    w = Wall(0.9, tuple(rng.normal(size=3)))
    a = np.array([0.12, 0.3])
    scale = 0.75 * np.sqrt(a[:, None] * a[None, :])[:, :, None, None]
    # far apart (3 to 5 times a_1 + a_2): the whole block, Oseen's part and the image's, averaged over both spheres
    pos = pair_at(w, rng, a, 3.0, 5.0)
    x, q = in_wall_frame(w, pos)
    b = np.einsum("ab,ijbc,dc->ijad", q, blocks(RPY, w, pos, a) / scale, q)  # into Blake's frame
    expected = surface_average(blake, x[0], a[0], x[1], a[1], n=12)
    assert np.abs(b[0, 1] - expected).max() < 1e-13 * np.abs(expected).max()  # measured 3e-15
    # close (1.02 to 1.3 times a_1 + a_2): the wall's part (the free part is RPY's, tests/test_mobility_3d.py)
    pos = pair_at(w, rng, a, 1.02, 1.3)
    x, q = in_wall_frame(w, pos)
    image = (blocks(RPY, w, pos, a) - FREE_SPACE.blocks(RPY, pos, a)) / scale
    image = np.einsum("ab,ijbc,dc->ijad", q, image, q)
    assert np.abs(image - np.swapaxes(image, 0, 1).swapaxes(2, 3)).max() < 1e-15 * np.abs(image).max()
    for i, j in ((0, 1), (0, 0), (1, 1)):  # the self blocks: the image averaged twice over the sphere itself
        expected = surface_average(blake_image, x[i], a[i], x[j], a[j], n=12)
        assert np.abs(image[i, j] - expected).max() < 1e-13 * np.abs(expected).max()  # measured 6e-14 at most


def layer(w: Wall, rng: np.random.Generator, count: int, s: int) -> tuple[np.ndarray, np.ndarray]:
    """Radii and ``count`` configurations of ``s`` spheres all 1e-6 to 0.1 radius above the wall, each (a chain
    along the wall) nearly touching the one before; overlapping ones dropped."""
    radii = rng.uniform(0.5, 1.5, s)
    a = arm_unit_radii(radii, conformance.DELTA)
    _, q = in_wall_frame(w, np.zeros((1, 3)))
    out = []
    while len(out) < count:
        x = np.zeros((s, 3))
        for k in range(1, s):
            phi = rng.uniform(0, 2 * np.pi)
            x[k, :2] = x[k - 1, :2] + (a[k - 1] + a[k]) * (1 + 1e-6) * np.array([np.cos(phi), np.sin(phi)])
        x[:, 2] = a * (1 + 10 ** rng.uniform(-6, -1, s))
        d = np.linalg.norm(x[:, None] - x[None, :], axis=-1) + np.eye(s) * 1e9
        if np.all(d > a[:, None] + a[None, :]):
            out.append((x - w.height * Z) @ q)
    return radii, np.array(out)


def test_rpy_near_a_wall_is_symmetric_and_positive_definite_at_every_configuration_tried():
    rng = np.random.default_rng(6)
    smallest = np.inf
    for s in (2, 4, 6):
        w = Wall(0.6, tuple(rng.normal(size=3)))
        for radii, xs in (near_wall(w, close=0.7, s=s)(rng, 600), layer(w, rng, 200, s)):
            b = normalised_grand(RPY, xs, radii, conformance.DELTA, w)
            assert np.abs(b - np.swapaxes(b, -1, -2)).max() < 2e-15 * np.abs(b).max()  # measured 5e-16
            smallest = min(smallest, float(np.linalg.eigvalsh(b)[:, 0].min()))
    assert smallest > 0  # measured 0.11: spheres within 1e-6 radius of the wall and of each other


# ----- one sphere: the known series ---------------------------------------------------------------------------
def faxen_parallel(x: np.ndarray) -> np.ndarray:
    """Faxen's parallel mobility of a sphere at height h over a wall, ``x = a / h``, through ``x^5``."""
    return 1 - 9 / 16 * x + x**3 / 8 - 45 / 256 * x**4 - x**5 / 16


def brenner_perpendicular(x: np.ndarray) -> np.ndarray:
    """Brenner's (1961) exact mobility of a sphere moving towards a wall, ``1 / lambda`` with ``cosh(alpha) = 1/x``
    and ``lambda = 4/3 sinh(alpha) sum_n n(n+1)/((2n-1)(2n+3)) [(2 sinh((2n+1)alpha) + (2n+1) sinh(2 alpha)) /
    (4 sinh^2((n+1/2)alpha) - (2n+1)^2 sinh^2(alpha)) - 1]``, each bracket divided through by ``exp((2n+1)alpha)``
    (no overflow, no cancellation)."""
    alpha = np.arccosh(1 / np.asarray(x))[..., None]
    n = np.arange(1, 400)
    k = 2 * n + 1
    e = np.exp(-k * alpha)  # 1 / exp((2n+1) alpha)
    sh, sh2 = np.sinh(alpha), np.sinh(2 * alpha)
    numerator = 1 - e**2 + k * sh2 * e  # 2 sinh(k alpha) + k sinh(2 alpha), divided
    denominator = 1 + e**2 - 2 * e - k**2 * sh**2 * e  # 4 sinh^2(k alpha / 2) - k^2 sinh^2(alpha), divided
    bracket = (numerator - denominator) / denominator
    lam = 4 / 3 * sh[..., 0] * np.sum(n * (n + 1) / ((2 * n - 1) * (2 * n + 3)) * bracket, axis=-1)
    return 1 / lam


def single_sphere(normal, x: np.ndarray, a: float = 0.2) -> tuple[np.ndarray, np.ndarray]:
    """Parallel and perpendicular self mobility (in units of the free one) of one sphere at heights ``a / x``."""
    w = Wall(1.0, normal)
    n = w.unit_normal
    t = np.cross(n, [0.3, 0.5, 0.8])
    t /= np.linalg.norm(t)
    pos = ((a / x - 1.0)[:, None] * n)[:, None, :]  # (count, 1, 3)
    b = blocks(RPY, w, pos, np.array([a]))[:, 0, 0]
    return t @ b @ t, n @ b @ n


def test_one_sphere_agrees_with_the_known_series_through_the_third_order_in_a_over_h():
    x = np.geomspace(0.01, 0.1, 8)
    parallel, perpendicular = single_sphere((0.2, -0.6, 0.7), x)
    assert fitted_exponent(x, parallel - faxen_parallel(x)) == pytest.approx(4.0, abs=0.1)  # 4.000 (45/256 x^4)
    assert fitted_exponent(x, perpendicular - brenner_perpendicular(x)) == pytest.approx(4.0, abs=0.1)  # 3.995
    # the test's Brenner sum starts as Lorentz's 1 - 9/8 x, with no x^2 term (2.96)
    assert fitted_exponent(x, brenner_perpendicular(x) - (1 - 9 / 8 * x)) == pytest.approx(3.0, abs=0.1)


# ----- far from the wall: free space --------------------------------------------------------------------------
@pytest.mark.parametrize("model", [RPY, OSEEN], ids=lambda m: m.name)
def test_far_from_the_wall_every_block_tends_to_free_space_as_one_over_the_height(model):
    rng = np.random.default_rng(7)
    normal = rng.normal(size=3)
    radii, xs = conformance.configurations(rng, 1, 4)
    a = arm_unit_radii(radii, conformance.DELTA)
    free = FREE_SPACE.blocks(model, xs[0], a)
    heights = np.array([1e2, 1e3, 1e4])
    change = np.array([blocks(model, Wall(h, tuple(normal)), xs[0], a) - free for h in heights])
    n = normal / np.linalg.norm(normal)
    # the leading term: Blake's self term -(9/16)(a/h)(I + n n^T), for every block (the spheres are as one point)
    leading = -9 / 16 * np.sqrt(a[:, None] * a[None, :])[:, :, None, None] * (EYE + np.outer(n, n))
    for h, c in zip(heights, change, strict=True):
        assert np.abs(h * c - leading).max() < 0.3 / h * np.abs(leading).max()  # the next order (0.255 / h)
    gaps = np.abs(change).max(axis=(1, 2, 3, 4))
    assert fitted_exponent(heights, gaps) == pytest.approx(-1.0, abs=1e-3)


# ----- symmetries of a plane ----------------------------------------------------------------------------------
def conjugated(q: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("ab,...ijbc,dc->...ijad", q, b, q)


@pytest.mark.parametrize("model", [RPY, OSEEN], ids=lambda m: m.name)
def test_the_blocks_have_the_symmetries_of_the_wall(model):
    rng = np.random.default_rng(8)
    w = Wall(0.8, tuple(rng.normal(size=3)))
    n = w.unit_normal
    radii, xs = near_wall(w, close=0.5)(rng, 20)
    a = arm_unit_radii(radii, conformance.DELTA)
    b = blocks(model, w, xs, a)
    scale = np.abs(b).max()
    m = np.cross(n, rng.normal(size=3))
    m /= np.linalg.norm(m)
    mirror = EYE - 2 * np.outer(m, m)  # a plane that contains the normal
    assert np.abs(blocks(model, w, xs @ mirror, a) - conjugated(mirror, b)).max() < 1e-14 * scale
    slide = np.cross(n, rng.normal(size=3))  # along the wall
    assert np.abs(blocks(model, w, xs + slide, a) - b).max() < 1e-14 * scale
    angle = rng.uniform(0, 2 * np.pi)
    nx = np.array([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
    turn = EYE + np.sin(angle) * nx + (1 - np.cos(angle)) * nx @ nx  # about the normal
    assert np.abs(blocks(model, w, xs @ turn.T, a) - conjugated(turn, b)).max() < 1e-14 * scale
    q = rotation(rng)  # turning everything, the wall's normal with it: the frame is any frame
    turned = Wall(w.height, tuple(q @ n))
    assert np.abs(blocks(model, turned, xs @ q.T, a) - conjugated(q, b)).max() < 1e-14 * scale
    lift = rng.uniform(0.1, 1.0)  # raising the spheres is raising the reference point over the wall
    assert np.abs(blocks(model, Wall(w.height + lift, w.normal), xs, a) - blocks(model, w, xs + lift * n, a)).max() < (
        1e-14 * scale
    )


# ----- the conformance check ----------------------------------------------------------------------------------
WALLS = [Wall(0.5), Wall(1.2, (0.3, -0.4, 0.9))]


@pytest.mark.parametrize("w", WALLS, ids=lambda w: w.name)
def test_the_wall_passes_the_environment_conformance_check_near_the_wall(w):
    conformance.check_environment(w, sample=near_wall(w))
    assert [m.name for m in registry.models() if w.refusal(m) is None] == ["oseen", "rpy"]


class NegatedPairImages(Wall):
    """A wall whose pair blocks have the image system with the wrong sign (the self blocks are right)."""

    def blocks(self, model, positions, a):
        image = wall.image_blocks(positions, a, self.unit_normal, self.height, wall.FAXEN_FACTOR[model.pair])
        pair = ~np.eye(positions.shape[-2], dtype=bool)[:, :, None, None]
        return super().blocks(model, positions, a) - 2 * image * pair


def sign_error(term: int, which: int):
    """The image coefficients with one sign flipped: coefficient ``term`` of ``W`` (which = 0), ``lap_i W`` (1),
    ``lap_j W`` (2) or ``lap_i lap_j W`` (3)."""
    right = wall.image_coefficients

    def broken(hi, hj, r2):
        parts = [list(p) for p in right(hi, hj, r2)]
        parts[which][term] = -parts[which][term]
        return tuple(parts)

    return broken


def test_broken_walls_are_rejected(monkeypatch):
    w = WALLS[1]
    with pytest.raises(conformance.ConformanceError, match="rpy: positive definiteness"):
        conformance.check_environment(NegatedPairImages(w.height, w.normal), sample=near_wall(w))
    for term, which, failing in ((3, 0, "oseen: symmetry"), (2, 1, "rpy: symmetry"), (4, 2, "rpy: symmetry")):
        monkeypatch.setattr(wall, "image_coefficients", sign_error(term, which))
        with pytest.raises(conformance.ConformanceError, match=failing):
            conformance.check_environment(w, sample=near_wall(w))
        monkeypatch.undo()


# ----- refusals -----------------------------------------------------------------------------------------------
LINE = TreeSwimmer.from_swimmer(Swimmer((1.0, 1.0, 1.0), (1.0, 1.0), 0.1, 0.2))
NO_DELTA = TreeSwimmer.from_swimmer(Swimmer((1.0, 1.0, 1.0), (1.0, 1.0), None, None))


@pytest.mark.parametrize(
    ("call", "key", "words"),
    [
        (
            lambda: body_twist(LINE, LINE.arm_array, np.ones(2), "friction", environment=Wall(1.0)),
            "model",
            "friction is a resistance model and has no image system at a wall; use oseen or rpy (optimise.model), or"
            " remove the [wall] table",
        ),
        (
            lambda: connection(NO_DELTA, NO_DELTA.arm_array, "rpy", environment=Wall(1.0)),
            "swimmer.delta",
            "is needed near a wall (every wall term scales with a / h); give swimmer.delta",
        ),
        (
            lambda: connection(LINE, LINE.arm_array, "rpy", environment=Wall(0.1, (0.0, 1.0, 0.0))),
            "wall.height",
            "sphere 0 reaches the wall",
        ),
        (lambda: Wall(0.0), "wall.height", "the reference point must be above the wall"),
        (lambda: Wall(float("nan")), "wall.height", "must be a finite number"),
        (lambda: Wall(1.0, (0.0, 0.0, 0.0)), "wall.normal", "must be a finite, non-zero vector"),
        (lambda: Wall(1.0, (1.0, 0.0)), "wall.normal", "must be three numbers"),
    ],
)
def test_what_a_wall_cannot_take_is_refused_in_one_line_naming_the_key_and_the_fix(call, key, words):
    with pytest.raises(ProblemError) as info:
        call()
    assert info.value.key == key
    assert words in info.value.message
    assert "\n" not in str(info.value)


def test_a_formula_with_no_image_system_is_refused():
    half = HydroModel(
        "half_oseen",
        "half Oseen",
        "mobility",
        lambda r2, ai, aj: (0.375 * (ai * aj / r2) ** 0.5,) * 2,
        0.1,
        "Oseen at half strength",
    )
    assert Wall(1.0).refusal(half).startswith("half_oseen has no image system at a wall")


# ----- the body twist of a tree at a pose near the wall -------------------------------------------------------
THREE = TreeSwimmer.from_swimmer(Swimmer((1.0, 1.0, 1.0), (1.0, 1.0), 0.1, 0.2))  # along x; radii 2 delta / 3
SHAPE = np.array([1.1, 0.9])


def test_a_line_parallel_to_the_wall_leaves_its_line_and_keeps_its_mirror_plane():
    free = connection(THREE, SHAPE, "rpy")
    along = np.abs(free.force[0::3]).max()
    assert np.abs(free.force.reshape(3, 3, 2)[:, 1:]).max() == 0.0  # in free space the forces stay on the line
    for height in (0.3, 1.0, 3.0):  # the spheres' gaps to the wall: 1.25 radii to 21 radii
        near = connection(THREE, SHAPE, "rpy", environment=Wall(height))
        assert np.all(np.isfinite(near.twist)) and np.all(np.isfinite(near.force))
        normal_forces = near.force.reshape(3, 3, 2)[:, 2]
        assert np.abs(normal_forces).max() > 5e-4 * along  # forces leave the line (7e-4 at height 3): the 3D path
        # the plane through the line and the normal is a mirror plane: no sideways motion, no roll, no yaw
        assert np.abs(near.twist[[1, 3, 5]]).max() < 1e-14 * np.abs(near.twist).max()
        assert np.abs(near.twist[[0, 2, 4]]).min() > 3e-4 * np.abs(near.twist).max()  # it sinks or rises, pitches


def test_far_from_the_wall_the_connection_tends_to_free_space_with_the_decay_of_a_force_dipoles_image():
    free = connection(THREE, SHAPE, "rpy").twist
    heights = np.geomspace(20, 160, 5)
    change = np.array([connection(THREE, SHAPE, "rpy", environment=Wall(h)).twist - free for h in heights])
    # the instantaneous force dipole's image moves the swimmer towards the wall as h^-2; parallel velocity and
    # pitch rate change as h^-3 and h^-4 (the dipole's image has neither, by fore-aft symmetry)
    for component, exponent in ((2, -2.0), (0, -3.0), (4, -4.0)):
        for arm in range(2):
            assert fitted_exponent(heights, change[:, component, arm]) == pytest.approx(exponent, abs=0.1)
    assert np.abs(change[-1]).max() < 5e-6 * np.abs(free).max()  # 2.6e-6 at height 160


def test_the_twist_near_the_wall_is_the_force_and_torque_balance_with_the_walls_mobility():
    """body_twist with the wall against a balance solved here with the wall's grand mobility (as the toy plane's)."""
    w = Wall(0.4, (0.1, 0.3, 0.95))
    rates = np.array([0.7, -0.4])
    twist, _ = body_twist(THREE, SHAPE, rates, "rpy", environment=w)
    r = THREE.sphere_positions(SHAPE)
    radii = np.asarray(THREE.sphere_radii)
    mob = as_matrix(blocks(RPY, w, r, arm_unit_radii(radii, THREE.delta))) / np.sqrt(
        np.repeat(radii, 3)[:, None] * np.repeat(radii, 3)[None, :]
    )
    res = np.linalg.inv(mob)

    def cross(v):
        return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])

    shape = (np.swapaxes(THREE.arm_displacements, 1, 2) @ rates).reshape(-1)
    k = np.vstack([np.hstack([EYE, -cross(ri)]) for ri in r])
    total = np.vstack([np.hstack([EYE] * 3), np.hstack([cross(ri) for ri in r])])
    e = THREE.collinear_axis  # no spin about the spheres' line (it moves no sphere)
    keep = np.linalg.qr(np.column_stack([np.r_[np.zeros(3), e], np.eye(6)]))[0][:, 1:6]
    reduced = keep.T @ total @ res
    expected = keep @ np.linalg.solve(reduced @ k @ keep, -reduced @ shape)
    assert np.abs(twist - expected).max() < 1e-14 * np.abs(expected).max()  # measured 5e-16
