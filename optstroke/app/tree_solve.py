"""``solve`` for a tree swimmer: optimise a twist objective, cross-check it, write result.json and the 3D figures."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from optstroke import interrupt
from optstroke.app.parallel.forked import Forked
from optstroke.app.result_blocks import run_blocks
from optstroke.app.tree_evaluation import tree_evaluation_block
from optstroke.app.tree_motion import along_of, differences_text, motion_line
from optstroke.errors import ContactError
from optstroke.io.output import staged_output_dir, to_json, write_text_atomic
from optstroke.io.problem import Problem
from optstroke.io.stroke_table import stroke_csv
from optstroke.optimise.core import objectives
from optstroke.optimise.core.result import OptimisationResult
from optstroke.optimise.core.status import Status
from optstroke.optimise.dispatch import optimise
from optstroke.optimise.leading.eigen import velocity_per_power_bound
from optstroke.optimise.twist.objectives import objective_forms, tree_stroke_forms
from optstroke.physics.hydro import registry
from optstroke.physics.line.leading_order import power_coefficient
from optstroke.physics.tree.exact import check_tree_no_contact
from optstroke.physics.tree.geometry import TreeSwimmer
from optstroke.version import __version__


def forms_model(model: str) -> str:
    """Mobility of the leading-order forms: the finite-amplitude model named, else the default (physics notes)."""
    return registry.hydro_model_of(model)


def solve_tree_problem(
    problem: Problem,
    cross_check: bool = True,
    model: str | None = None,
    workers: int | None = None,
    keep: Callable[[dict[str, Any], OptimisationResult, str], None] | None = None,
) -> tuple[dict[str, Any], OptimisationResult]:
    """Optimise a tree swimmer's problem and build its ``result.json`` dictionary (docs/tree-optimisation.md).

    ``keep``: as :func:`optstroke.app.solve.solve_problem`'s (the optimum, from the moment it is known).
    """
    settings = problem.require_optimise()
    if model is not None:
        settings = replace(settings, model=model)
    tree = problem.geometry
    assert isinstance(tree, TreeSwimmer)
    t0 = time.perf_counter()
    fm = forms_model(settings.model)
    forms = tree_stroke_forms(tree, fm)
    result = optimise(tree, settings, initial=problem.stroke, workers=workers, forms=forms)
    shield = contextlib.ExitStack()  # from the optimum on, a signal waits until the caller holds it (keep)
    shield.enter_context(interrupt.deferred())
    contact = None
    if result.feasible and tree.has_scales:  # the limits keep each arm's end spheres apart; check every pair
        try:
            result.check["smallest_sphere_gap"] = check_tree_no_contact(tree, result.stroke)
        except ContactError as exc:
            contact = str(exc).split(": ", 1)[-1]
            result.check["largest_violation"] = max(float(result.check["largest_violation"]), 1.0)
            result.extra["hint"] = (
                f"the optimal stroke brings spheres of different arms into contact ({contact}); the limits keep"
                " only each arm's end spheres apart: lower optimise.amplitude or swimmer.eps"
            )
    if not result.feasible and result.status.success:
        result = replace(result, status=Status.INFEASIBLE)
    stroke = result.stroke if result.feasible else None
    objective = objectives.named(settings.objective)
    data: dict[str, Any] = {
        "version": __version__,
        "problem": {"path": problem.source, "title": problem.title, "as_given": problem.raw},
        "objective": settings.objective,
        "objective_label": result.extra.get("objective_label", objective.label(settings, True)),
        "model": settings.model,
        "forms_model": fm,
        "value": result.value if stroke is not None else None,
        "value_meaning": objective.meaning(True, settings.model == "leading"),
        "status": str(result.status),
        "success": result.status.success,
        "stroke": None if stroke is None else stroke.to_dict(),
    }
    phase = interrupt.phases(keep, (data, result), shield)
    phase("the solve" if result.status == Status.INTERRUPTED else "the checks of the optimum")
    for key in (
        "hint",
        "method",
        "target_twist",
        "twist_reached",
        "eigen_power_bound",
        "power_over_bound",
        "eigen_bound_direction",
        "reach",
        "leading_order",
        "integration_error",
        "gradient",
    ):
        if key in result.extra:
            data[key] = result.extra[key]
    if stroke is not None:
        data.update(tree_evaluation_block(tree, stroke, model=fm, along=along_of(settings)))
        motion = (data.get("exact", {}).get(settings.model) or data["asymptotic"]).get("motion", {})
        if "note" in motion:  # a translation that goes round: said at the top as well as in its motion block
            data["motion_note"] = motion["note"]
    data.update(run_blocks(problem, tree, settings, result))
    if cross_check and stroke is not None:
        phase("the cross-checks")
        with interrupt.stoppable():
            data["cross_checks"] = tree_cross_checks(data, forms, settings, result)
    data["seconds_total"] = time.perf_counter() - t0
    return data, result


def tree_cross_checks(data: dict[str, Any], forms: Any, settings: Any, result: OptimisationResult) -> dict[str, Any]:
    """Independent evidence: the evaluation's twist against the optimiser's value, and the eigen bound.

    * ``evaluation_value``: the objective recomputed from ``asymptotic.twist_coefficient`` (the physics layer's
      curvature contraction, not the optimiser's quadratic form) or from ``exact.<model>.mean_twist``.
    * ``velocity_per_power_bound``: ``lambda_max`` of the objective's forms; ``(w . t) / p`` never exceeds it.
    * least power: the eigen bound never exceeds the optimum, and the twist reached equals the target.
    """
    out: dict[str, Any] = {}
    a = data["asymptotic"]
    t = np.asarray(a["twist_coefficient"])
    p = float(a["power_coefficient"])
    objective = objectives.named(settings.objective)
    if objective.target_key(True) is not None:  # least power for a twist
        target = np.asarray(settings.target_twist, float)
        out["twist_residual"] = float(np.linalg.norm(t - target) / np.linalg.norm(target))
        out["bound_holds"] = bool(result.value >= data["eigen_power_bound"] * (1 - 1e-9))
        out["power_matches_evaluation"] = bool(abs(p - result.value) <= 1e-9 * abs(result.value))
        return out
    w = objective.weights(objective.vector(settings))
    along = float(w @ t)
    if settings.model != "leading":
        model_twist = np.asarray(data["exact"][settings.model]["mean_twist"])
        along_model = float(w @ model_twist) / float(forms.eps) ** 2
        out["evaluation_value"] = along_model
        out["agrees"] = bool(abs(along_model - result.value) <= 1e-6 * abs(result.value))
        out["leading_order_value_of_this_stroke"] = along
        return out
    value = float(objective.combine(along, p, forms.rho))
    out["evaluation_value"] = value
    out["agrees"] = bool(abs(value - result.value) <= 1e-9 * max(abs(result.value), 1e-300))
    bound = velocity_per_power_bound(objective_forms(forms, settings)).velocity_per_power
    p_opt = float(power_coefficient(forms, result.stroke))
    out["velocity_per_power"] = along / p_opt
    out["velocity_per_power_bound"] = bound
    out["bound_holds"] = bool(along / p_opt <= bound * (1 + 1e-9))
    return out


def write_tree_solution(
    data: dict[str, Any], result: OptimisationResult, tree: TreeSwimmer, out: Path, force: bool, figures: bool = True
) -> None:
    """Write result.json, stroke.csv and (unless ``figures`` is false) the 3D figures into ``out``, atomically."""
    with staged_output_dir(out, force) as stage:
        if data["stroke"] is None:
            write_text_atomic(stage / "result.json", to_json(data))
            return
        write_text_atomic(stage / "stroke.csv", stroke_csv(result.stroke))
        if figures:
            draw_tree_figures(data, tree, result.stroke, result.limits, stage)
        write_text_atomic(stage / "result.json", to_json(data))


def draw_tree_figures(data: dict[str, Any], tree: TreeSwimmer, stroke: Any, limits: Any, folder: Path) -> None:
    """The tree's figures into ``folder``: ``path.png`` (the SE(3) integration over periods) in a forked child
    beside ``swimmer.png`` and ``arms.png`` (in turn without a safe fork)."""
    from optstroke.io.plots.tree_figures import tree_solution_figures

    child = Forked(tree_solution_figures, data, tree, stroke, limits, folder, ("path",))
    try:
        tree_solution_figures(data, tree, stroke, limits, folder, ("swimmer", "arms"))
        child.result()
    finally:
        child.cancel()


def format_tree_solution(data: dict[str, Any], out: Path) -> str:
    """Human-readable summary of a tree solve."""
    if data["stroke"] is None:
        return "\n".join(
            [
                f"{data['objective']} ({data['objective_label']}): no stroke satisfies every limit; status"
                f" {data['status']}",
                *([f"  {data['hint']}"] if "hint" in data else []),
                f"  written to {out} (result.json only, with stroke = null)",
            ]
        )
    a = data["asymptotic"]
    vec = ", ".join(f"{x:.4e}" for x in a["twist_coefficient"])
    lines = [
        f"{data['objective']} optimum  {data['value']:.10g}   status {data['status']}   ({data['objective_label']})",
        f"  value: {data['value_meaning']}",
        f"  twist coefficient [Ux, Uy, Uz, Wx, Wy, Wz] = [{vec}]   p = {a['power_coefficient']:.8g}"
        f"   (leading order, {a['model']} at delta = {a['delta']:g})",
    ]
    if "eigen_power_bound" in data:
        lines.append(f"  eigen lower bound on p {data['eigen_power_bound']:.8g}; method {data.get('method', '')}")
    if "leading_order" in data:
        lo = data["leading_order"]
        lines.append(
            f"  leading-order optimum {lo['value']:.8g}, on the {data['model']} model {lo['value_on_model']:.8g}"
        )
    if "motion" in a:
        lines.append(f"  {motion_line('leading order', a['motion'])}")
    for model, block in data.get("exact", {}).items():
        if isinstance(block, dict) and "mean_twist" in block:
            diff = differences_text(block["relative_difference_to_leading_order"])
            lines.append(f"  {model}: relative difference to leading order: {diff}")
            lines.append(f"  {motion_line(model, block['motion'])}")
    if "motion_note" in data:
        lines.append(f"  note: {data['motion_note']}")
    check = data["constraint_check"]
    lines.append(f"  fine-grid check on {check['points']} points: largest violation {check['largest_violation']:.3g}")
    cc = data.get("cross_checks", {})
    if "agrees" in cc:
        lines.append(f"  evaluation of the stroke gives {cc['evaluation_value']:.10g}: agrees = {cc['agrees']}")
    if "bound_holds" in cc:
        lines.append(f"  eigen bound holds: {cc['bound_holds']}")
    solver = data["solver"]
    lines.append(
        f"  solver {solver['seconds']:.3f} s, {solver['iterations']} iterations, {len(solver['starts'])} starts"
    )
    lines.append(f"  written to {out}")
    return "\n".join(lines)
