"""Strokes: periodic arm oscillations ``lt_alpha(tau)`` as truncated Fourier series.

``lt_alpha(tau) = sum_{k=1..K} a[alpha, k] cos(k tau) + b[alpha, k] sin(k tau)``
(physics notes). A harmonic stroke ``A_alpha cos(tau + phi_alpha)`` is the K = 1 case
with ``a = A cos(phi)``, ``b = -A sin(phi)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from optstroke.errors import ProblemError
from optstroke.physics.fourier_basis import combine, trig, wavenumbers

# the sampling grids are imported from here too (the basis lives in optstroke.physics.fourier_basis)
from optstroke.physics.fourier_basis import grid_trig as grid_trig
from optstroke.physics.fourier_basis import sample_times as sample_times
from optstroke.physics.ranges import MAX_SIZE, MIN_SIZE

#: Largest number of harmonics accepted (documented limit).
MAX_HARMONICS = 64
#: Largest size of a stroke coefficient or amplitude limit, and the smallest amplitude limit: v, p and e grow as its
#: square and e's v^2 as its fourth power (:mod:`optstroke.physics.ranges`; docs/problem-files.md, "Numbers").
MIN_AMPLITUDE, MAX_AMPLITUDE = MIN_SIZE, MAX_SIZE


@dataclass(frozen=True, eq=False)
class FourierStroke:
    """A stroke, or a batch of strokes, given by Fourier coefficients.

    Parameters
    ----------
    cos, sin
        Coefficients ``a`` and ``b`` of shape (..., N-1, K); leading dimensions index a
        batch of strokes. Column ``k - 1`` holds harmonic ``k``.
    """

    cos: np.ndarray
    sin: np.ndarray

    def __post_init__(self) -> None:
        a = np.asarray(self.cos, dtype=float)
        b = np.asarray(self.sin, dtype=float)
        if a.ndim < 2 or a.shape != b.shape:
            raise ProblemError("stroke", f"cos and sin must have the same shape (N-1, K), got {a.shape} and {b.shape}")
        if a.shape[-1] < 1:
            raise ProblemError("stroke", "needs at least one harmonic")
        if not (np.isfinite(a).all() and np.isfinite(b).all()):
            raise ProblemError("stroke", "coefficients must be finite numbers")
        if a.size and max(float(np.max(np.abs(a))), float(np.max(np.abs(b)))) > MAX_AMPLITUDE:
            raise ProblemError(
                "stroke",
                f"coefficients above {MAX_AMPLITUDE:g} are beyond what double precision supports (v and p grow as"
                " their square, e's v^2 as their fourth power); scale the stroke down: v, p and e scale exactly as"
                " the square of its size",
            )
        object.__setattr__(self, "cos", a)
        object.__setattr__(self, "sin", b)

    @property
    def n_arms(self) -> int:
        """Number of arms N - 1."""
        return self.cos.shape[-2]

    @property
    def harmonics(self) -> int:
        """Number of harmonics K."""
        return self.cos.shape[-1]

    @property
    def wavenumbers(self) -> np.ndarray:
        """``k = 1..K`` as floats."""
        return wavenumbers(self.harmonics)

    def __getitem__(self, index: Any) -> FourierStroke:
        """Select strokes from a batch (index over the leading dimensions)."""
        return FourierStroke(self.cos[index], self.sin[index])

    def evaluate(self, tau: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Arm oscillations and their tau-derivatives at the given times.

        Parameters
        ----------
        tau
            1-D array of M times.

        Returns
        -------
        lt, dlt
            Arrays of shape (..., N-1, M).
        """
        return combine(self.cos, self.sin, *trig(self.harmonics, tau))

    def evaluate_on_grid(self, points: int) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`evaluate` at :func:`sample_times` ``(points)``, with the grid's cosines and sines cached."""
        return combine(self.cos, self.sin, *grid_trig(self.harmonics, points))

    def with_harmonics(self, harmonics: int) -> FourierStroke:
        """The same stroke padded with zeros (or truncated) to ``harmonics`` harmonics."""
        k = self.harmonics
        if harmonics <= k:
            return FourierStroke(self.cos[..., :harmonics], self.sin[..., :harmonics])
        pad = [(0, 0)] * (self.cos.ndim - 1) + [(0, harmonics - k)]
        return FourierStroke(np.pad(self.cos, pad), np.pad(self.sin, pad))

    def scaled(self, factor: float) -> FourierStroke:
        """The stroke multiplied by ``factor``."""
        return FourierStroke(factor * self.cos, factor * self.sin)

    def to_dict(self) -> dict[str, list]:
        """Plain-data form ``{"cos": [[...]], "sin": [[...]]}``."""
        return {"cos": self.cos.tolist(), "sin": self.sin.tolist()}


def harmonic_stroke(phases: ArrayLike, amplitudes: ArrayLike | None = None) -> FourierStroke:
    """Harmonic stroke ``lt_alpha = A_alpha cos(tau + phi_alpha)`` (eq. 3-harm).

    Parameters
    ----------
    phases
        ``phi_alpha``, shape (..., N-1).
    amplitudes
        ``A_alpha``, broadcastable to ``phases``; default 1.
    """
    phi = np.asarray(phases, dtype=float)
    amp = np.ones_like(phi) if amplitudes is None else np.broadcast_to(np.asarray(amplitudes, float), phi.shape)
    return FourierStroke((amp * np.cos(phi))[..., None], (-amp * np.sin(phi))[..., None])


def phases_from_differences(differences: ArrayLike) -> np.ndarray:
    """Phases ``phi_alpha`` with ``phi_{N-1} = 0`` from the differences ``phi_alpha - phi_{alpha+1}``.

    Parameters
    ----------
    differences
        Shape (..., N-2): ``(phi, psi, chi, ...)`` of the paper.

    Returns
    -------
    numpy.ndarray
        Shape (..., N-1).
    """
    d = np.asarray(differences, dtype=float)
    tail = np.cumsum(d[..., ::-1], axis=-1)[..., ::-1]
    return np.concatenate([tail, np.zeros(d.shape[:-1] + (1,))], axis=-1)
