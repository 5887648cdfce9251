"""A toy hydrodynamic model, added as a new module with no edit to the package (docs/contributing.md).

Oseen at a fraction ``SCALE`` of its strength: the normalised pair block is ``SCALE`` times Oseen's. In code units
the mobility of spheres on a line is ``M_ii = 1 / R_i``, ``M_ij = SCALE delta / l_ij``, so the toy at ``delta``
is Oseen at ``SCALE delta`` (the tests use both facts).
"""

from __future__ import annotations

from typing import Any

from optstroke.physics.hydro import oseen
from optstroke.physics.hydro.model import HydroModel

SCALE = 0.5


def pair(r2: Any, a_i: Any, a_j: Any) -> tuple[Any, Any]:
    """``(c_I, c_rr)``: Oseen's, times :data:`SCALE`."""
    c_i, c_rr = oseen.pair(r2, a_i, a_j)
    return SCALE * c_i, SCALE * c_rr


MODEL = HydroModel(
    name="toy",
    label="toy model",
    kind="mobility",
    pair=pair,
    validity_threshold=0.1,
    summary="Oseen at half strength (a test of the model registry)",
)
