"""The ``supremum`` block of N = 3 solves, evaluations and certificates: the best over every K, and the ratio to it."""

from __future__ import annotations

from typing import Any

from optstroke.optimise.core import objectives
from optstroke.optimise.core.limits import Limits
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.line.three_sphere_limits import SUPREMA, Supremum, three_sphere_supremum
from optstroke.physics.stroke import FourierStroke


def supremum_of(swimmer: Swimmer, objective: str, limits: Limits) -> Supremum | None:
    """The supremum over all strokes for a three-sphere swimmer under ``limits``; None for N != 3 or least power."""
    if swimmer.n_spheres != 3 or objective not in SUPREMA:
        return None
    return three_sphere_supremum(swimmer, objective, limits.amplitude, limits.rate, limits.power, limits.lowest)


def stroke_value(swimmer: Swimmer, objective: str, stroke: FourierStroke) -> float:
    """Leading-order ``v`` or ``e`` of a stroke: what the supremum bounds."""
    return float(objectives.named(objective).coefficient(swimmer, stroke))


def solve_supremum_block(
    swimmer: Swimmer, settings: OptimiseSettings, limits: Limits, stroke: FourierStroke
) -> dict[str, Any] | None:
    """``supremum`` of a solve: :meth:`Supremum.to_dict` with the ratio of the stroke's leading-order value to it."""
    sup = supremum_of(swimmer, settings.objective, limits)
    if sup is None:
        return None
    block = sup.to_dict(stroke_value(swimmer, settings.objective, stroke))
    block["harmonics"] = stroke.harmonics
    return block


def evaluation_supremum_block(swimmer: Swimmer, settings: OptimiseSettings, stroke: FourierStroke) -> dict[str, Any]:
    """``supremum`` of an evaluation: velocity and efficiency suprema under the problem's ``[optimise]`` limits."""
    limits = Limits.for_swimmer(swimmer, settings.amplitude, settings.rate, settings.power)
    out: dict[str, Any] = {}
    for objective in SUPREMA:
        sup = supremum_of(swimmer, objective, limits)
        if sup is not None:
            out[objective] = sup.to_dict(stroke_value(swimmer, objective, stroke))
    out["limits"] = limits.to_dict()
    return out


def supremum_line(block: dict[str, Any], name: str | None = None) -> str:
    """One console line for a ``supremum`` block."""
    what = name or block["objective"]
    if block["value"] is None:
        return f"  supremum of the {what} over every K: infinite ({block.get('note', '')})"
    kind = "supremum" if block["exact"] else "upper bound"
    text = f"  {kind} of the {what} over every K: {block['value']:.8g}"
    if block.get("ratio") is not None:
        text += f"; this stroke reaches {block['ratio']:.5f} of it"
    text += f" [loop: {block['summary']}]"
    if block.get("note"):
        text += f" ({block['note']})"
    return text


def certificate_comparison(cert: dict[str, Any], block: dict[str, Any] | None) -> dict[str, Any]:
    """Fields for the certificate: the all-K supremum beside the K-harmonic bound, and which is tighter."""
    if block is None or block.get("value") is None or "upper_bound" not in cert:
        return {}
    sup = float(block["value"])
    upper = float(cert["upper_bound"])
    lower = float(cert["lower_bound"])
    tighter = "supremum" if sup < upper else "k_harmonic"
    return {
        "all_k_upper_bound": sup,
        "all_k_gap": (sup - lower) / lower if lower > 0 else None,
        "tighter_bound": tighter,
    }


def certificate_line(cert: dict[str, Any]) -> str | None:
    """Console line comparing the two bounds, or None."""
    if "all_k_upper_bound" not in cert:
        return None
    which = (
        "the all-K supremum is tighter (it bounds this K too)"
        if cert["tighter_bound"] == "supremum"
        else "the K-harmonic bound is tighter"
    )
    gap = cert["all_k_gap"]
    return f"  all-K upper bound (supremum) {cert['all_k_upper_bound']:.10g}: gap {100 * gap:.3g} %; {which}"
