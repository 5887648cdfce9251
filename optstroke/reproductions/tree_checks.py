"""Shared pieces of the tree-swimmer reproductions: problem variants, the finite-amplitude SE(3) check
at eps and eps/4 with its observed order, and the path and arm figures.
"""

from __future__ import annotations

import copy
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.io.problem import Problem, problem_from_dict
from optstroke.physics.stroke import FourierStroke
from optstroke.physics.tree.exact import tree_exact
from optstroke.physics.tree.geometry import TreeSwimmer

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
    """Mean twist of the stroke by SE(3) integration at eps and eps/4 against ``eps^2 target`` (relative)."""
    rows = []
    for factor in CHECK_EPS_FACTORS:
        assert tree.eps is not None
        eps = tree.eps * factor
        r = tree_exact(replace(tree, eps=eps), stroke, model)
        rel = float(np.linalg.norm(r.mean_twist / eps**2 - target) / np.linalg.norm(target))
        rows.append(
            {
                "eps": eps,
                "mean_twist": r.mean_twist.tolist(),
                "relative_difference": rel,
                "integration_error": r.integration_error,
            }
        )
    return rows


def order_text(check: list[dict]) -> str:
    """`` (order 1.0)``: the observed order in eps of the finite-amplitude difference, from eps and eps/4."""
    if len(check) != 2 or min(c["relative_difference"] for c in check) <= 0:
        return ""
    ratio = check[0]["relative_difference"] / check[1]["relative_difference"]
    return f" (order {np.log(ratio) / np.log(check[0]['eps'] / check[1]['eps']):.2f})"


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
    "finite_amplitude_check",
    "order_text",
    "path_and_arms_figures",
    "problem_variant",
    "tree_of",
]
