"""Leading-order (asymptotic) theory: velocity, power and efficiency coefficients.

All functions accept a batch of strokes (leading dimensions of the coefficient arrays)
and return arrays of the batch shape. Averages over a period are exact in closed form
for trigonometric polynomials (physics notes, "Structure that makes optimisation easy").

* velocity coefficient ``v``: ``V0 = eps^2 delta v`` (eqs. vel-self-prop-final+, G);
* power coefficient ``p``: mean power ``eps^2 p``;
* efficiency coefficient ``e = rho v^2 / p``: Lighthill efficiency ``eps^2 delta^2 e`` (eq. Eff).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from optstroke.physics.forms import Forms
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke, sample_times


def correlation(u_cos: np.ndarray, u_sin: np.ndarray, v_cos: np.ndarray, v_sin: np.ndarray) -> np.ndarray:
    """``<u dv/dtau> = 1/2 sum_k k (a_k^u b_k^v - b_k^u a_k^v)``, summed over the last axis."""
    k = np.arange(1, u_cos.shape[-1] + 1)
    return 0.5 * np.sum(k * (u_cos * v_sin - u_sin * v_cos), axis=-1)


def correlation_matrix(stroke: FourierStroke) -> np.ndarray:
    """``C[..., alpha, beta] = <lt_alpha d(lt_beta)/dtau>``, shape (..., N-1, N-1)."""
    k = stroke.wavenumbers
    a, b = stroke.cos, stroke.sin
    ab = np.einsum("...ak,...bk->...ab", a * k, b)
    return 0.5 * (ab - np.swapaxes(ab, -1, -2))


def _check(swimmer: Forms, stroke: FourierStroke) -> None:
    if stroke.n_arms != swimmer.n_arms:
        from optstroke.errors import ProblemError

        raise ProblemError(
            "stroke", f"has {stroke.n_arms} arms but the swimmer has {swimmer.n_arms}; give one row per arm"
        )


def velocity_coefficient(swimmer: Forms, stroke: FourierStroke) -> np.ndarray:
    """Velocity coefficient ``v`` through the coupling matrix ``W`` (production path).

    ``v = sum_{alpha<beta} W_{alpha beta} <lt_alpha d(lt_beta)/dtau>``, the triplet sum
    (vel-self-prop-final+) regrouped by arm pairs.
    """
    _check(swimmer, stroke)
    return np.sum(swimmer.coupling_matrix * correlation_matrix(stroke), axis=(-1, -2))


def velocity_coefficient_triplet(swimmer: Swimmer, stroke: FourierStroke) -> np.ndarray:
    """Velocity coefficient ``v`` by the triplet formula, eqs. (vel-self-prop-final+) and (G).

    ``v = rho^-2 sum_{i<k<l} 2 R_i R_k R_l (1/L_ik^2 + 1/L_kl^2 - 1/L_il^2) <lt_ik d(lt_kl)/dtau>``,
    vectorised over all N(N-1)(N-2)/6 triplets.
    """
    _check(swimmer, stroke)
    n = swimmer.n_spheres
    r, d = swimmer.radius_array, swimmer.mean_distances
    triplets = np.array([(i, k, l) for i in range(n) for k in range(i + 1, n) for l in range(k + 1, n)])
    i, k, l = triplets.T
    # coefficients of X_j = lt_1 + ... + lt_{j-1} (offset of sphere j), so lt_ik = X_k - X_i
    zero = np.zeros(stroke.cos.shape[:-2] + (1, stroke.harmonics))
    xa = np.concatenate([zero, np.cumsum(stroke.cos, axis=-2)], axis=-2)
    xb = np.concatenate([zero, np.cumsum(stroke.sin, axis=-2)], axis=-2)
    first = (xa[..., k, :] - xa[..., i, :], xb[..., k, :] - xb[..., i, :])
    second = (xa[..., l, :] - xa[..., k, :], xb[..., l, :] - xb[..., k, :])
    corr = correlation(first[0], first[1], second[0], second[1])
    golestanian = 2 * r[i] * r[k] * r[l] * (1 / d[i, k] ** 2 + 1 / d[k, l] ** 2 - 1 / d[i, l] ** 2) * corr
    return golestanian.sum(axis=-1) / swimmer.rho**2


def velocity_coefficient_matrix(swimmer: Swimmer, stroke: FourierStroke, samples: int | None = None) -> np.ndarray:
    """Velocity coefficient ``v`` by the matrix formula (HER), sampled in time.

    ``v = -(1/rho) < I . A0' C^-1 (dlt/dtau, 0) >`` with ``A0'_ik = R_i R_k lt_ik / L_ik^2``
    (eq. matrix-dec). Kept as an independent check of :func:`velocity_coefficient`; the
    average is exact for ``samples >= 2K + 1``.
    """
    _check(swimmer, stroke)
    m = samples or 2 * stroke.harmonics + 1
    lt, dlt = stroke.evaluate(sample_times(m))  # (..., N-1, M)
    n = swimmer.n_spheres
    c_inv = np.linalg.inv(swimmer.constraint_matrix)
    rhs = np.concatenate([dlt, np.zeros(dlt.shape[:-2] + (1, m))], axis=-2)
    g = c_inv @ rhs  # (..., N, M): sphere oscillation velocities x1_tau
    offsets = np.concatenate([np.zeros(lt.shape[:-2] + (1, m)), np.cumsum(lt, axis=-2)], axis=-2)
    lt_ik = offsets[..., None, :, :] - offsets[..., :, None, :]  # [..., i, k, M] = X_k - X_i
    sign = np.sign(np.subtract.outer(np.arange(n), np.arange(n)))  # -1 for i < k
    lt_ik = -sign[:, :, None] * lt_ik  # lt_ik = X_k - X_i for i < k, symmetric
    d = swimmer.mean_distances
    r = swimmer.radius_array
    with np.errstate(divide="ignore"):
        weight = np.where(d > 0, np.outer(r, r) / np.where(d > 0, d, 1.0) ** 2, 0.0)
    a_prime = weight[:, :, None] * lt_ik  # [..., i, k, M]
    total = np.einsum("...ikm,...km->...m", a_prime, g)
    return -total.mean(axis=-1) / swimmer.rho


def power_coefficient(swimmer: Forms, stroke: FourierStroke) -> np.ndarray:
    """Power coefficient ``p = <x1_tau^T diag(R) x1_tau>``; mean power is ``eps^2 p``.

    Closed form ``p = 1/2 sum_k k^2 (a_k^T G a_k + b_k^T G b_k)`` with
    ``G = B^T diag(R) B`` (:attr:`Swimmer.gram_matrix`).
    """
    _check(swimmer, stroke)
    g = swimmer.gram_matrix
    k2 = stroke.wavenumbers**2
    a, b = stroke.cos, stroke.sin
    quad = np.einsum("...ak,ab,...bk->...k", a, g, a) + np.einsum("...ak,ab,...bk->...k", b, g, b)
    return 0.5 * np.sum(k2 * quad, axis=-1)


def power_coefficient_sampled(swimmer: Swimmer, stroke: FourierStroke, samples: int | None = None) -> np.ndarray:
    """Power coefficient from sampled sphere velocities ``x1_tau = B dlt/dtau`` (eq. tilde-xC); a check."""
    _check(swimmer, stroke)
    m = samples or 2 * stroke.harmonics + 1
    _, dlt = stroke.evaluate(sample_times(m))
    x1 = swimmer.oscillation_map @ dlt  # (..., N, M)
    return np.mean(np.sum(swimmer.radius_array[:, None] * x1**2, axis=-2), axis=-1)


def efficiency_coefficient(swimmer: Forms, stroke: FourierStroke) -> np.ndarray:
    """Efficiency coefficient ``e = rho v^2 / p``; Lighthill efficiency is ``eps^2 delta^2 e`` (eq. Eff)."""
    v = velocity_coefficient(swimmer, stroke)
    p = power_coefficient(swimmer, stroke)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(p > 0, swimmer.rho * v**2 / np.where(p > 0, p, 1.0), 0.0)


def harmonic_coefficients(
    swimmer: Forms, phases: ArrayLike, amplitudes: ArrayLike | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``(v, p)`` of harmonic strokes ``A_alpha cos(tau + phi_alpha)``, fast path for sweeps.

    ``v = 1/2 sum_{alpha<beta} W A_alpha A_beta sin(phi_alpha - phi_beta)`` and
    ``p = 1/2 sum_{alpha,beta} G A_alpha A_beta cos(phi_alpha - phi_beta)``. The loop runs
    over arm pairs only; every grid point is handled by array operations.

    Parameters
    ----------
    phases
        Shape (..., N-1).
    amplitudes
        Shape (N-1,) or broadcastable to ``phases``; default 1.
    """
    phi = np.asarray(phases, dtype=float)
    na = swimmer.n_arms
    amp = np.ones(na) if amplitudes is None else np.asarray(amplitudes, dtype=float)
    amp = np.broadcast_to(amp, phi.shape)
    w, g = swimmer.coupling_matrix, swimmer.gram_matrix
    v = np.zeros(phi.shape[:-1])
    p = 0.5 * np.einsum("...a,a->...", amp**2, np.diag(g))
    for alpha in range(na):
        for beta in range(alpha + 1, na):
            diff = phi[..., alpha] - phi[..., beta]
            aa = amp[..., alpha] * amp[..., beta]
            if w[alpha, beta] != 0.0:
                v += (0.5 * w[alpha, beta]) * aa * np.sin(diff)
            p += g[alpha, beta] * aa * np.cos(diff)
    return v, p


