"""Leading order of a tree swimmer: curvature of the connection and the mean twist as six quadratic forms.

``F_ab = dA_b/dl_a - dA_a/dl_b + [A_a, A_b]`` at the rest shape, ``[(U1, W1), (U2, W2)] = (W1 x U2 - W2 x U1,
W1 x W2)``; the mean twist is ``eps^2 sum_{a<b} F_ab <lt_a dlt_b/dtau>`` (physics notes). The derivatives are
complex-step derivatives of :func:`~optstroke.physics.tree.balance.connection` (step 1e-30: truncation error
about 1e-60 relative, so they are exact to rounding; tests check them against central differences).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from optstroke.physics.hydro.registry import DEFAULT_MODEL
from optstroke.physics.line.leading_order import correlation_matrix
from optstroke.physics.stroke import FourierStroke
from optstroke.physics.tree.balance import connection
from optstroke.physics.tree.geometry import TreeSwimmer
from optstroke.physics.tree.motion import bracket

#: Complex step of the connection derivatives.
COMPLEX_STEP = 1e-30


def connection_derivatives(
    tree: TreeSwimmer, model: str = DEFAULT_MODEL, delta: float | None = None, lengths: np.ndarray | None = None
) -> np.ndarray:
    """``dA[a] = dA/dl_a`` (m, 6, m) at ``lengths`` (default: the rest shape), by complex step."""
    base = tree.arm_array if lengths is None else np.asarray(lengths, float)
    shifted = base[None, :] + 1j * COMPLEX_STEP * np.eye(tree.n_arms)  # one complex shape per arm
    return connection(tree, shifted, model, delta).twist.imag / COMPLEX_STEP


def curvature(
    tree: TreeSwimmer, model: str = DEFAULT_MODEL, delta: float | None = None, lengths: np.ndarray | None = None
) -> np.ndarray:
    """Curvature ``F`` (m, m, 6): ``F[a, b] = dA_b/dl_a - dA_a/dl_b + [A_a, A_b]``, antisymmetric in (a, b)."""
    base = tree.arm_array if lengths is None else np.asarray(lengths, float)
    a = connection(tree, base, model, delta).twist.T  # (m, 6): A_a
    da = connection_derivatives(tree, model, delta, base)  # [a, :, b] = dA_b / dl_a
    d = np.swapaxes(da, 1, 2)  # [a, b, :]
    return d - np.swapaxes(d, 0, 1) + bracket(a[:, None, :], a[None, :, :])


def antisymmetric_form(w: np.ndarray, harmonics: int) -> np.ndarray:
    """Symmetric ``Q`` with ``x^T Q x = sum_{a<b} w_ab <lt_a dlt_b/dtau>`` for antisymmetric ``w`` (m, m).

    Layout of :func:`optstroke.physics.line.leading_order.to_vector`; the closed form
    ``<u dv/dtau> = 1/2 sum_k k (a_k^u b_k^v - b_k^u a_k^v)``.
    """
    k = np.diag(np.arange(1.0, harmonics + 1))
    e12 = np.zeros((2 * harmonics, 2 * harmonics))
    e12[:harmonics, harmonics:] = k
    block = np.kron(w, e12)
    return 0.25 * (block + block.T)


@dataclass(frozen=True)
class TreeForms:
    """Leading-order forms of a tree swimmer at the rest shape, for one model and delta.

    Attributes
    ----------
    curvature
        ``F`` (m, m, 6) of :func:`curvature`.
    connection
        ``A`` (6, m) at rest.
    power_matrix
        ``G`` (m, m), positive definite: mean power ``eps^2 <dlt^T G dlt>``.
    model, delta
        The mobility and size parameter used.
    """

    curvature: np.ndarray
    connection: np.ndarray
    power_matrix: np.ndarray
    model: str
    delta: float
    _cache: dict[int, Any] = field(default_factory=dict, repr=False, compare=False)

    @property
    def n_arms(self) -> int:
        """Number of arms m."""
        return self.power_matrix.shape[0]

    def twist_forms(self, harmonics: int) -> np.ndarray:
        """``Q`` (6, n, n), ``n = 2 m K``: twist coefficient component ``j = x^T Q[j] x``."""
        return np.stack([antisymmetric_form(self.curvature[:, :, j], harmonics) for j in range(6)])

    def power_form(self, harmonics: int) -> np.ndarray:
        """Symmetric positive-definite ``Q_p`` (n, n): power coefficient ``p = x^T Q_p x``."""
        k2 = np.arange(1.0, harmonics + 1) ** 2
        return 0.5 * np.kron(self.power_matrix, np.diag(np.concatenate([k2, k2])))

    def twist_coefficient(self, stroke: FourierStroke) -> np.ndarray:
        """Twist coefficient (..., 6): ``sum_{a<b} F_ab <lt_a dlt_b/dtau>``; the mean twist is ``eps^2`` times it."""
        c = correlation_matrix(stroke)  # (..., m, m), antisymmetric
        return 0.5 * np.einsum("...ab,abj->...j", c, self.curvature)

    def power_coefficient(self, stroke: FourierStroke) -> np.ndarray:
        """Power coefficient ``p = 1/2 sum_k k^2 (a_k^T G a_k + b_k^T G b_k)``: mean power ``eps^2 p``."""
        k2 = stroke.wavenumbers**2
        g = self.power_matrix
        quad = np.einsum("...ak,ab,...bk->...k", stroke.cos, g, stroke.cos)
        quad = quad + np.einsum("...ak,ab,...bk->...k", stroke.sin, g, stroke.sin)
        return 0.5 * np.sum(k2 * quad, axis=-1)

    def reachable_rank(self, tol: float = 1e-9) -> int:
        """Rank of the twists the curvature reaches: of the 6 x m(m-1)/2 matrix of the ``F_ab``, a < b."""
        m = self.n_arms
        iu = np.triu_indices(m, 1)
        mat = self.curvature[iu].T  # (6, pairs)
        if mat.size == 0:
            return 0
        sv = np.linalg.svd(mat, compute_uv=False)
        return int(np.sum(sv > tol * max(sv[0], 1e-300)))


def tree_forms(tree: TreeSwimmer, model: str = DEFAULT_MODEL, delta: float | None = None) -> TreeForms:
    """The :class:`TreeForms` of a swimmer (model default ``rpy``; delta default ``tree.delta``, else 0)."""
    dl = (tree.delta or 0.0) if delta is None else float(delta)
    rest = connection(tree, tree.arm_array, model, dl)
    return TreeForms(curvature(tree, model, dl), rest.twist, rest.power_matrix(), model, dl)


@dataclass(frozen=True)
class TreeLeadingOrder:
    """Leading-order mean twist and power of one stroke.

    Attributes
    ----------
    twist_coefficient
        ``[Ux, Uy, Uz, Wx, Wy, Wz] / eps^2`` (6,).
    power_coefficient
        ``p``: mean power ``eps^2 p``.
    model, delta
        Mobility and size parameter of the forms.
    eps
        Amplitude parameter, when given: then ``mean_twist`` and ``power`` are set.
    """

    twist_coefficient: np.ndarray
    power_coefficient: float
    model: str
    delta: float
    eps: float | None = None

    @property
    def mean_twist(self) -> np.ndarray | None:
        """``eps^2`` times the twist coefficient (velocity in omega L, rotation in omega), or None."""
        return None if self.eps is None else self.eps**2 * self.twist_coefficient

    @property
    def power(self) -> float | None:
        """``eps^2 p``, or None."""
        return None if self.eps is None else self.eps**2 * self.power_coefficient

    def to_dict(self) -> dict[str, Any]:
        """JSON block ``asymptotic`` of a tree swimmer."""
        out: dict[str, Any] = {
            "model": self.model,
            "delta": self.delta,
            "twist_coefficient": [float(x) for x in self.twist_coefficient],
            "power_coefficient": self.power_coefficient,
        }
        twist = self.mean_twist
        if twist is not None:
            out["mean_twist"] = [float(x) for x in twist]
            out["power"] = self.power
        return out


def tree_leading_order(tree: TreeSwimmer, stroke: FourierStroke, model: str = DEFAULT_MODEL) -> TreeLeadingOrder:
    """Leading-order twist and power coefficients of one stroke (forms at ``tree.delta``, 0 when not given)."""
    if stroke.n_arms != tree.n_arms:
        from optstroke.errors import ProblemError

        raise ProblemError(
            "stroke", f"has {stroke.n_arms} arms but the swimmer has {tree.n_arms}; give one row per arm"
        )
    forms = tree_forms(tree, model)
    return TreeLeadingOrder(
        forms.twist_coefficient(stroke), float(forms.power_coefficient(stroke)), model, forms.delta, tree.eps
    )
