"""The paper's friction form (eqs. exact-1 to exact-1B): the first-order truncation of the Oseen resistance.

With ``X = D^1/2 M_oseen D^1/2 - I`` the normalised Oseen pair terms, the Oseen resistance is
``D^1/2 (I + X)^-1 D^1/2``; its first-order truncation is ``D^1/2 (I - X) D^1/2``, so the normalised pair
block is minus Oseen's. On a line ``A_ik = -delta R_i R_k / l_ik``. It is the paper's model of spheres on one
line and applies to them only. At eigenvalue ``1 - x`` of ``I - X`` the neglected terms are a fraction
``x^2`` of that mode's drag, at most 1/4 above the threshold 0.5.
"""

from __future__ import annotations

from typing import Any

from optstroke.physics.hydro import oseen
from optstroke.physics.hydro.model import HydroModel


def pair(r2: Any, a_i: Any, a_j: Any) -> tuple[Any, Any]:
    """``(c_I, c_rr)`` of the normalised pair block: minus Oseen's."""
    c_i, c_rr = oseen.pair(r2, a_i, a_j)
    return -c_i, -c_rr


MODEL = HydroModel(
    name="friction",
    label="friction model",
    kind="resistance",
    pair=pair,
    validity_threshold=0.5,
    summary="the paper's friction form, the first-order truncation of the Oseen resistance",
    collinear_only=True,
)
