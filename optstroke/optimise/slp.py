"""Sequential-LP (Frank-Wolfe) ascent over the collocation polytope of the amplitude, rate and no-contact limits.

Solves the velocity ``v = x^T Q_v x`` (paper eq. vel-self-prop-final+; physics notes, "Structure that
makes optimisation easy"), the efficiency ``rho v^2 / p`` (eq. Eff) and the finite-amplitude models
(physics notes, "Finite-amplitude (exact) model"); solver notes, "Where optstroke's solve time went".

Each step maximises the linearisation ``g^T y`` (``g`` the gradient) with HiGHS (ranged rows; the
cost is changed in place so the simplex basis carries over within an ascent; every ascent starts
from a fresh LP, so results do not depend on the order of the starts), then takes a line search
along ``y - x`` (exact for the quadratic and the rational efficiency). A converged ascent ends at a
vertex whose LP returns itself: a KKT point of the collocation problem, with the LP's row duals as
its multipliers. Fine-grid constraint generation adds the rows of the check grid that a point
violates and ascends again.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import scipy.sparse as sp

from optstroke.optimise.limits import Limits, linear_constraints, time_matrices
from optstroke.optimise.status import Status
from optstroke.physics.forms import Forms
from optstroke.physics.leading_order import power_form, velocity_form
from optstroke.physics.stroke import sample_times

#: Relative Frank-Wolfe gap ``g^T (y - x) / |v|`` below which the ascent has converged.
GAP_TOLERANCE = 1e-12


class Objective(Protocol):
    """A smooth objective of the coefficient vector: its value and gradient (e.g. a finite-amplitude model)."""

    def value(self, x: np.ndarray) -> float:
        """The objective at ``x``."""
        ...

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """Its gradient at ``x``."""
        ...


@contextlib.contextmanager
def silent_stdout() -> Iterator[None]:
    """Send file descriptor 1 to /dev/null: HiGHS prints its banner there when the first instance is made."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def new_highs() -> Any:
    """A silent, single-threaded HiGHS instance."""
    import highspy

    with silent_stdout():
        h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("threads", 1)
    return h


@dataclass
class Ascent:
    """One ascent: the point reached, its value, LPs solved and the last Frank-Wolfe gap.

    Attributes
    ----------
    x
        The point reached (a vertex of the collocation polytope when ``converged``).
    value
        ``x^T Q_v x``.
    lps
        LPs solved (the last one only confirms the point).
    gap
        Last Frank-Wolfe gap ``g^T (y - x)``, ``g = 2 Q_v x``: the largest first-order gain left.
    status
        ``optimal`` when the gap fell below :data:`GAP_TOLERANCE`, ``not_converged`` at the
        step limit, ``infeasible`` when the limits conflict, ``solver_error`` when HiGHS failed.
    seconds
        Wall time.
    """

    x: np.ndarray
    value: float
    lps: int
    gap: float
    status: Status
    seconds: float


