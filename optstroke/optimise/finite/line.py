"""Optimisation of a line on a finite-amplitude model (``solve --model MODEL``, any model of the registry).

The mean velocity and power are quadratures over ``samples`` equally spaced times of one
period; at each time the rigid velocity follows from force balance (translation
invariance), exactly as in :mod:`optstroke.physics.line.exact`. CasADi builds the per-time map once in
SX and maps it over the samples; IPOPT starts from the leading-order optimum (and from
random points), under the same amplitude, rate and no-contact limits.

The reported value is the model's coefficient, ``V / (eps^2 delta)`` for the velocity and
``E / (eps^2 delta^2)`` for the efficiency, so that it compares directly with ``v`` and ``e``.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from optstroke import interrupt
from optstroke.errors import ProblemError
from optstroke.optimise.core import objectives
from optstroke.optimise.core.limits import Limits, check_limits, continuous_scale, linear_constraints
from optstroke.optimise.core.multistart import (
    StartsOutcome,
    announce_best,
    available_cores,
    casadi_sparse,
    ipopt_options,
    run_ipopt,
    run_starts,
    scaled_assess,
)
from optstroke.optimise.core.result import FINE_FACTOR, OptimisationResult, orient_forward
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.core.status import Status, best
from optstroke.optimise.finite.force_balance import model_sample_function
from optstroke.optimise.finite.validity import (
    constrained,
    require_valid_at_rest,
    valid_assess,
    valid_scale,
    validity_pivots,
    validity_record,
)
from optstroke.optimise.leading.fourier import (
    POLISH_GAIN,
    WARM_OPTIONS,
    optimise_fourier,
    random_start,
    scale_into,
)
from optstroke.optimise.leading.slp import SequentialLP
from optstroke.physics.fourier_basis import grid_arm_basis, sample_times
from optstroke.physics.line.exact import exact
from optstroke.physics.line.leading_order import from_vector, to_vector
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke


def _sample_function(swimmer: Swimmer, model: str) -> Any:
    """CasADi function (lt, dlt) -> (x1t, power) at one time, for arm oscillations of shape (N-1,).

    The force balance of :func:`optstroke.optimise.finite.force_balance.model_sample_function`, with this
    swimmer's radii and mean arms put in for the geometry symbols.
    """
    import casadi as ca

    n = swimmer.n_spheres
    eps, delta = swimmer.eps, swimmer.delta
    assert eps is not None and delta is not None
    lt = ca.SX.sym("lt", n - 1)
    dlt = ca.SX.sym("dlt", n - 1)
    geometry = model_sample_function(n, eps, delta, model)
    x1t, power = geometry(lt, dlt, ca.DM(swimmer.radius_array), ca.DM(swimmer.arm_array))
    return ca.Function("sample", [lt, dlt], [x1t, power])


class ExactNLP:
    """Velocity or efficiency of a finite-amplitude model over Fourier coefficients, built once."""

    def __init__(self, swimmer: Swimmer, settings: OptimiseSettings, limits: Limits, validity: bool = False) -> None:
        import casadi as ca

        t0 = time.perf_counter()
        self.swimmer, self.settings, self.limits = swimmer, settings, limits
        k = settings.harmonics
        na = swimmer.n_arms
        self.points = settings.collocation_points_for(k)
        m = settings.samples
        e, d = grid_arm_basis(k, m)  # (M, 2K)
        x = ca.MX.sym("x", 2 * na * k)
        coeffs = ca.reshape(x, 2 * k, na)  # column alpha = arm alpha
        lt = ca.mtimes(ca.DM(e), coeffs).T  # (N-1, M)
        dlt = ca.mtimes(ca.DM(d), coeffs).T
        fmap = _sample_function(swimmer, settings.model).map(m)
        x1t, power = fmap(lt, dlt)
        eps, delta = swimmer.eps, swimmer.delta
        assert eps is not None and delta is not None
        p_mean = ca.sum2(power) / m
        registered = objectives.named(settings.objective)
        objective = registered.model_value(ca.sum2(x1t) / m, p_mean, swimmer.rho, eps, delta)
        f = -objective if registered.sense > 0 else objective
        self.objective_function = ca.Function("objective", [x], [objective])
        self.gradient_function = ca.Function("gradient", [x], [ca.gradient(objective, x)])
        a, self.lbg, self.ubg = linear_constraints(limits, k, self.points)
        g = [ca.mtimes(casadi_sparse(a), x)]
        if limits.power is not None:
            g.append(p_mean / eps**2)
            self.lbg = np.append(self.lbg, -np.inf)
            self.ubg = np.append(self.ubg, limits.power)
        if validity and constrained(settings.model):  # the model's matrix stays valid at every sample
            pivots = ca.reshape(validity_pivots(swimmer, settings.model).map(m)(lt), -1, 1)
            g.append(pivots)
            self.lbg = np.append(self.lbg, np.zeros(pivots.numel()))
            self.ubg = np.append(self.ubg, np.full(pivots.numel(), np.inf))
        opts = ipopt_options(settings, False)
        self.solver = ca.nlpsol("exact", "ipopt", {"x": x, "f": f, "g": ca.vertcat(*g)}, opts)
        self.warm_solver = ca.nlpsol(
            "exact_warm", "ipopt", {"x": x, "f": f, "g": ca.vertcat(*g)}, {**opts, **WARM_OPTIONS}
        )
        self.build_seconds = time.perf_counter() - t0

    def value(self, xvec: np.ndarray, samples: int = 1024) -> float:
        """The model coefficient of a coefficient vector (numpy quadrature of the physics layer)."""
        stroke = from_vector(xvec, self.swimmer.n_arms)
        return model_coefficient(self.swimmer, stroke, self.settings.model, self.settings.objective, samples)

    def solve(self, x0: np.ndarray) -> tuple[np.ndarray, Status, str, int, float]:
        """One IPOPT solve from ``x0``."""
        return run_ipopt(self.solver, x0, {"lbg": self.lbg, "ubg": self.ubg})

    def polish(self, x0: np.ndarray, lam_g: np.ndarray) -> tuple[np.ndarray, Status, str, int, float]:
        """One warm IPOPT solve from a KKT point ``x0`` and its constraint multipliers ``lam_g``."""
        return run_ipopt(self.warm_solver, x0, {"lbg": self.lbg, "ubg": self.ubg, "lam_g0": lam_g})

    def value_at_samples(self, x: np.ndarray) -> float:
        """The objective on the ``samples``-point quadrature (CasADi): what the sequential LP ascends."""
        return float(self.objective_function(x))

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """Gradient of :meth:`value_at_samples` (CasADi's exact derivative of the quadrature)."""
        return np.asarray(self.gradient_function(x), float).ravel()


class ModelObjective:
    """The finite-amplitude objective on the quadrature, as the sequential LP's :class:`Objective`."""

    def __init__(self, nlp: ExactNLP) -> None:
        self.nlp = nlp

    def value(self, x: np.ndarray) -> float:
        """Model coefficient on the ``samples``-point quadrature."""
        return self.nlp.value_at_samples(x)

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """Its exact gradient."""
        return self.nlp.gradient(x)


def model_coefficient(
    swimmer: Swimmer, stroke: FourierStroke, model: str, objective: str, samples: int = 1024
) -> float:
    """The objective of a stroke on a finite-amplitude model, e.g. ``V / (eps^2 delta)`` or ``E / (eps^2 delta^2)``
    (:meth:`optstroke.optimise.core.objectives.Objective.model_value`)."""
    eps, delta = swimmer.eps, swimmer.delta
    assert eps is not None and delta is not None
    r = exact(swimmer, stroke, model, samples)
    return float(objectives.named(objective).model_value(r.velocity, r.power, swimmer.rho, eps, delta))


def _valid_region_pass(
    swimmer: Swimmer,
    settings: OptimiseSettings,
    limits: Limits,
    starts: list[tuple[str, np.ndarray]],
    assess: Any,
    raw: np.ndarray,
    best_x: np.ndarray,
) -> StartsOutcome | None:
    """IPOPT with the validity constraints, when the sequential LP's optimum left the model's valid range.

    The sequential LP sees only the linear limits, and its points are scaled back into the valid range
    by the assessor; when that scaling was needed, the best valid stroke may lie elsewhere on the edge
    of the range, which IPOPT finds with the pivots of :func:`~optstroke.optimise.finite.validity.validity_pivots`
    as constraints (from the scaled optimum and the same starts). None when the optimum was valid.
    """
    if not constrained(settings.model) or valid_scale(swimmer, from_vector(raw, swimmer.n_arms), settings.model) >= 1:
        return None
    valid_nlp = ExactNLP(swimmer, settings, limits, validity=True)
    out = run_starts(
        [("optimum scaled into the valid range", best_x), *starts], valid_nlp.solve, assess, settings.harmonics
    )
    out.seconds += valid_nlp.build_seconds
    return out


def optimise_exact(
    swimmer: Swimmer,
    settings: OptimiseSettings,
    initial: FourierStroke | None = None,
    workers: int | None = None,
) -> OptimisationResult:
    """Best stroke on a finite-amplitude model, started from the leading-order optimum (and ``initial``).

    ``workers`` processes run the starts (default: the available cores); the result does not depend on it.
    """
    if not swimmer.has_scales:
        raise ProblemError("swimmer.eps", f"model {settings.model!r} needs swimmer.eps and swimmer.delta")
    if settings.phase_only:
        raise ProblemError("optimise.phase_only", "finite-amplitude models optimise Fourier strokes; set it to false")
    require_valid_at_rest(swimmer, settings.model)
    leading_settings = replace(settings, model="leading")
    leading = optimise_fourier(swimmer, leading_settings, initial=initial, workers=workers)
    limits = leading.limits
    nlp = ExactNLP(swimmer, settings, limits)
    rng = np.random.default_rng(settings.seed + 1)
    # the leading-order optimum, scaled into the model's range of validity if it leaves it
    leading_x = to_vector(leading.stroke) * valid_scale(swimmer, leading.stroke, settings.model)
    starts: list[tuple[str, np.ndarray]] = [("leading-order optimum", leading_x)]
    k = settings.harmonics
    if initial is not None:
        starts.insert(0, ("initial", to_vector(initial.with_harmonics(k))))
    for _ in range(max(0, settings.starts - 1)):
        starts.append(("random", random_start(swimmer, limits, k, nlp.points, rng)))
    if leading.status == Status.INTERRUPTED:  # stopped while finding the start: report it as it is
        starts = []

    # sequential LP on the model's quadrature (exact CasADi gradients), then IPOPT polishes the best
    slp = SequentialLP(swimmer, limits, k, nlp.points, min(settings.max_iter, 60), None, ModelObjective(nlp))
    workers = available_cores() if workers is None else max(1, workers)
    # every point is scaled into the limits on the fine grid, then into the model's range of validity
    assess = valid_assess(swimmer, settings.model, scaled_assess(swimmer, limits, nlp.points, nlp.value), nlp.value)
    run = run_starts(starts, slp.solve, assess, k, agree=settings.agree, workers=workers)
    records, seconds, iterations = run.records, run.seconds, run.iterations
    status = run.status
    best_x, best_value = leading_x, nlp.value(leading_x)
    method, method_check = "slp", None
    if run.best_x is not None and run.best_raw is not None and run.best_value > best_value:
        best_x, best_value = run.best_x, run.best_value
    with interrupt.stoppable():  # a signal during the polish keeps the best point so far
        if run.best_raw is not None and not interrupt.requested() and status != Status.INTERRUPTED:
            t0 = time.perf_counter()
            confirm = slp.ascend(run.best_raw)
            lam, residual = slp.multipliers(confirm.x)
            converged = confirm.status == Status.OPTIMAL
            x_raw, ip_status, ret, iters, secs = nlp.polish(confirm.x, lam) if converged else nlp.solve(confirm.x)
            x_ip, ip_value, _, _ = assess("polish", confirm.x, x_raw)
            difference = (nlp.value_at_samples(x_raw) - confirm.value) / max(abs(confirm.value), 1e-300)
            method_check = {
                "method": "ipopt (casadi), from the sequential-LP optimum"
                + (" and its multipliers" if converged else ""),
                "value": ip_value,
                "sequential_lp_value": best_value,
                "collocation_value": nlp.value_at_samples(x_raw),
                "sequential_lp_collocation_value": confirm.value,
                "relative_difference": difference,
                "agrees": bool(abs(difference) <= 1e-6),
                "improves": bool(ip_status.success and ip_value > best_value * (1 + POLISH_GAIN)),
                "kkt_residual": residual,
                "status": str(ip_status),
                "return_status": ret,
                "iterations": iters,
                "seconds": secs,
            }
            seconds += time.perf_counter() - t0
            iterations += iters + confirm.lps
            if ip_status.success and not status.success:
                status = ip_status  # IPOPT finished an ascent that stopped on a face
            if method_check["improves"]:
                best_x, best_value, method = x_ip, ip_value, "slp+ipopt"
            start = x_raw if method == "slp+ipopt" else confirm.x
            if not interrupt.requested():
                # IPOPT from the leading-order optimum, as before the sequential LP: its interior path can
                # reach a better optimum on a strongly nonlinear model (friction at eps = delta >= 0.2)
                x0 = to_vector(leading.stroke)
                ref_raw, ref_status, ref_ret, ref_iters, ref_secs = nlp.solve(x0)
                x_ref, ref_value, _, _ = assess("leading-order optimum", x0, ref_raw)
                seconds += ref_secs
                iterations += ref_iters
                method_check["ipopt_from_leading_order"] = {
                    "value": ref_value,
                    "status": str(ref_status),
                    "return_status": ref_ret,
                    "iterations": ref_iters,
                    "seconds": ref_secs,
                }
                if ref_status.success and ref_value > best_value:
                    best_x, best_value, method, start = x_ref, ref_value, "ipopt", ref_raw
            if not interrupt.requested():
                refined = slp.refine(start, scale_into(swimmer, limits, nlp.points))
                seconds += refined.seconds
                iterations += refined.lps
                refined_x = refined.x * valid_scale(swimmer, from_vector(refined.x, swimmer.n_arms), settings.model)
                refined_value = nlp.value(refined_x)
                if refined_value > best_value:
                    best_x, best_value, method = refined_x, refined_value, "slp"
        if run.best_raw is not None and not interrupt.requested() and status != Status.INTERRUPTED:
            valid_pass = _valid_region_pass(swimmer, settings, limits, starts, assess, run.best_raw, best_x)
            if valid_pass is not None:
                records += valid_pass.records
                seconds += valid_pass.seconds
                iterations += valid_pass.iterations
                if valid_pass.best_x is not None and valid_pass.best_value > best_value:
                    best_x, best_value, method = valid_pass.best_x, valid_pass.best_value, "ipopt"
    if starts:
        announce_best(k, len(starts), best_value)  # after the polish and the refinement
    statuses = [Status.INTERRUPTED] if leading.status == Status.INTERRUPTED or interrupt.requested() else [status]
    stroke = orient_forward(from_vector(best_x, swimmer.n_arms), swimmer)
    eps, delta = swimmer.eps, swimmer.delta
    assert eps is not None and delta is not None
    on_model = exact(swimmer, stroke, settings.model, 1024)  # run backwards if the objective is better so
    v_model, p_model = np.float64(on_model.velocity) / (eps**2 * delta), np.float64(on_model.power) / eps**2
    if objectives.named(settings.objective).better_reversed(float(v_model), float(p_model), swimmer.rho):
        stroke = FourierStroke(stroke.cos, -stroke.sin)
    scale = continuous_scale(stroke, limits)  # the limits hold at every time, not only on the check grid
    if scale < 1.0:
        stroke = stroke.scaled(scale)
        best_value = nlp.value(to_vector(stroke))
    check = check_limits(swimmer, stroke, limits, FINE_FACTOR * nlp.points).to_dict()
    check["collocation_points"] = nlp.points
    result = OptimisationResult(
        settings.objective,
        float(best_value),
        best(statuses),
        stroke,
        limits,
        records,
        [{"harmonics": k, "value": float(best_value), "status": str(best(statuses))}],
        check,
        seconds,
        nlp.build_seconds,
        iterations,
        method=method,
        method_check=method_check,
    )
    result.ladder[0].update({"starts": len(run.records), "distinct_optima": run.distinct_optima})
    result.ladder[0]["stopped_early"] = run.stopped_early
    leading_on_model = nlp.value(to_vector(leading.stroke))
    leading_validity = validity_record(swimmer, leading.stroke, settings.model)
    result.extra["model_validity"] = validity_record(swimmer, stroke, settings.model)
    result.extra["quadrature_check"] = {
        "samples": settings.samples,
        "value_at_samples": nlp.value(to_vector(stroke), settings.samples),
        "value_at_1024": nlp.value(to_vector(stroke), 1024),
    }
    result.extra["leading_order_stroke"] = leading.stroke
    result.extra["leading_order"] = {
        "value": leading.value,
        "value_on_model": leading_on_model,
        "valid_on_model": leading_validity["model_valid"],
        "smallest_eigenvalue_on_model": leading_validity["smallest_eigenvalue"],
        "gain_on_model": best_value / leading_on_model - 1 if leading_on_model else None,
        "stroke_distance": stroke_distance(stroke, leading.stroke),
        "seconds": leading.seconds,
    }
    return result


def stroke_distance(a: FourierStroke, b: FourierStroke, points: int = 256) -> float:
    """RMS difference of two strokes over a period, minimised over time shifts, relative to the RMS of ``b``.

    A time shift describes the same loop, so it is not counted as a change of stroke.
    """
    tau = sample_times(points)
    la, _ = a.evaluate(tau)
    lb, _ = b.evaluate(tau)
    shifts = (np.arange(points)[:, None] + np.arange(points)[None, :]) % points  # [shift, time]
    diff = la[:, shifts] - lb[:, None, :]  # (N-1, shift, time)
    return float(np.sqrt(np.min(np.mean(diff**2, axis=(0, 2))) / np.mean(lb**2)))
