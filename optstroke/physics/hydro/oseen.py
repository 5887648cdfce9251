"""The Oseen model: point forces, the mobility form of Golestanian and Ajdari on a line.

Pair mobility ``(I + r r^T / r^2) / (8 pi mu r)``; normalised by the self mobilities ``1 / (6 pi mu a)``:
``B_ij = (3 sqrt(a_i a_j) / 4r) (I + r r^T / r^2)``. On a line ``e . M_ij . e = delta sqrt(R_i R_j) / l_ij``
in code units. It can lose positive definiteness for close spheres, so its validity keeps a margin.
"""

from __future__ import annotations

from typing import Any

from optstroke.physics.hydro.model import HydroModel


def pair(r2: Any, a_i: Any, a_j: Any) -> tuple[Any, Any]:
    """``(c_I, c_rr)`` of the normalised Oseen pair block."""
    c = 0.75 * (a_i * a_j) ** 0.5 * r2**-0.5
    return c, c


MODEL = HydroModel(
    name="oseen",
    label="Oseen model",
    kind="mobility",
    pair=pair,
    validity_threshold=0.1,
    summary="point forces, the mobility form of Golestanian and Ajdari",
)
