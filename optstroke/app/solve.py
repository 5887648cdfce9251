"""``solve``: optimise a problem, cross-check the optimum, and write the result folder."""

from __future__ import annotations

import contextlib
import functools
import time
import warnings
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path as Path  # re-exported: callers build output paths from here
from typing import TYPE_CHECKING, Any

import numpy as np

from optstroke import interrupt, line_only
from optstroke.app.evaluation import evaluation_block
from optstroke.app.result_blocks import run_blocks
from optstroke.app.solve_output import (
    DrawnFigures,
    collocation_lines,
    contact_is_active,
    design_title,
    draw_figures,
    format_solution,
    prepare_figures,
    write_solution,
)
from optstroke.app.supremum import certificate_comparison, solve_supremum_block
from optstroke.errors import IgnoredSettingWarning, ProblemError
from optstroke.io.problem import Problem
from optstroke.optimise.core import objectives
from optstroke.optimise.core.limits import Limits, check_limits, continuous_scale, feasible_scale, peak_values
from optstroke.optimise.core.objectives import Shape
from optstroke.optimise.core.result import FINE_FACTOR, OptimisationResult
from optstroke.optimise.core.scaling import scale_factor, scale_limits
from optstroke.optimise.core.settings import OptimiseSettings, check_certifiable
from optstroke.optimise.core.status import Status
from optstroke.optimise.dispatch import optimise
from optstroke.optimise.leading.convex import block_ascent, block_efficiency_ascent, block_power_descent, block_sweeps
from optstroke.optimise.leading.eigen import velocity_per_power_bound
from optstroke.physics.line.leading_order import (
    correlation_matrix,
    power_coefficient,
    velocity_coefficient,
)
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke, sample_times
from optstroke.version import __version__

if TYPE_CHECKING:
    from optstroke.app.parallel.forked import Prepared


def cross_checks(problem: Problem, result: OptimisationResult) -> dict[str, Any]:
    """Independent evidence for the optimum.

    * ``velocity_per_power_bound``: the exact maximum of ``v/p`` (scipy), which the
      optimum's ``v/p`` can never exceed.
    * ``block_ascent``: for a velocity objective over Fourier strokes, cvxpy block
      ascent started from IPOPT's collocation optimum; a gain above 1e-6 (relative)
      means IPOPT stopped short of a local optimum.
    * ``block_efficiency_ascent``: the same for an efficiency objective, each arm's
      quasi-concave ``v / sqrt(p)`` maximised by one SOCP (Charnes-Cooper).
    * ``block_descent``: for least power, cvxpy block descent from IPOPT's stroke.
    """
    swimmer = problem.swimmer
    bound = velocity_per_power_bound(swimmer)
    v = float(velocity_coefficient(swimmer, result.stroke))
    p = float(power_coefficient(swimmer, result.stroke))
    out: dict[str, Any] = {
        "velocity_per_power_bound": bound.velocity_per_power,
        "velocity_per_power": v / p if p > 0 else 0.0,
    }
    settings = problem.require_optimise()
    objective = objectives.named(settings.objective)
    # in the units the optimiser solved in (the largest amplitude, optstroke.optimise.core.scaling): values times
    # s^degree, the objective's degree
    s = float(result.extra.get("solved_in_units_of", 1.0))
    by = scale_factor(s, objective.degree)
    least_power = objective.shape is Shape.LEAST_POWER
    if least_power and result.status.success and "unconstrained_minimum_power" in result.extra:
        points = settings.collocation_points_for(settings.harmonics)
        assert settings.target_velocity is not None
        # the same (tightened) collocation limits that IPOPT solved with
        limits = scale_limits(result.extra["collocation_limits"], 1.0 / s)
        target = settings.target_velocity / scale_factor(s, objectives.VELOCITY.degree)
        polish = block_power_descent(swimmer, limits, result.stroke.scaled(1.0 / s), points, target)
        polish = replace(polish, value=polish.value * by, stroke=polish.stroke.scaled(s))
        gain = (result.value - polish.value) / result.value
        out["block_descent"] = {
            **polish.to_dict(),
            "start_value": result.value,
            "relative_gain": gain,
            "agrees": bool(gain <= 1e-6),
        }
    start = result.extra.get("collocation_optimum")  # only for leading-order Fourier solves
    if objective.shape in BLOCK_CHECKS and not settings.phase_only and start is not None:
        points = settings.collocation_points_for(settings.harmonics)
        limits, unit_start = scale_limits(result.limits, 1.0 / s), start.scaled(1.0 / s)
        sweeps: int | None = None
        name = BLOCK_CHECKS[objective.shape]
        if objective.shape is Shape.QUADRATIC:
            sweeps = block_sweeps(2 * swimmer.n_arms * settings.harmonics)
            polish = block_ascent(swimmer, limits, unit_start, points, max_sweeps=sweeps, bounded=sweeps == 1)
        else:
            polish = block_efficiency_ascent(swimmer, limits, unit_start, points)
        start_value = float(objective.coefficient(swimmer, start))
        polish = replace(polish, value=polish.value * by, stroke=polish.stroke.scaled(s))
        gain = (polish.value - start_value) / max(abs(start_value), 1e-300)
        # the block ascent's stroke scaled to hold the limits at every time, against the reported value
        into = continuous_scale(polish.stroke, result.limits) * feasible_scale(
            swimmer, polish.stroke, result.limits, FINE_FACTOR * points
        )
        within = polish.stroke.scaled(into)
        scaled = float(objective.coefficient(swimmer, within))
        beats = (scaled - result.value) / max(abs(result.value), 1e-300)
        out[name] = {
            **polish.to_dict(),
            "max_sweeps": sweeps,
            "start_value": start_value,
            "relative_gain": gain,
            "value_within_limits": scaled,
            "gain_over_reported": beats,
            "agrees": bool(beats <= 1e-6),  # finds no better stroke within the limits at every time
        }
    return out


