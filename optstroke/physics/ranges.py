"""The numbers double precision supports: the range of every scale a problem gives, from the formulas that use it.

Every result is a power of the problem's scales times coefficients of order one (radii and arms are in units of
their means): ``v`` and ``p`` grow as the square of the stroke's size ``s``, ``e``'s ``v^2`` as its fourth power;
the physical velocity is ``eps^2 delta v``, the power ``eps^2 p`` and the efficiency ``eps^2 delta^2 e``, and
``eps`` is itself a size (``eps lt`` is the arm's change in units of its length). A *size* (degree 1) in
``[MIN_SIZE, MAX_SIZE]`` keeps fourth powers within ``[MIN_SIZE^4, MAX_SIZE^4] = [1e-200, 1e200]``, which leaves
:data:`MARGIN` (a hundred orders of magnitude) inside the normal doubles ``[2.2e-308, 1.8e308]`` for the sums and
the coefficients; a quantity of degree 2 (a power budget, a target velocity, a target twist) is the square of a size,
so its range is the square of the sizes' (a target twist's top is lower: the stroke that reaches it must be a size).
Outside, a result would underflow to 0 or overflow to infinity, and the key is refused (:func:`check_range`).
docs/problem-files.md, "Numbers", is :func:`markdown_table`.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Any

from optstroke.errors import ProblemError

#: Smallest and largest normal double.
TINY, HUGE = sys.float_info.min, sys.float_info.max
#: Smallest and largest size (an amplitude, a rate, a stroke coefficient, eps, delta).
MIN_SIZE, MAX_SIZE = 1e-50, 1e50
#: Orders of magnitude kept inside double precision by the fourth powers of the sizes (a test checks the constants).
MARGIN = 1e100
#: A quantity within this fraction of one it is computed beside is rounding: a thousand units of double precision.
ROUNDING = 1e3 * sys.float_info.epsilon


@dataclass(frozen=True)
class Range:
    """The accepted magnitudes of one key.

    Attributes
    ----------
    key
        The key, as the refusal names it (``optimise.target_twist`` is checked by its Euclidean norm).
    low, high
        Smallest and largest magnitude accepted.
    why
        The formulas that fix them, in words.
    """

    key: str
    low: float
    high: float
    why: str


#: The smallest twist per unit squared stroke coefficient for which a target twist up to :data:`MAX_TWIST` is
#: reached by a stroke within :data:`MAX_SIZE`: ``sqrt(MAX_TWIST / TWIST_PER_STROKE) = MAX_SIZE``.
TWIST_PER_STROKE = 1e-20
#: Largest target twist: the twist least power starts from the eigen stroke, of size ``sqrt(|t| / lambda)`` (``lambda``
#: the twist per unit squared stroke, at least :data:`TWIST_PER_STROKE`), which must be a size.
MAX_TWIST = MAX_SIZE**2 * TWIST_PER_STROKE

_SIZE = "a size: v and p grow as its square and e's v^2 as its fourth power"
_SQUARE = "degree 2, the square of a size (the least power is solved in units of the amplitude)"

#: Every scale a problem gives, with its range.
RANGES: dict[str, Range] = {
    r.key: r
    for r in (
        Range("optimise.amplitude", MIN_SIZE, MAX_SIZE, _SIZE),
        Range("optimise.rate", MIN_SIZE, MAX_SIZE, _SIZE),
        Range("stroke", 0.0, MAX_SIZE, _SIZE + " (each Fourier coefficient and amplitude)"),
        Range(
            "swimmer.radii",
            MIN_SIZE,
            MAX_SIZE,
            "a size, in units of the mean radius; the power form must also stay positive definite in double precision",
        ),
        Range(
            "swimmer.arms", MIN_SIZE, MAX_SIZE, "a size, in units of the mean arm: the triplet sums take 1 / distance^2"
        ),
        Range("swimmer.eps", MIN_SIZE, MAX_SIZE, "a size (eps lt is the arm's change): the physical power is eps^2 p"),
        Range(
            "swimmer.delta",
            MIN_SIZE,
            MAX_SIZE,
            "a size (the sphere radius over the arm): the physical velocity is eps^2 delta v, the efficiency"
            " eps^2 delta^2 e; the spheres must also not overlap at rest",
        ),
        Range("optimise.power", MIN_SIZE**2, MAX_SIZE**2, _SQUARE),
        Range("optimise.target_velocity", MIN_SIZE**2, MAX_SIZE**2, _SQUARE),
        Range(
            "optimise.target_twist",
            MIN_SIZE**2,
            MAX_TWIST,
            "its Euclidean norm; degree 2: the stroke reaching |t| has the size sqrt(|t| / lambda), lambda the twist"
            f" per unit squared stroke, which stays within {MAX_SIZE:g} for lambda >= {TWIST_PER_STROKE:g}",
        ),
    )
}


def check_range(key: str, value: float, name: str | None = None) -> float:
    """``value`` if its magnitude lies in the range of ``key`` (a key of :data:`RANGES`), else a one-line refusal.

    ``name``: the key as the refusal names it (e.g. ``optimise.amplitude[2]``); default ``key``. Zero passes (a
    coefficient may be 0; the checks of sign are the caller's).
    """
    r = RANGES[key]
    x = abs(float(value))
    if x == 0.0 or r.low <= x <= r.high:
        return value
    side = "below" if x < r.low else "above"
    what = "underflow to 0" if x < r.low else "overflow"
    raise ProblemError(
        name or key,
        f"{x:.3g} is {side} what double precision supports here: its magnitude must lie in [{r.low:g}, {r.high:g}]"
        f" ({r.why}), or results would {what}; give a value in that range",
    )


def markdown_table() -> str:
    """The table of docs/problem-files.md, "Numbers": each key, its range and why."""
    rows = ["| key | accepted magnitude | why |", "|---|---|---|"]
    rows += [f"| `{r.key}` | [{r.low:g}, {r.high:g}] | {r.why} |" for r in RANGES.values()]
    return "\n".join(rows)


def norm(values: Any) -> float:
    """The Euclidean norm of ``values`` without overflow or underflow in the squares."""
    big = max((abs(float(v)) for v in values), default=0.0)
    if big == 0.0 or not math.isfinite(big):
        return big
    return big * math.sqrt(sum((float(v) / big) ** 2 for v in values))
