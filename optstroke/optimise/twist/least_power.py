"""Least power for a prescribed mean twist (``objective = "power"`` with ``target_twist``): six quadratic equalities.

IPOPT minimises ``p = x^T Q_p x`` subject to ``B^T t(x) = B^T target`` (``B`` an orthonormal basis of the reachable
span, so the equalities are independent) and the collocation limits, from the eigen-bound stroke and random starts;
the limits are then made to hold on the fine grid by tightening and re-solving warm.
"""

from __future__ import annotations

import time

import numpy as np

from optstroke.optimise.core.limits import Limits, check_limits, linear_constraints
from optstroke.optimise.core.multistart import casadi_sparse, ipopt_options, run_ipopt, run_starts
from optstroke.optimise.core.result import FINE_FACTOR, OptimisationResult, StartRecord
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.core.status import Status
from optstroke.optimise.twist.reach import (
    Reach,
    correlation_start,
    eigen_power_bound,
    one_harmonic_is_degenerate,
    one_harmonic_least_power,
    require_one_harmonic_reach,
    require_reachable,
    twist_coefficient,
    twist_forms,
)
from optstroke.physics.forms import StrokeForms
from optstroke.physics.line.leading_order import from_vector, power_form, to_vector
from optstroke.physics.stroke import FourierStroke

#: Relative residual of the twist equalities below which a point reaches the target.
TWIST_TOLERANCE = 1e-7


def twist_residual(forms: StrokeForms, x: np.ndarray, target: np.ndarray) -> float:
    """``|t(x) - target| / |target|``."""
    t = twist_coefficient(forms, from_vector(x, forms.n_arms))
    return float(np.linalg.norm(t - target)) / max(float(np.linalg.norm(target)), 1e-300)


def optimise_twist_power(
    forms: StrokeForms, settings: OptimiseSettings, target: np.ndarray, initial: FourierStroke | None = None
) -> OptimisationResult:
    """Least-power stroke whose twist coefficient equals ``target`` (6,), under the amplitude and rate limits.

    Refuses (:class:`~optstroke.errors.ProblemError`) a target outside the span of reachable twists. The value
    is the power coefficient ``p``; ``extra`` holds the eigen lower bound, the reach and the twist reached.
    """
    target = np.asarray(target, float)
    size = float(np.linalg.norm(target))
    if np.isfinite(size) and size > 0.0 and size != 1.0:
        return _in_units_of_the_target(forms, settings, target, size, initial)
    reach = require_reachable(forms, target)
    if settings.harmonics == 1:
        require_one_harmonic_reach(forms, target, reach)
    bound = eigen_power_bound(forms, target)
    k, m = settings.harmonics, forms.n_arms
    limits = Limits.for_swimmer(forms, settings.amplitude, settings.rate, None)
    points = settings.collocation_points_for(k)
    fine = FINE_FACTOR * points
    qp = power_form(forms, k)
    method = "ipopt: minimise p subject to the twist equalities and the limits"
    best_x: np.ndarray | None
    if one_harmonic_is_degenerate(forms, k):
        x_closed = one_harmonic_least_power(forms, target)
        value = float(x_closed @ qp @ x_closed)
        records = [StartRecord(k, 0, "closed form", Status.OPTIMAL, "closed form", value, 0, 0.0)]
        best_x, status, seconds, build, iterations = x_closed, Status.OPTIMAL, 0.0, 0.0, 0
        method = "closed form: least power over the SL(2) orbit of the unique rank-2 correlation (no limit imposed)"
    else:
        best_x, status, records, seconds, build, iterations = _ipopt_twist_power(
            forms, settings, target, reach, bound.stroke, bound.power, limits, initial
        )
    found = best_x is not None and twist_residual(forms, best_x, target) <= TWIST_TOLERANCE
    if best_x is not None and found:
        found = check_limits(forms, from_vector(best_x, m), limits, fine).largest_violation <= 1e-9
    if not found:  # IPOPT's infeasible stays infeasible; a point off the target or the fine grid is not converged
        status = Status.NOT_CONVERGED if status.success else status
    x_out = best_x if (found and best_x is not None) else np.zeros(qp.shape[0])
    stroke = from_vector(x_out, m)
    value = float(x_out @ qp @ x_out) if found else float("nan")
    check = {**check_limits(forms, stroke, limits, fine).to_dict(), "collocation_points": points}
    result = OptimisationResult(
        "power",
        value,
        status,
        stroke,
        limits,
        records,
        [{"harmonics": k, "value": value if found else None, "status": str(status)}],
        check,
        seconds,
        build,
        iterations,
        stroke_found=bool(found),
    )
    result.extra["method"] = method
    result.extra["target_twist"] = target.tolist()
    result.extra["twist_reached"] = twist_coefficient(forms, stroke).tolist()
    result.extra["eigen_power_bound"] = bound.power
    result.extra["eigen_bound_direction"] = bound.direction.tolist()
    result.extra["reach"] = reach.to_dict()
    if found:
        result.extra["power_over_bound"] = value / bound.power if bound.power > 0 else None
    else:
        result.extra["hint"] = (
            (
                "the least-power one-harmonic stroke (closed form) breaks the limits; set harmonics >= 2 so that IPOPT"
                " imposes them, or relax optimise.amplitude or optimise.rate"
            )
            if records and records[0].kind == "closed form"
            else (
                f"no stroke within the limits at K = {k} reached optimise.target_twist; lower the target, relax"
                " optimise.amplitude or optimise.rate, or raise harmonics (one harmonic gives a rank-2 correlation"
                " matrix, which cannot reach every twist of a swimmer with four or more arms)"
            )
        )
    return result