#: The block-method cross-check of each objective shape (cvxpy, :mod:`optstroke.optimise.leading.convex`).
BLOCK_CHECKS = {Shape.QUADRATIC: "block_ascent", Shape.RATIO: "block_efficiency_ascent"}


def prepare_cross_checks() -> None:
    """Import what the cross-checks need (cvxpy, which probes its solvers on import), e.g. in a child forked
    before the solve."""
    from optstroke.optimise.core.lazy_cvxpy import cvxpy

    cvxpy()


def cross_checks_beside(
    problem: Problem,
    result: OptimisationResult,
    alongside: Callable[[], None] | None = None,
    checker: Prepared | None = None,
) -> dict[str, Any]:
    """:func:`cross_checks`, in a forked child while ``alongside()`` runs here (in turn without a safe fork).

    ``checker``: a child forked earlier with :func:`prepare_cross_checks` (it has imported cvxpy during the
    solve), which then runs the cross-checks; without one a child is forked now.
    """
    if alongside is None and checker is None:
        return cross_checks(problem, result)
    from optstroke.app.parallel.forked import Forked

    job = Forked(cross_checks, problem, result) if checker is None else checker.submit(_cross_checks, problem, result)
    try:
        if alongside is not None:
            alongside()
        return job.result()
    finally:
        job.cancel()  # nothing left to stop once the result is in


def _cross_checks(problem: Problem, result: OptimisationResult) -> dict[str, Any]:
    """:func:`cross_checks` as the prepared child knows it (sent by name: pickled by reference)."""
    return cross_checks(problem, result)


def certificate_block(
    problem: Problem, settings: OptimiseSettings, result: OptimisationResult, supremum: dict[str, Any] | None = None
) -> dict[str, Any]:
    """The ``certificate`` block: a certified upper bound on the optimum and the gap to ``result.value``.

    The reported stroke's value is the lower bound; IPOPT's collocation value (feasible for the
    collocation problem) prunes the branch-and-bound. The N = 3 ``supremum`` block's value (over every K, so over
    this K too) is a bound the certificate holds from the start: when it meets the target gap, no search runs.
    Without a usable optimum nothing is certified.
    """
    from optstroke.optimise.certify.branch_and_bound import certify

    if not result.status.success or not result.value > 0:
        return {"attempted": False, "reason": f"no positive optimum to certify (status {result.status})"}
    incumbent = result.extra.get("collocation_value")
    held = {"supremum": None if supremum is None else supremum.get("value")}
    cert = certify(problem.swimmer, settings, result.value, incumbent, bounds=held)
    return {"attempted": True, **cert.to_dict()}


