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

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import scipy.sparse as sp

from optstroke.optimise.core import objectives
from optstroke.optimise.core.limits import Limits
from optstroke.optimise.core.objectives import Objective, VectorObjective
from optstroke.optimise.core.status import Status
from optstroke.optimise.leading.arm_lp import ArmLPs
from optstroke.physics.forms import Forms

#: Relative Frank-Wolfe gap ``g^T (y - x) / |v|`` below which the ascent has converged.
GAP_TOLERANCE = 1e-12


def csr_forms(swimmer: Forms, harmonics: int) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """``Q_v`` and ``Q_p`` (:func:`optstroke.physics.line.leading_order.velocity_form`, ``power_form``) built sparse.

    The same entries as the dense forms, so the same sparse matrices: at N = 64, K = 32 the dense ``Q_v`` took 2 s.
    """
    k = sp.diags(np.arange(1.0, harmonics + 1))
    e12 = sp.bmat([[None, k], [sp.csr_matrix((harmonics, harmonics)), None]], format="csr")
    ws = swimmer.coupling_matrix - swimmer.coupling_matrix.T
    q = (0.25 * (sp.kron(ws, e12) + sp.kron(ws.T, e12.T))).tocsr()
    k2 = np.arange(1.0, harmonics + 1) ** 2
    qp = (0.5 * sp.kron(swimmer.gram_matrix, sp.diags(np.concatenate([k2, k2])))).tocsr()
    for m in (q, qp):
        m.eliminate_zeros()
        m.sort_indices()
    return q, qp