def _in_units_of_the_target(
    forms: StrokeForms, settings: OptimiseSettings, target: np.ndarray, size: float, initial: FourierStroke | None
) -> OptimisationResult:
    """The least power for ``target`` solved for the unit target ``target / size`` and scaled back exactly.

    ``t`` and ``p`` are quadratic forms, so the stroke ``x`` reaches ``target`` within limits ``A`` when
    ``x / sqrt(size)`` reaches the unit target within ``A / sqrt(size)`` and ``eps sqrt(size)`` (the no-contact bound
    holds ``eps lt``); its power is ``size`` times the unit problem's. Every equality and acceptance test then works
    on the unit target, whatever the target's size.
    """
    from dataclasses import replace

    s = float(np.sqrt(size))
    unit_settings = replace(
        settings,
        amplitude=tuple(a / s for a in settings.amplitude),
        rate=None if settings.rate is None else tuple(r / s for r in settings.rate),
        target_twist=tuple(float(x) for x in target / size),
    )
    # eps times s: the no-contact bound holds eps lt, which the unit problem's stroke lt / s must keep unchanged
    unit_forms = forms if forms.eps is None else replace(forms, eps=forms.eps * s)
    unit = optimise_twist_power(
        unit_forms, unit_settings, target / size, None if initial is None else initial.scaled(1 / s)
    )
    limits = Limits.for_swimmer(forms, settings.amplitude, settings.rate, None)
    stroke = unit.stroke.scaled(s)
    points = int(unit.check.get("collocation_points", settings.collocation_points_for(settings.harmonics)))
    check = {**check_limits(forms, stroke, limits, FINE_FACTOR * points).to_dict(), "collocation_points": points}
    records = [replace(r, value=r.value * size) for r in unit.starts]
    ladder = [{**rung, "value": None if rung.get("value") is None else rung["value"] * size} for rung in unit.ladder]
    result = replace(
        unit, value=unit.value * size, stroke=stroke, limits=limits, starts=records, ladder=ladder, check=check
    )
    result.extra = dict(unit.extra)
    result.extra["target_twist"] = target.tolist()
    result.extra["twist_reached"] = twist_coefficient(forms, stroke).tolist()
    result.extra["eigen_power_bound"] = unit.extra["eigen_power_bound"] * size
    result.extra["solved_for_unit_target"] = {"target_norm": size, "stroke_scale": s}
    return result


