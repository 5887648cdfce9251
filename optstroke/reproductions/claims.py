"""What the results' READMEs may claim: the rung strokes behind each row, brought into the limits at every
time, with the accuracy of their values, and numbers printed to no more digits than that accuracy supports.
"""

from __future__ import annotations

import math
from typing import Any

from optstroke.optimise.core import objectives
from optstroke.optimise.core.limits import Limits, continuous_scale, peak_values
from optstroke.optimise.core.result import METHOD_NAMES, OptimisationResult
from optstroke.optimise.core.settings import AGREE_TOLERANCE, OptimiseSettings
from optstroke.physics.line.swimmer import Swimmer


def decimals(uncertainty: float, most: int = 6) -> int:
    """Decimals whose last digit is no finer than ``uncertainty`` (absolute), between 0 and ``most``."""
    if not math.isfinite(uncertainty) or uncertainty <= 0:
        return most
    return max(0, min(most, math.floor(-math.log10(uncertainty))))


def fixed(value: float, uncertainty: float, most: int = 6) -> str:
    """``value`` with the decimals its absolute ``uncertainty`` supports (no ``-0``)."""
    text = f"{value:.{decimals(uncertainty, most)}f}"
    return text[1:] if text.startswith("-") and float(text) == 0 else text


def relative_accuracy(value: float | None, collocation_value: float | None) -> float:
    """Relative accuracy of a rung's value as the optimum at its K.

    The collocation problem relaxes the limits between its points, so its optimum lies above the
    K-harmonic optimum (when the solver found it), and the reported value, which holds the limits at
    every time, below: the optimum is within ``(collocation_value - value) / value``. Values closer
    than the solver's agreement tolerance count as one optimum, so the accuracy is never finer.
    """
    gap = 0.0
    if value and collocation_value is not None and math.isfinite(collocation_value):
        gap = max(0.0, (collocation_value - value) / abs(value))
    return max(gap, AGREE_TOLERANCE)


def rung_rows(swimmer: Swimmer, settings: OptimiseSettings, result: OptimisationResult) -> list[dict[str, Any]]:
    """One row per rung of the K ladder: its stroke, scaled to hold the limits at every time, and that stroke's value.

    Every number of a row belongs to one stroke (stored in the row), so a table built from the rows
    never mixes a rung's stroke with another's value.
    """
    limits = Limits.for_swimmer(swimmer, settings.amplitude, settings.rate, settings.power)
    objective = objectives.named(settings.objective).coefficient
    strokes = result.extra.get("rung_strokes", {})
    rows = []
    for rung in result.ladder:
        k = rung["harmonics"]
        if k not in strokes:
            continue
        stroke = strokes[k]
        scale = continuous_scale(stroke, limits)
        if scale < 1.0:
            stroke = stroke.scaled(scale)
        value = float(objective(swimmer, stroke))
        lt_peak, dlt_peak = peak_values(stroke)
        rows.append(
            {
                "harmonics": k,
                "value": value,
                "collocation_value": rung.get("collocation_value"),
                "relative_accuracy": relative_accuracy(value, rung.get("collocation_value")),
                "scale_to_hold_at_every_time": scale,
                "peak_amplitude_ratio": float((lt_peak / limits.amplitude).max()),
                "peak_rate_ratio": None if limits.rate is None else float((dlt_peak / limits.rate).max()),
                "status": rung["status"],
                "stroke": stroke.to_dict(),
            }
        )
    return rows


def method_text(methods: list[str] | set[str]) -> str:
    """The solver methods of ``solver.method`` fields, spelt out (``ipopt``, ``slp``, ``slp+ipopt``)."""
    names = sorted(set(methods))
    return "; ".join(f"{METHOD_NAMES.get(m, m)} (`{m}`)" for m in names)
