"""Finite-amplitude mean twist and power of a tree swimmer with their gradients in the Fourier coefficients.

Complex-step derivatives through the whole computation (force balance, Magnus steps, SE(3) product, rotation
vector): one complex evaluation per coefficient, batched, so the gradient is exact to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from optstroke.physics.leading_order import to_vector
from optstroke.physics.stroke import FourierStroke, sample_times
from optstroke.physics.tree.balance import body_twist, check_model
from optstroke.physics.tree.exact import STEPS, check_tree_no_contact
from optstroke.physics.tree.geometry import TreeSwimmer
from optstroke.physics.tree.motion import gauss_times, mean_twist_of, product, step_exponentials

#: Complex step of the gradients.
STEP = 1e-30
#: Complex shapes evaluated at once (bounds memory: chunk x times x (3s)^2 complex numbers).
CHUNK_ENTRIES = 4_000_000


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
        (6, n): ``d mean_twist / dx``, x in :func:`optstroke.physics.leading_order.to_vector`'s layout.
    power, power_gradient
        Mean power and its gradient (n,).
    """

    model: str
    mean_twist: np.ndarray
    twist_gradient: np.ndarray
    power: float
    power_gradient: np.ndarray


def tree_exact_gradient(
    tree: TreeSwimmer, stroke: FourierStroke, model: str = "rpy", steps: int | None = None, samples: int = 256
) -> TreeExactGradient:
    """Mean twist and mean power at the swimmer's eps and delta, and their gradients (complex step).

    ``steps`` Magnus steps (default as :func:`~optstroke.physics.tree.exact.tree_exact`) and ``samples``
    equally spaced times for the power (exact for a stroke of fewer than ``samples / 4`` harmonics, since the
    power's integrand is a ratio that decays fast; the default 256 suits K <= 16). Contact is checked first.
    """
    check_model(tree, model)
    check_tree_no_contact(tree, stroke)
    assert tree.eps is not None
    eps = tree.eps
    n_steps = steps or max(STEPS, 32 * stroke.harmonics)
    h = 2.0 * np.pi / n_steps
    n = 2 * stroke.n_arms * stroke.harmonics
    times = {"twist": gauss_times(0.0, 2.0 * np.pi, n_steps), "power": sample_times(samples)}
    base, basis = {}, {}
    for key, tau in times.items():
        lt, dlt = stroke.evaluate(tau)
        base[key] = ((tree.arm_array[:, None] + eps * lt).T, (eps * dlt).T)  # (M, m)
        basis[key] = _basis(stroke, tau)
    twist = np.zeros(6)
    power = 0.0
    d_twist = np.zeros((6, n))
    d_power = np.zeros(n)
    size = (3 * tree.n_spheres) ** 2 * (times["twist"].size + samples)
    chunk = max(1, CHUNK_ENTRIES // size)
    for start in range(0, n, chunk):
        js = slice(start, min(n, start + chunk))
        shapes = {
            key: (
                base[key][0] + 1j * STEP * eps * basis[key][0][js],
                base[key][1] + 1j * STEP * eps * basis[key][1][js],
            )
            for key in times
        }  # (c, M, m) complex
        xi, _ = body_twist(tree, *shapes["twist"], model)  # (c, 2N, 6)
        g = product(step_exponentials(xi.reshape(xi.shape[0], n_steps, 2, 6), h))
        mean = mean_twist_of(g)  # (c, 6)
        p = body_twist(tree, *shapes["power"], model)[1].mean(axis=-1)  # (c,)
        d_twist[:, js] = mean.imag.T / STEP
        d_power[js] = p.imag / STEP
        twist, power = mean[0].real, float(p[0].real)
    return TreeExactGradient(model, twist, d_twist, power, d_power)


def coefficient_vector(stroke: FourierStroke) -> np.ndarray:
    """The stroke's coefficient vector x (the layout of the gradients)."""
    return to_vector(stroke)
