"""The collinear finite-amplitude models against an independent 3D implementation.

The reference below writes the full 3x3-per-sphere Oseen and Rotne-Prager-Yamakawa tensors
in their textbook, dimensional form (generalised RPY for unequal, non-overlapping spheres,
Zuk et al., J. Fluid Mech. 741, R5, 2014):

    M_ii = I / (6 pi mu a_i),
    M_ij = [(1 + (a_i^2 + a_j^2) / (3 r^2)) I + (1 - (a_i^2 + a_j^2) / r^2) rr] / (8 pi mu r)   (RPY),
    M_ij = (I + rr) / (8 pi mu r)                                                                (Oseen),

places the spheres on a line of arbitrary direction in 3D, and solves the force-free balance
``u_i = U + (S l_t)_i n``, ``u = M F``, ``sum F_i = 0`` for the forces and the rigid velocity U
(3 components). The paper's friction form is the first-order truncation of the Oseen
resistance, ``2 D - D M D`` with ``D = 6 pi mu diag(a)``. Results are mapped to the code's units
(physics notes): velocity over ``omega L``, power over ``6 pi mu R omega^2 L^2``, with R the
mean radius, ``delta = 3 R / (2 L)``.
"""

from __future__ import annotations

import numpy as np
import pytest

from optstroke import Swimmer
from optstroke.physics.line.exact import exact
from optstroke.physics.stroke import FourierStroke, sample_times

# dimensional scales of the reference: any positive values must give the same dimensionless result
MU, LENGTH, OMEGA = 0.83, 2.7, 1.7
DIRECTION = np.array([0.48, -0.6, 0.64]) / np.linalg.norm([0.48, -0.6, 0.64])
ORIGIN = np.array([0.3, 1.1, -0.4])

SWIMMERS = {
    "equal": ((1.0, 1.0, 1.0, 1.0), (1.0, 1.0, 1.0)),
    "unequal": ((0.7, 1.4, 0.9, 1.0), (1.2, 0.8, 1.0)),  # radii and arms of mean 1
}


def pair_tensors(rvec: np.ndarray, ai: float, aj: float, model: str) -> np.ndarray:
    """3x3 pair mobilities (M, 3, 3) for separation vectors ``rvec`` (M, 3), dimensional."""
    r = np.linalg.norm(rvec, axis=-1)[:, None, None]
    rr = np.einsum("mi,mj->mij", rvec, rvec) / r**2
    eye = np.eye(3)
    if model == "oseen":
        return (eye + rr) / (8 * np.pi * MU * r)
    s = ai**2 + aj**2
    return ((1 + s / (3 * r**2)) * eye + (1 - s / r**2) * rr) / (8 * np.pi * MU * r)


def mobility_3d(pos: np.ndarray, a: np.ndarray, model: str) -> np.ndarray:
    """Grand mobility matrix (M, 3N, 3N) for sphere centres ``pos`` (M, N, 3) and radii ``a`` (N,)."""
    m_count, n, _ = pos.shape
    mob = np.zeros((m_count, 3 * n, 3 * n))
    for i in range(n):
        mob[:, 3 * i : 3 * i + 3, 3 * i : 3 * i + 3] = np.eye(3) / (6 * np.pi * MU * a[i])
        for j in range(n):
            if i != j:
                mob[:, 3 * i : 3 * i + 3, 3 * j : 3 * j + 3] = pair_tensors(pos[:, i] - pos[:, j], a[i], a[j], model)
    return mob


