"""Grand mobility and resistance of point spheres in 3D: Oseen, Rotne-Prager-Yamakawa (unequal radii), friction.

Code units (physics notes): velocity in ``omega L``, force in ``6 pi mu Rbar omega L``, lengths in L, radii
``R_i`` in Rbar, ``a_i = (2 delta / 3) R_i`` in L. Then ``M_ii = I / R_i`` and, for ``i != j`` at separation r,

* ``oseen``: ``M_ij = (delta / 2r) (I + rr)``;
* ``rpy``:   ``M_ij = (delta / 2r) [(1 + (a_i^2 + a_j^2) / 3r^2) I + (1 - (a_i^2 + a_j^2) / r^2) rr]``
  (generalised RPY for non-overlapping unequal spheres, Zuk et al. 2014);
* ``friction``: the resistance ``D^1/2 (I - X) D^1/2``, first-order truncation of the Oseen resistance,
  ``X = D^1/2 M_oseen D^1/2 - I``, ``D = diag(R)``. On a line it is the paper's eq. (exact-1).

On a line along ``e`` each reduces to the line models of :mod:`optstroke.physics.line.exact`. Every
function here is complex-safe (no ``abs`` or conjugate), so complex-step derivatives go through it.
"""

from __future__ import annotations

import numpy as np

from optstroke.errors import ProblemError

#: Models of a tree swimmer; ``friction`` applies only to spheres on one line (the paper's model).
TREE_MODELS: tuple[str, ...] = ("friction", "oseen", "rpy")


def _pairs(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Separations: ``inv_r`` (..., s, s) with 0 on the diagonal, ``rr`` (..., s, s, 3, 3) and ``r^2``."""
    s = positions.shape[-2]
    d = positions[..., :, None, :] - positions[..., None, :, :]
    r2 = np.einsum("...d,...d->...", d, d)
    eye = np.eye(s, dtype=bool)
    safe = np.where(eye, 1.0, r2)
    inv_r = np.where(eye, 0.0, 1.0 / np.sqrt(safe))
    rr = d[..., :, None] * d[..., None, :] / safe[..., None, None]
    return inv_r, rr, safe


def _blocks_to_matrix(blocks: np.ndarray) -> np.ndarray:
    """(..., s, s, 3, 3) -> (..., 3s, 3s)."""
    s = blocks.shape[-3]
    return np.swapaxes(blocks, -3, -2).reshape(blocks.shape[:-4] + (3 * s, 3 * s))


def normalised_interaction(positions: np.ndarray, radii: np.ndarray, delta: float, model: str) -> np.ndarray:
    """``D^1/2 M D^1/2`` (``oseen``, ``rpy``) or ``D^-1/2 R D^-1/2`` (``friction``), shape (..., 3s, 3s).

    Far apart this is the identity; its smallest eigenvalue measures how far the interactions have taken
    the model (the line's validity rule, :data:`optstroke.physics.line.exact.VALIDITY_THRESHOLD`).
    """
    if model not in TREE_MODELS:
        raise ProblemError("model", f"unknown model {model!r}; use one of {', '.join(TREE_MODELS)}")
    r = np.asarray(radii, float)
    inv_r, rr, r2 = _pairs(positions)
    eye3 = np.eye(3)
    scale = (0.5 * delta) * np.sqrt(np.outer(r, r)) * inv_r  # (..., s, s)
    if model == "rpy":
        a2 = (2.0 * delta / 3.0) ** 2 * (r[:, None] ** 2 + r[None, :] ** 2)
        q = a2 / r2
        tensor = (1.0 + q / 3.0)[..., None, None] * eye3 + (1.0 - q)[..., None, None] * rr
    else:
        tensor = eye3 + rr
    blocks = scale[..., None, None] * tensor
    coupling = _blocks_to_matrix(blocks)
    ident = np.eye(3 * r.size)
    return ident - coupling if model == "friction" else ident + coupling


def mobility_matrices(positions: np.ndarray, radii: np.ndarray, delta: float, model: str) -> np.ndarray:
    """Grand translational mobility ``M`` (..., 3s, 3s) of torque-free spheres (``oseen`` or ``rpy``)."""
    if model == "friction":
        raise ProblemError("model", "friction is a resistance model; use resistance_matrices")
    root = np.repeat(1.0 / np.sqrt(np.asarray(radii, float)), 3)
    return root[:, None] * normalised_interaction(positions, radii, delta, model) * root[None, :]


def resistance_matrices(positions: np.ndarray, radii: np.ndarray, delta: float, model: str) -> np.ndarray:
    """Grand resistance ``f = R u`` (..., 3s, 3s): ``M^-1`` for the mobilities, the truncation for ``friction``."""
    if model == "friction":
        root = np.repeat(np.sqrt(np.asarray(radii, float)), 3)
        return root[:, None] * normalised_interaction(positions, radii, delta, model) * root[None, :]
    return np.linalg.inv(mobility_matrices(positions, radii, delta, model))
