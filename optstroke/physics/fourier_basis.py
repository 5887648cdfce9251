"""The Fourier basis of the strokes: ``cos(k tau)``, ``sin(k tau)`` and their derivatives at sample times.

One arm's oscillation is ``lt(tau) = sum_k a_k cos(k tau) + b_k sin(k tau)`` (physics notes), its coefficients laid
out ``[a_1..a_K, b_1..b_K]``. Every module that needs the basis at some times (the strokes, the limits' collocation
rows, the peak searches, the finite-amplitude gradients) takes it from here; the grids that recur at every step of a
solve are cached, read-only.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike


def sample_times(count: int) -> np.ndarray:
    """``count`` equally spaced times on [0, 2 pi); averages over them are exact for degree < count / 2."""
    return 2.0 * np.pi * np.arange(count) / count


def wavenumbers(harmonics: int) -> np.ndarray:
    """``k = 1..K`` as floats, shape (K,)."""
    return np.arange(1, harmonics + 1, dtype=float)


def trig(harmonics: int, tau: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """``cos(k tau_j)`` and ``sin(k tau_j)``, each (K, M), at the times ``tau`` (M,)."""
    phase = np.outer(wavenumbers(harmonics), np.atleast_1d(np.asarray(tau, dtype=float)))
    return np.cos(phase), np.sin(phase)


def _read_only(*arrays: np.ndarray) -> None:
    for a in arrays:
        a.setflags(write=False)


@lru_cache(maxsize=16)
def grid_trig(harmonics: int, points: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`trig` at ``tau = sample_times(points)``; cached, read-only.

    The grids of the limit checks and peak searches are the same few at every step of a solve (a ladder of five
    rungs uses 15); the 16 kept cost at most 16 x 10 MB (K = 64 on the 10 240-point check grid).
    """
    c, s = trig(harmonics, sample_times(points))
    _read_only(c, s)
    return c, s


def combine(cos: np.ndarray, sin: np.ndarray, c: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``lt`` and ``dlt/dtau`` (..., M) of coefficients ``cos``, ``sin`` (..., K) from :func:`trig`'s ``c, s``."""
    k = wavenumbers(cos.shape[-1])[:, None]
    lt = cos @ c + sin @ s
    dlt = sin @ (k * c) - cos @ (k * s)
    return lt, dlt


def arm_basis(harmonics: int, tau: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Value and rate rows ``E``, ``D`` (M, 2K) of one arm: ``lt(tau_j) = E[j] @ [a, b]``, ``dlt = D[j] @ [a, b]``."""
    c, s = (np.ascontiguousarray(a.T) for a in trig(harmonics, tau))  # (M, K), C order: products keep their rounding
    k = wavenumbers(harmonics)
    return np.hstack([c, s]), np.hstack([-s * k, c * k])


@lru_cache(maxsize=16)
def grid_arm_basis(harmonics: int, points: int) -> tuple[np.ndarray, np.ndarray]:
    """:func:`arm_basis` at ``sample_times(points)``; cached, read-only (the collocation grids)."""
    e, d = arm_basis(harmonics, sample_times(points))
    _read_only(e, d)
    return e, d


def derivative_rows(harmonics: int, tau: ArrayLike, order: ArrayLike) -> np.ndarray:
    """Rows (M, 2K) of the ``order``-th tau-derivative of one arm at ``tau``; ``order`` (M,) or one integer >= 0.

    ``d^n cos(k tau) = k^n cos(k tau + n pi / 2)`` and ``d^n sin(k tau) = k^n sin(k tau + n pi / 2)``, by the
    phase shift (the interior point's peak rows, whose results it keeps; :func:`arm_basis` gives orders 0 and 1
    as signed cosines and sines, equal to rounding).
    """
    t = np.atleast_1d(np.asarray(tau, dtype=float))
    n = np.broadcast_to(np.asarray(order), t.shape)[:, None]
    k = wavenumbers(harmonics)
    phase = np.outer(t, k) + n * (np.pi / 2)
    power = k[None, :] ** n
    return np.hstack([power * np.cos(phase), power * np.sin(phase)])
