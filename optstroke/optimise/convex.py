"""Convex subproblems with cvxpy: block-coordinate methods, a second solver independent of IPOPT.

With every arm but one fixed, ``v`` is affine in the free arm's coefficients (the coupling
matrix W has a zero diagonal; physics notes, "Structure"). Maximising it is an LP under
amplitude and rate limits, or an SOCP with a power budget; cycling over the arms is a
block-coordinate ascent. The same blocks give a block descent for least power.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from optstroke.optimise.limits import Limits, arm_matrices
from optstroke.optimise.status import Status, from_cvxpy
from optstroke.physics.leading_order import from_vector, power_form, to_vector, velocity_form
from optstroke.physics.stroke import FourierStroke
from optstroke.physics.swimmer import Swimmer


class ArmSubproblem:
    """One arm's convex subproblem, compiled once (DPP) and re-solved for every arm and sweep.

    ``maximise c^T y`` (``sense="velocity"``) or ``minimise p(y)`` subject to
    ``c^T y = t`` (``sense="power"``), with the arm's amplitude, no-contact and rate
    limits on the collocation grid, and, for the velocity, an optional power budget.
    """

    def __init__(self, harmonics: int, points: int, with_power: bool, sense: str = "velocity") -> None:
        import cvxpy as cp

        _, e, d = arm_matrices(harmonics, points)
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
        cons = [e @ self.y >= self.low, e @ self.y <= self.high, cp.abs(d @ self.y) <= self.rate]
        # p(y) = power_scale^2 |diag(k) y|^2 + power_linear^T y + constant
        power = cp.sum_squares(self.power_scale * cp.multiply(dk, self.y)) + self.power_linear @ self.y
        if sense == "velocity":
            if with_power:
                cons.append(power <= self.power_budget)
            objective: cp.Maximize | cp.Minimize = cp.Maximize(self.c @ self.y)
        else:
            cons.append(self.c @ self.y == self.target)
            objective = cp.Minimize(power)
        self.problem = cp.Problem(objective, cons)
        self.sense = sense
        self.points = points

    def load_arm(
        self, limits: Limits, arm: int, sl: slice, qv: np.ndarray, qp: np.ndarray, x: np.ndarray
    ) -> np.ndarray:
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
        import cvxpy as cp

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


def _arm_slices(n_arms: int, harmonics: int) -> list[slice]:
    return [slice(2 * harmonics * a, 2 * harmonics * (a + 1)) for a in range(n_arms)]


def block_ascent(
    swimmer: Swimmer,
    limits: Limits,
    start: FourierStroke,
    points: int,
    max_sweeps: int = 500,
    tolerance: float = 1e-10,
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
    """
    t0 = time.perf_counter()
    harmonics = start.harmonics
    qv, qp = velocity_form(swimmer, harmonics), power_form(swimmer, harmonics)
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
        status = Status.NOT_CONVERGED
    return BlockAscentResult(
        from_vector(x, swimmer.n_arms), history[-1], status, sweeps, solves, time.perf_counter() - t0, history
    )


def block_power_descent(
    swimmer: Swimmer, limits: Limits, start: FourierStroke, points: int, target: float, sweeps: int = 50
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