def velocity_form(swimmer: Forms, harmonics: int) -> np.ndarray:
    """Symmetric ``Q_v`` with ``v = x^T Q_v x`` for the coefficient vector ``x``.

    ``x`` is laid out arm by arm as ``[a_{alpha,1..K}, b_{alpha,1..K}]`` (see :func:`to_vector`).
    """
    k = np.diag(np.arange(1.0, harmonics + 1))
    e12 = np.zeros((2 * harmonics, 2 * harmonics))
    e12[:harmonics, harmonics:] = k
    ws = swimmer.coupling_matrix - swimmer.coupling_matrix.T
    return 0.25 * (np.kron(ws, e12) + np.kron(ws.T, e12.T))


def power_form(swimmer: Forms, harmonics: int) -> np.ndarray:
    """Symmetric positive-definite ``Q_p`` with ``p = x^T Q_p x`` (layout of :func:`to_vector`)."""
    k2 = np.arange(1.0, harmonics + 1) ** 2
    return 0.5 * np.kron(swimmer.gram_matrix, np.diag(np.concatenate([k2, k2])))


def to_vector(stroke: FourierStroke) -> np.ndarray:
    """Coefficient vector ``x`` (..., 2 (N-1) K), arm by arm ``[a_1..a_K, b_1..b_K]``."""
    x = np.concatenate([stroke.cos, stroke.sin], axis=-1)
    return x.reshape(x.shape[:-2] + (-1,))