def _ipopt_twist_power(
    forms: StrokeForms,
    settings: OptimiseSettings,
    target: np.ndarray,
    reach: Reach,
    eigen_stroke: np.ndarray,
    eigen_power: float,
    limits: Limits,
    initial: FourierStroke | None,
) -> tuple[np.ndarray | None, Status, list[StartRecord], float, float, int]:
    """IPOPT multistart, then tightening until the fine grid holds: point, status, records, seconds, build, its."""
    import casadi as ca

    k, m = settings.harmonics, forms.n_arms
    points = settings.collocation_points_for(k)
    fine = FINE_FACTOR * points
    t0 = time.perf_counter()
    q, qp = twist_forms(forms, k), power_form(forms, k)
    basis = reach.basis  # (6, r)
    qb = np.einsum("jr,jab->rab", basis, q)
    level = basis.T @ target
    a, lbg, ubg = linear_constraints(limits, k, points)
    x = ca.MX.sym("x", qp.shape[0])
    eqs = [ca.bilin(casadi_sparse(qb[r]), x, x) for r in range(reach.rank)]
    g = ca.vertcat(ca.mtimes(casadi_sparse(a), x), *eqs)
    # p in units of its eigen lower bound, so that IPOPT's objective is of order 1 whatever the swimmer
    f = ca.bilin(ca.sparsify(ca.DM(qp / eigen_power if eigen_power > 0 else qp)), x, x)
    solver = ca.nlpsol("twist_power", "ipopt", {"x": x, "f": f, "g": g}, ipopt_options(settings, False))
    build = time.perf_counter() - t0

    def bounds(shrink: float) -> dict[str, np.ndarray]:
        return {"lbg": np.concatenate([lbg * shrink, level]), "ubg": np.concatenate([ubg * shrink, level])}

    rng = np.random.default_rng(settings.seed)
    eigen = to_vector(from_vector(eigen_stroke, m).with_harmonics(k))
    starts: list[tuple[str, np.ndarray]] = [
        ("least-norm correlation, one rank-2 piece per harmonic", correlation_start(forms, target, k)),
        ("eigen-bound stroke", eigen),
    ]
    if initial is not None:
        starts.insert(0, ("initial", to_vector(initial.with_harmonics(k))))
    for _ in range(max(0, settings.starts - 2)):  # random strokes of about the eigen stroke's power
        xr = rng.normal(size=qp.shape[0])
        starts.append(("random", xr * np.sqrt(max(eigen_power, 1e-12) / float(xr @ qp @ xr))))

    def assess(kind: str, x0: np.ndarray, xs: np.ndarray) -> tuple[np.ndarray, float, float | None, float]:
        return xs, float(xs @ qp @ xs), None, 1.0

    def usable(status: Status) -> bool:
        return status.success

    run = run_starts(starts, lambda x0: run_ipopt(solver, x0, bounds(1.0)), assess, k, sense=-1.0, usable=usable)
    records, seconds, iterations = run.records, run.seconds, run.iterations
    best_x, status = run.best_x, run.status
    shrink = 1.0
    for _ in range(6):  # the limits hold on the collocation points; tighten by the overshoot between them
        if best_x is None or not status.success:
            break
        over = check_limits(forms, from_vector(best_x, m), limits, fine).largest_violation
        if over <= 1e-9:
            break
        shrink /= 1.0 + 1.2 * over
        xs, st, ret, iters, secs = run_ipopt(solver, best_x, bounds(shrink))
        seconds, iterations = seconds + secs, iterations + iters
        records.append(
            StartRecord(k, len(records), f"tightened x{shrink:.6f}", st, ret, float(xs @ qp @ xs), iters, secs)
        )
        if not st.success:
            status = st
            break
        best_x = xs
    return best_x, status, records, seconds, build, iterations
