"""Convex subproblems with cvxpy: block-coordinate methods, a second solver independent of IPOPT.

With every arm but one fixed, ``v`` is affine in the free arm's coefficients (the coupling
matrix W has a zero diagonal; physics notes, "Structure"). Maximising it is an LP under
amplitude and rate limits, or an SOCP with a power budget; cycling over the arms is a
block-coordinate ascent. The same blocks give a block descent for least power.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from optstroke.optimise.core.lazy_cvxpy import cvxpy
from optstroke.optimise.core.limits import Limits
from optstroke.optimise.core.status import Status, from_cvxpy
from optstroke.optimise.leading.slp import csr_forms
from optstroke.physics.forms import Forms
from optstroke.physics.fourier_basis import grid_arm_basis
from optstroke.physics.line.leading_order import from_vector, power_form, to_vector, velocity_form
from optstroke.physics.stroke import FourierStroke


class ArmSubproblem:
    """One arm's convex subproblem, compiled once (DPP) and re-solved for every arm and sweep.

    ``maximise c^T y`` (``sense="velocity"``) or ``minimise p(y)`` subject to
    ``c^T y = t`` (``sense="power"``), with the arm's amplitude, no-contact and rate
    limits on the collocation grid, and, for the velocity, an optional power budget.
    """

    def __init__(self, harmonics: int, points: int, with_power: bool, sense: str = "velocity") -> None:
        cp = cvxpy()

        e, d = grid_arm_basis(harmonics, points)
        n = 2 * harmonics
        self.y = cp.Variable(n)
        self.c = cp.Parameter(n)
        self.low = cp.Parameter(points)
        self.high = cp.Parameter(points)
        self.rate = cp.Parameter(nonneg=True)
        self.target = cp.Parameter()
        self.power_scale = cp.Parameter(nonneg=True)
        self.power_linear = cp.Parameter(n)
        self.power_budget = cp.Parameter()
        k = np.arange(1, harmonics + 1)
        dk = np.concatenate([k, k]).astype(float)
        rate = d @ self.y  # two rows, not abs(): the same LP, about 30 % faster in Clarabel (K = 32)
        cons = [e @ self.y >= self.low, e @ self.y <= self.high, rate <= self.rate, rate >= -self.rate]
        # p(y) = power_scale^2 |diag(k) y|^2 + power_linear^T y + constant
        power = cp.sum_squares(self.power_scale * cp.multiply(dk, self.y)) + self.power_linear @ self.y
        if sense == "velocity":
            if with_power:
                cons.append(power <= self.power_budget)
            objective: Any = cp.Maximize(self.c @ self.y)
        else:
            cons.append(self.c @ self.y == self.target)
            objective = cp.Minimize(power)
        self.problem = cp.Problem(objective, cons)
        self.sense = sense
        self.points = points

    def load_arm(self, limits: Limits, arm: int, sl: slice, qv: Any, qp: Any, x: np.ndarray) -> np.ndarray:
        """Fix every arm but ``arm`` (coefficients ``x[sl]``) at ``x`` and load the free arm's data.

        Returns ``x`` with the free arm zeroed.

        ``v`` is affine in the free arm (``c``); ``p`` is ``power_scale^2 |diag(k) y|^2 +
        power_linear . y + const``, since the block ``Q_p[arm, arm]`` is ``G_aa/2 diag(k^2, k^2)``.
        """
        rest = x.copy()
        rest[sl] = 0.0
        low, high = limits.amplitude_interval()
        self.c.value = 2.0 * (qv[sl] @ rest)
        self.low.value = np.full(self.points, low[arm])
        self.high.value = np.full(self.points, high[arm])
        self.rate.value = float(limits.rate[arm]) if limits.rate is not None else 1e6
        self.power_scale.value = float(np.sqrt(qp[sl, sl][0, 0]))
        self.power_linear.value = 2.0 * (qp[sl] @ rest)
        return rest

    def solve(self) -> tuple[np.ndarray | None, Status]:
        """Solve with Clarabel; a cvxpy SolverError becomes ``solver_error``."""
        cp = cvxpy()

        try:
            self.problem.solve(solver=cp.CLARABEL)
        except cp.error.SolverError:
            return None, Status.SOLVER_ERROR
        status = from_cvxpy(self.problem.status)
        if self.y.value is None:
            return None, status
        return np.asarray(self.y.value, float), status


@dataclass
class BlockAscentResult:
    """Outcome of block-coordinate ascent."""

    stroke: FourierStroke
    value: float
    status: Status
    sweeps: int
    solves: int
    seconds: float
    history: list[float]

    def to_dict(self) -> dict[str, object]:
        """Plain-data form (without the stroke)."""
        return {
            "value": self.value,
            "status": str(self.status),
            "sweeps": self.sweeps,
            "solves": self.solves,
            "seconds": self.seconds,
        }


#: Coefficients above which the block-ascent cross-check makes one sweep over the arms (each arm's LP once, from the
#: optimum) instead of sweeping to convergence: at N = 10, K = 32 (576) one arm's Clarabel LP takes 0.15-0.3 s and
#: the full ascent took 12 s, 5 sweeps that each gained less than its grid relaxes. One sweep still flags a stroke
#: that any arm alone can improve (tests/test_cheap_checks.py).
ONE_SWEEP_ABOVE = 400


def block_sweeps(coefficients: int) -> int:
    """Sweeps the block-ascent cross-check makes for this many Fourier coefficients: 500, or 1 above the limit."""
    return 1 if coefficients > ONE_SWEEP_ABOVE else 500


def _arm_slices(n_arms: int, harmonics: int) -> list[slice]:
    return [slice(2 * harmonics * a, 2 * harmonics * (a + 1)) for a in range(n_arms)]


def block_ascent(
    swimmer: Forms,
    limits: Limits,
    start: FourierStroke,
    points: int,
    max_sweeps: int = 500,
    tolerance: float = 1e-10,
    bounded: bool = False,
) -> BlockAscentResult:
    """Maximise ``v`` by cycling LPs (or SOCPs with a power budget) over the arms.

    Parameters
    ----------
    swimmer, limits
        The problem.
    start
        Starting stroke; it should satisfy the limits.
    points
        Collocation points (as for IPOPT).
    max_sweeps, tolerance
        Stop after ``max_sweeps`` cycles or when a cycle gains less than ``tolerance``
        (relative).
    bounded
        ``max_sweeps`` is the plan (a cross-check of that many sweeps), not a limit: reaching it keeps
        the status ``optimal`` instead of ``not_converged``.
    """
    t0 = time.perf_counter()
    harmonics = start.harmonics
    qv, qp = csr_forms(swimmer, harmonics)  # sparse: at N = 64, K = 32 the dense forms cost seconds
    x = to_vector(start).copy()
    slices = _arm_slices(swimmer.n_arms, harmonics)
    sub = ArmSubproblem(harmonics, points, limits.power is not None)
    history = [float(x @ qv @ x)]
    status = Status.OPTIMAL
    solves = sweeps = 0
    for sweep in range(1, max_sweeps + 1):
        sweeps = sweep
        for a, sl in enumerate(slices):
            rest = sub.load_arm(limits, a, sl, qv, qp, x)
            sub.power_budget.value = 0.0 if limits.power is None else float(limits.power - rest @ qp @ rest)
            y, st = sub.solve()
            solves += 1
            if y is None or not st.success:
                status = st if y is None else Status.OPTIMAL_INACCURATE
                if y is None:
                    break
            if y is not None:
                candidate = x.copy()
                candidate[sl] = y
                if candidate @ qv @ candidate >= x @ qv @ x:
                    x = candidate
        history.append(float(x @ qv @ x))
        gain = history[-1] - history[-2]
        if status == Status.SOLVER_ERROR or status == Status.INFEASIBLE:
            break
        if gain <= tolerance * max(1.0, abs(history[-1])):
            break
    else:
        status = status if bounded else Status.NOT_CONVERGED
    return BlockAscentResult(
        from_vector(x, swimmer.n_arms), history[-1], status, sweeps, solves, time.perf_counter() - t0, history
    )


def block_power_descent(
    swimmer: Forms, limits: Limits, start: FourierStroke, points: int, target: float, sweeps: int = 50
) -> BlockAscentResult:
    """Minimise ``p`` arm by arm (a QP per arm, cvxpy) keeping ``v`` at its value at ``start`` (>= target).

    With the other arms fixed, ``v`` is affine in the free arm, so ``v = t`` is one linear
    equality; a cross-check of IPOPT's least-power stroke.
    """
    t0 = time.perf_counter()
    harmonics = start.harmonics
    qv, qp = velocity_form(swimmer, harmonics), power_form(swimmer, harmonics)
    x = to_vector(start).copy()
    level = max(target, float(x @ qv @ x))
    sub = ArmSubproblem(harmonics, points, with_power=False, sense="power")
    history = [float(x @ qp @ x)]
    status, solves, done = Status.OPTIMAL, 0, 0
    for sweep in range(1, sweeps + 1):
        done = sweep
        for a, sl in enumerate(_arm_slices(swimmer.n_arms, harmonics)):
            rest = sub.load_arm(limits, a, sl, qv, qp, x)
            sub.target.value = level - float(rest @ qv @ rest)
            sub.power_budget.value = 0.0
            y, st = sub.solve()
            solves += 1
            if y is None:
                status = st
                break
            candidate = x.copy()
            candidate[sl] = y
            if candidate @ qp @ candidate <= x @ qp @ x:
                x = candidate
        history.append(float(x @ qp @ x))
        if status in (Status.SOLVER_ERROR, Status.INFEASIBLE) or history[-2] - history[-1] <= 1e-10 * history[-1]:
            break
    return BlockAscentResult(
        from_vector(x, swimmer.n_arms), history[-1], status, done, solves, time.perf_counter() - t0, history
    )


class EfficiencySubproblem:
    """One arm's SOCP for the efficiency, compiled once (DPP): ``max v(y) / sqrt(p(y))`` in one solve.

    With every other arm fixed, ``v(y) = c . y + v_0`` is affine and ``p(y) = |s K y + h|^2 + c_0`` a convex
    quadratic (``K = diag(k, k)``, the square completed), so ``v / sqrt(p)`` is quasi-concave. The
    Charnes-Cooper substitution ``y = u / t`` (``t > 0``) makes the ratio homogeneous of degree 0 in ``(u, t)``;
    fixing ``sqrt(p) t <= 1`` turns it into the SOCP ``max c . u + v_0 t`` subject to
    ``|(s K u + h t, sqrt(c_0) t)| <= 1`` and the arm's limits times ``t``, whose optimum is the arm's exact
    maximum of ``v / sqrt(p)`` (when positive).
    """

    def __init__(self, harmonics: int, points: int, with_power: bool) -> None:
        cp = cvxpy()

        e, d = grid_arm_basis(harmonics, points)
        n = 2 * harmonics
        k = np.arange(1, harmonics + 1)
        self.dk = np.concatenate([k, k]).astype(float)
        self.u = cp.Variable(n)
        self.t = cp.Variable(nonneg=True)
        self.c = cp.Parameter(n)
        self.v0 = cp.Parameter()
        self.low = cp.Parameter(points)
        self.high = cp.Parameter(points)
        self.rate = cp.Parameter(nonneg=True)
        self.scale = cp.Parameter(nonneg=True)  # s
        self.shift = cp.Parameter(n)  # h
        self.rest = cp.Parameter(nonneg=True)  # sqrt(c_0)
        self.root_budget = cp.Parameter(nonneg=True)  # sqrt(power budget)
        shifted = self.scale * cp.multiply(self.dk, self.u) + self.shift * self.t
        root_power = cp.norm(cp.hstack([shifted, cp.reshape(self.rest * self.t, (1,), "C")]))  # sqrt(p(u / t)) t
        cons = [
            root_power <= 1.0,
            e @ self.u >= self.low * self.t,
            e @ self.u <= self.high * self.t,
            cp.abs(d @ self.u) <= self.rate * self.t,
        ]
        if with_power:
            cons.append(root_power <= self.root_budget * self.t)
        self.problem = cp.Problem(cp.Maximize(self.c @ self.u + self.v0 * self.t), cons)
        self.points = points

    def load_arm(self, limits: Limits, arm: int, sl: slice, qv: np.ndarray, qp: np.ndarray, x: np.ndarray) -> None:
        """Fix every arm but ``arm`` at ``x``: ``v(y) = c . y + v_0`` and ``p(y) = |s K y + h|^2 + c_0``."""
        rest = x.copy()
        rest[sl] = 0.0
        low, high = limits.amplitude_interval()
        self.c.value = 2.0 * (qv[sl] @ rest)
        self.v0.value = float(rest @ qv @ rest)
        self.low.value = np.full(self.points, low[arm])
        self.high.value = np.full(self.points, high[arm])
        self.rate.value = float(limits.rate[arm]) if limits.rate is not None else 1e6
        s = float(np.sqrt(qp[sl, sl][0, 0]))
        h = (qp[sl] @ rest) / (s * self.dk)  # 2 (Q_p rest)_sl / (2 s k)
        self.scale.value, self.shift.value = s, h
        self.rest.value = float(np.sqrt(max(float(rest @ qp @ rest) - float(h @ h), 0.0)))
        self.root_budget.value = float(np.sqrt(limits.power)) if limits.power is not None else 0.0

    def maximise(
        self, limits: Limits, arm: int, sl: slice, qv: np.ndarray, qp: np.ndarray, x: np.ndarray
    ) -> tuple[np.ndarray, int, Status]:
        """Best ``x`` over arm ``arm`` (the others fixed): one SOCP (Charnes-Cooper). Returns ``x``, solves, status.

        The arm's point is replaced only when it raises ``v / sqrt(p)``: the ascent never goes down.
        """
        cp = cvxpy()

        self.load_arm(limits, arm, sl, qv, qp, x)
        try:
            self.problem.solve(solver=cp.CLARABEL)
        except cp.error.SolverError:
            return x, 1, Status.SOLVER_ERROR
        status = from_cvxpy(self.problem.status)
        t = self.t.value
        if self.u.value is None or t is None or not float(t) > 0:
            return x, 1, status if not status.success else Status.SOLVER_ERROR
        candidate = x.copy()
        candidate[sl] = np.asarray(self.u.value, float) / float(t)
        if velocity_per_root_power(candidate, qv, qp) > velocity_per_root_power(x, qv, qp):
            x = candidate
        return x, 1, status if status.success else Status.OPTIMAL_INACCURATE


def velocity_per_root_power(x: np.ndarray, qv: np.ndarray, qp: np.ndarray) -> float:
    """``v / sqrt(p)`` of a coefficient vector (0 at rest); the efficiency is ``rho`` times its square."""
    p = float(x @ qp @ x)
    return float(x @ qv @ x) / float(np.sqrt(p)) if p > 0 else 0.0


def block_efficiency_ascent(
    swimmer: Forms,
    limits: Limits,
    start: FourierStroke,
    points: int,
    max_sweeps: int = 200,
    tolerance: float = 1e-10,
) -> BlockAscentResult:
    """Maximise the efficiency ``e = rho v^2 / p`` arm by arm: one SOCP per arm (Charnes-Cooper).

    ``v / sqrt(p)`` is quasi-concave in one arm's coefficients (``v`` affine, ``p`` convex quadratic),
    so each arm's maximum under the arm's collocation limits is one SOCP (:meth:`EfficiencySubproblem.maximise`).

    Parameters
    ----------
    swimmer, limits
        The problem.
    start
        Starting stroke, inside the limits; it is time-reversed first if it swims backwards.
    points
        Collocation points (as for IPOPT).
    max_sweeps, tolerance
        Stop after ``max_sweeps`` cycles over the arms or when a cycle gains less than ``tolerance``
        (relative).
    """
    t0 = time.perf_counter()
    harmonics = start.harmonics
    qv, qp = velocity_form(swimmer, harmonics), power_form(swimmer, harmonics)
    x = to_vector(start).copy()
    if x @ qv @ x < 0:  # time reversal b -> -b: the same efficiency, swimming forwards
        x = to_vector(FourierStroke(start.cos, -start.sin))

    sub = EfficiencySubproblem(harmonics, points, limits.power is not None)
    history = [swimmer.rho * velocity_per_root_power(x, qv, qp) ** 2]
    status = Status.OPTIMAL
    solves = sweeps = 0
    for sweep in range(1, max_sweeps + 1):
        sweeps = sweep
        for a, sl in enumerate(_arm_slices(swimmer.n_arms, harmonics)):
            x, used, st = sub.maximise(limits, a, sl, qv, qp, x)
            solves += used
            if st != Status.OPTIMAL:
                status = st
            if status in (Status.SOLVER_ERROR, Status.INFEASIBLE):
                break
        history.append(swimmer.rho * velocity_per_root_power(x, qv, qp) ** 2)
        if status in (Status.SOLVER_ERROR, Status.INFEASIBLE):
            break
        if history[-1] - history[-2] <= tolerance * max(1e-300, abs(history[-1])):
            break
    else:
        status = Status.NOT_CONVERGED
    return BlockAscentResult(
        from_vector(x, swimmer.n_arms), history[-1], status, sweeps, solves, time.perf_counter() - t0, history
    )
