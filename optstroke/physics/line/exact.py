"""Finite-amplitude (exact) models: mean velocity, power and efficiency at any eps, delta.

Positions are ``x = x_1 I + S l``. Force balance ``sum f_i = 0`` with ``f = A(l) x_t``
gives the rigid velocity from the current shape and its rate alone (translation
invariance): ``x_1t = -(I^T A S l_t) / (I^T A I)``. The mean velocity over a period is
therefore one quadrature (physics notes, "Finite-amplitude (exact) model").

The models are those of the registry (:mod:`optstroke.physics.hydro`), each reduced to the line
(``A`` is the friction matrix, dimensionless as in eq. exact-1-dless): for example

* ``friction``: ``A_ii = R_i``, ``A_ik = -delta R_i R_k / l_ik`` (eqs. exact-1 to exact-1B);
* ``oseen``: ``A = M^-1``, ``M_ii = 1/R_i``, ``M_ij = delta / l_ij`` (Golestanian and Ajdari);
* ``rpy``: as ``oseen`` with ``M_ij = delta/l_ij (1 - (a_i^2 + a_j^2) / (3 l_ij^2))``,
  ``a_i = (2 delta / 3) R_i``.

Velocity is in units of ``omega L`` (tends to ``eps^2 delta v``), power in the units of
eq. (exact-1-dless) (tends to ``eps^2 p``), efficiency ``rho V^2 / P`` (tends to
``eps^2 delta^2 e``). :func:`model_validity` checks that a model's matrix stays well away from
singular along a stroke (each model's validity threshold).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from optstroke.errors import ContactError, ProblemError
from optstroke.physics.hydro import registry
from optstroke.physics.hydro.matrices import line_friction, line_normalised
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke, sample_times


def _scales(swimmer: Swimmer) -> tuple[float, float]:
    if swimmer.eps is None or swimmer.delta is None:
        missing = "swimmer.eps" if swimmer.eps is None else "swimmer.delta"
        raise ProblemError(missing, "is needed by the finite-amplitude models; add it to [swimmer]")
    return swimmer.eps, swimmer.delta


def check_no_contact(swimmer: Swimmer, stroke: FourierStroke, samples: int = 2048) -> float:
    """Smallest gap ``l_alpha - a_alpha - a_{alpha+1}`` over the stroke, in units of L.

    Raises
    ------
    ContactError
        If two neighbouring spheres touch or overlap, naming the arm and the time.
    """
    eps, _ = _scales(swimmer)
    tau = sample_times(samples)
    lt, _ = stroke.evaluate(tau)
    a = swimmer.sphere_radii_in_arm_units()
    gap = swimmer.arm_array[:, None] + eps * lt - (a[:-1] + a[1:])[:, None]
    alpha, m = np.unravel_index(np.argmin(gap), gap.shape)
    smallest = float(gap[alpha, m])
    if smallest <= 0.0:
        raise ContactError(
            "stroke",
            f"spheres {alpha + 1} and {alpha + 2} touch on arm {alpha + 1} at tau = {tau[m]:.4f} "
            f"(gap {smallest:.3g} L); reduce swimmer.eps or the amplitudes, or lengthen swimmer.arms",
        )
    return smallest


def normalised_matrices(
    radii: np.ndarray, arm_lengths: np.ndarray, delta: np.ndarray | float, model: str
) -> np.ndarray:
    """The model's matrix scaled by the drags, ``B`` (..., M, N, N), for arm lengths of shape (..., N-1, M).

    ``B = D^-1/2 A D^-1/2`` (the resistance matrix) for a resistance model such as ``friction`` and
    ``B = D^1/2 M D^1/2`` (the mobility matrix) for a mobility model such as ``oseen`` and ``rpy``, with
    ``D = diag(R)``; the pair terms are the model's, :meth:`~optstroke.physics.hydro.model.HydroModel.line_pair`.
    Far apart, ``B = I``; its smallest eigenvalue measures how far the interaction has taken the model (see
    :func:`model_validity`). ``delta`` is a number or an array broadcastable to the leading dimensions.
    """
    hydro = registry.lookup(model, "model")
    lead = arm_lengths.shape[:-2]
    m = arm_lengths.shape[-1]
    dl = np.asarray(delta, float).reshape(np.shape(delta) + (1,) * (len(lead) - np.ndim(delta)) + (1, 1, 1))
    x = np.concatenate([np.zeros((*lead, 1, m)), np.cumsum(arm_lengths, axis=-2)], axis=-2)
    return line_normalised(hydro, radii, np.swapaxes(x, -1, -2), dl)  # positions (..., M, N)


def friction_matrices(radii: np.ndarray, arm_lengths: np.ndarray, delta: np.ndarray | float, model: str) -> np.ndarray:
    """Friction matrices ``A`` (..., M, N, N) for arm lengths of shape (..., N-1, M).

    ``A = D^1/2 B D^1/2`` for a resistance model and ``A = (D^-1/2 B D^-1/2)^-1`` for a mobility model,
    ``B`` from :func:`normalised_matrices`.
    """
    hydro = registry.lookup(model, "model")
    return line_friction(hydro, radii, normalised_matrices(radii, arm_lengths, delta, model))


def __getattr__(name: str) -> Any:
    """``MODELS`` and ``VALIDITY_THRESHOLD``, read from the model registry when asked (kept for the API).

    The validity threshold of a model is the smallest eigenvalue of its normalised matrix
    (:func:`normalised_matrices`) below which it is outside its range of validity (docs/models.md).
    """
    if name == "MODELS":
        return registry.names()
    if name == "VALIDITY_THRESHOLD":
        return registry.validity_thresholds()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(frozen=True)
class ModelValidity:
    """Smallest eigenvalue of a model's normalised matrix over one period of a stroke.

    Attributes
    ----------
    model
        The model.
    smallest_eigenvalue
        Smallest eigenvalue found at the quadrature samples.
    tau
        Time of that sample.
    threshold
        The model's validity threshold.
    samples
        Number of samples checked.
    """

    model: str
    smallest_eigenvalue: float
    tau: float
    threshold: float
    samples: int

    @property
    def valid(self) -> bool:
        """True when the smallest eigenvalue is above the threshold."""
        return self.smallest_eigenvalue > self.threshold

    def to_dict(self) -> dict[str, object]:
        """JSON form."""
        return {
            "model_valid": self.valid,
            "smallest_eigenvalue": self.smallest_eigenvalue,
            "eigenvalue_threshold": self.threshold,
            "at_tau": self.tau,
        }


def smallest_eigenvalues(swimmer: Swimmer, stroke: FourierStroke, model: str, tau: np.ndarray) -> np.ndarray:
    """Smallest eigenvalue of the normalised matrix at each time ``tau`` (M,), vectorised over the times."""
    eps, delta = _scales(swimmer)
    lt, _ = stroke.evaluate(tau)
    lengths = swimmer.arm_array[:, None] + eps * lt
    return np.linalg.eigvalsh(normalised_matrices(swimmer.radius_array, lengths, delta, model))[..., 0]


def model_validity(swimmer: Swimmer, stroke: FourierStroke, model: str, samples: int = 1024) -> ModelValidity:
    """Smallest eigenvalue of the model's normalised matrix at ``samples`` equally spaced times."""
    tau = sample_times(samples)
    lam = smallest_eigenvalues(swimmer, stroke, model, tau)
    m = int(np.argmin(lam))
    threshold = registry.lookup(model, "model").validity_threshold
    return ModelValidity(model, float(lam[m]), float(tau[m]), threshold, samples)


