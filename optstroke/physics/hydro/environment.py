"""The environment beside the model: what surrounds the swimmer. Free space now; the seam for a wall.

An environment turns a model and the sphere positions into the normalised grand matrix's blocks
``B_ij`` (self blocks on the diagonal). In free space the self blocks are ``I`` and the pair blocks the
model's, which depend on the separation only; near a wall (issue 27) both depend on the positions
themselves (the heights), so the interface takes positions and radii, not distances. An environment also
says whether a line swimmer stays on its line there (free space: yes, so the line's scalar path applies;
near a wall forces leave the line and it goes through the 3D path), and which models it refuses.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from optstroke.physics.hydro.model import HydroModel


class Environment(Protocol):
    """What surrounds the swimmer (docs/contributing.md, "Add an environment")."""

    @property
    def name(self) -> str:
        """Words for outputs (``free space``)."""
        ...

    @property
    def keeps_lines(self) -> bool:
        """True when spheres on a line stay on it (their forces do), so the line's scalar matrices apply."""
        ...

    def refusal(self, model: HydroModel) -> str | None:
        """Why ``model`` cannot be used here (one line), or None."""
        ...

    def blocks(self, model: HydroModel, positions: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Normalised grand-matrix blocks ``B_ij`` (..., s, s, 3, 3) at positions (..., s, 3), radii ``a`` (s,) in L.

        Real or complex positions (the complex step); every block is complex-safe.
        """
        ...


def pair_blocks(model: HydroModel, positions: np.ndarray, a: np.ndarray) -> np.ndarray:
    """The model's free-space pair blocks ``c_I I + c_rr r r^T / r^2`` (..., s, s, 3, 3), zero on the diagonal."""
    s = positions.shape[-2]
    d = positions[..., :, None, :] - positions[..., None, :, :]
    r2 = np.einsum("...d,...d->...", d, d)
    eye = np.eye(s, dtype=bool)
    safe = np.where(eye, 1.0, r2)
    a = np.asarray(a)
    c_i, c_rr = model.pair(safe, a[:, None], a[None, :])
    c_i = np.where(eye, 0.0, c_i)
    c_rr = np.where(eye, 0.0, c_rr)
    rr = d[..., :, None] * d[..., None, :] / safe[..., None, None]
    return c_i[..., None, None] * np.eye(3) + c_rr[..., None, None] * rr


@dataclass(frozen=True)
class FreeSpace:
    """An unbounded fluid at rest far away: self blocks ``I``, the model's pair blocks."""

    name: str = "free space"
    keeps_lines: bool = True

    def refusal(self, model: HydroModel) -> str | None:
        """Every model applies in free space."""
        return None

    def blocks(self, model: HydroModel, positions: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``I`` on the diagonal, :func:`pair_blocks` off it."""
        blocks = pair_blocks(model, positions, a)
        s = positions.shape[-2]
        return blocks + np.eye(s)[:, :, None, None] * np.eye(3)


#: The default environment.
FREE_SPACE = FreeSpace()
