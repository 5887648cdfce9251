"""Free swimming of a tree: the body twist from zero total force and torque, and the connection ``A(l)``.

Sphere velocities ``u_i = U + Omega x (X_i - o) + dX_i/dt`` (body frame), forces ``f = R u``; the swimmer is
free, ``sum f_i = 0`` and ``sum (X_i - o) x f_i = 0``, so ``(U, Omega) = A(l) dl/dt`` (physics notes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from optstroke.errors import ProblemError
from optstroke.physics.hydro import registry
from optstroke.physics.hydro.environment import FREE_SPACE, Environment
from optstroke.physics.hydro.registry import DEFAULT_MODEL
from optstroke.physics.tree.geometry import TreeSwimmer
from optstroke.physics.tree.mobility import mobility_matrices, resistance_matrices

#: Memory of one batch of shapes in :func:`body_twist` and the finite-amplitude gradients (bytes): bounded at any N
#: and K. Measured: the ten-sphere tripod's value and gradient took 58 ms at 64 MB, 89 ms at 16 MB (more batches);
#: 40 spheres took 0.4-0.7 s for 1024 shapes in batches of 64 to 256, 1.6 s in one.
CHUNK_BYTES = 64 * 2**20


def check_model(tree: TreeSwimmer, model: str) -> None:
    """Refuse a model that does not apply to this swimmer (``friction``: spheres on one line only).

    Raises
    ------
    ProblemError
        For an unknown model, or a model that does not apply, in one line with the models that do.
    """
    reason = registry.lookup(model).refusal(tree.collinear_axis is not None)
    if reason is not None:
        others = [m.name for m in registry.models() if m.refusal(tree.collinear_axis is not None) is None]
        raise ProblemError("optimise.model", f"{reason}; use {' or '.join(others)}")


def model_applies(tree: TreeSwimmer, model: str) -> bool:
    """True when :func:`check_model` accepts the model."""
    try:
        check_model(tree, model)
    except ProblemError:
        return False
    return True


def spin_basis(tree: TreeSwimmer) -> np.ndarray:
    """Orthonormal basis (6, 6) or (6, 5) of the twists kept: no spin about the spheres' line when collinear."""
    e = tree.collinear_axis
    if e is None:
        return np.eye(6)
    # orthonormal complement of (0, e) in R^6
    q, _ = np.linalg.qr(np.column_stack([np.concatenate([np.zeros(3), e]), np.eye(6)]))
    return q[:, 1:6]


def rigid_map(relative: np.ndarray) -> np.ndarray:
    """``K`` (..., 3s, 6) with ``u_i = U + Omega x r_i = K (U, Omega)`` for ``r_i`` = ``relative`` (..., s, 3)."""
    r = relative
    zero = np.zeros_like(r[..., 0])
    # -[r]x rows: Omega x r = -r x Omega
    cross = np.stack(
        [
            np.stack([zero, r[..., 2], -r[..., 1]], axis=-1),
            np.stack([-r[..., 2], zero, r[..., 0]], axis=-1),
            np.stack([r[..., 1], -r[..., 0], zero], axis=-1),
        ],
        axis=-2,
    )  # (..., s, 3, 3)
    ident = np.broadcast_to(np.eye(3), cross.shape)
    k = np.concatenate([ident, cross], axis=-1)  # (..., s, 3, 6)
    return k.reshape(k.shape[:-3] + (3 * r.shape[-2], 6))


@dataclass(frozen=True)
class Connection:
    """The connection and the sphere velocities and forces per unit arm rate, at a batch of shapes.

    Attributes
    ----------
    twist
        ``A`` (..., 6, m): ``(U, Omega) = A dl/dt``.
    velocity
        ``Y`` (..., 3s, m): sphere velocities ``u = Y dl/dt`` (rigid and shape parts).
    force
        ``F`` (..., 3s, m): sphere forces ``f = F dl/dt``.
    rigid_force
        ``R K`` (..., 3s, q): the forces of the rigid motions, ``K`` the rigid map times :func:`spin_basis` (q
        columns), ``R`` the grand resistance.
    rigid_resistance
        ``K^T R K`` (..., q, q): the resistance of the rigid motions (the system the twist solves).
    """

    twist: np.ndarray
    velocity: np.ndarray
    force: np.ndarray
    rigid_force: np.ndarray
    rigid_resistance: np.ndarray

    def power_matrix(self) -> np.ndarray:
        """``G = Y^T F`` (..., m, m), symmetric positive semi-definite: power ``dl/dt^T G dl/dt``."""
        g = np.einsum("...ia,...ib->...ab", self.velocity, self.force)
        return 0.5 * (g + np.swapaxes(g, -1, -2))


