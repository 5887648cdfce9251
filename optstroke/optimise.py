"""Stroke optimisation with CasADi and IPOPT: velocity or efficiency under limits.

The NLP is built once per number of harmonics from the quadratic forms of
:mod:`optstroke.theory` (``v = x^T Q_v x``, ``p = x^T Q_p x``) and the sparse linear
limits of :mod:`optstroke.limits`, then re-solved from every start. Continuation in K
warm-starts each K from the optimum at the lower K, so the optimum never decreases.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from optstroke import interrupt
from optstroke.errors import IllPosedError, ProblemError
from optstroke.limits import Limits, check_limits, feasible_scale, linear_constraints
from optstroke.problem import OptimiseSettings
from optstroke.status import Status, best, from_ipopt
from optstroke.stroke import FourierStroke, harmonic_stroke
from optstroke.swimmer import Swimmer
from optstroke.theory import (
    efficiency_coefficient,
    from_vector,
    harmonic_coefficients,
    power_form,
    to_vector,
    velocity_coefficient,
    velocity_form,
)

FINE_FACTOR = 10


@dataclass
class StartRecord:
    """Outcome of one IPOPT start."""

    harmonics: int
    start: int
    kind: str
    status: Status
    return_status: str
    value: float
    iterations: int
    seconds: float
    collocation_value: float | None = None
    feasibility_scale: float = 1.0

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form."""
        out = dict(self.__dict__)
        out["status"] = str(self.status)
        return out


@dataclass
class OptimisationResult:
    """The best stroke found, with every start's outcome and the limit check."""

    objective: str
    value: float
    status: Status
    stroke: FourierStroke
    limits: Limits
    starts: list[StartRecord]
    ladder: list[dict[str, Any]]
    check: dict[str, Any]
    seconds: float
    build_seconds: float
    iterations: int
    phase_differences: list[float] | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def solver_block(self) -> dict[str, Any]:
        """The ``solver`` block of result.json."""
        return {
            "name": "ipopt (casadi)",
            "seconds": self.seconds,
            "build_seconds": self.build_seconds,
            "iterations": self.iterations,
            "starts": [s.to_dict() for s in self.starts],
            "ladder": self.ladder,
        }


def check_well_posed(settings: OptimiseSettings) -> None:
    """Refuse problems whose optimum is not finite (physics notes, "Pitfall").

    Raises
    ------
    IllPosedError
        For a velocity objective under amplitude bounds alone with more than one harmonic.
    """
    if (
        settings.objective == "velocity"
        and not settings.phase_only
        and settings.harmonics > 1
        and settings.rate is None
        and settings.power is None
    ):
        raise IllPosedError(
            "optimise",
            "the velocity under amplitude bounds alone grows without limit as harmonics grow (a stroke can run"
            " its loop K times per period); add optimise.rate (an actuator speed limit, e.g. 4*amplitude/pi)"
            " or optimise.power (a power budget), or set harmonics = 1",
        )


def _ipopt_options(settings: OptimiseSettings, constant: bool) -> dict[str, Any]:
    opts: dict[str, Any] = {
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "print_time": 0,
        "record_time": True,
        "ipopt.tol": settings.tolerance,
        "ipopt.max_iter": settings.max_iter,
        "ipopt.linear_solver": "mumps",
    }
    if constant:
        opts.update({"ipopt.hessian_constant": "yes", "ipopt.jac_c_constant": "yes", "ipopt.jac_d_constant": "yes"})
    return opts


def run_ipopt(solver: Any, x0: np.ndarray, bounds: dict[str, Any]) -> tuple[np.ndarray, Status, str, int, float]:
    """Call a CasADi ``nlpsol`` once; a CasADi exception becomes ``solver_error`` at the start point.

    Returns the point, status, IPOPT return status, iterations and wall seconds.
    """
    t0 = time.perf_counter()
    try:
        sol = solver(x0=x0, **bounds)
    except RuntimeError as exc:
        return np.asarray(x0, float), Status.SOLVER_ERROR, f"exception: {exc}".splitlines()[0], 0, 0.0
    seconds = time.perf_counter() - t0
    stats = solver.stats()
    ret = str(stats.get("return_status", "unknown"))
    return np.array(sol["x"]).ravel(), from_ipopt(ret), ret, int(stats.get("iter_count", 0)), seconds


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
            "stroke", "ipopt", {"x": x, "f": f, "g": ca.vertcat(*g)}, _ipopt_options(settings, constant)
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


