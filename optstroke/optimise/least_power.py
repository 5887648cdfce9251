"""Least power for a target velocity (``objective = "power"``).

Exact by the generalised eigenvector when no limit is active (``p = v / lambda_max``);
otherwise IPOPT minimises ``p`` subject to ``v >= target`` and tightened collocation limits.
"""

from __future__ import annotations

import time

import numpy as np

from optstroke.optimise.eigen import min_power_stroke
from optstroke.optimise.limits import Limits, check_limits, feasible_scale, linear_constraints
from optstroke.optimise.multistart import ipopt_options, run_ipopt, run_starts
from optstroke.optimise.result import FINE_FACTOR, OptimisationResult, StartRecord, orient_forward
from optstroke.optimise.settings import OptimiseSettings
from optstroke.optimise.status import Status
from optstroke.physics.leading_order import from_vector, power_form, to_vector, velocity_form
from optstroke.physics.stroke import FourierStroke
from optstroke.physics.swimmer import Swimmer


def optimise_min_power(
    swimmer: Swimmer, settings: OptimiseSettings, initial: FourierStroke | None = None
) -> OptimisationResult:
    """Least-power stroke with velocity coefficient at least ``settings.target_velocity``.

    ``initial`` is an extra first start (e.g. the neighbouring point of a frontier).

    Without active limits the optimum is exact: the generalised eigenvector of ``(Q_v, Q_p)``
    scaled to the target, with ``p = v / lambda_max`` (:func:`optstroke.optimise.eigen.min_power_stroke`).
    When that stroke breaks a limit, IPOPT minimises ``p`` subject to ``v >= target`` and the
    collocation limits, from the eigen stroke (scaled into the limits), ``initial`` and random starts.
    """
    import casadi as ca

    target = settings.target_velocity
    assert target is not None
    k = settings.harmonics
    limits = Limits.for_swimmer(swimmer, settings.amplitude, settings.rate, None)
    points = settings.collocation_points_for(k)
    eigen, p_exact = min_power_stroke(swimmer, target)
    eigen = eigen.with_harmonics(k)
    fine = FINE_FACTOR * points
    check = check_limits(swimmer, eigen, limits, fine)
    records: list[StartRecord] = []
    if check.largest_violation <= 0.0:
        result = OptimisationResult(
            "power",
            p_exact,
            Status.OPTIMAL,
            eigen,
            limits,
            records,
            [{"harmonics": k, "value": p_exact, "status": "optimal"}],
            {**check.to_dict(), "collocation_points": points},
            0.0,
            0.0,
            0,
        )
        result.extra["method"] = "generalised eigenvalue (exact; no limit is active)"
        return result
    t0 = time.perf_counter()
    qv, qp = velocity_form(swimmer, k), power_form(swimmer, k)
    a, lbg, ubg = linear_constraints(limits, k, points)
    x = ca.MX.sym("x", qv.shape[0])
    g = ca.vertcat(ca.mtimes(ca.DM(a), x), ca.bilin(ca.sparsify(ca.DM(qv)), x, x))
    solver = ca.nlpsol(
        "power", "ipopt", {"x": x, "f": ca.bilin(ca.sparsify(ca.DM(qp)), x, x), "g": g}, ipopt_options(settings, False)
    )
    build = time.perf_counter() - t0
    bounds = {"lbg": np.append(lbg, target), "ubg": np.append(ubg, np.inf)}
    rng = np.random.default_rng(settings.seed)
    starts = [("eigen, scaled into the limits", to_vector(eigen.scaled(feasible_scale(swimmer, eigen, limits, fine))))]
    if initial is not None:
        starts.insert(0, ("initial", to_vector(initial.with_harmonics(k))))
    for _ in range(settings.starts - 1):
        s = FourierStroke(rng.normal(size=(swimmer.n_arms, k)), rng.normal(size=(swimmer.n_arms, k)))
        scale = 0.5 * feasible_scale(swimmer, s, limits, fine)
        starts.append(("random", to_vector(orient_forward(s, swimmer).scaled(scale))))
    if initial is not None:
        starts.insert(0, ("initial", to_vector(initial.with_harmonics(k))))
    run = run_starts(
        starts,
        lambda x0: run_ipopt(solver, x0, bounds),
        lambda kind, x0, xs: (xs, float(xs @ qp @ xs), None, 1.0),
        k,
        sense=-1.0,
        usable=lambda st: st.success,
    )
    records, seconds, iterations = run.records, run.seconds, run.iterations
    best_x, best_p, final = run.best_x, run.best_value, run.status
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
        tight = {"lbg": np.append(lbg * shrink, target), "ubg": np.append(ubg * shrink, np.inf)}
        xs, status, ret, iters, secs = run_ipopt(solver, best_x, tight)
        seconds += secs
        iterations += iters
        records.append(
            StartRecord(k, len(records), f"tightened x{shrink:.6f}", status, ret, float(xs @ qp @ xs), iters, secs)
        )
        if not status.success:
            final = status
            break
        best_x, best_p = xs, float(xs @ qp @ xs)
    stroke = from_vector(best_x, swimmer.n_arms) if best_x is not None else eigen
    value = best_p if best_x is not None else p_exact
    check = check_limits(swimmer, stroke, limits, fine)
    if final == Status.OPTIMAL and check.largest_violation > 1e-6:
        final = Status.OPTIMAL_INACCURATE  # the limits hold on the collocation points, not quite between them
    result = OptimisationResult(
        "power",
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
    )
    result.extra["method"] = "ipopt: minimise p subject to v >= target and the limits"
    result.extra["unconstrained_minimum_power"] = p_exact
    result.extra["collocation_limits"] = Limits(
        limits.amplitude * shrink,
        None if limits.rate is None else limits.rate * shrink,
        None,
        None if limits.lowest is None else limits.lowest * shrink,
    )
    return result
