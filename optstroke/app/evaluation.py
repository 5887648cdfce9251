"""``evaluate``: leading-order and finite-amplitude coefficients of a given stroke."""

from __future__ import annotations

from typing import Any

from optstroke.app.supremum import evaluation_supremum_block, supremum_line
from optstroke.io.problem import Problem
from optstroke.optimise.core import objectives
from optstroke.physics.hydro import registry
from optstroke.physics.line.exact import exact, model_validity
from optstroke.physics.line.leading_order import leading_order
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.line.three_sphere_limits import SUPREMA
from optstroke.physics.stroke import FourierStroke
from optstroke.physics.tree.geometry import TreeSwimmer
from optstroke.version import __version__


def evaluation_block(swimmer: Swimmer, stroke: FourierStroke, samples: int = 1024) -> dict[str, Any]:
    """The ``asymptotic`` block, and the ``exact`` block when eps and delta are given."""
    lo = leading_order(swimmer, stroke)
    out: dict[str, Any] = {"asymptotic": lo.to_dict()}
    if swimmer.has_scales:
        exact_block: dict[str, Any] = {}
        for model in registry.names():
            r = exact(swimmer, stroke, model, samples)
            block: dict[str, Any] = dict(r.to_dict())
            block["ratio_to_leading_order"] = {
                "velocity": r.velocity / lo.velocity if lo.velocity else None,
                "power": r.power / lo.power if lo.power else None,
                "efficiency": r.efficiency / lo.efficiency if lo.efficiency else None,
            }
            block.update(model_validity(swimmer, stroke, model, samples).to_dict())
            exact_block[model] = block
        exact_block["samples"] = samples
        out["exact"] = exact_block
    return out


def evaluate_problem(problem: Problem) -> dict[str, Any]:
    """Everything ``optimise-stroke evaluate --json`` prints, as a dictionary."""
    stroke = problem.require_stroke()
    out: dict[str, Any] = {
        "problem": problem.source,
        "title": problem.title,
        "version": __version__,
        "swimmer": problem.geometry.to_dict(),
        **({"normalisation": problem.normalisation.to_dict()} if problem.normalisation is not None else {}),
        "stroke": stroke.to_dict(),
    }
    if problem.is_tree:
        from optstroke.app.tree_evaluation import tree_evaluation_block
        from optstroke.app.tree_motion import along_of

        assert isinstance(problem.geometry, TreeSwimmer)
        along = along_of(problem.optimise)
        out.update(tree_evaluation_block(problem.geometry, stroke, model=_tree_model(problem), along=along))
    else:
        out.update(evaluation_block(problem.swimmer, stroke))
        if problem.optimise is not None and problem.swimmer.n_spheres == 3:  # limits known: the best over every K
            out["supremum"] = evaluation_supremum_block(problem.swimmer, problem.optimise, stroke)
    if problem.optimise is not None:
        out["objective"] = objective_block(problem, stroke)
    return out


def objective_block(problem: Problem, stroke: FourierStroke) -> dict[str, Any]:
    """The ``objective`` block: the problem's objective at leading order for this stroke, with its words.

    For a stroke that ``solve`` wrote at leading order, ``value`` is the solve's ``value`` (a result.json round trip).
    """
    settings = problem.require_optimise()
    objective = objectives.named(settings.objective)
    tree = problem.is_tree
    if tree:
        from optstroke.optimise.twist.objectives import tree_stroke_forms

        assert isinstance(problem.geometry, TreeSwimmer)
        forms: Any = tree_stroke_forms(problem.geometry, _tree_model(problem))
    else:
        forms = problem.swimmer
    own = objective.forms_for(forms, settings)
    return {
        "name": objective.name,
        "label": objective.label(settings, tree),
        "value": float(objective.coefficient(own, stroke)),
        "value_meaning": objective.meaning(tree),
    }


def _tree_model(problem: Problem) -> str:
    """The model of a tree's leading-order forms: ``optimise.model`` when it names one, else the default."""
    named = problem.optimise.model if problem.optimise is not None else registry.LEADING
    return registry.hydro_model_of(named)


def _plain(values: list[float]) -> str:
    """``[1.25, 0.75]``: 12 significant digits, so that rounding noise (0.7499999999999999) is not shown."""
    return "[" + ", ".join(f"{float(x):.12g}" for x in values) + "]"


def format_evaluation(result: dict[str, Any]) -> str:
    """Human-readable text of :func:`evaluate_problem`'s result."""
    if "twist_coefficient" in result["asymptotic"]:
        from optstroke.app.tree_evaluation import format_tree_evaluation

        return format_tree_evaluation(result)
    sw = result["swimmer"]
    a = result["asymptotic"]
    lines = [
        f"problem  {result.get('problem') or '-'}  {result.get('title') or ''}".rstrip(),
        f"swimmer  N = {len(sw['radii'])}, radii = {_plain(sw['radii'])}, arms = {_plain(sw['arms'])}"
        + (f", eps = {sw['eps']:.12g}, delta = {sw['delta']:.12g}" if "eps" in sw and "delta" in sw else ""),
        f"stroke   K = {len(result['stroke']['cos'][0])} harmonics",
        "leading order",
        f"  velocity coefficient    v = {a['velocity_coefficient']:.10g}",
        f"  power coefficient       p = {a['power_coefficient']:.10g}",
        f"  efficiency coefficient  e = {a['efficiency_coefficient']:.10g}   (e = rho v^2 / p)",
    ]
    if "velocity" in a:
        lines += [
            f"  velocity    eps^2 delta v   = {a['velocity']:.6g}  (units of omega L)",
            f"  efficiency  eps^2 delta^2 e = {a['efficiency']:.6g}",
        ]
    if "exact" in result:
        lines.append("finite amplitude (exact)      velocity        power     efficiency   V/V0    smallest eigenvalue")
        for model in registry.names():
            r = result["exact"][model]
            ratio = r["ratio_to_leading_order"]["velocity"]
            shown = "-" if ratio is None else f"{ratio:.4f}"
            validity = f"{r['smallest_eigenvalue']:.4f}" if "smallest_eigenvalue" in r else "-"
            if r.get("model_valid") is False:
                validity += f" < {r['eigenvalue_threshold']:g}: model not valid here"
            lines.append(
                f"  {model:9s}            {r['velocity']:13.6g} {r['power']:12.6g} {r['efficiency']:12.6g}"
                f"   {shown:6s}  {validity}"
            )
    for objective in SUPREMA:
        if objective in result.get("supremum", {}):
            lines.append(supremum_line(result["supremum"][objective], f"{objective} under the [optimise] limits"))
    return "\n".join(lines)