def solve_problem(
    problem: Problem,
    cross_check: bool = True,
    model: str | None = None,
    workers: int | None = None,
    certify: bool | None = None,
    alongside: Callable[[dict[str, Any], OptimisationResult], None] | None = None,
    checker: Prepared | None = None,
    keep: Callable[[dict[str, Any], OptimisationResult, str], None] | None = None,
) -> tuple[dict[str, Any], OptimisationResult]:
    """Optimise the problem and build the ``result.json`` dictionary.

    ``model`` overrides ``optimise.model`` (``leading``, ``friction``, ``oseen`` or ``rpy``);
    ``workers`` is the number of processes for the starts (default: 1 at leading order, the cores on a model).
    ``certify`` overrides ``optimise.certify`` (add the ``certificate`` block).
    ``alongside(data, result)`` runs while the cross-checks run in a forked child (the command line
    draws its figures there); it is called only when there are cross-checks to run.
    ``checker``: a :class:`~optstroke.app.parallel.forked.Prepared` child forked with :func:`prepare_cross_checks`
    before the solve, which runs the cross-checks (the command line's; it is stopped by its owner).
    ``keep(data, result, phase)``: called from the moment the optimum is known and at each later phase, so that a
    caller interrupted by a signal (KeyboardInterrupt, raised here at the next phase when one came) still holds it.
    """
    from dataclasses import replace

    if problem.is_tree:  # a swimmer in 3D: its twist objectives (docs/tree-optimisation.md)
        from optstroke.app.tree_solve import solve_tree_problem

        if certify:
            raise line_only.refusal("--certify")
        return solve_tree_problem(problem, cross_check, model, workers, keep)
    settings = problem.require_optimise()
    if model is not None:
        settings = replace(settings, model=model)
    if certify is not None:
        settings = replace(settings, certify=certify)
    check_certify_request(problem, settings, model, certify)
    t0 = time.perf_counter()
    # [stroke] is the first start; a [design] table co-designs the geometry (its formulation's extra["design"])
    result = optimise(problem.swimmer, settings, initial=problem.stroke, workers=workers, design=problem.design)
    shield = contextlib.ExitStack()  # from the optimum on, a signal waits until the caller holds it (keep)
    shield.enter_context(interrupt.deferred())
    design = result.extra.get("design")
    if design is not None:
        problem = replace(problem, geometry=design.swimmer)  # the optimal geometry, for the blocks below
    if result.stroke_found:  # re-check the stroke it writes, from the settings, whatever the optimiser says
        result.check = recheck_limits(problem.swimmer, settings, result)
    writable = result.feasible
    if writable:  # re-checked here, independently of the optimiser's own check, at the stroke's exact peaks
        excess = peak_excess(problem.swimmer, result.stroke, result.limits)
        result.check["peak_excess"] = excess
        writable = excess <= RECHECK_TOLERANCE
    if not writable and result.status.success:  # never report a stroke that breaks a limit as a solution
        result = replace(result, status=Status.INFEASIBLE)
    stroke = result.stroke if writable else None  # nothing that breaks a limit is written
    data: dict[str, Any] = {
        "version": __version__,
        "problem": {"path": problem.source, "title": problem.title, "as_given": problem.raw},
        "objective": settings.objective,
        "model": settings.model,
        "value": result.value,
        "status": str(result.status),
        "success": result.status.success,
        "stroke": None if stroke is None else stroke.to_dict(),
    }
    phase = interrupt.phases(keep, (data, result), shield)
    phase("the solve" if result.status == Status.INTERRUPTED else "the checks of the optimum")
    if "hint" in result.extra:
        data["hint"] = result.extra["hint"]
    for key in ("largest_reachable_velocity", "velocity_reached"):
        if key in result.extra:
            data[key] = result.extra[key]
    if "method" in result.extra:
        data["method"] = result.extra["method"]
        data["target_velocity"] = settings.target_velocity
        data["unconstrained_minimum_power"] = result.extra.get("unconstrained_minimum_power", result.value)
    if "collocation_value" in result.extra:
        # the collocation problem relaxes the limits between points: its optimum bounds the
        # K-harmonic optimum from above, while `value` (rescaled to hold on the fine grid) is feasible
        data["collocation_value"] = result.extra["collocation_value"]
    if result.phase_differences is not None:
        data["phase_differences"] = result.phase_differences
    if stroke is not None:
        square = square_loop_comparison(problem, settings, stroke)
        if square is not None:
            data["square_loop"] = square
        supremum = solve_supremum_block(problem.swimmer, settings, result.limits, stroke)  # N = 3: over every K
        if supremum is not None:
            data["supremum"] = supremum
        data.update(evaluation_block(problem.swimmer, stroke))
        if settings.model == "leading":
            notes = validity_notes(problem.swimmer, stroke, data.get("exact"))
            for note in notes:
                warnings.warn(note, IgnoredSettingWarning, stacklevel=2)
            if notes:
                data["validity_notes"] = notes
    data.update(run_blocks(problem, problem.swimmer, settings, result))
    data["value_meaning"] = objectives.named(settings.objective).meaning(False, settings.model == "leading")
    if settings.model != "leading":
        data["leading_order_comparison"] = result.extra["leading_order"]
        data["quadrature_check"] = result.extra["quadrature_check"]
        if "model_validity" in result.extra:
            data["model_validity"] = result.extra["model_validity"]
    if design is not None:
        data["design"] = design.to_dict()
    if cross_check and stroke is not None:
        phase("the cross-checks and the figures")
        checks: dict[str, Any] = {"interrupted": True}
        with interrupt.stoppable():  # a signal here must not lose the optimum found above
            beside = None if alongside is None else functools.partial(alongside, data, result)
            checks = cross_checks_beside(problem, result, beside, checker)
        data["cross_checks"] = checks
        if checks.get("interrupted") and result.status != Status.INTERRUPTED:
            data["status_before_interrupt"] = data["status"]
            result.status = Status.INTERRUPTED  # the optimum stands; its cross-check was stopped
            data.update(status=str(result.status), success=False)
    if stroke is not None:
        verdicts = disagreements(data)
        if verdicts:
            data["cross_check_disagreements"] = verdicts
            if result.status == Status.OPTIMAL:  # the optimum stands, but is not confirmed to its tolerance
                result.status = Status.OPTIMAL_INACCURATE
                data["status"] = str(result.status)
    if settings.certify:
        phase("the certificate")
        data["certificate"] = (
            certificate_block(problem, settings, result, data.get("supremum"))
            if stroke is not None
            else {"attempted": False, "reason": "no stroke meets the limits on the fine grid"}
        )
        data["certificate"].update(certificate_comparison(data["certificate"], data.get("supremum")))
    data["seconds_total"] = time.perf_counter() - t0
    return data, result


