"""What a hydrodynamic model declares: its name, label, kind, validity, the swimmers it applies to, its pair term.

The pair term is written once, as the two scalar coefficients of ``I`` and ``r r^T / r^2`` of the *normalised*
pair block: with ``G`` the grand mobility (or resistance) and ``S`` its free-space self blocks (``I / a_i`` for
a mobility, ``a_i I`` for a resistance, in units of ``6 pi mu`` with lengths in L),

    ``B_ij = S_i^-1/2 G_ij S_j^-1/2 = c_I(r^2, a_i, a_j) I + c_rr(r^2, a_i, a_j) r r^T / r^2``,

``r = x_i - x_j`` and ``a_i = (2 delta / 3) R_i`` the radii, all in units of the mean arm L. Far apart
``B_ij -> 0`` and the normalised grand matrix is the identity. The formula uses ``+ - * /`` and ``**`` only,
so the same function serves numpy arrays (batched over samples), complex numbers (the complex step: no
``abs``, no conjugate) and CasADi SX/MX scalars; :mod:`optstroke.physics.hydro.conformance` checks that.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

#: ``(r2, a_i, a_j) -> (c_I, c_rr)``: the normalised pair block ``c_I I + c_rr r r^T / r^2`` (module docstring).
PairTerm = Callable[[Any, Any, Any], tuple[Any, Any]]

#: The two kinds of model: the grand mobility ``u = M f``, or the grand resistance ``f = R u``.
KINDS = ("mobility", "resistance")


@dataclass(frozen=True)
class HydroModel:
    """One hydrodynamic model, declared once.

    Attributes
    ----------
    name
        The name in problem files, ``--model`` and result.json.
    label
        Words for outputs (``RPY model``).
    kind
        ``mobility`` (``pair`` is a block of ``D^1/2 M D^1/2``) or ``resistance`` (of ``D^-1/2 R D^-1/2``).
    pair
        The normalised pair block's coefficients, :data:`PairTerm`.
    validity_threshold
        Smallest eigenvalue of the normalised grand matrix, in [0, 1), below which the model is outside its
        range of validity (docs/models.md).
    summary
        One line on what the model is, for docs and refusals.
    collinear_only
        True when the model applies only to spheres on one line.
    positive_definite
        True when the model claims a positive-definite grand matrix for every non-overlapping configuration
        (the conformance check tests it).
    """

    name: str
    label: str
    kind: Literal["mobility", "resistance"]
    pair: PairTerm
    validity_threshold: float
    summary: str
    collinear_only: bool = False
    positive_definite: bool = False

    def line_pair(self, r2: Any, a_i: Any, a_j: Any) -> Any:
        """``e . B_ij . e`` for spheres on a line along a unit vector ``e``: ``c_I + c_rr``."""
        c_i, c_rr = self.pair(r2, a_i, a_j)
        return c_i + c_rr

    def refusal(self, collinear: bool) -> str | None:
        """Why the model does not apply to a swimmer (one line), or None when it does."""
        if self.collinear_only and not collinear:
            return f"{self.name} applies to spheres on one line only ({self.summary}), and this swimmer's are not"
        return None


def arm_unit_radii(radii: Any, delta: Any) -> Any:
    """Sphere radii in units of the mean arm, ``a_i = (2 delta / 3) R_i`` (``delta = 3 Rbar / (2 L)``)."""
    return (2.0 * delta / 3.0) * radii
