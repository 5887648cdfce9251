"""``evaluate`` for a tree swimmer: leading-order and finite-amplitude mean twist and power (docs/tree-swimmers.md)."""

from __future__ import annotations

from typing import Any

import numpy as np

from optstroke.app.tree_motion import (
    Along,
    differences_text,
    leading_motion,
    model_motion,
    motion_line,
    part_differences,
)
from optstroke.physics.hydro import registry
from optstroke.physics.line.leading_order import leading_order
from optstroke.physics.stroke import FourierStroke
from optstroke.physics.tree.balance import check_model
from optstroke.physics.tree.curvature import tree_forms
from optstroke.physics.tree.exact import tree_exact, tree_model_validity
from optstroke.physics.tree.geometry import TreeSwimmer

#: Model of the leading-order forms unless the problem names another.
DEFAULT_MODEL = registry.DEFAULT_MODEL


def tree_asymptotic_block(
    tree: TreeSwimmer, stroke: FourierStroke, model: str = DEFAULT_MODEL, along: Along | None = None
) -> dict[str, Any]:
    """The ``asymptotic`` block: forms at the swimmer's delta (0 without one), twist and power coefficients, and
    with eps the ``motion`` over a period (along the objective's vector ``along``).

    A line swimmer given as a tree also reports the triplet theory's ``velocity_coefficient`` (along its
    direction) and the line's coefficients under ``triplet``.
    """
    check_model(tree, model)
    forms = tree_forms(tree, model)
    twist = forms.twist_coefficient(stroke)
    p = float(forms.power_coefficient(stroke))
    out: dict[str, Any] = {
        "model": model,
        "delta": forms.delta,
        "twist_coefficient": [float(x) for x in twist],
        "power_coefficient": p,
        "reachable_rank": forms.reachable_rank(),
    }
    if tree.delta is None:
        out["note"] = "no swimmer.delta: the forms of point spheres without interactions (delta -> 0)"
    if tree.eps is not None:
        out["mean_twist"] = [float(tree.eps**2 * x) for x in twist]
        out["power"] = tree.eps**2 * p
        out["motion"] = leading_motion(out["mean_twist"], along, tree.eps)
    line = tree.line_swimmer()
    if line is not None:
        lo = leading_order(line, stroke)
        out["velocity_coefficient"] = lo.velocity_coefficient
        out["triplet"] = {"direction": [float(x) for x in tree.chain_direction], **lo.to_dict()}  # type: ignore[union-attr]
    return out


def tree_evaluation_block(
    tree: TreeSwimmer,
    stroke: FourierStroke,
    samples: int = 1024,
    model: str = DEFAULT_MODEL,
    along: Along | None = None,
) -> dict[str, Any]:
    """The ``asymptotic`` block, and the ``exact`` block (every model that applies) when eps and delta are given;
    each with its ``motion`` along the objective's vector ``along``."""
    asymptotic = tree_asymptotic_block(tree, stroke, model, along)
    out: dict[str, Any] = {"asymptotic": asymptotic}
    if not tree.has_scales:
        return out
    exact_block: dict[str, Any] = {}
    lo_twist = np.asarray(asymptotic["mean_twist"])
    for hydro in registry.models():
        name = hydro.name
        reason = hydro.refusal(tree.collinear_axis is not None)
        if reason is not None:
            exact_block[name] = {"applies": False, "reason": reason}
            continue
        r = tree_exact(tree, stroke, name, samples)
        block: dict[str, Any] = dict(r.to_dict())
        block["relative_difference_to_leading_order"] = {
            **part_differences(r.mean_twist, lo_twist),
            "power": abs(r.power - asymptotic["power"]) / asymptotic["power"] if asymptotic["power"] else None,
        }
        assert tree.eps is not None
        block["motion"] = model_motion(r, along, tree.eps)
        block.update(tree_model_validity(tree, stroke, name, samples).to_dict())
        exact_block[name] = block
    exact_block["samples"] = samples
    out["exact"] = exact_block
    return out


def _vector(values: list[float]) -> str:
    return "[" + ", ".join(f"{x:11.4e}" for x in values) + "]"


def format_tree_evaluation(result: dict[str, Any]) -> str:
    """Human-readable text of a tree swimmer's evaluation."""
    sw = result["swimmer"]
    a = result["asymptotic"]
    hubs = sum(1 for r in sw["radii"] if r == 0)
    lines = [
        f"problem  {result.get('problem') or '-'}  {result.get('title') or ''}".rstrip(),
        f"swimmer  tree of {len(sw['radii']) - hubs} spheres and {hubs} hubs on {len(sw['arms'])} arms,"
        f" radii = {sw['radii']}, arms = {sw['arms']}, parents = {sw['parents']}"
        + (f", eps = {sw['eps']}" if "eps" in sw else "")
        + (f", delta = {sw['delta']}" if "delta" in sw else ""),
        f"stroke   K = {len(result['stroke']['cos'][0])} harmonics",
        f"leading order ({a['model']} at delta = {a['delta']:g}); twists are [Ux, Uy, Uz, Wx, Wy, Wz]",
        f"  twist coefficient   {_vector(a['twist_coefficient'])}   (mean twist / eps^2)",
        f"  power coefficient   p = {a['power_coefficient']:.10g}",
    ]
    if "velocity_coefficient" in a:
        lines.append(f"  velocity coefficient (triplet theory, line swimmer)  v = {a['velocity_coefficient']:.10g}")
    if "mean_twist" in a:
        lines.append(f"  mean twist          {_vector(a['mean_twist'])}   (omega L, omega)")
        lines.append(f"  power     eps^2 p = {a['power']:.6g}")
        lines += _motion_lines("leading order", a["motion"])
    if "exact" in result:
        lines.append("finite amplitude (exact)  mean twist                                                  power")
        for model in registry.names():
            r = result["exact"][model]
            if not r.get("applies", True):
                lines.append(f"  {model:9s}  does not apply: {r['reason']}")
                continue
            valid = ""
            if not r.get("model_valid", True):
                valid = f"  model not valid here (eigenvalue {r['smallest_eigenvalue']:.3g})"
            lines.append(f"  {model:9s} {_vector(r['mean_twist'])}  {r['power']:12.6g}{valid}")
        for model in registry.names():
            r = result["exact"][model]
            if r.get("applies", True):
                diff = differences_text(r["relative_difference_to_leading_order"])
                lines.append(f"  {model}: relative difference to leading order: {diff}")
                lines += _motion_lines(model, r["motion"])
    return "\n".join(lines)


def _motion_lines(label: str, block: dict[str, Any]) -> list[str]:
    """The console line of a motion block, and its note (a translation that goes round) when it has one."""
    return [f"  {motion_line(label, block)}", *([f"  note: {block['note']}"] if "note" in block else [])]
