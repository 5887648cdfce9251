"""Finite-amplitude mean twist and power of a tree swimmer with their gradients in the Fourier coefficients.

The connection and the power matrix are differentiated in the m arm lengths by complex step at every time
(m evaluations, not one per coefficient); the chain rule gives each coefficient's twist and power rates, and a
complex step through the Magnus steps, the SE(3) product and the rotation vector gives the mean twist's
gradient. Every derivative is exact to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from optstroke.physics.hydro.registry import DEFAULT_MODEL
from optstroke.physics.line.leading_order import to_vector
from optstroke.physics.stroke import FourierStroke, sample_times
from optstroke.physics.tree.balance import check_model, connection
from optstroke.physics.tree.exact import STEPS, check_tree_no_contact
from optstroke.physics.tree.geometry import TreeSwimmer
from optstroke.physics.tree.motion import gauss_times, mean_twist_of, product, step_exponentials

#: Complex step of the gradients.
STEP = 1e-30


def _basis(stroke: FourierStroke, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Arm oscillation and rate of each coefficient of :func:`to_vector`'s layout: (n, M, m) each."""
    m, k = stroke.n_arms, stroke.harmonics
    phase = np.outer(np.arange(1, k + 1), tau)  # (K, M)
    kk = np.arange(1, k + 1)[:, None]
    per_arm = np.concatenate([np.cos(phase), np.sin(phase)])  # (2K, M): [a_1..a_K, b_1..b_K]
    rate_arm = np.concatenate([-kk * np.sin(phase), kk * np.cos(phase)])
    n = 2 * m * k
    lt = np.zeros((n, tau.size, m))
    dlt = np.zeros((n, tau.size, m))
    for alpha in range(m):
        rows = slice(2 * k * alpha, 2 * k * (alpha + 1))
        lt[rows, :, alpha] = per_arm
        dlt[rows, :, alpha] = rate_arm
    return lt, dlt


@dataclass(frozen=True)
class TreeExactGradient:
    """Finite-amplitude mean twist and power of one stroke, with gradients in the coefficient vector x.

    Attributes
    ----------
    model
        The model.
    mean_twist
        (6,) as :class:`~optstroke.physics.tree.exact.TreeExactResult`.
    twist_gradient
        (6, n): ``d mean_twist / dx``, x in :func:`optstroke.physics.line.leading_order.to_vector`'s layout.
    power, power_gradient
        Mean power and its gradient (n,).
    """

    model: str
    mean_twist: np.ndarray
    twist_gradient: np.ndarray
    power: float
    power_gradient: np.ndarray


def _shape_derivatives(
    tree: TreeSwimmer, lengths: np.ndarray, model: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``A`` (M, 6, m), ``dA/dl_a`` (m, M, 6, m), ``G`` (M, m, m) and ``dG/dl_a`` (m, M, m, m) at lengths (M, m)."""
    m = tree.n_arms
    shifted = lengths[None, :, :] + 1j * STEP * np.eye(m)[:, None, :]  # (m, M, m): one complex shape per arm
    c = connection(tree, shifted, model)
    g = c.power_matrix()
    return c.twist[0].real, c.twist.imag / STEP, g[0].real, g.imag / STEP


def tree_exact_gradient(
    tree: TreeSwimmer, stroke: FourierStroke, model: str = DEFAULT_MODEL, steps: int | None = None, samples: int = 256
) -> TreeExactGradient:
    """Mean twist and mean power at the swimmer's eps and delta, and their gradients in the coefficients.

    ``steps`` Magnus steps (default as :func:`~optstroke.physics.tree.exact.tree_exact`) and ``samples``
    equally spaced times for the power (the default 256 suits K <= 16). Contact is checked first.
    """
    check_model(tree, model)
    check_tree_no_contact(tree, stroke)
    assert tree.eps is not None
    eps, m, k = tree.eps, stroke.n_arms, stroke.harmonics
    n_steps = steps or max(STEPS, 32 * k)
    h = 2.0 * np.pi / n_steps

    def rates_and_bases(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        lt, dlt = stroke.evaluate(tau)
        b, db = _basis(stroke, tau)  # (n, M, m), one arm nonzero per coefficient
        return (tree.arm_array[:, None] + eps * lt).T, (eps * dlt).T, b.sum(axis=-1), db.sum(axis=-1)

    arm_of = np.repeat(np.arange(m), 2 * k)  # the arm of each coefficient
    # twist at the Gauss points and its derivative in each coefficient: d xi = eps (b dA_alpha ldot + db A_alpha)
    lengths, rates, b, db = rates_and_bases(gauss_times(0.0, 2.0 * np.pi, n_steps))
    a, da, _, _ = _shape_derivatives(tree, lengths, model)
    xi = np.einsum("tja,ta->tj", a, rates)  # (M, 6)
    da_rate = np.einsum("atjb,tb->atj", da, rates)  # (m, M, 6): dA/dl_alpha ldot
    d_xi = eps * (b[:, :, None] * da_rate[arm_of] + db[:, :, None] * np.moveaxis(a, 2, 0)[arm_of])  # (n, M, 6)
    g = product(step_exponentials((xi[None] + 1j * STEP * d_xi).reshape(-1, n_steps, 2, 6), h))
    mean = mean_twist_of(g)  # (n, 6)
    # power at equally spaced times: dP = eps (b ldot^T dG_alpha ldot + 2 db (G ldot)_alpha)
    lengths, rates, b, db = rates_and_bases(sample_times(samples))
    _, _, gram, d_gram = _shape_derivatives(tree, lengths, model)
    g_rate = np.einsum("tab,tb->ta", gram, rates)
    power = float(np.einsum("ta,ta->", rates, g_rate)) / samples
    quad = np.einsum("tb,atbc,tc->at", rates, d_gram, rates)  # ldot^T dG/dl_alpha ldot
    d_power = eps * (b * quad[arm_of] + 2.0 * db * g_rate.T[arm_of]).mean(axis=-1)
    return TreeExactGradient(model, mean[0].real, mean.imag.T / STEP, power, d_power)


def coefficient_vector(stroke: FourierStroke) -> np.ndarray:
    """The stroke's coefficient vector x (the layout of the gradients)."""
    return to_vector(stroke)