def connection(
    tree: TreeSwimmer,
    lengths: np.ndarray,
    model: str = DEFAULT_MODEL,
    delta: float | None = None,
    environment: Environment = FREE_SPACE,
) -> Connection:
    """The connection at arm lengths (..., m) (real or complex), vectorised over the leading dimensions.

    Parameters
    ----------
    tree
        The swimmer.
    lengths
        Arm lengths ``l`` in units of L, shape (..., m).
    model
        A registered model (:mod:`optstroke.physics.hydro.registry`) that applies to the swimmer.
    delta
        Size parameter; default ``tree.delta``, and 0 (no interactions) when that is not given either.
    environment
        What surrounds the swimmer (:mod:`optstroke.physics.hydro.environment`); it sees the sphere positions
        relative to the reference point, in the body frame.
    """
    check_model(tree, model)
    dl = (tree.delta or 0.0) if delta is None else float(delta)
    lengths = np.asarray(lengths)
    rel = tree.sphere_positions(lengths)  # (..., s, 3)
    k = rigid_map(rel) @ spin_basis(tree)  # (..., 3s, q)
    e = tree.arm_displacements  # (s, m, 3)
    per_rate = np.swapaxes(e, 1, 2).reshape(3 * tree.n_spheres, tree.n_arms)  # E: shape velocity per arm rate
    shape = np.broadcast_to(per_rate, k.shape[:-1] + (tree.n_arms,))
    q = k.shape[-1]
    rhs = np.concatenate([k, shape], axis=-1)
    if registry.lookup(model).kind == "resistance":
        z = resistance_matrices(rel, tree.sphere_radii, dl, model, environment) @ rhs
    else:
        z = np.linalg.solve(mobility_matrices(rel, tree.sphere_radii, dl, model, environment), rhs)  # R [K, E]
    kt = np.swapaxes(k, -1, -2)
    h = kt @ z[..., :q]  # K^T R K
    b = kt @ z[..., q:]  # K^T R E
    eta = -np.linalg.solve(h, b)  # (..., q, m)
    twist = spin_basis(tree) @ eta
    velocity = k @ eta + shape
    force = z[..., :q] @ eta + z[..., q:]
    return Connection(twist, velocity, force, z[..., :q], h)


def shape_chunk(tree: TreeSwimmer, factor: int = 1) -> int:
    """Shapes per batch of :func:`connection` within :data:`CHUNK_BYTES`, for ``factor`` copies of its arrays."""
    size = 3 * tree.n_spheres
    per_shape = 8 * factor * (size * (size + 2 * (6 + tree.n_arms)) + 6 * tree.n_arms)
    return max(1, CHUNK_BYTES // per_shape)


def body_twist(
    tree: TreeSwimmer,
    lengths: np.ndarray,
    rates: np.ndarray,
    model: str = DEFAULT_MODEL,
    delta: float | None = None,
    environment: Environment = FREE_SPACE,
) -> tuple[np.ndarray, np.ndarray]:
    """Body twist ``(U, Omega)`` (..., 6) and power ``sum u_i . f_i`` (...) at lengths and rates (..., m).

    The shapes go through :func:`connection` in batches of :func:`shape_chunk`, so memory stays bounded.
    """
    lengths, rates = np.broadcast_arrays(np.asarray(lengths), np.asarray(rates))
    lead = lengths.shape[:-1]
    flat_l, flat_r = lengths.reshape(-1, lengths.shape[-1]), rates.reshape(-1, rates.shape[-1])
    chunk = shape_chunk(tree, 2 if np.iscomplexobj(flat_l) else 1)
    twists, powers = [], []
    for i in range(0, max(flat_l.shape[0], 1), chunk):
        c = connection(tree, flat_l[i : i + chunk], model, delta, environment)
        r = flat_r[i : i + chunk]
        twists.append(np.einsum("...ja,...a->...j", c.twist, r))
        powers.append(np.einsum("...a,...ab,...b->...", r, c.power_matrix(), r))
    return np.concatenate(twists).reshape(lead + (6,)), np.concatenate(powers).reshape(lead)
