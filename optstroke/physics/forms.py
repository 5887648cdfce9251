"""Leading-order forms of a swimmer, what every leading-order optimiser needs: objective coupling and power Gram.

The line's triplet theory (:class:`optstroke.physics.line.swimmer.Swimmer`) is one provider; a tree's curvature,
contracted with a direction, is another (:class:`StrokeForms`). See docs/tree-optimisation.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np


class Forms(Protocol):
    """What a leading-order optimiser reads of a swimmer (the line's :class:`Swimmer` is one).

    The objective is ``v = sum_{alpha<beta} W[alpha, beta] <lt_alpha d(lt_beta)/dtau>`` (``W`` strictly upper
    triangular, the quadratic form ``x^T Q_v x`` of :func:`optstroke.physics.line.leading_order.velocity_form`), the
    power ``p = <dlt^T G dlt>`` (``G`` symmetric positive definite) and the efficiency ``rho v^2 / p``.
    """

    @property
    def n_arms(self) -> int:
        """Number of arms m (the stroke has one row per arm)."""
        ...

    @property
    def rho(self) -> float:
        """Drag of the rigid swimmer, ``sum_i R_i`` (the efficiency's normalisation)."""
        ...

    @property
    def coupling_matrix(self) -> np.ndarray:
        """``W``, (m, m) strictly upper triangular: the objective's coupling of arm pairs."""
        ...

    @property
    def gram_matrix(self) -> np.ndarray:
        """``G``, (m, m) symmetric positive definite: ``p = <dlt^T G dlt>``."""
        ...

    def contact_lowest(self, margin: float) -> np.ndarray | None:
        """Per-arm lower bound on ``lt_alpha`` that keeps the arm's end spheres apart, or None (no scales)."""
        ...


@dataclass(frozen=True)
class StrokeForms:
    """Forms given directly: an objective coupling, a power Gram matrix and the no-contact data.

    Attributes
    ----------
    coupling_matrix
        ``W`` (m, m): the objective ``sum_{alpha<beta} W_ab <lt_a dlt_b>`` (only the strict upper triangle counts;
        an antisymmetric matrix ``F`` is cut to its upper triangle).
    gram_matrix
        ``G`` (m, m), symmetric positive definite: the power coefficient ``p = <dlt^T G dlt>``.
    rho
        ``sum R_i`` of the spheres (hubs left out): the efficiency is ``rho v^2 / p``.
    contact_gaps
        Per arm, its mean length minus the radii of its two end spheres (in units of the mean arm), or None.
    eps
        Amplitude parameter (needed with ``contact_gaps``).
    label
        What the objective is, for reports (e.g. ``"translation along (1, 0, 0)"``).
    twist_couplings
        Optional (6, m, m) antisymmetric curvature ``F^j``: twist coefficient ``t_j = sum_{a<b} F^j_ab C_ab``.
    """

    coupling_matrix: np.ndarray
    gram_matrix: np.ndarray
    rho: float
    contact_gaps: np.ndarray | None = None
    eps: float | None = None
    label: str = ""
    twist_couplings: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        w = np.triu(np.asarray(self.coupling_matrix, float), 1)
        g = np.asarray(self.gram_matrix, float)
        if w.ndim != 2 or w.shape[0] != w.shape[1] or g.shape != w.shape:
            raise ValueError(f"coupling {w.shape} and Gram {g.shape} matrices must be square and of one size")
        object.__setattr__(self, "coupling_matrix", w)
        object.__setattr__(self, "gram_matrix", 0.5 * (g + g.T))
        if self.contact_gaps is not None:
            object.__setattr__(self, "contact_gaps", np.asarray(self.contact_gaps, float))

    @classmethod
    def of(cls, provider: Forms, label: str = "") -> StrokeForms:
        """The forms of any provider (e.g. the line swimmer), frozen into a :class:`StrokeForms`."""
        low0, low1 = provider.contact_lowest(0.0), provider.contact_lowest(1.0)
        eps = gaps = None
        if low0 is not None and low1 is not None:  # lowest(margin) = (margin - gap) / eps
            eps = 1.0 / float(np.mean(low1 - low0))
            gaps = -low0 * eps
        return cls(provider.coupling_matrix, provider.gram_matrix, provider.rho, gaps, eps, label)

    @property
    def n_arms(self) -> int:
        """Number of arms m."""
        return int(self.coupling_matrix.shape[0])

    def contact_lowest(self, margin: float) -> np.ndarray | None:
        """``(margin - gap) / eps`` per arm: ``L + eps lt`` stays ``margin`` above the end spheres' radii."""
        if self.contact_gaps is None or self.eps is None:
            return None
        return (margin - self.contact_gaps) / self.eps

    def along(self, weights: np.ndarray, label: str = "") -> StrokeForms:
        """The forms of the objective ``weights . t`` (t the twist coefficient), power and contact unchanged."""
        if self.twist_couplings is None:
            raise ValueError("these forms carry no twist couplings")
        w = np.einsum("j,jab->ab", np.asarray(weights, float), self.twist_couplings)
        return StrokeForms(w, self.gram_matrix, self.rho, self.contact_gaps, self.eps, label, self.twist_couplings)