def from_vector(x: ArrayLike, n_arms: int) -> FourierStroke:
    """Inverse of :func:`to_vector`."""
    arr = np.asarray(x, dtype=float)
    arr = arr.reshape((*arr.shape[:-1], n_arms, -1))
    k = arr.shape[-1] // 2
    return FourierStroke(arr[..., :k], arr[..., k:])


@dataclass(frozen=True)
class LeadingOrder:
    """Leading-order coefficients of one stroke, and the dimensional-less physical values.

    Attributes
    ----------
    velocity_coefficient, power_coefficient, efficiency_coefficient
        ``v``, ``p`` and ``e``.
    velocity, efficiency
        ``eps^2 delta v`` and ``eps^2 delta^2 e`` when the swimmer has ``eps`` and ``delta``.
    """

    velocity_coefficient: float
    power_coefficient: float
    efficiency_coefficient: float
    velocity: float | None = None
    efficiency: float | None = None
    power: float | None = None

    def to_dict(self) -> dict[str, float]:
        """JSON block ``asymptotic``; physical values appear only when eps and delta are given."""
        out = {
            "velocity_coefficient": self.velocity_coefficient,
            "power_coefficient": self.power_coefficient,
            "efficiency_coefficient": self.efficiency_coefficient,
        }
        for name in ("velocity", "efficiency", "power"):
            value = getattr(self, name)
            if value is not None:
                out[name] = value
        return out


def leading_order(swimmer: Swimmer, stroke: FourierStroke) -> LeadingOrder:
    """``v``, ``p``, ``e`` of one stroke, and ``eps^2 delta v``, ``eps^2 delta^2 e``, ``eps^2 p`` if known."""
    v = float(velocity_coefficient(swimmer, stroke))
    p = float(power_coefficient(swimmer, stroke))
    e = float(efficiency_coefficient(swimmer, stroke))
    if swimmer.has_scales:
        eps, delta = swimmer.eps, swimmer.delta
        assert eps is not None and delta is not None
        return LeadingOrder(v, p, e, eps**2 * delta * v, eps**2 * delta**2 * e, eps**2 * p)
    return LeadingOrder(v, p, e)
