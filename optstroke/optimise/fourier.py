"""Velocity or efficiency over all Fourier coefficients (leading order), with continuation in K.

The NLP is built once per K from the quadratic forms ``v = x^T Q_v x``, ``p = x^T Q_p x``
(paper eqs. vel-self-prop-final+ and G; physics notes, "Structure") and the sparse
collocation limits; each K is warm-started from the optimum at the lower K.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from optstroke import interrupt
from optstroke.optimise.limits import Limits, check_limits, feasible_scale, linear_constraints
from optstroke.optimise.multistart import default_ladder, ipopt_options, run_ipopt, run_starts, scaled_assess
from optstroke.optimise.result import FINE_FACTOR, OptimisationResult, StartRecord, orient_forward
from optstroke.optimise.settings import OptimiseSettings, check_well_posed
from optstroke.optimise.status import Status
from optstroke.physics.leading_order import (
    efficiency_coefficient,
    from_vector,
    power_form,
    to_vector,
    velocity_coefficient,
    velocity_form,
)
from optstroke.physics.stroke import FourierStroke
from optstroke.physics.swimmer import Swimmer


class FourierNLP:
    """Velocity or efficiency over the Fourier coefficients of all arms, built once for one K.

    Parameters
    ----------
    swimmer, settings, limits
        The problem.
    harmonics
        K for this NLP.
    """

    def __init__(self, swimmer: Swimmer, settings: OptimiseSettings, limits: Limits, harmonics: int) -> None:
        import casadi as ca

        t0 = time.perf_counter()
        self.swimmer, self.settings, self.limits, self.harmonics = swimmer, settings, limits, harmonics
        self.points = settings.collocation_points_for(harmonics)
        n = 2 * swimmer.n_arms * harmonics
        self.qv = velocity_form(swimmer, harmonics)
        self.qp = power_form(swimmer, harmonics)
        a, self.lbg, self.ubg = linear_constraints(limits, harmonics, self.points)
        x = ca.MX.sym("x", n)
        v = ca.bilin(ca.DM(self.qv), x, x)
        p = ca.bilin(ca.DM(self.qp), x, x)
        g = [ca.mtimes(ca.DM(a), x)]
        if limits.power is not None:
            g.append(p)
            self.lbg = np.append(self.lbg, -np.inf)
            self.ubg = np.append(self.ubg, limits.power)
        if settings.objective == "velocity":
            f = -v
            constant = limits.power is None
        else:
            f = -swimmer.rho * v**2 / p
            constant = False
        self.solver = ca.nlpsol(
            "stroke", "ipopt", {"x": x, "f": f, "g": ca.vertcat(*g)}, ipopt_options(settings, constant)
        )
        self.build_seconds = time.perf_counter() - t0

    def value(self, x: np.ndarray) -> float:
        """Objective value of a coefficient vector (numpy, not IPOPT's)."""
        stroke = from_vector(x, self.swimmer.n_arms)
        if self.settings.objective == "velocity":
            return float(velocity_coefficient(self.swimmer, stroke))
        return float(efficiency_coefficient(self.swimmer, stroke))

    def random_start(self, rng: np.random.Generator) -> np.ndarray:
        """A random nonzero start, scaled to lie well inside the limits."""
        k = np.arange(1, self.harmonics + 1)
        shape = (self.swimmer.n_arms, self.harmonics)
        stroke = FourierStroke(rng.normal(size=shape) / k**1.5, rng.normal(size=shape) / k**1.5)
        scale = 0.5 * feasible_scale(self.swimmer, stroke, self.limits, 4 * self.points)
        return to_vector(stroke.scaled(scale))

    def solve(self, x0: np.ndarray) -> tuple[np.ndarray, Status, str, int, float]:
        """One IPOPT solve from ``x0``: point, status, IPOPT status, iterations, seconds."""
        return run_ipopt(self.solver, x0, {"lbg": self.lbg, "ubg": self.ubg})


def optimise_fourier(
    swimmer: Swimmer,
    settings: OptimiseSettings,
    ladder: list[int] | None = None,
    initial: FourierStroke | None = None,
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
    """
    check_well_posed(settings)
    limits = Limits.for_swimmer(swimmer, settings.amplitude, settings.rate, settings.power)
    if ladder is None and settings.ladder is not None:
        ladder = list(settings.ladder)
    if ladder is None:
        ladder = default_ladder(settings.harmonics) if settings.continuation else [settings.harmonics]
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
    with interrupt.stoppable():
        for harmonics in ladder:
            nlp = FourierNLP(swimmer, settings, limits, harmonics)
            build_seconds += nlp.build_seconds
            # `starts` solves per rung; above the first rung one of them is the warm start from the lower K
            n_random = settings.starts if warm is None else settings.starts - 1
            starts: list[tuple[str, np.ndarray]] = [("random", nlp.random_start(rng)) for _ in range(n_random)]
            if warm is not None:
                starts.insert(0, ("warm", to_vector(from_vector(warm, swimmer.n_arms).with_harmonics(harmonics))))
            if initial is not None:
                starts.insert(0, ("initial", to_vector(initial.with_harmonics(harmonics))))

            assess = scaled_assess(swimmer, limits, nlp.points, nlp.value, keep_warm=True)
            run = run_starts(starts, nlp.solve, assess, harmonics)
            records += run.records
            solve_seconds += run.seconds
            iterations += run.iterations
            final_status = run.status
            rungs.append(
                {
                    "harmonics": harmonics,
                    "value": run.best_value if run.best_x is not None else None,
                    "status": str(run.status),
                    "collocation_points": nlp.points,
                }
            )
            if run.best_x is not None:
                warm = run.best_x
                rung_strokes[harmonics] = orient_forward(from_vector(run.best_x, swimmer.n_arms), swimmer)
                final_x, final_value = run.best_x, run.best_value
                if harmonics == ladder[-1]:
                    best_raw = run.best_raw
            elif warm is not None:  # nothing usable at this K: keep the lower-K optimum, padded
                final_x = to_vector(from_vector(warm, swimmer.n_arms).with_harmonics(harmonics))
                final_value = nlp.value(final_x)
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
    )
    result.extra["rung_strokes"] = rung_strokes
    if best_raw is not None and final_status.success:
        raw_stroke = from_vector(best_raw, swimmer.n_arms)
        result.extra["collocation_optimum"] = raw_stroke
        objective = velocity_coefficient if settings.objective == "velocity" else efficiency_coefficient
        result.extra["collocation_value"] = float(objective(swimmer, raw_stroke))
    return result