def check_certify_request(
    problem: Problem, settings: OptimiseSettings, model: str | None, certify: bool | None
) -> None:
    """Refuse a certificate the branch-and-bound cannot give, naming what the user wrote (flag or file key).

    ``model`` and ``certify`` are the command-line overrides (``--model``, ``--certify``), None when not given.
    """
    if not settings.certify:
        return
    certify_key = "--certify" if certify else "optimise.certify"
    if problem.is_tree:  # line-only first (optstroke.line_only), before what the certificate covers
        raise line_only.refusal(certify_key)
    try:
        check_certifiable(settings)
    except ProblemError as err:
        model_fix = "drop --model" if model is not None else "set optimise.model = 'leading'"
        message = err.message.replace("drop certify", f"drop {certify_key}")
        message = message.replace("set model = 'leading' or drop --certify", f"{model_fix} or --certify")
        message = message.replace("set model = 'leading'", model_fix)
        message = message.replace("set phase_only", "set optimise.phase_only")
        raise ProblemError(certify_key, message) from None
    if problem.design is not None:
        raise ProblemError(
            certify_key, f"bounds the stroke of a fixed swimmer, not a co-design; drop {certify_key} or [design]"
        )


def recheck_limits(swimmer: Swimmer, settings: OptimiseSettings, result: OptimisationResult) -> dict[str, Any]:
    """The fine-grid check of ``result.stroke``, made here from the settings rather than taken from the optimiser.

    The limits are rebuilt from ``settings`` and the stroke is sampled on ``FINE_FACTOR`` times the
    collocation grid of its K; the optimiser's own check is kept beside it, and the larger of the two
    violations counts.
    """
    limits = Limits.for_swimmer(swimmer, settings.amplitude, settings.rate, settings.power)
    points = FINE_FACTOR * settings.collocation_points_for(result.stroke.harmonics)
    own: dict[str, Any] = check_limits(swimmer, result.stroke, limits, points).to_dict()
    reported = float(result.check.get("largest_violation", 0.0))
    return {**result.check, **own, "largest_violation": max(float(own["largest_violation"]), reported)}