@dataclass
class StartsOutcome:
    """What a multistart produced: every start's record, the best usable point and the best of all."""

    records: list[StartRecord] = field(default_factory=list)
    statuses: list[Status] = field(default_factory=list)
    best_x: np.ndarray | None = None  # best point of a converged (or iteration-limited) start
    best_value: float = -np.inf
    best_raw: np.ndarray | None = None  # the solver's point behind best_x, before assessment
    fallback_x: np.ndarray | None = None  # best point of any start, failed ones too
    fallback_value: float = -np.inf
    seconds: float = 0.0
    iterations: int = 0
    interrupted: bool = False

    @property
    def status(self) -> Status:
        """The combined status: interrupted, or the best start's."""
        return Status.INTERRUPTED if self.interrupted else best(self.statuses)


Assess = Callable[[str, np.ndarray, np.ndarray], tuple[np.ndarray, float, float | None, float]]


def scaled_assess(
    swimmer: Swimmer, limits: Limits, points: int, value: Callable[[np.ndarray], float], keep_warm: bool = False
) -> Assess:
    """Assessor for :func:`run_starts`: scale each point down until the limits hold on the fine grid, then score it.

    With ``keep_warm``, a warm start that the solve made worse is kept as it was, so the
    optimum never decreases along the continuation ladder.
    """

    def assess(kind: str, x0: np.ndarray, x_raw: np.ndarray) -> tuple[np.ndarray, float, float | None, float]:
        scale = feasible_scale(swimmer, from_vector(x_raw, swimmer.n_arms), limits, FINE_FACTOR * points)
        scored = value(x_raw * scale)
        if keep_warm and kind == "warm" and scored < value(x0):
            return x0, value(x0), value(x_raw), 1.0
        return x_raw * scale, scored, value(x_raw), scale

    return assess


def run_starts(
    starts: list[tuple[str, np.ndarray]],
    solve: Callable[[np.ndarray], tuple[np.ndarray, Status, str, int, float]],
    assess: Assess,
    harmonics: int,
    sense: float = 1.0,
    usable: Callable[[Status], bool] = lambda s: s.success or s == Status.NOT_CONVERGED,
) -> StartsOutcome:
    """Solve from every start and keep the best, stopping quietly on SIGINT/SIGTERM.

    Parameters
    ----------
    starts
        ``(kind, x0)`` pairs.
    solve
        One solve from ``x0``: point, status, solver status, iterations, seconds.
    assess
        ``(kind, x0, x) -> (reported point, value, collocation value, scale)``; a point that is
        not finite is replaced by its start before assessment.
    harmonics
        K, for the records.
    sense
        +1 to maximise the value, -1 to minimise it.
    usable
        Which statuses may provide the best point.
    """
    out = StartsOutcome()
    if sense < 0:
        out.best_value = out.fallback_value = np.inf
    with interrupt.stoppable():
        for index, (kind, x0) in enumerate(starts):
            x_raw, status, ret, iters, secs = solve(x0)
            if interrupt.requested():
                status = Status.INTERRUPTED
            out.seconds += secs
            out.iterations += iters
            if not np.all(np.isfinite(x_raw)):
                x_raw = x0  # a failed solve may return garbage: keep the (feasible) start
            x, value, raw_value, scale = assess(kind, x0, x_raw)
            out.records.append(StartRecord(harmonics, index, kind, status, ret, value, iters, secs, raw_value, scale))
            out.statuses.append(status)
            if sense * value > sense * out.fallback_value:
                out.fallback_x, out.fallback_value = x, value
            if usable(status) and sense * value > sense * out.best_value:
                out.best_x, out.best_value, out.best_raw = x, value, x_raw
            if status == Status.INTERRUPTED:
                break
    out.interrupted = out.interrupted or interrupt.requested()
    return out


