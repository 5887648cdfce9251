"""A toy environment, added as a new module with no edit to the package (docs/contributing.md, "Add an environment").

A plane below the swimmer that changes only each sphere's self block, to first order in ``a / h``, as a no-slip
wall does (Faxen, Lorentz): ``1 - 9 a / 16 h`` parallel to the plane and ``1 - 9 a / 8 h`` along its normal, ``h``
the sphere's height. It has no image terms between spheres, so it is not a wall model; it shows that blocks
may depend on the positions themselves, and that an environment can refuse a model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from optstroke.physics.hydro.environment import pair_blocks
from optstroke.physics.hydro.model import HydroModel


@dataclass(frozen=True)
class SelfTermsPlane:
    """The plane ``n . x = -height`` (body frame), with its first-order self terms only."""

    height: float
    normal: tuple[float, float, float] = (0.0, 0.0, 1.0)
    name: str = "toy plane (self terms only)"
    keeps_lines: bool = False

    def refusal(self, model: HydroModel) -> str | None:
        """The self terms are those of a mobility."""
        return (
            None if model.kind == "mobility" else f"{model.name} is a resistance model; the toy plane needs a mobility"
        )

    def blocks(self, model: HydroModel, positions: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Free-space pair blocks, and self blocks ``I - (9 a / 16 h) (I + n n^T)`` at heights ``h``."""
        n = np.asarray(self.normal, float)
        h = self.height + positions @ n  # (..., s)
        c = 9.0 * np.asarray(a) / (16.0 * h)  # complex-safe: a division
        self_blocks = np.eye(3) - c[..., None, None] * (np.eye(3) + np.outer(n, n))
        s = positions.shape[-2]
        out = pair_blocks(model, positions, a)
        idx = np.arange(s)
        out[..., idx, idx, :, :] = self_blocks
        return out
