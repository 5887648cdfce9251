"""Velocity or efficiency over all Fourier coefficients (leading order), with continuation in K.

The NLP is built once per K from the quadratic forms ``v = x^T Q_v x``, ``p = x^T Q_p x``
(paper eqs. vel-self-prop-final+ and G; physics notes, "Structure") and the sparse
collocation limits; each K is warm-started from the optimum at the lower K. Under amplitude and
rate limits alone the velocity is solved by the sequential LP of :mod:`optstroke.optimise.leading.slp` (polished
by IPOPT, which also cross-checks it), the efficiency by the interior point of
:mod:`optstroke.optimise.leading.interior_point`.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from optstroke import interrupt
from optstroke.optimise.core import objectives
from optstroke.optimise.core.limits import Limits, check_limits, continuous_scale, feasible_scale, linear_constraints
from optstroke.optimise.core.multistart import (
    announce_best,
    casadi_sparse,
    default_ladder,
    ipopt_options,
    run_ipopt,
    run_starts,
    rung_agree,
    scaled_assess,
)
from optstroke.optimise.core.objectives import Shape
from optstroke.optimise.core.result import FINE_FACTOR, OptimisationResult, StartRecord, orient_forward
from optstroke.optimise.core.settings import OptimiseSettings, check_well_posed
from optstroke.optimise.core.status import Status
from optstroke.optimise.leading.interior_point import MAX_ITERATIONS, EfficiencyIPM
from optstroke.optimise.leading.ipm_check import CHECK_ITERATIONS, ipopt_check, ipopt_verdict
from optstroke.optimise.leading.slp import SequentialLP
from optstroke.physics.forms import Forms
from optstroke.physics.line.leading_order import (
    from_vector,
    power_form,
    to_vector,
    velocity_form,
)
from optstroke.physics.stroke import FourierStroke


class FourierNLP:
    """Velocity or efficiency over the Fourier coefficients of all arms, built once for one K.

    Parameters
    ----------
    swimmer, settings, limits
        The problem.
    harmonics
        K for this NLP.
    warm
        Tune IPOPT for a start next to the optimum, with its multipliers (a polish).
    rows
        The linear rows ``(A, lower, upper)`` to impose instead of the collocation grid's (the
        sequential LP's rows, peak rows included, for its polish).
    """

    def __init__(
        self,
        swimmer: Forms,
        settings: OptimiseSettings,
        limits: Limits,
        harmonics: int,
        warm: bool = False,
        rows: tuple[Any, np.ndarray, np.ndarray] | None = None,
    ) -> None:
        import casadi as ca

        t0 = time.perf_counter()
        self.objective = objectives.named(settings.objective)
        swimmer = self.objective.forms_for(swimmer, settings)  # the forms whose coupling is the objective's v
        self.swimmer, self.settings, self.limits, self.harmonics = swimmer, settings, limits, harmonics
        self.points = settings.collocation_points_for(harmonics)
        n = 2 * swimmer.n_arms * harmonics
        self.qv = velocity_form(swimmer, harmonics)
        self.qp = power_form(swimmer, harmonics)
        a, self.lbg, self.ubg = rows if rows is not None else linear_constraints(limits, harmonics, self.points)
        x = ca.MX.sym("x", n)
        v = ca.bilin(casadi_sparse(self.qv), x, x)
        p = ca.bilin(casadi_sparse(self.qp), x, x)
        g = [ca.mtimes(casadi_sparse(a), x)]
        if limits.power is not None:
            g.append(p)
            self.lbg = np.append(self.lbg, -np.inf)
            self.ubg = np.append(self.ubg, limits.power)
        f = self.objective.minimised(v, p, swimmer.rho)
        constant = self.objective.shape is Shape.QUADRATIC and limits.power is None  # -v: a constant Hessian
        options = ipopt_options(settings, constant)
        if warm:
            options.update(WARM_OPTIONS)
        self.solver = ca.nlpsol("stroke", "ipopt", {"x": x, "f": f, "g": ca.vertcat(*g)}, options)
        self.build_seconds = time.perf_counter() - t0

    def value(self, x: np.ndarray) -> float:
        """Objective value of a coefficient vector (numpy, not IPOPT's)."""
        return self.objective.value(self.swimmer, x)

    def random_start(self, rng: np.random.Generator) -> np.ndarray:
        """A random nonzero start, scaled to lie well inside the limits."""
        return random_start(self.swimmer, self.limits, self.harmonics, self.points, rng)

    def solve(self, x0: np.ndarray) -> tuple[np.ndarray, Status, str, int, float]:
        """One IPOPT solve from ``x0``: point, status, IPOPT status, iterations, seconds."""
        return run_ipopt(self.solver, x0, {"lbg": self.lbg, "ubg": self.ubg})

    def polish(self, x0: np.ndarray, lam_g: np.ndarray) -> tuple[np.ndarray, Status, str, int, float]:
        """One warm IPOPT solve from ``x0`` and constraint multipliers ``lam_g`` (build with ``warm=True``)."""
        return run_ipopt(self.solver, x0, {"lbg": self.lbg, "ubg": self.ubg, "lam_g0": lam_g})


#: IPOPT options for a start at a (near-)optimal point with its multipliers (solver notes: 3-4 iterations).
WARM_OPTIONS: dict[str, Any] = {
    "ipopt.warm_start_init_point": "yes",
    "ipopt.mu_init": 1e-6,
    "ipopt.warm_start_bound_push": 1e-9,
    "ipopt.warm_start_slack_bound_push": 1e-9,
    "ipopt.warm_start_mult_bound_push": 1e-9,
}


def random_start(swimmer: Forms, limits: Limits, harmonics: int, points: int, rng: np.random.Generator) -> np.ndarray:
    """A random start away from the saddle ``v = 0``: moving forward, and at 90 % of the limits.

    The harmonics decay like ``k^-1.5``; the stroke is time-reversed when its velocity is
    negative and scaled to 0.9 of the largest factor that keeps it within the limits.
    """
    k = np.arange(1, harmonics + 1)
    shape = (swimmer.n_arms, harmonics)
    stroke = FourierStroke(rng.normal(size=shape) / k**1.5, rng.normal(size=shape) / k**1.5)
    stroke = orient_forward(stroke, swimmer)
    return to_vector(stroke.scaled(0.9 * feasible_scale(swimmer, stroke, limits, 4 * points)))


#: LPs per velocity ascent: its optima are vertices (a few LPs); one that zigzags on a face keeps its point.
MAX_LPS = 60

#: The solver of each objective shape under amplitude and rate limits alone: the sequential LP for ``v`` itself (its
#: optima are vertices), the interior point for ``rho v^2 / p`` (its optima lie on faces of the polytope, where a
#: Frank-Wolfe ascent zigzags); IPOPT for any other shape, and for every shape under a power budget.
LIMIT_SOLVERS = {Shape.QUADRATIC: "slp", Shape.RATIO: "ipm"}


def uses_slp(settings: OptimiseSettings) -> bool:
    """True when the IPOPT NLP is not needed: an objective of a shape of :data:`LIMIT_SOLVERS`, no power budget,
    method auto or slp."""
    shape = objectives.named(settings.objective).shape
    return settings.method != "ipopt" and shape in LIMIT_SOLVERS and settings.power is None


def optimise_fourier(
    swimmer: Forms,
    settings: OptimiseSettings,
    ladder: list[int] | None = None,
    initial: FourierStroke | None = None,
    workers: int | None = None,
    check_posed: bool = True,
) -> OptimisationResult:
    """Maximise the velocity or efficiency coefficient over Fourier strokes (leading order).

    Parameters
    ----------
    swimmer, settings
        The problem; ``settings.harmonics`` is the final K.
    ladder
        Increasing list of K for continuation (default :func:`default_ladder`, or just K
        when ``settings.continuation`` is false).
    initial
        Optional extra start (e.g. a stroke from an earlier run).
    workers
        Worker processes for the starts (default 1: on two cores a second process was slower); the result does not
        depend on it.
    check_posed
        Refuse a velocity objective that is ill-posed as K grows (:func:`check_well_posed`); the
        least-power reachability turns it off, since at a fixed K the optimum is finite.
    """
    if check_posed:
        check_well_posed(settings)
    objective = objectives.named(settings.objective)
    swimmer = objective.forms_for(swimmer, settings)  # the forms whose coupling is the objective's v
    limits = Limits.for_swimmer(swimmer, settings.amplitude, settings.rate, settings.power)
    if ladder is None and settings.ladder is not None:
        ladder = list(settings.ladder)
    if ladder is None:
        ladder = default_ladder(settings.harmonics) if settings.continuation else [settings.harmonics]
    workers = 1 if workers is None else max(1, workers)  # measured: a second process costs more than it gives
    solver_name = LIMIT_SOLVERS[objective.shape] if uses_slp(settings) else "ipopt"
    rng = np.random.default_rng(settings.seed)
    records: list[StartRecord] = []
    rungs: list[dict[str, Any]] = []
    warm: np.ndarray | None = None  # best usable point of the last rung that had one
    solve_seconds = build_seconds = 0.0
    iterations = 0
    best_raw: np.ndarray | None = None
    rung_strokes: dict[int, FourierStroke] = {}
    final_status = Status.SOLVER_ERROR
    final_x: np.ndarray | None = None
    final_value = 0.0
    solver: SequentialLP | FourierNLP | EfficiencyIPM | None = None
    method, method_check = "ipopt", None
    won = False  # the warm start reached the best value of the rung below
    with interrupt.stoppable():
        for harmonics in ladder:
            points = settings.collocation_points_for(harmonics)
            if solver_name == "ipm":  # the interior-point method of optimise.leading.interior_point
                solver = EfficiencyIPM(swimmer, limits, harmonics, points, min(settings.max_iter, MAX_ITERATIONS))
            elif solver_name == "slp":
                # a velocity ascent that zigzags on a face keeps its point (not converged), and the best point
                # of the top rung is polished by IPOPT anyway
                solver = SequentialLP(
                    swimmer,
                    limits,
                    harmonics,
                    slp_points(settings, harmonics),
                    min(settings.max_iter, MAX_LPS),
                    None,
                    objective,
                )
            else:
                solver = FourierNLP(swimmer, settings, limits, harmonics)
            build_seconds += solver.build_seconds
            # `starts` solves per rung; above the first rung one of them is the warm start from the lower K
            n_random = settings.starts if warm is None else settings.starts - 1
            starts: list[tuple[str, np.ndarray]] = [
                ("random", random_start(swimmer, limits, harmonics, points, rng)) for _ in range(n_random)
            ]
            if warm is not None:
                starts.insert(0, ("warm", to_vector(from_vector(warm, swimmer.n_arms).with_harmonics(harmonics))))
            if initial is not None:
                starts.insert(0, ("initial", to_vector(initial.with_harmonics(harmonics))))

            value = objective_function(swimmer, settings.objective)
            assess = scaled_assess(swimmer, limits, points, value, keep_warm=True)
            agree = rung_agree(settings.agree, harmonics == ladder[-1], won)
            by_lp = isinstance(solver, SequentialLP)  # its starts agree by their collocation values (run_starts)
            run = run_starts(
                starts, solver.solve, assess, harmonics, agree=agree, workers=workers, agree_by_solver_value=by_lp
            )
            won = run.continuation_best()  # before the refinement raises the rung's best
            records += run.records
            solve_seconds += run.seconds
            iterations += run.iterations
            final_status = run.status
            rung: dict[str, Any] = {
                "harmonics": harmonics,
                "value": run.best_value if run.best_x is not None else None,
                "status": str(run.status),
                "collocation_points": points,
                "starts": len(run.records),
                "distinct_optima": run.distinct_optima,
                "stopped_early": run.stopped_early,
                "agree": agree,  # starts that had to agree: one fewer on the top rung after a winning continuation
            }
            rungs.append(rung)
            if isinstance(solver, SequentialLP | EfficiencyIPM) and run.best_raw is not None and run.best_x is not None:
                method = solver_name
                refined = None
                if not interrupt.requested():  # the rung's best point only
                    refined = solver.refine(run.best_raw, scale_into(swimmer, limits, points))
                    solve_seconds += refined.seconds
                    iterations += refined.lps
                rung["peak_rows_added"] = solver.added_rows  # the refinement's rows for good, one per violated lobe
                rung["step_lp_peak_rows"] = solver.peak_rows  # the last step LP's own peak rows
                rung["refine_seconds"] = None if refined is None else refined.seconds
                rung["refine_lps"] = None if refined is None else refined.lps
                rung["collocation_value"] = value(run.best_raw)
                if refined is not None and refined.value > run.best_value:
                    run.best_x, run.best_value = refined.x, refined.value
                    if refined.raw is not None:
                        run.best_raw = refined.raw
                    rung["value"] = refined.value
                top = harmonics == ladder[-1]
                usable = run.status.success or run.status == Status.NOT_CONVERGED
                if top and usable and isinstance(solver, SequentialLP) and not interrupt.requested():
                    method_check = polish_slp_optimum(swimmer, settings, limits, solver, run.best_raw)
                    solve_seconds += method_check.pop("seconds_total")
                    build_seconds += method_check.pop("build_seconds")
                    x_polished, raw_polished = method_check.pop("x"), method_check.pop("x_raw")
                    method = "slp"
                    polished_status = Status(method_check["status"])
                    if polished_status.success and not final_status.success:
                        final_status = polished_status  # IPOPT finished a point that zigzagged on a face
                        rung["status"] = str(polished_status)
                    if method_check["improves"] and method_check["value"] > run.best_value:
                        method = "slp+ipopt"
                        run.best_x, run.best_value, run.best_raw = x_polished, method_check["value"], raw_polished
                        rung["value"] = run.best_value
                top_e = harmonics == ladder[-1]
                small = run.best_x.size <= POLISH_COEFFICIENTS  # IPOPT's dense KKT costs seconds above it
                if top_e and usable and small and isinstance(solver, EfficiencyIPM) and not interrupt.requested():
                    capped = replace(settings, max_iter=min(settings.max_iter, CHECK_ITERATIONS))
                    nlp = FourierNLP(swimmer, capped, limits, harmonics)
                    method_check = ipopt_check(swimmer, limits, nlp, run.best_x, value, FINE_FACTOR * points)
                    solve_seconds += method_check.pop("seconds_total")
                    build_seconds += method_check.pop("build_seconds")
                    x_checked, raw_checked = method_check.pop("x"), method_check.pop("x_raw")
                    if method_check["improves"] and method_check["value"] > run.best_value:
                        method = "ipm+ipopt"
                        run.best_x, run.best_value, run.best_raw = x_checked, method_check["value"], raw_checked
                        rung["value"] = run.best_value
            if run.best_x is not None:  # every rung's stroke holds its limits at every time, not only on a grid
                at_rung = from_vector(run.best_x, swimmer.n_arms)
                s_all = continuous_scale(at_rung, limits)
                if s_all < 1.0:
                    run.best_x = run.best_x * s_all
                    run.best_value = value(run.best_x)
                    rung["value"] = run.best_value
            if isinstance(solver, SequentialLP | EfficiencyIPM) and run.best_x is not None:
                announce_best(harmonics, len(starts), run.best_value)  # after the polish and the refinement
            if run.best_x is not None:
                warm = run.best_x
                rung_strokes[harmonics] = orient_forward(from_vector(run.best_x, swimmer.n_arms), swimmer)
                final_x, final_value = run.best_x, run.best_value
                if harmonics == ladder[-1]:
                    best_raw = run.best_raw
            elif warm is not None:  # nothing usable at this K: keep the lower-K optimum, padded
                final_x = to_vector(from_vector(warm, swimmer.n_arms).with_harmonics(harmonics))
                final_value = value(final_x)
            elif run.fallback_x is not None:
                final_x, final_value = run.fallback_x, run.fallback_value
            if run.interrupted:
                break
    if interrupt.requested():  # also when the signal landed between rungs
        final_status = Status.INTERRUPTED
    k_final = settings.harmonics
    if final_x is None:
        zeros = np.zeros((swimmer.n_arms, k_final))
        stroke = FourierStroke(zeros, zeros)
        final_value = 0.0
    else:
        stroke = orient_forward(from_vector(final_x, swimmer.n_arms), swimmer).with_harmonics(k_final)
        scale = continuous_scale(stroke, limits)  # the limits hold at every time, not only on the check grid
        if scale < 1.0:
            stroke = stroke.scaled(scale)
            final_value = objective_function(swimmer, settings.objective)(to_vector(stroke))
            if rungs and rungs[-1]["harmonics"] == k_final and rungs[-1]["value"] is not None:
                rungs[-1]["value"] = final_value
                announce_best(k_final, rungs[-1]["starts"], final_value)
    points = settings.collocation_points_for(k_final)
    check = check_limits(swimmer, stroke, limits, FINE_FACTOR * points).to_dict()
    check["collocation_points"] = points
    result = OptimisationResult(
        settings.objective,
        float(final_value),
        final_status,
        stroke,
        limits,
        records,
        rungs,
        check,
        solve_seconds,
        build_seconds,
        iterations,
        method=method,
        method_check=method_check,
    )
    result.extra["rung_strokes"] = rung_strokes
    if best_raw is not None and final_status.success:
        raw_stroke = from_vector(best_raw, swimmer.n_arms)
        result.extra["collocation_optimum"] = raw_stroke
        result.extra["collocation_value"] = float(objective.coefficient(swimmer, raw_stroke))
    return result


def objective_function(swimmer: Forms, objective: str) -> Any:
    """``x -> f(x)`` of a coefficient vector (numpy) for the named objective on these (objective) forms."""
    registered = objectives.named(objective)

    def value(x: np.ndarray) -> float:
        return registered.value(swimmer, x)

    return value


#: The fine-grid refinement generates rows on, and scales into, a grid this many times denser than the
#: check grid. 1: the check grid itself, the engine's promise. A stroke at its limits on many check points
#: overshoots between them (by about 1e-6 at K = 8); 8 removes most of that, but costs up to 2e-5 of the
#: objective, below some earlier optima that held on the check grid only.
REFINE_GUARD = 1


def slp_points(settings: OptimiseSettings, harmonics: int) -> int:
    """Grid of the base rows of the semi-infinite step LP: ``optimise.collocation`` if set, else ``max(4 K, 16)``.

    The peak rows hold the limits between the points, so a coarse grid suffices (issue 17, item 3).
    """
    return settings.collocation or max(4 * harmonics, 16)


def scale_into(swimmer: Forms, limits: Limits, points: int) -> Any:
    """``x -> s``: the factor that keeps ``x`` within the limits on a grid ``REFINE_GUARD`` x the check grid."""

    def scale(x: np.ndarray) -> float:
        return feasible_scale(swimmer, from_vector(x, swimmer.n_arms), limits, REFINE_GUARD * FINE_FACTOR * points)

    return scale


#: IPOPT iterations of the polish (a cross-check): warm from a vertex and its multipliers it needs 1-4. Capped: at
#: N = 10, K = 32 (576 coefficients, ~10 000 rows) 20 iterations took 45.7 s at load 3.9 without converging.
POLISH_ITERATIONS = 5

#: Coefficients above which the IPOPT polish is skipped: at N = 10, K = 32 (576) its 5 iterations took 3.5-5 s (quiet
#: machine) without converging, a third of the whole solve; the LP's own KKT residual (numpy) is reported instead.
POLISH_COEFFICIENTS = 400

#: Relative gain above which the IPOPT polish replaces the sequential-LP point.
POLISH_GAIN = 1e-12


def polish_slp_optimum(
    swimmer: Forms, settings: OptimiseSettings, limits: Limits, slp: SequentialLP, x_slp: np.ndarray
) -> dict[str, Any]:
    """Polish the sequential-LP optimum with IPOPT (warm, with the LP's multipliers): the cross-check.

    Returns the IPOPT outcome: its point scaled into the limits (``x``) and as solved
    (``x_raw``), its value, status and iterations, the relative difference to the LP value (both
    scaled to hold the limits at every time), whether they agree (IPOPT finds no stroke better by
    more than 1e-6: IPOPT solves the LP's rows, which hold the limits at every time to 1e-6, so IPOPT's
    point scaled into the limits may be lower) and whether IPOPT improves on the LP (then its point is
    reported), and the KKT residual of the LP's multipliers.
    """
    t0 = time.perf_counter()
    confirm = slp.ascend(x_slp)  # at a converged point the LP returns the point (its peak rows again), and its duals
    if confirm.status == Status.OPTIMAL and confirm.value >= slp.value(x_slp):
        x_slp = confirm.x  # the vertex the last LP returned: its duals are the multipliers there
    lam, residual = slp.multipliers(x_slp)
    # the LP duals are multipliers only at a converged vertex; a point that zigzagged on a face gets a cold start
    converged = confirm.status == Status.OPTIMAL and residual <= 1e-6
    coefficients = x_slp.size
    if coefficients > POLISH_COEFFICIENTS:  # IPOPT's dense KKT: seconds an iteration, and no convergence in the cap
        return skipped_polish(slp, x_slp, confirm, residual, converged, time.perf_counter() - t0)
    capped = replace(settings, max_iter=min(settings.max_iter, POLISH_ITERATIONS))  # a cross-check, not the solve
    # IPOPT solves the LP's own rows (its grid and the peak rows that hold the limits at every time, where the LP point
    # is a vertex; with the collocation grid too it started infeasible and drifted, 4x slower); both points are scaled
    # to hold the limits at every time: IPOPT must find no better stroke
    nlp = FourierNLP(swimmer, capped, limits, slp.harmonics, warm=converged, rows=slp.rows())
    value = objective_function(swimmer, settings.objective)
    fine = FINE_FACTOR * settings.collocation_points_for(slp.harmonics)

    def into(x: np.ndarray) -> float:  # the factor that holds the limits on the check grid and at every time
        stroke = from_vector(x, swimmer.n_arms)
        return min(feasible_scale(swimmer, stroke, limits, fine), continuous_scale(stroke, limits))

    slp_value = value(x_slp * into(x_slp))
    # CasADi minimises f = -v with the Lagrangian f + lam^T g: stationarity is A^T lam = 2 Q_v x
    solved = nlp.polish(x_slp, lam) if converged else nlp.solve(x_slp)
    x_raw = solved[0]
    x = x_raw * into(x_raw)
    polished = value(x)  # both points hold the limits at every time
    return {
        "method": "ipopt (casadi), from the sequential-LP optimum" + (" and its multipliers" if converged else ""),
        "value": polished,
        "collocation_value": value(x_raw),
        "sequential_lp_value": slp_value,
        "sequential_lp_collocation_value": value(x_slp),
        **ipopt_verdict(polished, slp_value, solved, POLISH_GAIN),
        "kkt_residual": residual,
        "confirming_lps": confirm.lps,
        "x": x,
        "x_raw": x_raw,
        "build_seconds": nlp.build_seconds,
        "seconds_total": time.perf_counter() - t0 - nlp.build_seconds,
    }


def skipped_polish(
    slp: SequentialLP, x: np.ndarray, confirm: Any, residual: float, converged: bool, seconds: float
) -> dict[str, Any]:
    """The ``method_check`` of a polish skipped for size: the confirming LP and the KKT residual of its duals."""
    value = slp.value(x)
    return {
        "method": "none: the sequential LP's KKT residual (its duals, checked in numpy) stands for IPOPT",
        "skipped": f"{x.size} coefficients, above {POLISH_COEFFICIENTS}: IPOPT's capped iterations cost seconds there",
        "sequential_lp_collocation_value": value,
        **{"status": str(confirm.status), "kkt_residual": residual},
        "kkt_point": bool(converged),  # the confirming LP returned the point and its duals satisfy KKT to 1e-6
        "confirming_lps": confirm.lps,
        **{"iterations": 0, "seconds": 0.0, "improves": False, "x": x, "x_raw": x, "build_seconds": 0.0},
        "seconds_total": seconds,
    }