class SmoothObjective(Protocol):
    """A smooth objective of the coefficient vector: its value and gradient (e.g. a finite-amplitude model)."""

    def value(self, x: np.ndarray) -> float:
        """The objective at ``x``."""
        ...

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """Its gradient at ``x``."""
        ...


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
    raw: np.ndarray | None = None  # the refinement's ascent point behind ``x`` (before scaling into the limits)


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
        A registered objective or its name (:mod:`optstroke.optimise.core.objectives`) on these forms: the
        velocity with the exact line search of the quadratic, the efficiency with that of the rational function
        (the ``fallback`` always finishes its ascent, since its optima lie on faces); or a
        :class:`SmoothObjective` (e.g. a finite-amplitude model), with a bounded scalar line search.
    cuts
        Make every step LP semi-infinite: the limits hold at every time, by exact peak rows
        (:class:`optstroke.optimise.leading.arm_lp.ArmLPs`); ``points`` is then the grid of the base rows.
    """

    def __init__(
        self,
        swimmer: Forms,
        limits: Limits,
        harmonics: int,
        points: int,
        max_lps: int = 60,
        fallback: Callable[[np.ndarray], tuple[np.ndarray, Status, str, int, float]] | None = None,
        objective: str | Objective | SmoothObjective = "velocity",
        cuts: bool = False,
        cut_tolerance: float | None = None,
    ) -> None:
        if limits.power is not None:
            raise ValueError("the sequential LP handles linear limits only; a power budget needs IPOPT")
        t0 = time.perf_counter()
        self.swimmer, self.limits, self.harmonics, self.points = swimmer, limits, harmonics, points
        self.max_lps = max_lps
        self.fallback = fallback
        self.added_rows = 0
        self.q, self.qp = csr_forms(swimmer, harmonics)
        self.rho = swimmer.rho
        if isinstance(objective, str):
            objective = objectives.named(objective)
        self.objective = objective
        self.f = objective.on_forms(self.q, self.qp, self.rho) if isinstance(objective, Objective) else objective
        self.n = 2 * swimmer.n_arms * harmonics
        self.lp = ArmLPs(limits, harmonics, points, cuts, cut_tolerance)
        self.lp_status = Status.OPTIMAL
        self.peak_rows = 0  # peak rows the step LPs of the last ascent added (semi-infinite, with ``cuts``)
        self.build_seconds = time.perf_counter() - t0

    def load(self) -> None:
        """Every arm's LP afresh (its grid rows and the refinement's peak rows), discarding any basis."""
        self.lp.load()

    @property
    def row_duals(self) -> np.ndarray | None:
        """Row duals of the last step LP, in the order of :meth:`rows` (None before the first)."""
        return self.lp.row_duals() if all(d.size for d in self.lp.duals) else None

    def rows(self) -> tuple[sp.csc_matrix, np.ndarray, np.ndarray]:
        """The rows ``lower <= A y <= upper`` of the step LP as it stands (grid, refinement and peak rows)."""
        return self.lp.rows()

    def value(self, x: np.ndarray) -> float:
        """The objective at ``x``: ``v = x^T Q_v x``, ``e = rho v^2 / p``, or the given one."""
        return float(self.f.value(x))

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """Gradient of :meth:`value`."""
        return np.asarray(self.f.gradient(x), float).ravel()

    def step(self, x: np.ndarray, d: np.ndarray, gap: float) -> float:
        """Line search: the ``t`` in [0, 1] that maximises the objective along ``x + t d`` (exact for v and e).

        A smooth objective with a ``line_search(x, d, gap)`` method does its own; any other gets scipy's bounded
        scalar search.
        """
        exact = self.f.line_maximum(x, d, gap) if isinstance(self.f, VectorObjective) else None
        if exact is not None:
            return exact
        search = getattr(self.f, "line_search", None)
        if search is not None:
            return float(search(x, d, gap))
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

    def linear_maximiser(self, c: np.ndarray) -> np.ndarray | None:
        """The vertex maximising ``c^T y`` over the polytope, arm by arm (None if HiGHS fails)."""
        y = self.lp.maximise(c)
        self.peak_rows = self.lp.cut_rows
        if y is None:
            self.lp_status = Status.INFEASIBLE if self.lp.status == "infeasible" else Status.SOLVER_ERROR
        return y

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
        finish = isinstance(self.f, VectorObjective) and self.f.finish_with_fallback
        if self.fallback is not None and (r.status == Status.NOT_CONVERGED or finish):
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
        a = self.rows()[0]
        candidates = [self.row_duals, -self.row_duals]  # whatever HiGHS's sign convention for a maximisation
        residuals = [float(np.max(np.abs(a.T @ lam - g))) / scale for lam in candidates]
        pick = int(np.argmin(residuals))
        return candidates[pick], residuals[pick]

    def add_peak_rows(self, x: np.ndarray) -> int:
        """Add to the LP one row at the exact peak of every lobe that ``x`` breaks (kept for later ascents)."""
        bad = self.lp.violated_peak_rows(np.asarray(x, float).reshape(self.swimmer.n_arms, -1))
        added = 0
        for alpha, (rows, lower, upper) in bad.items():
            self.lp.add_rows(alpha, rows, lower, upper, persistent=True)
            added += rows.shape[0]
        self.added_rows += added
        return added

    def refine(self, x: np.ndarray, scale: Callable[[np.ndarray], float], rounds: int = 4, max_lps: int = 60) -> Ascent:
        """Semi-infinite from ``x``: the step LPs hold the limits at every time, then peak rows at 1e-12.

        Every round first adds, for good, a row at the exact peak of every lobe that the point breaks
        by more than 1e-12, then ascends from the point scaled into the limits, every step LP adding a
        row at the peak of each lobe that breaks a limit (:class:`optstroke.optimise.leading.arm_lp.ArmLPs`, to
        its cut tolerance). The first round starts from ``x`` scaled into the limits: from ``x`` itself,
        a collocation optimum outside them, the ascent would stop at once (no LP vertex inside the
        limits is better), after the most expensive LP of the refinement. ``scale(x)`` is the factor
        that brings ``x`` within the limits; the value never falls below that of the scaled ``x``.
        Stops when no peak breaks a limit, when a round gains nothing, or after ``rounds``.
        """
        t0 = time.perf_counter()
        self.lp.cuts = True
        limit, self.max_lps = self.max_lps, max(self.max_lps, max_lps)
        best = Ascent(x * scale(x), self.value(x * scale(x)), 0, 0.0, Status.OPTIMAL, 0.0)
        lps = 0
        start = best.x
        try:
            for round_ in range(rounds):
                if self.add_peak_rows(x) == 0 and round_:
                    break
                r = self.ascend(start)
                lps += r.lps
                if r.status in (Status.SOLVER_ERROR, Status.INFEASIBLE):
                    break
                x = r.x
                candidate = x * scale(x)
                value = self.value(candidate)
                if value <= best.value and round_:
                    break
                if value > best.value:
                    best = Ascent(candidate, value, 0, r.gap, r.status, 0.0, x)
                start = candidate
        finally:
            self.max_lps = limit
        best.lps, best.seconds = lps, time.perf_counter() - t0
        return best