class SequentialLP:
    """The collocation problem of one K as a HiGHS LP (built once) and the ascent over it.

    Parameters
    ----------
    swimmer, limits
        The problem; ``limits.power`` must be None.
    harmonics, points
        K and the number of collocation points.
    max_lps
        Step limit of one ascent. The ascent converges in a few LPs when the optimum is a
        vertex; on a face of the polytope it zigzags, and ``fallback`` takes over.
    fallback
        Optional solve (IPOPT) from the point where the ascent stopped without converging.
    objective
        ``"velocity"`` (``v``, exact line search of the quadratic), ``"efficiency"``
        (``e = rho v^2 / p``, exact line search of the rational function; the ``fallback``
        always finishes the ascent, since its optima lie on faces), or an :class:`Objective`
        (a bounded scalar line search).
    """

    def __init__(
        self,
        swimmer: Forms,
        limits: Limits,
        harmonics: int,
        points: int,
        max_lps: int = 60,
        fallback: Callable[[np.ndarray], tuple[np.ndarray, Status, str, int, float]] | None = None,
        objective: str | Objective = "velocity",
    ) -> None:
        import highspy

        if limits.power is not None:
            raise ValueError("the sequential LP handles linear limits only; a power budget needs IPOPT")
        t0 = time.perf_counter()
        self.swimmer, self.limits, self.harmonics, self.points = swimmer, limits, harmonics, points
        self.max_lps = max_lps
        self.fallback = fallback
        self.added_rows = 0
        self.objective = objective
        self.q = sp.csr_matrix(velocity_form(swimmer, harmonics))
        self.qp = sp.csr_matrix(power_form(swimmer, harmonics))
        self.rho = swimmer.rho
        a, self.lower, self.upper = linear_constraints(limits, harmonics, points)
        self.a = sp.csc_matrix(a)
        n = self.a.shape[1]
        self.n = n
        self.highs = new_highs()
        self.highs.setOptionValue("presolve", "off")  # presolve would discard the basis carried between steps
        self.load()
        self._optimal = highspy.HighsModelStatus.kOptimal
        self._infeasible = highspy.HighsModelStatus.kInfeasible
        self.lp_status = Status.OPTIMAL
        self._columns = np.arange(n, dtype=np.int32)
        self.row_duals: np.ndarray | None = None
        self.build_seconds = time.perf_counter() - t0

    def load(self) -> None:
        """Pass the LP (rows ``lower <= A y <= upper``, free columns) to HiGHS afresh, discarding any basis."""
        import highspy

        lp = highspy.HighsLp()
        lp.num_col_, lp.num_row_ = self.n, self.a.shape[0]
        lp.col_cost_ = np.zeros(self.n)
        lp.col_lower_ = np.full(self.n, -highspy.kHighsInf)
        lp.col_upper_ = np.full(self.n, highspy.kHighsInf)
        lp.row_lower_ = np.asarray(self.lower, float)
        lp.row_upper_ = np.asarray(self.upper, float)
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_ = self.a.indptr
        lp.a_matrix_.index_ = self.a.indices
        lp.a_matrix_.value_ = self.a.data
        lp.sense_ = highspy.ObjSense.kMaximize
        self.highs.passModel(lp)

    def value(self, x: np.ndarray) -> float:
        """``v = x^T Q_v x``, ``e = rho v^2 / p`` for the efficiency, or the given objective."""
        if not isinstance(self.objective, str):
            return float(self.objective.value(x))
        v = float(x @ (self.q @ x))
        if self.objective == "velocity":
            return v
        p = float(x @ (self.qp @ x))
        return self.rho * v * v / p if p > 0 else 0.0

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """Gradient of :meth:`value`."""
        if not isinstance(self.objective, str):
            return np.asarray(self.objective.gradient(x), float).ravel()
        gv = 2.0 * (self.q @ x)
        if self.objective == "velocity":
            return gv
        v, p = float(x @ (self.q @ x)), float(x @ (self.qp @ x))
        return self.rho * (2.0 * v * gv / p - v * v * 2.0 * (self.qp @ x) / p**2)

    def step(self, x: np.ndarray, d: np.ndarray, gap: float) -> float:
        """Line search: the ``t`` in [0, 1] that maximises the objective along ``x + t d`` (exact for v and e)."""
        if not isinstance(self.objective, str):
            from scipy.optimize import minimize_scalar

            line = minimize_scalar(
                lambda t: -self.value(x + t * d),
                bounds=(0.0, 1.0),
                method="bounded",
                options={"xatol": 1e-9, "maxiter": 60},
            )
            ts = [0.0, 1.0, float(line.x)]
            values = [self.value(x + t * d) for t in ts]
            return ts[int(np.argmax(values))]
        cv = float(d @ (self.q @ d))  # v(t) = v0 + t bv + t^2 cv
        if self.objective == "velocity":  # v(t) = v + t gap + t^2 cv
            return 1.0 if cv >= 0 else min(1.0, gap / (-2.0 * cv))
        v0, bv = float(x @ (self.q @ x)), 2.0 * float(x @ (self.q @ d))
        p0, bp, cp = float(x @ (self.qp @ x)), 2.0 * float(x @ (self.qp @ d)), float(d @ (self.qp @ d))
        # e'(t) = 0 where v = 0 or 2 v' p - v p' = 0 (a cubic); candidates and the ends of [0, 1]
        vpoly, ppoly = np.array([cv, bv, v0]), np.array([cp, bp, p0])
        cubic = np.polysub(2.0 * np.polymul(np.polyder(vpoly), ppoly), np.polymul(vpoly, np.polyder(ppoly)))
        roots = np.concatenate([np.roots(cubic), np.roots(vpoly)]) if np.any(cubic) else np.roots(vpoly)
        ts = [0.0, 1.0] + [float(r.real) for r in roots if abs(r.imag) < 1e-12 and 0.0 < r.real < 1.0]
        values = [self.value(x + t * d) for t in ts]
        return ts[int(np.argmax(values))]

    def linear_maximiser(self, c: np.ndarray) -> np.ndarray | None:
        """The vertex maximising ``c^T y`` over the collocation polytope (None if HiGHS fails)."""
        self.highs.changeColsCost(self.n, self._columns, np.asarray(c, float))
        self.highs.run()
        status = self.highs.getModelStatus()
        if status != self._optimal:
            self.lp_status = Status.INFEASIBLE if status == self._infeasible else Status.SOLVER_ERROR
            return None
        sol = self.highs.getSolution()
        self.row_duals = np.array(sol.row_dual)
        return np.array(sol.col_value)

    def ascend(self, x0: np.ndarray) -> Ascent:
        """Frank-Wolfe ascent from ``x0`` with the exact line search of the quadratic."""
        t0 = time.perf_counter()
        self.load()  # every ascent starts from the same fresh LP: results do not depend on what ran before
        x = np.asarray(x0, float).copy()
        f = self.value(x)
        gap = np.inf
        for lps in range(1, self.max_lps + 1):
            g = self.gradient(x)
            y = self.linear_maximiser(g)
            if y is None:
                return Ascent(x, f, lps, gap, self.lp_status, time.perf_counter() - t0)
            d = y - x
            gap = float(g @ d)
            if gap <= GAP_TOLERANCE * max(abs(f), 1e-300):
                return Ascent(x, f, lps, max(gap, 0.0), Status.OPTIMAL, time.perf_counter() - t0)
            t = self.step(x, d, gap)
            if t == 0.0:  # no gain along the LP direction (efficiency): a stationary point of the line
                return Ascent(x, f, lps, gap, Status.NOT_CONVERGED, time.perf_counter() - t0)
            x = x + t * d
            f = self.value(x)
        return Ascent(x, f, self.max_lps, gap, Status.NOT_CONVERGED, time.perf_counter() - t0)

    def solve(self, x0: np.ndarray) -> tuple[np.ndarray, Status, str, int, float]:
        """One ascent, in the form of a multistart solve: point, status, detail, LPs, seconds."""
        r = self.ascend(x0)
        detail = f"frank-wolfe gap {r.gap:.3g} after {r.lps} LPs"
        if r.status in (Status.INFEASIBLE, Status.SOLVER_ERROR):
            detail = f"highs: {r.status} LP"
        if self.fallback is not None and (r.status == Status.NOT_CONVERGED or self.objective == "efficiency"):
            x, status, ret, iters, secs = self.fallback(r.x)
            if status.success and self.value(x) >= r.value:
                return x, status, f"{detail}, then ipopt: {ret}", r.lps + iters, r.seconds + secs
        return r.x, r.status, detail, r.lps, r.seconds

    def multipliers(self, x: np.ndarray) -> tuple[np.ndarray, float]:
        """Row multipliers ``lam`` of the last LP and the relative stationarity residual.

        ``lam`` is signed so that ``A^T lam = grad f(x)`` at a KKT point (a row at its upper
        bound has ``lam >= 0``, at its lower bound ``lam <= 0``); the residual is
        ``|A^T lam - grad f|_inf / |grad f|_inf``. At a converged ascent the last LP returned
        ``x`` itself, so its duals are the KKT multipliers of the collocation problem at ``x``.
        """
        if self.row_duals is None:
            raise ValueError("no LP solved yet")
        g = self.gradient(x)
        scale = max(float(np.max(np.abs(g))), 1e-300)
        candidates = [self.row_duals, -self.row_duals]  # whatever HiGHS's sign convention for a maximisation
        residuals = [float(np.max(np.abs(self.a.T @ lam - g))) / scale for lam in candidates]
        pick = int(np.argmin(residuals))
        return candidates[pick], residuals[pick]

    def add_fine_rows(self, x: np.ndarray, fine_points: int) -> int:
        """Add to the LP the fine-grid rows that ``x`` violates (constraint generation); returns how many."""
        tau = sample_times(fine_points)
        e, d = time_matrices(self.harmonics, tau)
        na, w = self.swimmer.n_arms, 2 * self.harmonics
        xs = x.reshape(na, w)
        low, high = self.limits.amplitude_interval()
        rows, lower, upper = [], [], []
        tol = 1e-12
        for alpha in range(na):
            lt = e @ xs[alpha]
            bad = (lt > high[alpha] * (1 + tol)) | (lt < low[alpha] - tol * abs(low[alpha]))
            kinds = [(e[bad], low[alpha], high[alpha])]
            if self.limits.rate is not None:
                r = self.limits.rate[alpha]
                dlt = d @ xs[alpha]
                kinds.append((d[np.abs(dlt) > r * (1 + tol)], -r, r))
            for block, lo, hi in kinds:
                if block.shape[0]:
                    full = np.zeros((block.shape[0], na * w))
                    full[:, alpha * w : (alpha + 1) * w] = block
                    rows.append(full)
                    lower.append(np.full(block.shape[0], lo))
                    upper.append(np.full(block.shape[0], hi))
        if not rows:
            return 0
        new = sp.csr_matrix(np.vstack(rows))
        lo_all, hi_all = np.concatenate(lower), np.concatenate(upper)
        self.a = sp.vstack([self.a, new], format="csc")
        self.lower, self.upper = np.concatenate([self.lower, lo_all]), np.concatenate([self.upper, hi_all])
        self.added_rows += new.shape[0]
        return int(new.shape[0])

    def refine(
        self, x: np.ndarray, fine_points: int, scale: Callable[[np.ndarray], float], rounds: int = 8, max_lps: int = 60
    ) -> Ascent:
        """Constraint generation on the fine grid: add the violated fine-grid rows and ascend again, warm.

        ``scale(x)`` is the factor that brings ``x`` within the limits on the fine grid. Each
        round starts from the scaled point, so the value never falls below that of the
        scaled point; it ends when the fine grid holds or after ``rounds`` rounds (of at most
        ``max_lps`` LPs each). A round may gain nothing and the next one gain again.
        """
        t0 = time.perf_counter()
        lps = 0
        best = Ascent(x * scale(x), self.value(x * scale(x)), 0, 0.0, Status.OPTIMAL, 0.0)
        for _ in range(rounds):
            if self.add_fine_rows(x, fine_points) == 0:
                break
            limit, self.max_lps = self.max_lps, max(self.max_lps, max_lps)
            try:
                r = self.ascend(x * scale(x))
            finally:
                self.max_lps = limit
            lps += r.lps
            if r.status in (Status.SOLVER_ERROR, Status.INFEASIBLE):
                break
            x = r.x
            candidate = x * scale(x)
            if self.value(candidate) > best.value:
                best = Ascent(candidate, self.value(candidate), 0, r.gap, r.status, 0.0)
        best.lps, best.seconds = lps, time.perf_counter() - t0
        return best
