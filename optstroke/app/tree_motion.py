"""The ``motion`` blocks of a tree's result and their console lines (docs/outputs.md#the-motion-of-a-tree).

The motion per period is a screw (:mod:`optstroke.physics.tree.screw`): at leading order that of ``exp(2 pi
eps^2 t)``, on a finite-amplitude model that of the integrated ``g(2 pi)``. Each block states the kind (straight
line, circle, helix), radius, pitch and drift per period, and the long-time velocity along the objective's
direction or axis; a translation whose long-time progress falls short of its mean velocity says so in a sentence
built from the numbers. The translation and the rotation of a twist are compared with the leading order apart.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from optstroke.optimise.core import objectives
from optstroke.physics.tree.exact import TreeExactResult
from optstroke.physics.tree.screw import CIRCLE, PROGRESS_NOTED, ROUNDING, STRAIGHT, Screw, screw_of, screw_of_twist


@dataclass(frozen=True)
class Along:
    """The objective's body-frame vector: ``key`` (``direction`` or ``axis``), the unit ``vector``, and whether
    the objective is a translation along it (``translation``: a long-time progress that falls short is noted)."""

    key: str
    vector: np.ndarray
    translation: bool


def along_of(settings: Any) -> Along | None:
    """The objective's direction (translation, efficiency) or axis (rotation), or None (least power, none given)."""
    if settings is None:
        return None
    objective = objectives.named(settings.objective)
    key = objective.vector_key(True)
    value = None if key is None else getattr(settings, key, None)
    if key is None or value is None:
        return None
    v = np.asarray(value, float)
    return Along(key, v / np.linalg.norm(v), objective.twist_offset == 0)


def _vec(v: Any, digits: int = 3) -> str:
    return "(" + ", ".join(f"{float(x):.{digits}g}" for x in v) + ")"


def progress_note(screw: Screw, along: Along, long_time: float, mean: float, eps: float) -> str | None:
    """A sentence when a translation's long-time progress along its direction is below ``PROGRESS_NOTED`` of the
    mean velocity along it (or of the other sign); None otherwise."""
    if not along.translation or mean == 0.0 or long_time / mean >= PROGRESS_NOTED or screw.axis is None:
        return None
    d = _vec(along.vector, 4)
    tilt = float(np.degrees(np.arccos(np.clip(abs(screw.axis @ along.vector), 0.0, 1.0))))
    shape = f"a {screw.kind} of radius {screw.radius:.3g} L"
    if screw.kind != CIRCLE and screw.pitch is not None:
        shape += f" and pitch {screw.pitch:.3g} L"
    speed = f"{mean:.4g} omega L ({mean / eps**2:.4g} per eps^2)"
    if long_time == 0.0:
        progress = f"it makes no progress along {d} at all, though the mean twist gives it {speed} along it"
    else:
        progress = (
            f"its long-time velocity along {d} is {long_time:.3g} omega L ({long_time / eps**2:.3g} per eps^2),"
            f" {long_time / mean:.2g} times the {speed} that the mean twist gives"
        )
    return (
        f"Over many periods this stroke does not swim along {d}: it turns {screw.angle:.3g} rad a period (one turn"
        f" in {screw.turn_periods:.4g} periods) about an axis at {tilt:.1f} degrees to {d}, so the reference point"
        f" goes round {shape}; {progress}."
    )


def motion_block(screw: Screw, mean_twist: Any, along: Along | None, eps: float) -> dict[str, Any]:
    """The ``motion`` block: the screw, and along the objective's vector the long-time and the mean velocity."""
    block = screw.to_dict()
    if along is not None:
        long_time = screw.velocity_along(along.vector)
        mean = float(np.asarray(mean_twist, float)[:3] @ along.vector)
        block["along"] = {
            "vector": along.key,
            "unit": [float(x) for x in along.vector],
            "long_time_velocity": long_time,
            "mean_velocity": mean,
            "ratio": long_time / mean if mean != 0.0 else None,
        }
        note = progress_note(screw, along, long_time, mean, eps)
        if note is not None:
            block["note"] = note
    return block


def leading_motion(mean_twist: Any, along: Along | None, eps: float) -> dict[str, Any]:
    """The leading order's motion block: the screw of ``exp(2 pi mean_twist)``, mean twist ``eps^2 t``."""
    return motion_block(screw_of_twist(mean_twist), mean_twist, along, eps)


def model_motion(result: TreeExactResult, along: Along | None, eps: float) -> dict[str, Any]:
    """A finite-amplitude model's motion block: the screw of ``g(2 pi)``, accurate to the integration error."""
    screw = screw_of(result.net_motion, error=2.0 * np.pi * result.integration_error)
    return motion_block(screw, result.mean_twist, along, eps)


def motion_line(label: str, block: dict[str, Any]) -> str:
    """One console line, e.g. ``motion (rpy): helix, radius 0.0245 L, pitch 6.2e-06 L, drift 3.5e-09 L a period
    along (0.02, -0.59, -0.81), 0.00353 rad a period (one turn in 1780 periods)``."""
    kind, theta = block["kind"], block["angle_per_period"]
    axis = "-" if block["axis"] is None else _vec(block["axis"])
    if kind == STRAIGHT:
        text = f"straight line, drift {block['drift_along_axis']:.3g} L a period along {axis}"
        if theta > 0:
            text += f", turning {theta:.3g} rad a period about it"
    else:
        text = f"{kind}, radius {block['circle_radius']:.3g} L"
        if kind == CIRCLE:
            text += f" about {axis} through {_vec(block['axis_point'])}, no drift"
        else:
            text += f", pitch {block['pitch']:.3g} L, drift {block['drift_along_axis']:.3g} L a period along {axis}"
        text += f", {theta:.3g} rad a period (one turn in {block['periods_per_turn']:.4g} periods)"
    if "along" in block:
        a = block["along"]
        text += f"; long-time velocity along {_vec(a['unit'])} {a['long_time_velocity']:.3g} omega L"
        if a["ratio"] is not None and a["vector"] == "direction":
            text += f" ({a['ratio']:.3g} times the mean)"
    return f"motion ({label}): {text}"


def part_differences(twist: Any, reference: Any) -> dict[str, float | None]:
    """Differences of a twist's translation and rotation parts from a reference's, apart.

    ``translation`` and ``rotation`` are ``|part - part_0| / |part_0|``; a part whose reference is zero (at most
    ``ROUNDING`` of the reference twist's size in natural units) has None there, and its absolute difference
    (``translation_absolute`` in omega L, ``rotation_absolute`` in omega, or the twist's own units) says how
    large it is.
    """
    t, r = np.asarray(twist, float), np.asarray(reference, float)
    size = float(np.linalg.norm(r))
    out: dict[str, float | None] = {}
    for name, part in (("translation", slice(0, 3)), ("rotation", slice(3, 6))):
        scale = float(np.linalg.norm(r[part]))
        diff = float(np.linalg.norm(t[part] - r[part]))
        out[name] = diff / scale if scale > ROUNDING * size else None
        out[f"{name}_absolute"] = diff
    return out


def differences_text(diff: dict[str, Any]) -> str:
    """``translation 0.0312, rotation 0.0114`` (``rotation 0 at leading order, 3e-19 apart`` for a zero part)."""
    words = []
    for name in ("translation", "rotation"):
        rel, absolute = diff[name], diff[f"{name}_absolute"]
        words.append(f"{name} {rel:.3g}" if rel is not None else f"{name} 0 at leading order, {absolute:.3g} apart")
    return ", ".join(words)