def default_ladder(harmonics: int) -> list[int]:
    """Continuation ladder ending at K: K, (K-1)//2, ... down to 1, in increasing order."""
    ladder = [harmonics]
    while ladder[-1] > 1:
        ladder.append(max(1, (ladder[-1] - 1) // 2))
    return sorted(set(ladder))


def _orient(stroke: FourierStroke, swimmer: Swimmer) -> FourierStroke:
    """Time-reverse a stroke (``b -> -b``) if its velocity is negative; efficiency is unchanged."""
    if velocity_coefficient(swimmer, stroke) < 0:
        return FourierStroke(stroke.cos, -stroke.sin)
    return stroke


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
                rung_strokes[harmonics] = _orient(from_vector(run.best_x, swimmer.n_arms), swimmer)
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
        stroke = _orient(from_vector(final_x, swimmer.n_arms), swimmer).with_harmonics(k_final)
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


class PhaseNLP:
    """Phases of harmonic strokes with fixed amplitudes; ``phi_{N-1} = 0`` fixes the time origin."""

    def __init__(self, swimmer: Swimmer, settings: OptimiseSettings) -> None:
        import casadi as ca

        t0 = time.perf_counter()
        self.swimmer, self.settings = swimmer, settings
        na = swimmer.n_arms
        amp = np.asarray(settings.amplitude)
        phi = ca.SX.sym("phi", na)
        w, g = swimmer.coupling_matrix, swimmer.gram_matrix
        v = 0
        p = 0.5 * float(np.sum(np.diag(g) * amp**2))
        for a in range(na):
            for b in range(a + 1, na):
                v += 0.5 * w[a, b] * amp[a] * amp[b] * ca.sin(phi[a] - phi[b])
                p += g[a, b] * amp[a] * amp[b] * ca.cos(phi[a] - phi[b])
        f = -v if settings.objective == "velocity" else -swimmer.rho * v**2 / p
        cons = []
        self.lbg, self.ubg = [], []
        if settings.power is not None:
            cons.append(p)
            self.lbg, self.ubg = [-np.inf], [settings.power]
        nlp = {"x": phi, "f": f, "g": ca.vertcat(*cons) if cons else ca.SX(0, 1)}
        self.solver = ca.nlpsol("phases", "ipopt", nlp, _ipopt_options(settings, False))
        self.lbx = np.full(na, -np.inf)
        self.ubx = np.full(na, np.inf)
        self.lbx[-1] = self.ubx[-1] = 0.0
        self.build_seconds = time.perf_counter() - t0

    def value(self, phases: np.ndarray) -> float:
        """Objective of harmonic strokes with these phases."""
        v, p = harmonic_coefficients(self.swimmer, phases, self.settings.amplitude)
        if self.settings.objective == "velocity":
            return float(v)
        return float(self.swimmer.rho * v**2 / p)

    def solve(self, x0: np.ndarray) -> tuple[np.ndarray, Status, str, int, float]:
        """One IPOPT solve from phases ``x0``."""
        return run_ipopt(self.solver, x0, {"lbx": self.lbx, "ubx": self.ubx, "lbg": self.lbg, "ubg": self.ubg})


def wrap_phase(x: np.ndarray) -> np.ndarray:
    """Phases wrapped into [0, 2 pi)."""
    return np.mod(x, 2 * np.pi)


def optimise_phases(swimmer: Swimmer, settings: OptimiseSettings) -> OptimisationResult:
    """Maximise velocity or efficiency over the phases of harmonic strokes of fixed amplitudes."""
    amp = np.asarray(settings.amplitude)
    if settings.rate is not None and np.any(amp > np.asarray(settings.rate)):
        raise ProblemError(
            "optimise.rate", "a harmonic stroke of amplitude A has rate A; raise rate to at least the amplitudes"
        )
    limits = Limits.for_swimmer(swimmer, settings.amplitude, settings.rate, settings.power)
    nlp = PhaseNLP(swimmer, settings)
    rng = np.random.default_rng(settings.seed)
    starts = []
    for _ in range(settings.starts):
        x0 = rng.uniform(0, 2 * np.pi, swimmer.n_arms)
        x0[-1] = 0.0
        starts.append(("random", x0))
    run = run_starts(starts, nlp.solve, lambda kind, x0, x: (x, nlp.value(x), None, 1.0), 1)
    best_phi, best_value = run.best_x, run.best_value
    if best_phi is None:
        best_phi, best_value = np.zeros(swimmer.n_arms), 0.0
    stroke = harmonic_stroke(best_phi, amp)
    if velocity_coefficient(swimmer, stroke) < 0:  # time reversal: phases -> -phases
        best_phi = -best_phi
        stroke = harmonic_stroke(best_phi, amp)
    diffs = wrap_phase(best_phi[:-1] - best_phi[1:])
    check = check_limits(swimmer, stroke, limits, 320).to_dict()
    check["collocation_points"] = None
    return OptimisationResult(
        settings.objective,
        float(best_value),
        run.status,
        stroke,
        limits,
        run.records,
        [{"harmonics": 1, "value": float(best_value), "status": str(run.status)}],
        check,
        run.seconds,
        nlp.build_seconds,
        run.iterations,
        phase_differences=diffs.tolist(),
    )


def optimise_min_power(swimmer: Swimmer, settings: OptimiseSettings) -> OptimisationResult:
    """Least-power stroke with velocity coefficient at least ``settings.target_velocity``.

    Without active limits the optimum is exact: the generalised eigenvector of ``(Q_v, Q_p)``
    scaled to the target, with ``p = v / lambda_max`` (:func:`optstroke.convex.min_power_stroke`).
    When that stroke breaks a limit, IPOPT minimises ``p`` subject to ``v >= target`` and the
    collocation limits, from the eigen stroke (scaled into the limits) and random starts.
    """
    import casadi as ca

    from optstroke.convex import min_power_stroke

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
    g = ca.vertcat(ca.mtimes(ca.DM(a), x), ca.bilin(ca.DM(qv), x, x))
    solver = ca.nlpsol(
        "power", "ipopt", {"x": x, "f": ca.bilin(ca.DM(qp), x, x), "g": g}, _ipopt_options(settings, False)
    )
    build = time.perf_counter() - t0
    bounds = {"lbg": np.append(lbg, target), "ubg": np.append(ubg, np.inf)}
    rng = np.random.default_rng(settings.seed)
    starts = [("eigen, scaled into the limits", to_vector(eigen.scaled(feasible_scale(swimmer, eigen, limits, fine))))]
    for _ in range(settings.starts - 1):
        s = FourierStroke(rng.normal(size=(swimmer.n_arms, k)), rng.normal(size=(swimmer.n_arms, k)))
        starts.append(("random", to_vector(_orient(s, swimmer).scaled(0.5 * feasible_scale(swimmer, s, limits, fine)))))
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


def optimise(swimmer: Swimmer, settings: OptimiseSettings, ladder: list[int] | None = None) -> OptimisationResult:
    """Best stroke of the problem at leading order (phase-only or Fourier)."""
    if settings.model != "leading":
        from optstroke.exact_optimise import optimise_exact

        return optimise_exact(swimmer, settings)
    if settings.objective == "power":
        return optimise_min_power(swimmer, settings)
    if settings.phase_only:
        return optimise_phases(swimmer, settings)
    return optimise_fourier(swimmer, settings, ladder)


__all__ = [
    "FourierNLP",
    "OptimisationResult",
    "PhaseNLP",
    "optimise",
    "optimise_fourier",
    "optimise_min_power",
    "optimise_phases",
]
