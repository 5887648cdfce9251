"""Solve in scaled units: the largest amplitude limit becomes 1, so that results scale exactly with the amplitude.

At leading order ``v``, ``p`` and ``e`` are quadratic in the stroke, so a problem with limits ``s A`` has the optimum
``s`` times the stroke and ``s^2`` times the value of the problem with limits ``A`` (docs/units.md, "Scale").
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from optstroke.optimise.core.limits import Limits
from optstroke.optimise.core.result import OptimisationResult, StartRecord
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke

#: ``result.extra`` entries that scale like the value (``s^2``), like the stroke (``s``), or are limits.
VALUE_KEYS = (
    "collocation_value",
    "largest_reachable_velocity",
    "velocity_reached",
    "unconstrained_minimum_power",
)
METHOD_CHECK_VALUES = (
    "value",
    "collocation_value",
    "sequential_lp_value",
    "sequential_lp_collocation_value",
    "interior_point_value",
)


def unit_of(swimmer: Any, settings: OptimiseSettings) -> float:
    """The scale ``s`` to divide by: the largest amplitude limit, or 1 when the problem is in those units already
    (or is not a leading-order problem of a line swimmer)."""
    if settings.model != "leading" or not isinstance(swimmer, Swimmer):
        return 1.0
    s = float(max(settings.amplitude))
    return 1.0 if math.isclose(s, 1.0, rel_tol=1e-12) else s


def scaled_problem(
    swimmer: Swimmer, settings: OptimiseSettings, initial: FourierStroke | None, s: float
) -> tuple[Swimmer, OptimiseSettings, FourierStroke | None]:
    """The same problem in units of ``s``: limits over ``s`` (the power and the target over ``s^2``), and ``eps``
    times ``s`` so that the no-contact bound ``eps lt`` is unchanged."""
    s2 = s * s
    settings = replace(
        settings,
        amplitude=tuple(a / s for a in settings.amplitude),
        rate=None if settings.rate is None else tuple(r / s for r in settings.rate),
        power=None if settings.power is None else settings.power / s2,
        target_velocity=None if settings.target_velocity is None else settings.target_velocity / s2,
    )
    if swimmer.eps is not None:
        swimmer = Swimmer(swimmer.radii, swimmer.arms, swimmer.eps * s, swimmer.delta, "as_given")
    return swimmer, settings, None if initial is None else initial.scaled(1.0 / s)


def scale_limits(limits: Limits, s: float) -> Limits:
    """The limits of the stroke ``s lt``: amplitude, rate and no-contact bound times ``s``, power times ``s^2``."""
    return Limits(
        limits.amplitude * s,
        None if limits.rate is None else limits.rate * s,
        None if limits.power is None else limits.power * s * s,
        None if limits.lowest is None else limits.lowest * s,
    )


def unscaled_result(result: OptimisationResult, s: float, settings: OptimiseSettings) -> OptimisationResult:
    """``result`` of the scaled problem in the units of the original one (``settings``)."""
    from optstroke.optimise.leading.least_power import out_of_reach_hint

    s2 = s * s
    extra = dict(result.extra)
    for key in VALUE_KEYS:
        if isinstance(extra.get(key), (int, float)):
            extra[key] = extra[key] * s2
    if isinstance(extra.get("collocation_optimum"), FourierStroke):
        extra["collocation_optimum"] = extra["collocation_optimum"].scaled(s)
    if isinstance(extra.get("collocation_limits"), Limits):
        extra["collocation_limits"] = scale_limits(extra["collocation_limits"], s)
    if isinstance(extra.get("rung_strokes"), dict):
        extra["rung_strokes"] = {k: st.scaled(s) for k, st in extra["rung_strokes"].items()}
    if "hint" in extra and settings.target_velocity is not None and "largest_reachable_velocity" in extra:
        extra["hint"] = out_of_reach_hint(
            settings.target_velocity, settings.harmonics, extra["largest_reachable_velocity"]
        )
    extra["solved_in_units_of"] = s
    starts = [
        replace(
            r,
            value=r.value * s2,
            collocation_value=None if r.collocation_value is None else r.collocation_value * s2,
        )
        if isinstance(r, StartRecord)
        else r
        for r in result.starts
    ]
    ladder = []
    for rung in result.ladder:
        rung = dict(rung)
        for key in ("value", "collocation_value"):
            if isinstance(rung.get(key), (int, float)):
                rung[key] = rung[key] * s2
        ladder.append(rung)
    check = result.method_check
    if check is not None:
        check = dict(check)
        for key in METHOD_CHECK_VALUES:
            if isinstance(check.get(key), (int, float)):
                check[key] = check[key] * s2
        for key in ("x", "x_raw"):
            if isinstance(check.get(key), np.ndarray):
                check[key] = check[key] * s
    return replace(
        result,
        value=result.value * s2,
        stroke=result.stroke.scaled(s),
        limits=scale_limits(result.limits, s),
        starts=starts,
        ladder=ladder,
        extra=extra,
        method_check=check,
    )