def sphere_rates(
    swimmer: Swimmer,
    stroke: FourierStroke,
    tau: np.ndarray,
    eps: np.ndarray | float,
    delta: np.ndarray | float,
    model: str,
) -> tuple[np.ndarray, np.ndarray]:
    """Sphere velocities ``x_t`` (G, N, M) and friction matrices ``A`` (G, M, N, N).

    Vectorised over G parameter values ``(eps, delta)`` and the M times ``tau``. The rigid
    velocity is ``x_1t = -(I^T A S l_t) / (I^T A I)`` (force balance); ``x_t = x_1t I + S l_t``.
    The caller checks contact.
    """
    eps_a = np.atleast_1d(np.asarray(eps, float))
    delta_a = np.broadcast_to(np.atleast_1d(np.asarray(delta, float)), eps_a.shape)
    lt, dlt = stroke.evaluate(tau)
    lengths = swimmer.arm_array[:, None] + eps_a[:, None, None] * lt  # (G, N-1, M)
    a = friction_matrices(swimmer.radius_array, lengths, delta_a, model)  # (G, M, N, N)
    rate = eps_a[:, None, None] * dlt
    shape_rate = np.concatenate([np.zeros((eps_a.size, 1, tau.size)), np.cumsum(rate, axis=1)], axis=1)  # S l_t
    row = a.sum(axis=-2)  # I^T A: (G, M, N)
    x1t = -np.einsum("gmn,gnm->gm", row, shape_rate) / row.sum(axis=-1)
    return x1t[:, None, :] + shape_rate, a


