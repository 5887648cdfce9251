"""Shared pieces of the tree-swimmer reproductions: problem variants, the finite-amplitude SE(3) check
at eps and eps/4 with its observed order, and the path and arm figures.
"""

from __future__ import annotations

import copy
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.app.tree_motion import part_differences
from optstroke.io.problem import Problem, problem_from_dict
from optstroke.physics.stroke import FourierStroke
from optstroke.physics.tree.exact import tree_exact
from optstroke.physics.tree.geometry import TreeSwimmer
from optstroke.physics.tree.screw import ROUNDING

#: The small eps of the finite-amplitude checks (the problem's eps, then a quarter of it).
CHECK_EPS_FACTORS = (1.0, 0.25)


def problem_variant(problem: Problem, optimise: dict[str, Any], swimmer: dict[str, Any] | None = None) -> Problem:
    """The shipped problem with its [optimise] table (and optionally [swimmer] keys) replaced, validated again."""
    raw = copy.deepcopy(problem.raw)
    merged = {**raw.get("optimise", {}), **optimise}
    raw["optimise"] = {k: v for k, v in merged.items() if v is not None}  # None: drop the key
    if swimmer is not None:
        raw["swimmer"] = {**raw["swimmer"], **swimmer}
    raw.pop("stroke", None)
    return problem_from_dict(raw, problem.source)


def tree_of(problem: Problem) -> TreeSwimmer:
    assert isinstance(problem.geometry, TreeSwimmer)
    return problem.geometry


def finite_amplitude_check(tree: TreeSwimmer, stroke: FourierStroke, model: str, target: np.ndarray) -> list[dict]:
    """Mean twist of the stroke by SE(3) integration at eps and eps/4 against ``eps^2 target``: the translation and
    the rotation apart (``difference``, :func:`~optstroke.app.tree_motion.part_differences` in twist-coefficient
    units)."""
    rows = []
    for factor in CHECK_EPS_FACTORS:
        assert tree.eps is not None
        eps = tree.eps * factor
        r = tree_exact(replace(tree, eps=eps), stroke, model)
        rows.append(
            {
                "eps": eps,
                "mean_twist": r.mean_twist.tolist(),
                "difference": part_differences(r.mean_twist / eps**2, target),
                "target_size": float(np.linalg.norm(target)),
                "integration_error": r.integration_error,
            }
        )
    return rows


def _size(check: dict, part: str) -> float:
    """The part's relative difference, or its absolute one (twist-coefficient units) where the target's is zero."""
    d = check["difference"]
    return d[part] if d[part] is not None else d[f"{part}_absolute"]


def order_text(check: list[dict], part: str) -> str:
    """`` (order 1.0)``: the observed order in eps of the finite-amplitude difference of ``part`` (``translation``
    or ``rotation``), from eps and eps/4."""
    if len(check) != 2 or min(_size(c, part) for c in check) <= 0:
        return ""
    absolute = check[0]["difference"][part] is None
    if absolute and max(_size(c, part) / c["target_size"] for c in check) <= ROUNDING:
        return " (rounding)"
    ratio = _size(check[0], part) / _size(check[1], part)
    return f" (order {np.log(ratio) / np.log(check[0]['eps'] / check[1]['eps']):.2f})"


def difference_cell(check: list[dict], part: str) -> str:
    """``1.46e-03 / 9.11e-05 (order 2.00)``: the relative difference of ``part`` at eps and eps/4 with its order;
    ``|.| 2.1e-05 / 1.3e-06`` (absolute, twist-coefficient units) for a part the target does not have, with
    ``(rounding)`` for its order where it is at rounding of the target."""
    if not check:
        return "-"
    absolute = check[0]["difference"][part] is None
    cells = " / ".join(f"{_size(c, part):.2e}" for c in check)
    return ("|.| " if absolute else "") + cells + order_text(check, part)


def motion_cell(motion: dict[str, Any], eps: float | None = None) -> str:
    """``helix, R 0.0245 L, P 6.2e-06 L``: the kind of a motion block with its radius and pitch (a straight line: its
    drift and turn); with ``eps``, the long-time velocity along the objective's vector over eps^2 in brackets."""
    kind = motion["kind"]
    if kind == "straight line":
        text = f"straight line, drift {motion['drift_along_axis']:.2g} L a period"
        if motion["angle_per_period"] > 0:
            text += f", turning {motion['angle_per_period']:.3g} rad a period about it"
    else:
        text = f"{kind}, R {motion['circle_radius']:.3g} L"
    if kind == "helix":
        text += f", P {motion['pitch']:.3g} L"
    if eps is not None and "along" in motion:
        text += f" ({motion['along']['long_time_velocity'] / eps**2:.3g})"
    return text


def path_and_arms_figures(
    stage: Path, data: dict[str, Any], tree: TreeSwimmer, stroke: FourierStroke, name: str
) -> None:
    from optstroke.io.plots.figures import arms_figure
    from optstroke.io.plots.tree_figures import path_figure, tree_caption

    caption = tree_caption(data)
    path_figure(tree, stroke, data["forms_model"], stage / f"path-{name}.png", caption)
    limits = data["limits"]
    arms_figure(
        stroke,
        stage / f"arms-{name}.png",
        caption,
        np.asarray(limits["amplitude"]),
        None if limits["rate"] is None else np.asarray(limits["rate"]),
    )


__all__ = [
    "CHECK_EPS_FACTORS",
    "difference_cell",
    "finite_amplitude_check",
    "motion_cell",
    "order_text",
    "path_and_arms_figures",
    "problem_variant",
    "tree_of",
]
