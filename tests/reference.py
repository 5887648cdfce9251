"""Reference problems paired with their known values (closed forms of the paper, recomputed)."""

from __future__ import annotations

import numpy as np

A5, B5, C5 = 7 / 8, 41 / 18, 151 / 72
C4 = 41 / 63


def closed_form_n3(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(v, e) of the equal three-sphere swimmer, eq. (3-vel-phase)."""
    return 7 / 36 * np.sin(phi), (7 / 12) ** 2 * np.sin(phi) ** 2 / (2 + np.cos(phi))


def closed_form_n4(phi: np.ndarray, psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(v, e) of the equal four-sphere swimmer, eqs. (V04), (4-eff)."""
    s4 = (1 + C4) * (np.sin(phi) + np.sin(psi)) + 2 * C4 * np.sin(phi + psi)
    den = 5 + 2 * np.cos(phi) + 2 * np.cos(psi) + np.cos(phi + psi)
    return 7 / 64 * s4, (7 / 16) ** 2 * s4**2 / den


def closed_form_n5(phi: np.ndarray, psi: np.ndarray, chi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(v, e) of the equal five-sphere swimmer, eqs. (V05), (5-eff)."""
    a, b, c = A5, B5, C5
    s5 = (
        (4 * a + b + c) * (np.sin(phi) + np.sin(chi))
        + (5 * a + 2 * b) * np.sin(psi)
        + (a + 2 * b + c) * (np.sin(phi + psi) + np.sin(psi + chi))
        + (a + 2 * c) * np.sin(phi + psi + chi)
    )
    p5 = (
        10
        + 3 * np.cos(phi)
        + 4 * np.cos(psi)
        + 3 * np.cos(chi)
        + 2 * np.cos(phi + psi)
        + 2 * np.cos(psi + chi)
        + np.cos(phi + psi + chi)
    )
    return s5 / 50, s5**2 / p5 / 100


def golestanian_ajdari_velocity(a: np.ndarray, lengths: np.ndarray, corr: float) -> float:
    """Dimensional mean velocity ``K <u1 du2/dt>`` of Golestanian and Ajdari (PRE 77, 036308)."""
    l1, l2 = lengths
    k = 3 * a[0] * a[1] * a[2] / a.sum() ** 2 * (1 / l1**2 + 1 / l2**2 - 1 / (l1 + l2) ** 2)
    return float(k * corr)


def random_swimmer(rng: np.random.Generator, n: int):
    """An unequal swimmer with radii and arms in [0.4, 2.5]."""
    from optstroke import Swimmer

    return Swimmer(tuple(rng.uniform(0.4, 2.5, n)), tuple(rng.uniform(0.4, 2.5, n - 1)))


def random_stroke(rng: np.random.Generator, n_arms: int, harmonics: int, batch: tuple[int, ...] = ()):
    """A random Fourier stroke (or batch of strokes)."""
    from optstroke import FourierStroke

    shape = (*batch, n_arms, harmonics)
    return FourierStroke(rng.normal(size=shape), rng.normal(size=shape))
