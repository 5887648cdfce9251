"""The Rotne-Prager-Yamakawa model, generalised to unequal non-overlapping spheres (Zuk et al. 2014).

Pair mobility ``[(1 + s / 3r^2) I + (1 - s / r^2) r r^T / r^2] / (8 pi mu r)``, ``s = a_i^2 + a_j^2``; normalised
as for Oseen. On a line it is Oseen times ``1 - (a_i^2 + a_j^2) / (3 r^2)``. Positive definite for every
configuration of spheres that do not overlap, so its validity threshold is 0.
"""

from __future__ import annotations

from typing import Any

from optstroke.physics.hydro.model import HydroModel


def pair(r2: Any, a_i: Any, a_j: Any) -> tuple[Any, Any]:
    """``(c_I, c_rr)`` of the normalised RPY pair block."""
    c = 0.75 * (a_i * a_j) ** 0.5 * r2**-0.5
    q = (a_i * a_i + a_j * a_j) / r2
    return c * (1.0 + q / 3.0), c * (1.0 - q)


MODEL = HydroModel(
    name="rpy",
    label="RPY model",
    kind="mobility",
    pair=pair,
    validity_threshold=0.0,
    summary="Rotne-Prager-Yamakawa, Oseen with the finite-size correction (unequal radii, Zuk et al. 2014)",
    positive_definite=True,
)
