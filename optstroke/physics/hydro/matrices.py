"""The matrices built from a model and an environment: the 3D grand matrices, and the line's scalar ones.

Code units (physics notes): velocity in ``omega L``, force in ``6 pi mu Rbar omega L``, radii ``R_i`` in
Rbar, so the free self mobility is ``1 / R_i``. With ``D = diag(R)`` and ``B`` the normalised grand matrix
(:mod:`optstroke.physics.hydro.model`), the mobility is ``D^-1/2 B D^-1/2`` and the resistance
``D^1/2 B D^1/2``. On a line along ``e`` the pair term is ``e . B_ij . e``
(:meth:`~optstroke.physics.hydro.model.HydroModel.line_pair`), as numpy arrays batched over samples
(:func:`line_normalised`) or scalar by scalar for CasADi (:func:`line_normalised_entries`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from optstroke.errors import ProblemError
from optstroke.physics.hydro.environment import FREE_SPACE, Environment
from optstroke.physics.hydro.model import HydroModel, arm_unit_radii


def _blocks_to_matrix(blocks: np.ndarray) -> np.ndarray:
    """(..., s, s, 3, 3) -> (..., 3s, 3s)."""
    s = blocks.shape[-3]
    return np.swapaxes(blocks, -3, -2).reshape(blocks.shape[:-4] + (3 * s, 3 * s))


def normalised_grand(
    model: HydroModel, positions: np.ndarray, radii: np.ndarray, delta: float, environment: Environment = FREE_SPACE
) -> np.ndarray:
    """The normalised grand matrix ``B`` (..., 3s, 3s) at positions (..., s, 3) in L, radii ``R`` (s,) in Rbar.

    Far apart ``B = I``; its smallest eigenvalue measures how far the interactions have taken the model.

    Raises
    ------
    ProblemError
        When the environment refuses the model.
    """
    reason = environment.refusal(model)
    if reason is not None:
        raise ProblemError("model", reason)
    a = arm_unit_radii(np.asarray(radii, float), float(delta))
    return _blocks_to_matrix(environment.blocks(model, positions, a))


def grand_mobility(
    model: HydroModel, positions: np.ndarray, radii: np.ndarray, delta: float, environment: Environment = FREE_SPACE
) -> np.ndarray:
    """Grand translational mobility ``M`` (..., 3s, 3s) of torque-free spheres (``u = M f``), code units.

    For a resistance model this is the inverse of its resistance.
    """
    if model.kind == "resistance":
        return np.linalg.inv(grand_resistance(model, positions, radii, delta, environment))
    root = np.repeat(1.0 / np.sqrt(np.asarray(radii, float)), 3)
    return root[:, None] * normalised_grand(model, positions, radii, delta, environment) * root[None, :]


def grand_resistance(
    model: HydroModel, positions: np.ndarray, radii: np.ndarray, delta: float, environment: Environment = FREE_SPACE
) -> np.ndarray:
    """Grand resistance ``R`` (..., 3s, 3s) (``f = R u``), code units: ``M^-1`` for a mobility model."""
    if model.kind == "mobility":
        return np.linalg.inv(grand_mobility(model, positions, radii, delta, environment))
    root = np.repeat(np.sqrt(np.asarray(radii, float)), 3)
    return root[:, None] * normalised_grand(model, positions, radii, delta, environment) * root[None, :]


def line_normalised(model: HydroModel, radii: np.ndarray, x: np.ndarray, delta: Any) -> np.ndarray:
    """Normalised matrix ``B`` (..., N, N) of spheres on a line at positions ``x`` (..., N) in L, free space.

    ``delta`` is a number or an array broadcastable to the leading dimensions of ``x`` followed by (1, 1).
    """
    r = np.asarray(radii, float)
    n = r.size
    d = x[..., :, None] - x[..., None, :]
    eye = np.eye(n, dtype=bool)
    r2 = np.where(eye, 1.0, d * d)
    a_i = arm_unit_radii(r[:, None], delta)
    a_j = arm_unit_radii(r[None, :], delta)
    return np.eye(n) + np.where(eye, 0.0, model.line_pair(r2, a_i, a_j))


def line_normalised_entries(model: HydroModel, radii: list[Any], x: list[Any], delta: float) -> list[list[Any]]:
    """``B`` entry by entry (lists of scalars: CasADi SX or MX, numbers) for spheres on a line at ``x``."""
    n = len(x)
    a = [arm_unit_radii(radius, delta) for radius in radii]
    out: list[list[Any]] = []
    for i in range(n):
        row = []
        for j in range(n):
            d = x[i] - x[j]
            row.append(1.0 if i == j else model.line_pair(d * d, a[i], a[j]))
        out.append(row)
    return out


def line_friction(model: HydroModel, radii: np.ndarray, normalised: np.ndarray) -> np.ndarray:
    """The line's friction matrices ``A`` (``f = A x_t``) from ``B`` (..., N, N): ``D^1/2 B D^1/2`` or
    ``(D^-1/2 B D^-1/2)^-1``."""
    root = np.sqrt(np.asarray(radii, float))
    if model.kind == "resistance":
        return root[:, None] * normalised * root[None, :]
    return np.linalg.inv(normalised / root[:, None] / root[None, :])