def disagreements(data: dict[str, Any]) -> list[str]:
    """One sentence per cross-check that disagrees beyond its tolerance: what it means and what to do.

    A non-empty list turns status ``optimal`` into ``optimal_inaccurate`` (:func:`solve_problem`).
    """
    out = []
    cc = data.get("cross_checks", {})
    for name in ("block_ascent", "block_efficiency_ascent"):
        b = cc.get(name)
        if b is not None and not b["agrees"]:
            out.append(
                f"{name.replace('_', ' ')} (cvxpy) gains {b['relative_gain']:.2g} (relative, above 1e-6) over the"
                " solver's collocation optimum: the solver stopped short of a local optimum, and a better stroke"
                " exists; re-run with more optimise.starts or a tighter optimise.tolerance"
            )
    b = cc.get("block_descent")
    if b is not None and not b["agrees"]:
        out.append(
            f"block descent (cvxpy) lowers the power by {b['relative_gain']:.2g} (relative, above 1e-6): the"
            " least-power solve stopped short; re-run with more optimise.starts or a tighter optimise.tolerance"
        )
    ratio, bound = cc.get("velocity_per_power"), cc.get("velocity_per_power_bound")
    if ratio is not None and bound is not None and ratio > bound * (1 + 1e-9):
        out.append(
            "v/p exceeds its exact eigenvalue bound: the stroke's numbers are inconsistent; please report this problem"
        )
    mc = data.get("solver", {}).get("method_check")
    if mc and mc.get("skipped") and not mc.get("kkt_point"):
        out.append(
            f"the sequential LP's optimum is not a confirmed KKT point (KKT residual {mc['kkt_residual']:.2g}) and the"
            " IPOPT polish was skipped for size: re-run with more optimise.starts, or method = 'ipopt' to compare"
        )
    if mc and "agrees" in mc and not mc["agrees"] and not mc.get("improves", False):
        residual = mc.get("kkt_residual")
        kkt = "" if residual is None else f", KKT residual {residual:.2g}"
        out.append(
            f"IPOPT from the solver's optimum ends {mc['relative_difference']:.2g} (relative, beyond 1e-6) from"
            f" it{kkt}: the reported optimum is not confirmed as a local optimum to 1e-6; re-run with more"
            " optimise.starts, or method = 'ipopt' to compare"
        )
    return out


#: Largest relative excess over a limit at the written stroke's exact peaks: the fine-grid check holds to 1e-9 at
#: its points, and strokes scaled on the fine grid alone (IPOPT paths) overshoot between them by about 1e-6.
RECHECK_TOLERANCE = 1e-5


