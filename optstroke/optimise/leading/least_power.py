"""Least power for a target velocity (``objective = "power"``).

Exact by the generalised eigenvector when no limit is active (``p = v / lambda_max``); otherwise the
interior-point method of :mod:`optstroke.optimise.leading.interior_point` (or IPOPT, ``method = "ipopt"``)
minimises ``p`` subject to ``v >= target`` and tightened collocation limits.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from optstroke.optimise.core.limits import Limits, check_limits, continuous_scale, feasible_scale, linear_constraints
from optstroke.optimise.core.multistart import casadi_sparse, ipopt_options, run_ipopt, run_starts
from optstroke.optimise.core.result import FINE_FACTOR, OptimisationResult, StartRecord, orient_forward
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.core.status import Status
from optstroke.optimise.leading.eigen import min_power_stroke
from optstroke.optimise.leading.fourier import optimise_fourier
from optstroke.optimise.leading.interior_point import MAX_ITERATIONS, EfficiencyIPM, apply
from optstroke.physics.forms import Forms
from optstroke.physics.line.leading_order import from_vector, power_form, to_vector, velocity_coefficient, velocity_form
from optstroke.physics.stroke import FourierStroke


def largest_reachable_velocity(
    swimmer: Forms, settings: OptimiseSettings, initial: FourierStroke | None = None, workers: int | None = None
) -> tuple[float, np.ndarray, float]:
    """The velocity optimum under the same limits: ``solve``'s own answer to ``objective = "velocity"``.

    The same solver, settings, seed and starts as ``solve`` (warm from ``initial``, the problem's
    ``[stroke] from``), so every target at or below what ``solve`` reports is reached. Returns the
    velocity coefficient, its coefficient vector and the solver seconds: any target up to it is reached
    by that stroke scaled by ``sqrt(target / v_max)``, which keeps every limit at every time.
    """
    velocity = replace(settings, objective="velocity", target_velocity=None, power=None)
    # at a fixed K the velocity is bounded under amplitude limits alone: no well-posedness check here
    fast = optimise_fourier(swimmer, velocity, initial=initial, workers=workers, check_posed=False)
    if not fast.stroke_found or not np.isfinite(fast.value):
        return 0.0, np.zeros(2 * swimmer.n_arms * settings.harmonics), fast.seconds + fast.build_seconds
    stroke = fast.stroke.with_harmonics(settings.harmonics)
    return float(velocity_coefficient(swimmer, stroke)), to_vector(stroke), fast.seconds + fast.build_seconds


def out_of_reach_hint(target: float, harmonics: int, v_max: float) -> str:
    """The words for a target velocity above the velocity optimum ``v_max``."""
    return (
        f"optimise.target_velocity = {target:g} is out of reach: the largest velocity coefficient under these"
        f" limits at K = {harmonics} is {v_max:.6g}; lower target_velocity below it, or relax optimise.amplitude"
        " or optimise.rate"
    )


class PowerNLP:
    """The least-power NLP ``min p s.t. v >= target`` and the collocation limits of one swimmer, limits and K.

    The target is a bound of the last row, not part of the expression, so one build serves every target
    (a frontier builds it once instead of at every point).
    """

    def __init__(self, swimmer: Forms, settings: OptimiseSettings, limits: Limits) -> None:
        import casadi as ca

        t0 = time.perf_counter()
        k, points = settings.harmonics, settings.collocation_points_for(settings.harmonics)
        self.key = (k, points, repr(limits.to_dict()))
        self.qv, self.qp = velocity_form(swimmer, k), power_form(swimmer, k)
        a, self.lbg, self.ubg = linear_constraints(limits, k, points)
        x = ca.MX.sym("x", self.qv.shape[0])
        g = ca.vertcat(ca.mtimes(casadi_sparse(a), x), ca.bilin(casadi_sparse(self.qv), x, x))
        f = ca.bilin(casadi_sparse(self.qp), x, x)
        self.solver = ca.nlpsol("power", "ipopt", {"x": x, "f": f, "g": g}, ipopt_options(settings, False))
        self.build_seconds = time.perf_counter() - t0


class PowerIPM(EfficiencyIPM):
    """``min p`` subject to ``v >= level`` and the collocation rows: the interior-point method of the efficiency.

    ``p`` is a convex quadratic and ``sigma = v - level`` the one nonlinear row; a start is scaled to
    ``v = level (1 + 1e-6)`` and must then lie strictly inside every row (else it is infeasible for this
    method and reported so).
    """

    def __init__(
        self, swimmer: Forms, limits: Limits, harmonics: int, points: int, level: float, max_iterations: int
    ) -> None:
        super().__init__(swimmer, limits, harmonics, points, max_iterations)
        self.level = level

    def objective(self, x: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """``p``, its gradient and Hessian."""
        gp = 2.0 * (self.qpd @ x)
        return 0.5 * float(x @ gp), gp, 2.0 * self.qpd

    def objective_value(self, x: np.ndarray) -> float:
        """``p``."""
        return float(x @ (self.qp @ x))

    def objective_scale(self, x: np.ndarray) -> float:
        """``p`` at the start."""
        return max(self.objective_value(x), 1e-300)

    def constraint(self, x: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """``sigma = v - level > 0``, its gradient and Hessian."""
        gv = 2.0 * (self.qd @ x)
        return 0.5 * float(x @ gv) - self.level, gv, 2.0 * self.qd

    def correct(self, trial: np.ndarray, sigma: float) -> np.ndarray:
        """The trial point scaled so that ``v - level`` is the Newton step's linear prediction ``sigma``.

        ``v`` is quadratic, so a step along the constraint loses ``v`` at second order; ``v`` and ``p`` are
        homogeneous of degree 2, so the scaling restores it exactly at a cost of the same order.
        """
        v = float(trial @ (self.q @ trial))
        return trial * np.sqrt((self.level + sigma) / v) if v > 0 else trial

    def prepare(self, x0: np.ndarray) -> np.ndarray | None:
        """``x0`` scaled to ``v`` 1 % above the level, or half way to the rows if they come first (None: no room)."""
        x0 = np.asarray(x0, float)
        v = float(x0 @ (self.q @ x0))
        if not v > 0:
            return None
        lhs = apply(self.g3, x0.reshape(self.n_arms, self.width))
        positive = lhs > 0
        largest = float(np.min(self.h3[positive] / lhs[positive])) if np.any(positive) else np.inf
        v_cap = v * largest**2 * (1 - 1e-6)  # the most v that x0's direction reaches within the rows
        if not v_cap > self.level:
            return None
        goal = min(1.01 * self.level, 0.5 * (self.level + v_cap))
        return x0 * np.sqrt(goal / v)


#: Weights of a start in its mix with the fastest stroke, tried in turn until the mix reaches the target.
MIX_WEIGHTS = (1.0, 63 / 64, 15 / 16, 3 / 4, 1 / 2, 1 / 4, 1 / 8, 1 / 16, 1 / 32, 1 / 64)


def reaching_start(ipm: PowerIPM, kind: str, x0: np.ndarray, reach: np.ndarray) -> tuple[str, np.ndarray]:
    """``x0``, or its mix ``w x0 + (1 - w) reach`` with a stroke that reaches the target, that reaches the target.

    A start whose direction cannot reach the target within the limits is mixed with ``reach`` (the fastest
    stroke), by the largest weight ``w`` of :data:`MIX_WEIGHTS` that can (the kind says which).
    """
    x0 = np.asarray(x0, float)
    for w in MIX_WEIGHTS:
        mixed = w * x0 + (1 - w) * reach
        if ipm.prepare(mixed) is not None:
            return (kind, x0) if w == 1.0 else (f"{kind}, mixed {w:g} with the fastest stroke", mixed)
    return kind, x0


def optimise_min_power(
    swimmer: Forms,
    settings: OptimiseSettings,
    initial: FourierStroke | None = None,
    reachable: tuple[float, np.ndarray] | None = None,
    workers: int | None = None,
    nlp: PowerNLP | None = None,
) -> OptimisationResult:
    """Least-power stroke with velocity coefficient at least ``settings.target_velocity``.

    ``initial`` is an extra first start (e.g. the neighbouring point of a frontier); ``reachable``
    is the velocity optimum and its coefficient vector for these limits, if already known (a frontier's
    top point); otherwise :func:`largest_reachable_velocity` computes it, and ``solver.seconds`` includes it.
    ``nlp``: the :class:`PowerNLP` of these settings, built once for every target of a frontier.

    Without active limits the optimum is exact: the generalised eigenvector of ``(Q_v, Q_p)``
    scaled to the target, with ``p = v / lambda_max`` (:func:`optstroke.optimise.leading.eigen.min_power_stroke`).
    When that stroke breaks a limit, IPOPT minimises ``p`` subject to ``v >= target`` and the
    collocation limits, from the eigen stroke (scaled into the limits), ``initial`` and random starts.
    """
    target = settings.target_velocity
    assert target is not None
    k = settings.harmonics
    limits = Limits.for_swimmer(swimmer, settings.amplitude, settings.rate, None)
    points = settings.collocation_points_for(k)
    t_eigen = time.perf_counter()
    eigen, p_exact = min_power_stroke(swimmer, target)
    eigen = eigen.with_harmonics(k)
    fine = FINE_FACTOR * points
    check = check_limits(swimmer, eigen, limits, fine)
    records: list[StartRecord] = []
    if check.largest_violation <= 0.0:  # the exact answer: the eigen path's own method and time
        result = OptimisationResult(
            settings.objective,
            p_exact,
            Status.OPTIMAL,
            eigen,
            limits,
            records,
            [{"harmonics": k, "value": p_exact, "status": "optimal"}],
            {**check.to_dict(), "collocation_points": points},
            time.perf_counter() - t_eigen,
            0.0,
            0,
            method="eigen",
        )
        result.extra["method"] = "generalised eigenvalue (exact; no limit is active)"
        return result
    # above IPOPT's constraint tolerance, so that the stroke reaches the target; the IPM holds it strictly
    level = target * (1 + (1e-9 if settings.method != "ipopt" else 1e-7))
    use_ipm = settings.method != "ipopt"  # the interior-point method unless IPOPT is asked for
    t_build = time.perf_counter()
    if use_ipm:
        iterations_limit = min(settings.max_iter, MAX_ITERATIONS)
        ipm = PowerIPM(swimmer, limits, k, points, level, iterations_limit)
        qv, qp, build = ipm.qd, ipm.qpd, time.perf_counter() - t_build
        solve = ipm.solve
        described = "interior point (numpy): minimise p subject to v >= target and the limits"
    else:
        if nlp is None or nlp.key != (k, points, repr(limits.to_dict())):  # built for other limits: not this one
            nlp = PowerNLP(swimmer, settings, limits)
        solver, qv, qp, lbg, ubg, build = nlp.solver, nlp.qv, nlp.qp, nlp.lbg, nlp.ubg, nlp.build_seconds
        nlp.build_seconds = 0.0  # counted once, by the first solve that builds it
        bounds = {"lbg": np.append(lbg, level), "ubg": np.append(ubg, np.inf)}

        def solve(x0: np.ndarray) -> tuple[np.ndarray, Status, str, int, float]:
            return run_ipopt(solver, x0, bounds)

        described = "ipopt: minimise p subject to v >= target and the limits"
    scaled_eigen = to_vector(eigen.scaled(feasible_scale(swimmer, eigen, limits, fine)))
    reach_seconds = 0.0
    if reachable is None:
        v_max, x_fast, reach_seconds = largest_reachable_velocity(swimmer, settings, initial, workers)
    else:
        v_max, x_fast = reachable
    if v_max < target * (1 - 1e-12):  # no stroke within the limits reaches it (beyond rounding): report none
        result = OptimisationResult(
            settings.objective,
            float("nan"),
            Status.INFEASIBLE,
            FourierStroke(np.zeros((swimmer.n_arms, k)), np.zeros((swimmer.n_arms, k))),
            limits,
            records,
            [{"harmonics": k, "value": None, "status": str(Status.INFEASIBLE)}],
            {**check.to_dict(), "collocation_points": points},
            reach_seconds,
            build,
            0,
            stroke_found=False,
        )
        result.extra["method"] = described
        result.extra["unconstrained_minimum_power"] = p_exact
        result.extra["largest_reachable_velocity"] = v_max
        result.extra["hint"] = out_of_reach_hint(target, k, v_max)
        return result
    # the fastest stroke scaled down to the target keeps every limit and reaches the target exactly
    reach = x_fast * np.sqrt(target / v_max)
    rng = np.random.default_rng(settings.seed)
    starts = [("fastest stroke scaled to the target", reach), ("eigen, scaled into the limits", scaled_eigen)]
    if initial is not None:
        starts.insert(0, ("initial", to_vector(initial.with_harmonics(k))))
    for _ in range(settings.starts - 2):
        s = FourierStroke(rng.normal(size=(swimmer.n_arms, k)), rng.normal(size=(swimmer.n_arms, k)))
        scale = 0.5 * feasible_scale(swimmer, s, limits, fine)
        starts.append(("random", to_vector(orient_forward(s, swimmer).scaled(scale))))
    if use_ipm:  # the interior point needs a start that reaches the target within the limits
        starts = [reaching_start(ipm, kind, x0, reach) for kind, x0 in starts]
    run = run_starts(
        starts,
        solve,
        lambda kind, x0, xs: (xs, float(xs @ qp @ xs), None, 1.0),
        k,
        sense=-1.0,
        usable=lambda st: st.success,
        agree=settings.agree,
    )
    records, seconds, iterations = run.records, run.seconds + reach_seconds, run.iterations
    best_x, final = run.best_x, run.status
    # the limits hold on the collocation points; tighten them by the overshoot found between
    # points and re-solve warm until they hold on the fine grid too (a few rounds at most)
    shrink = 1.0
    for _ in range(6):
        if best_x is None or final != Status.OPTIMAL:
            break
        over = check_limits(swimmer, from_vector(best_x, swimmer.n_arms), limits, fine).largest_violation
        if over <= 1e-9:
            break
        shrink /= 1.0 + 1.2 * over
        if use_ipm:  # limits times shrink = the same problem at the level / shrink^2, times shrink (homogeneity)
            raised = PowerIPM(swimmer, limits, k, points, level / shrink**2, iterations_limit)
            _, start = reaching_start(raised, "", best_x, x_fast)  # the best point, mixed with the fastest stroke
            ys, status, ret, iters, secs = raised.solve(start)
            xs = ys * shrink
        else:
            tight = {"lbg": np.append(lbg * shrink, level), "ubg": np.append(ubg * shrink, np.inf)}
            xs, status, ret, iters, secs = run_ipopt(solver, best_x, tight)
        seconds += secs
        iterations += iters
        records.append(
            StartRecord(k, len(records), f"tightened x{shrink:.6f}", status, ret, float(xs @ qp @ xs), iters, secs)
        )
        if not status.success:  # tightened out of reach: keep the last point; scaling below settles it
            break
        best_x = xs
    if best_x is not None:  # what remains between the points is scaled away (at every time); the target must hold
        solved = from_vector(best_x, swimmer.n_arms)
        best_x = best_x * min(feasible_scale(swimmer, solved, limits, fine), continuous_scale(solved, limits))
        short = float(best_x @ qv @ best_x) < target * (1 - 1e-8)
        if short or float(best_x @ qp @ best_x) > float(reach @ qp @ reach):
            best_x = None
    if best_x is None:  # keep the feasible stroke that reaches the target, labelled by IPOPT's status
        best_x = reach
        if final.success or target * (1 + 1e-6) >= v_max:  # at the top the fastest stroke is all there is
            final = Status.OPTIMAL_INACCURATE
    stroke = from_vector(best_x, swimmer.n_arms)
    value = float(best_x @ qp @ best_x)
    check = check_limits(swimmer, stroke, limits, fine)
    result = OptimisationResult(
        settings.objective,
        float(value),
        final,
        stroke,
        limits,
        records,
        [{"harmonics": k, "value": float(value), "status": str(final)}],
        {**check.to_dict(), "collocation_points": points},
        seconds,
        build,
        iterations,
        method="ipm" if use_ipm else "ipopt",
    )
    result.extra["method"] = described
    result.extra["unconstrained_minimum_power"] = p_exact
    result.extra["largest_reachable_velocity"] = v_max
    result.extra["reachability_seconds"] = reach_seconds
    result.extra["velocity_reached"] = float(best_x @ qv @ best_x)
    result.extra["collocation_limits"] = Limits(
        limits.amplitude * shrink,
        None if limits.rate is None else limits.rate * shrink,
        None,
        None if limits.lowest is None else limits.lowest * shrink,
    )
    return result