def reference(
    radii: tuple[float, ...], arms: tuple[float, ...], h: float, stroke: FourierStroke, model: str, samples: int
) -> tuple[float, float, float]:
    """Mean velocity along the swimmer, mean power (code units) and the largest transverse velocity."""
    radii_a, arms_a = np.asarray(radii), np.asarray(arms)
    n = radii_a.size
    eps = delta = h
    rref = 2 * delta * LENGTH / 3  # delta = 3 R / (2 L)
    a = rref * radii_a
    lt, dlt = stroke.evaluate(sample_times(samples))  # (N-1, M)
    lengths = LENGTH * (arms_a[:, None] + eps * lt)
    rates = LENGTH * OMEGA * eps * dlt
    s = np.vstack([np.zeros((1, samples)), np.cumsum(lengths, axis=0)]).T  # (M, N)
    srate = np.vstack([np.zeros((1, samples)), np.cumsum(rates, axis=0)]).T
    pos = ORIGIN + s[..., None] * DIRECTION
    mob = mobility_3d(pos, a, "oseen" if model == "friction" else model)
    big = np.zeros((samples, 3 * n + 3, 3 * n + 3))
    rhs = np.zeros((samples, 3 * n + 3))
    tile = np.kron(np.ones((n, 1)), np.eye(3))  # (3N, 3): U on every sphere; sum of forces
    if model == "friction":
        drag = np.kron(np.diag(6 * np.pi * MU * a), np.eye(3))
        resistance = 2 * drag - drag @ mob @ drag  # first-order truncation of the Oseen resistance
        # unknowns (u, U): F = R u, u = U + shape rate, sum F = 0  ->  solve for U with u eliminated
        shape = (srate[..., None] * DIRECTION).reshape(samples, 3 * n)
        lhs = tile.T @ resistance @ tile  # (M, 3, 3)
        velocity = np.linalg.solve(lhs, -np.einsum("ij,mjk,mk->mi", tile.T, resistance, shape)[..., None])[..., 0]
        u = velocity @ tile.T + shape
        power = np.einsum("mi,mij,mj->m", u, resistance, u)
    else:
        big[:, : 3 * n, : 3 * n] = mob
        big[:, : 3 * n, 3 * n :] = -tile
        big[:, 3 * n :, : 3 * n] = tile.T
        rhs[:, : 3 * n] = (srate[..., None] * DIRECTION).reshape(samples, 3 * n)
        sol = np.linalg.solve(big, rhs[..., None])[..., 0]
        forces, velocity = sol[:, : 3 * n], sol[:, 3 * n :]
        power = np.einsum("mi,mij,mj->m", forces, mob, forces)
    mean_u = velocity.mean(axis=0)
    along = float(mean_u @ DIRECTION)
    transverse = float(np.abs(velocity - np.outer(velocity @ DIRECTION, DIRECTION)).max())
    return along / (OMEGA * LENGTH), float(power.mean()) / (6 * np.pi * MU * rref * OMEGA**2 * LENGTH**2), transverse


def strokes() -> list[FourierStroke]:
    """Two strokes with a clear net velocity: a harmonic travelling wave and a two-harmonic loop."""
    wave = FourierStroke(np.array([[0.9], [0.0], [-0.9]]), np.array([[0.0], [-0.9], [0.0]]))
    rng = np.random.default_rng(4)
    two = FourierStroke(0.35 * rng.normal(size=(3, 2)), 0.35 * rng.normal(size=(3, 2)))
    return [wave, two]


@pytest.mark.parametrize("model", ["oseen", "rpy", "friction"])
@pytest.mark.parametrize("geometry", list(SWIMMERS))
def test_collinear_models_match_the_3d_tensors(model, geometry):
    radii, arms = SWIMMERS[geometry]
    for h in (0.1, 0.2, 0.3):
        sw = Swimmer(radii, arms, h, h)
        for stroke in strokes():
            ours = exact(sw, stroke, model, samples=128)
            velocity, power, transverse = reference(radii, arms, h, stroke, model, samples=128)
            assert transverse < 1e-14  # collinear spheres: no sideways motion
            assert ours.velocity == pytest.approx(velocity, rel=1e-10, abs=0)
            assert ours.power == pytest.approx(power, rel=1e-10, abs=0)
            assert abs(ours.velocity) > 1e-3 * h**3  # the comparison is not between two near-zeros


def test_rpy_finite_size_term_is_visible_at_these_tolerances():
    # the check above can tell RPY from Oseen: their difference is far above 1e-10 relative
    radii, arms = SWIMMERS["unequal"]
    sw = Swimmer(radii, arms, 0.1, 0.1)
    stroke = strokes()[0]
    rpy, oseen = exact(sw, stroke, "rpy", 128), exact(sw, stroke, "oseen", 128)
    assert abs(rpy.velocity / oseen.velocity - 1) > 1e-4
    assert abs(rpy.power / oseen.power - 1) > 1e-5


@pytest.mark.parametrize("model", ["oseen", "rpy", "friction"])
def test_optimiser_objective_matches_the_3d_tensors(model):
    # the finite-amplitude NLP builds its own CasADi copy of the models: check its objective too
    import dataclasses

    from optstroke.optimise.core.limits import Limits
    from optstroke.optimise.core.settings import OptimiseSettings
    from optstroke.optimise.finite.line import ExactNLP
    from optstroke.physics.line.leading_order import to_vector

    radii, arms = SWIMMERS["unequal"]
    h = 0.25
    sw = Swimmer(radii, arms, h, h)
    stroke = strokes()[1]
    base = OptimiseSettings(objective="velocity", harmonics=2, amplitude=(1.0,) * 3, starts=1, samples=32, model=model)
    for objective in ("velocity", "efficiency"):
        settings = dataclasses.replace(base, objective=objective)
        nlp = ExactNLP(sw, settings, Limits.for_swimmer(sw, settings.amplitude))
        f = float(nlp.solver.get_function("nlp_f")(to_vector(stroke), []))
        velocity, power, _ = reference(radii, arms, h, stroke, model, samples=32)
        expected = velocity / h**3 if objective == "velocity" else sw.rho * velocity**2 / power / h**4
        assert -f == pytest.approx(expected, rel=1e-10, abs=0)