def peak_excess(swimmer: Any, stroke: FourierStroke, limits: Any) -> float:
    """Largest relative excess of ``stroke`` over its amplitude, rate and power limits, at the exact peaks of
    ``|lt|`` and ``|d lt/d tau|`` (:func:`optstroke.optimise.core.limits.peak_values`), 0 when all hold."""
    amp, rate = peak_values(stroke)
    excess = [float(np.max(amp / np.asarray(limits.amplitude))) - 1.0]
    if limits.rate is not None:
        excess.append(float(np.max(rate / np.asarray(limits.rate))) - 1.0)
    if limits.power is not None:
        excess.append(float(power_coefficient(swimmer, stroke)) / limits.power - 1.0)
    return max(0.0, *excess)


#: A gap between neighbouring spheres below this fraction of the sum of their radii counts as near contact.
NEAR_CONTACT = 0.1


def validity_notes(swimmer: Swimmer, stroke: FourierStroke, exact_block: dict[str, Any] | None) -> list[str]:
    """Words for a leading-order optimum that eps and delta put outside a model's validity or near contact."""
    if not swimmer.has_scales or exact_block is None:
        return []
    notes = []
    invalid = [m for m, block in exact_block.items() if isinstance(block, dict) and block.get("model_valid") is False]
    scales = f"eps = {swimmer.eps:g}, delta = {swimmer.delta:g}"
    if invalid:
        notes.append(
            f"at {scales} this leading-order stroke leaves the valid region of the {', '.join(invalid)} model"
            " (smallest eigenvalue below its threshold): its finite-amplitude values there are not to be trusted;"
            " lower eps or delta, or optimise on a valid model (--model rpy)"
        )
    assert swimmer.eps is not None
    lt, _ = stroke.evaluate(sample_times(2400))
    a = swimmer.sphere_radii_in_arm_units()
    touching = (a[:-1] + a[1:])[:, None]
    gap = (swimmer.arm_array[:, None] + swimmer.eps * lt - touching) / touching
    alpha, j = np.unravel_index(int(np.argmin(gap)), gap.shape)
    if gap[alpha, j] < NEAR_CONTACT:
        notes.append(
            f"at {scales} spheres {alpha + 1} and {alpha + 2} come within {100 * gap[alpha, j]:.3g} % of the sum of"
            " their radii of touching: the leading-order theory assumes well-separated spheres; lower eps or delta,"
            " or optimise on a finite-amplitude model (--model rpy)"
        )
    return notes


def square_loop_comparison(
    problem: Problem, settings: OptimiseSettings, stroke: FourierStroke
) -> dict[str, float] | None:
    """For N = 3 under amplitude A and rate 4A/pi: the correlation against the square loop's 2 A^2/pi.

    The square loop run once at uniform speed is feasible under exactly these limits, and its
    correlation ``<lt_1 d lt_2/d tau> = 2 A^2/pi`` is the limit of the optimum as K grows (physics
    notes, "Pitfall: amplitude bounds alone"). None for any other problem.
    """
    amp, rate = settings.amplitude, settings.rate
    objective = objectives.named(settings.objective)
    velocity = objective.shape is Shape.QUADRATIC and objective.on_line  # v itself, W_12 <lt_1 dlt_2> for N = 3
    if problem.swimmer.n_spheres != 3 or not velocity or rate is None or settings.power is not None:
        return None
    a = float(amp[0])
    if not (np.allclose(amp, a, rtol=1e-9) and np.allclose(rate, 4 * a / np.pi, rtol=1e-6)):
        return None
    corr = float(correlation_matrix(stroke)[0, 1])
    square = 2 * a**2 / np.pi
    return {"correlation": corr, "square_loop_correlation": square, "ratio": corr / square}


__all__ = [
    "NEAR_CONTACT",
    "RECHECK_TOLERANCE",
    "DrawnFigures",
    "certificate_block",
    "check_certify_request",
    "collocation_lines",
    "contact_is_active",
    "cross_checks",
    "cross_checks_beside",
    "design_title",
    "disagreements",
    "draw_figures",
    "format_solution",
    "peak_excess",
    "prepare_cross_checks",
    "prepare_figures",
    "recheck_limits",
    "solve_problem",
    "square_loop_comparison",
    "validity_notes",
    "write_solution",
]
