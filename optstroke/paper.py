"""Values printed in the paper (eqs. 3-maxima, 4-maxima, 5-maxima), for side-by-side comparison only.

These numbers are never used as expected results: the engine recomputes every optimum,
and :mod:`optstroke.reproduce` reports and explains where the two differ.
"""

from __future__ import annotations

import math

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
