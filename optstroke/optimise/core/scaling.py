"""Solve in scaled units: the largest amplitude limit becomes 1, so that results scale exactly with the amplitude.

At leading order ``v`` and ``p`` are quadratic in the stroke (and so is ``e = rho v^2 / p``), so a problem with limits
``s A`` has the optimum ``s`` times the stroke and ``s^degree`` times the value of the problem with limits ``A``, the
degree being the objective's (:attr:`optstroke.optimise.core.objectives.Objective.degree`: 2 for v, p and e, 0 for an
objective such as v / p); a target velocity and a power budget scale like ``v`` and ``p`` (docs/units.md, "Scale").
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from optstroke.optimise.core import objectives
from optstroke.optimise.core.limits import Limits
from optstroke.optimise.core.result import OptimisationResult, StartRecord
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke

#: ``result.extra`` entries of a fixed quantity, and the objective whose degree they scale with (``collocation_value``
#: scales like the result's own objective).
FIXED_KEYS = {
    "largest_reachable_velocity": objectives.VELOCITY,
    "velocity_reached": objectives.VELOCITY,
    "unconstrained_minimum_power": objectives.POWER,
}
#: ``method_check`` entries that are values of the objective.
METHOD_CHECK_VALUES = (
    "value",
    "collocation_value",
    "sequential_lp_value",
    "sequential_lp_collocation_value",
    "interior_point_value",
)


def scale_factor(s: float, degree: int) -> float:
    """``s^degree``, by repeated products (``s * s`` for degree 2, exactly 1 for degree 0)."""
    factor = math.prod([s] * abs(degree))
    return factor if degree >= 0 else 1.0 / factor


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
    sp, sv = scale_factor(s, objectives.POWER.degree), scale_factor(s, objectives.VELOCITY.degree)
    settings = replace(
        settings,
        amplitude=tuple(a / s for a in settings.amplitude),
        rate=None if settings.rate is None else tuple(r / s for r in settings.rate),
        power=None if settings.power is None else settings.power / sp,
        target_velocity=None if settings.target_velocity is None else settings.target_velocity / sv,
    )
    if swimmer.eps is not None:
        swimmer = Swimmer(swimmer.radii, swimmer.arms, swimmer.eps * s, swimmer.delta, "as_given")
    return swimmer, settings, None if initial is None else initial.scaled(1.0 / s)


def scale_limits(limits: Limits, s: float) -> Limits:
    """The limits of the stroke ``s lt``: amplitude, rate and no-contact bound times ``s``, power times ``s^2``."""
    return Limits(
        limits.amplitude * s,
        None if limits.rate is None else limits.rate * s,
        None if limits.power is None else limits.power * s * s,  # p has degree 2
        None if limits.lowest is None else limits.lowest * s,
    )


def unscaled_result(result: OptimisationResult, s: float, settings: OptimiseSettings) -> OptimisationResult:
    """``result`` of the scaled problem in the units of the original one (``settings``)."""
    from optstroke.optimise.leading.least_power import out_of_reach_hint

    factor = scale_factor(s, objectives.named(settings.objective).degree)  # the value's factor
    extra = dict(result.extra)
    degrees = {"collocation_value": factor, **{k: scale_factor(s, o.degree) for k, o in FIXED_KEYS.items()}}
    for key, by in degrees.items():
        if isinstance(extra.get(key), (int, float)):
            extra[key] = extra[key] * by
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
            value=r.value * factor,
            collocation_value=None if r.collocation_value is None else r.collocation_value * factor,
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
                rung[key] = rung[key] * factor
        ladder.append(rung)
    check = result.method_check
    if check is not None:
        check = dict(check)
        for key in METHOD_CHECK_VALUES:
            if isinstance(check.get(key), (int, float)):
                check[key] = check[key] * factor
        for key in ("x", "x_raw"):
            if isinstance(check.get(key), np.ndarray):
                check[key] = check[key] * s
    return replace(
        result,
        value=result.value * factor,
        stroke=result.stroke.scaled(s),
        limits=scale_limits(result.limits, s),
        starts=starts,
        ladder=ladder,
        extra=extra,
        method_check=check,
    )
