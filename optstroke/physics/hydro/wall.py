"""A no-slip plane wall as an environment: Blake's image system, and the Rotne-Prager-Blake mobility (docs/wall.md).

The wall is the plane ``n . x = -height`` in the body frame (``x`` relative to the swimmer's reference point,
``n`` the unit normal into the fluid), so sphere ``i`` is at height ``h_i = height + n . x_i``. With Blake's
tensor ``G = S(x_i - x_j) + W(x_i, x_j)`` (Blake 1971; ``S`` the Oseen tensor, ``W`` the image system of a point
force at ``x_j``, both in units of ``1 / 8 pi mu``), a model whose free pair block is the Faxen projection of
point forces ``(1 + f a_i^2/6 lap_i)(1 + f a_j^2/6 lap_j) S`` (Oseen: ``f = 0``; RPY: ``f = 1``) is, near the
wall, the same projection of ``G``, each sphere with its own radius:

    ``B_ij = B_ij^free + (3/4) sqrt(a_i a_j) (1 + f a_i^2/6 lap_i)(1 + f a_j^2/6 lap_j) W(x_i, x_j)``,

for ``i = j`` too (``B_ii^free = I``). For RPY this is Swan and Brady's (2007) Rotne-Prager-Blake tensor, with
unequal radii; for Oseen it is Blake's point-force tensor with the self terms to first order in ``a / h``.
With ``R = x_i - x_j + 2 h_j n`` (from the image of ``x_j``) and ``p = R . n = h_i + h_j``, every term is a
combination of ``I, R R^T, R n^T, n R^T, n n^T`` with the coefficients of :func:`image_coefficients`, derived in
docs/wall.md. Complex-safe (the complex step): ``+ - * /`` and ``**`` only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from optstroke.errors import ProblemError
from optstroke.physics.hydro import oseen, rpy
from optstroke.physics.hydro.environment import pair_blocks
from optstroke.physics.hydro.model import HydroModel

#: The Faxen factor ``f`` of each free pair formula that has an image system here: point forces (``f = 0``) and
#: their Faxen projection over each sphere's surface (``f = 1``); keyed by the formula, not by the model's name.
FAXEN_FACTOR: dict[Any, float] = {oseen.pair: 0.0, rpy.pair: 1.0}


def image_coefficients(hi: Any, hj: Any, r2: Any) -> tuple[list[Any], list[Any], list[Any], list[Any]]:
    """The five coefficients of ``I, R R^T, R n^T, n R^T, n n^T`` in ``W``, ``lap_i W``, ``lap_j W`` and
    ``lap_i lap_j W`` (units of ``1 / 8 pi mu``), from the heights ``h_i, h_j`` and ``|R|^2`` (docs/wall.md)."""
    p = hi + hj
    q1 = r2**-0.5
    q3 = q1 / r2
    q5 = q3 / r2
    q7 = q5 / r2
    q9 = q7 / r2
    w = [
        -q1 - 2 * hi * hj * q3,
        -q3 + 6 * hi * hj * q5,
        2 * hj * q3 - 12 * hi * hj * p * q5,
        2 * hj * q3,
        -4 * hj * hj * q3,
    ]
    wi = [
        -2 * q3 + 12 * p * hj * q5,
        6 * q5 - 60 * p * hj * q7,
        -12 * hj * q5 + 120 * p * p * hj * q7,
        12 * hj * q5,
        -48 * p * hj * q5,
    ]
    wj = [
        -2 * q3 + 12 * p * hi * q5,
        6 * q5 - 60 * p * hi * q7,
        -(24 * hi + 12 * hj) * q5 + 120 * p * p * hi * q7,
        -12 * hj * q5,
        -24 * p * (hi - hj) * q5,
    ]
    wij = [
        24 * q5 - 120 * p * p * q7,
        -120 * q7 + 840 * p * p * q9,
        480 * p * q7 - 1680 * p * p * p * q9,
        -240 * p * q7,
        -96 * q5 + 720 * p * p * q7,
    ]
    return w, wi, wj, wij


def image_blocks(positions: np.ndarray, a: np.ndarray, normal: np.ndarray, height: Any, faxen: float) -> np.ndarray:
    """The wall's part of the normalised blocks, ``(3/4) sqrt(a_i a_j) (Faxen_i Faxen_j W)`` (..., s, s, 3, 3).

    Parameters
    ----------
    positions
        Sphere positions (..., s, 3) relative to the reference point, real or complex.
    a
        Radii (s,) in the units of the positions.
    normal
        Unit normal (3,) into the fluid.
    height
        Height of the reference point above the wall.
    faxen
        ``f``: 0 for point forces, 1 for the Faxen projection over the spheres' surfaces.
    """
    a = np.asarray(a, float)
    h = height + positions @ normal  # (..., s)
    hi = h[..., :, None]
    hj = h[..., None, :]
    big_r = positions[..., :, None, :] - positions[..., None, :, :] + 2.0 * hj[..., None] * normal
    r2 = np.einsum("...d,...d->...", big_r, big_r)
    w, wi, wj, wij = image_coefficients(hi, hj, r2)
    ai = faxen * a[:, None] ** 2 / 6.0
    aj = faxen * a[None, :] ** 2 / 6.0
    c = [w[k] + ai * wi[k] + aj * wj[k] + ai * aj * wij[k] for k in range(5)]
    rn = big_r[..., :, None] * normal  # R n^T
    tensors = (
        c[0][..., None, None] * np.eye(3)
        + c[1][..., None, None] * (big_r[..., :, None] * big_r[..., None, :])
        + c[2][..., None, None] * rn
        + c[3][..., None, None] * np.swapaxes(rn, -1, -2)
        + c[4][..., None, None] * np.outer(normal, normal)
    )
    return 0.75 * np.sqrt(a[:, None] * a[None, :])[:, :, None, None] * tensors


def _unit(values: Any) -> np.ndarray:
    try:
        n = np.asarray(values, dtype=float).reshape(3)
    except (TypeError, ValueError):
        raise ProblemError("wall.normal", "must be three numbers (the wall's normal into the fluid)") from None
    size = float(np.sqrt(n @ n))
    if not np.all(np.isfinite(n)) or size == 0.0:
        raise ProblemError("wall.normal", "must be a finite, non-zero vector (the wall's normal into the fluid)")
    return n / size


@dataclass(frozen=True)
class Wall:
    """A no-slip plane ``normal . x = -height`` in the swimmer's frame (``x`` from its reference point).

    Parameters
    ----------
    height
        Distance from the wall to the reference point, in units of the arms (> 0).
    normal
        The wall's normal into the fluid, in the body frame (normalised here); default ``(0, 0, 1)``.
    """

    height: float
    normal: tuple[float, float, float] = (0.0, 0.0, 1.0)
    keeps_lines: bool = field(default=False, init=False)

    def __post_init__(self) -> None:
        height = self.height
        if isinstance(height, bool) or not isinstance(height, (int, float)) or not math.isfinite(height):
            raise ProblemError("wall.height", "must be a finite number (the height of the reference point)")
        if height <= 0:
            raise ProblemError("wall.height", f"is {height:g}; the reference point must be above the wall (> 0)")
        object.__setattr__(self, "height", float(height))
        object.__setattr__(self, "normal", tuple(float(v) for v in _unit(self.normal)))

    @property
    def name(self) -> str:
        """Words for outputs."""
        return f"a no-slip wall at height {self.height:g}"

    @property
    def unit_normal(self) -> np.ndarray:
        """The normal (3,) as an array."""
        return np.asarray(self.normal)

    def heights(self, positions: np.ndarray) -> np.ndarray:
        """Heights ``h_i`` (..., s) above the wall of points at ``positions`` (..., s, 3) from the reference point."""
        return self.height + positions @ self.unit_normal

    def refusal(self, model: HydroModel) -> str | None:
        """Refuse a resistance (the friction form has no image system) and a formula with no image system here."""
        accepted = "oseen or rpy (optimise.model), or remove the [wall] table"
        if model.kind == "resistance":
            return f"{model.name} is a resistance model and has no image system at a wall; use {accepted}"
        if model.pair not in FAXEN_FACTOR:
            return (
                f"{model.name} has no image system at a wall (the wall has those of point forces and of their"
                f" Faxen projection); use {accepted}"
            )
        return None

    def blocks(self, model: HydroModel, positions: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The model's free-space blocks plus the wall's :func:`image_blocks` (..., s, s, 3, 3).

        Raises
        ------
        ProblemError
            For spheres of no size (every wall term scales with ``a / h``: give ``swimmer.delta``), and for a
            sphere that reaches the wall.
        """
        a = np.asarray(a, float)
        if not np.all(a > 0):
            raise ProblemError(
                "swimmer.delta", "is needed near a wall (every wall term scales with a / h); give swimmer.delta"
            )
        gap = np.real(self.heights(positions)) - a
        if np.min(gap) <= 0:
            i = int(np.unravel_index(np.argmin(gap), gap.shape)[-1])
            raise ProblemError(
                "wall.height",
                f"sphere {i} reaches the wall (its height is {np.min(gap) + a[i]:.4g} and its radius {a[i]:.4g});"
                " raise wall.height",
            )
        s = positions.shape[-2]
        free = pair_blocks(model, positions, a) + np.eye(s)[:, :, None, None] * np.eye(3)
        return free + image_blocks(positions, a, self.unit_normal, self.height, FAXEN_FACTOR[model.pair])
