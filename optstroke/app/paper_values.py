"""Values printed in the paper (eqs. 3-maxima, 4-maxima, 5-maxima), for side-by-side comparison only.

These numbers are never used as expected results: the engine recomputes every optimum,
and :mod:`optstroke.reproductions.registry` reports and explains where the two differ.
"""

from __future__ import annotations

import math

import numpy as np

from optstroke.optimise.core import objectives
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import harmonic_stroke, phases_from_differences

#: (N, objective) -> (printed maximum coefficient, printed phase differences)
PRINTED_MAXIMA: dict[tuple[int, str], tuple[float, tuple[float, ...]]] = {
    (3, "velocity"): (0.19, (math.pi / 2,)),
    (3, "efficiency"): (0.182, (1.80,)),
    (4, "velocity"): (0.44, (1.10, 1.10)),
    (4, "efficiency"): (0.55, (1.38, 1.38)),
    (5, "velocity"): (0.77, (0.86, 0.83, 0.86)),
    (5, "efficiency"): (1.00, (1.14, 1.08, 1.14)),
}

#: digits after the decimal point of each printed value (its rounding half-width is 0.5 10^-d)
PRINTED_DIGITS: dict[tuple[int, str], int] = {
    (3, "velocity"): 2,
    (3, "efficiency"): 3,
    (4, "velocity"): 2,
    (4, "efficiency"): 2,
    (5, "velocity"): 2,
    (5, "efficiency"): 2,
}


def explain_difference(
    n: int, objective: str, ours: float, phases: list[float], printed: float, printed_phases: tuple[float, ...]
) -> tuple[bool, str]:
    """Whether our maximum agrees with the paper's printed one, and if not, why (in words).

    The paper's closed form is evaluated at its printed phases, so that a disagreement is
    shown by computation, not asserted.
    """
    swimmer = Swimmer.equal(n)
    stroke = harmonic_stroke(phases_from_differences(np.array(printed_phases)))
    at_printed = float(objectives.named(objective).coefficient(swimmer, stroke))
    half = 0.5 * 10 ** -PRINTED_DIGITS[(n, objective)]
    value_ok = abs(ours - printed) <= half + 1e-12
    phase_gap = max(abs(a - b) for a, b in zip(phases, printed_phases, strict=True))
    phase_ok = phase_gap <= 0.01 + 1e-9
    if value_ok and phase_ok:
        return True, "agrees to the printed digits"
    notes = []
    if not value_ok:
        notes.append(
            f"the printed maximum {printed} is not attained: the global maximum is {ours:.4f}, and the paper's own"
            f" closed form at its printed phases gives {at_printed:.4f}"
        )
    if not phase_ok:
        notes.append(
            f"the maximiser differs by {phase_gap:.3f} rad; at the printed phases the value is {at_printed:.5f}, "
            f"only {100 * (ours - at_printed) / ours:.2f} % below the maximum, which is flat there"
        )
    return False, "; ".join(notes)