def mean_velocity_and_power(
    swimmer: Swimmer,
    stroke: FourierStroke,
    eps: np.ndarray | float,
    delta: np.ndarray | float,
    model: str,
    samples: int = 1024,
) -> tuple[np.ndarray, np.ndarray]:
    """Mean velocity ``<x_1t>`` and power ``<x_t^T A x_t>`` (trapezoidal rule) for arrays of eps and delta."""
    xt, a = sphere_rates(swimmer, stroke, sample_times(samples), eps, delta, model)
    power = np.einsum("gnm,gmnk,gkm->gm", xt, a, xt)
    return xt[:, 0, :].mean(axis=-1), power.mean(axis=-1)


@dataclass(frozen=True)
class ExactResult:
    """Mean velocity, power and efficiency of one stroke on one finite-amplitude model."""

    model: str
    velocity: float
    power: float
    efficiency: float
    samples: int

    def to_dict(self) -> dict[str, float]:
        """JSON form."""
        return {"velocity": self.velocity, "power": self.power, "efficiency": self.efficiency}


def exact(
    swimmer: Swimmer, stroke: FourierStroke, model: str = registry.PAPER_MODEL, samples: int = 1024
) -> ExactResult:
    """Mean velocity ``<x_1t>``, power ``<x_t^T A x_t>`` and efficiency ``rho V^2 / P``.

    The trapezoidal rule on ``samples`` equally spaced times is spectrally accurate for
    these smooth periodic integrands.
    """
    check_no_contact(swimmer, stroke)
    eps, delta = _scales(swimmer)
    v, p = mean_velocity_and_power(swimmer, stroke, eps, delta, model, samples)
    velocity, power = float(v[0]), float(p[0])
    efficiency = swimmer.rho * velocity**2 / power if power > 0 else 0.0
    return ExactResult(model, velocity, power, efficiency, samples)


def trajectories(
    swimmer: Swimmer, stroke: FourierStroke, periods: float = 3.0, model: str = registry.PAPER_MODEL, points: int = 600
) -> tuple[np.ndarray, np.ndarray]:
    """Sphere positions over time: ``x_1`` is the time integral of the rigid velocity ``x_1t``.

    ``x_1t`` depends on the time alone (force balance on the current shape and its rate), so
    it is sampled on ``max(512, 32 K)`` points of one period and integrated term by term in
    its Fourier series (exact for the sampled band; the tests compare it with an ODE solver).

    Returns
    -------
    tau, positions
        Times (points,) and positions (N, points) in units of L, sphere 1 starting at 0.
    """
    check_no_contact(swimmer, stroke)
    eps, delta = _scales(swimmer)
    m = max(512, 32 * stroke.harmonics)
    xt, _ = sphere_rates(swimmer, stroke, sample_times(m), eps, delta, model)
    coeffs = np.fft.rfft(xt[0, 0]) / m
    t_eval = np.linspace(0.0, 2.0 * np.pi * periods, points)
    k = np.arange(1, coeffs.size, dtype=float)
    weight = np.full(k.size, 2.0)
    if m % 2 == 0:
        weight[-1] = 1.0  # the Nyquist term appears once
    # the integral of c e^{ik tau} from 0 to t is c (e^{ik t} - 1) / (ik)
    series = (weight * coeffs[1:] / (1j * k)) @ (np.exp(1j * np.outer(k, t_eval)) - 1.0)
    x1 = coeffs[0].real * t_eval + series.real
    lt, _ = stroke.evaluate(t_eval)
    lengths = swimmer.arm_array[:, None] + eps * lt
    positions = x1[None, :] + np.concatenate([np.zeros((1, points)), np.cumsum(lengths, axis=0)], axis=0)
    return t_eval, positions
