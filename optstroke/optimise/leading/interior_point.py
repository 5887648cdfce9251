"""The efficiency ``e = rho v^2 / p`` over the collocation polytope by a primal-dual interior-point method (numpy).

``v = x^T Q_v x`` and ``p = x^T Q_p x`` are quadratic forms (paper eqs. vel-self-prop-final+, G and Eff), so the
exact gradient and Hessian of ``e`` cost a few dense products; every limit involves one arm, so the barrier's
Hessian is block-diagonal. Peak rows (:func:`optstroke.optimise.core.limits.lobe_extrema`) make it semi-infinite.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
from scipy.linalg.lapack import dpotrf as potrf
from scipy.linalg.lapack import dpotrs as potrs

from optstroke.optimise.core.limits import Limits, lobe_extrema
from optstroke.optimise.core.status import Status
from optstroke.optimise.leading.slp import Ascent
from optstroke.physics.forms import Forms
from optstroke.physics.fourier_basis import derivative_rows, grid_arm_basis
from optstroke.physics.line.leading_order import power_form, velocity_form

#: Largest IPM iterations of one solve.
MAX_ITERATIONS = 300
#: Barrier parameter at the start of a cold solve and its floor, times the objective's scale over the rows.
MU_START, MU_FINAL = 1.0, 1e-11
#: Barrier parameter of a warm re-solve (after peak rows were added at a near-optimal point).
MU_WARM = 1e-3
#: Iterations of one warm re-solve of the semi-infinite refinement.
REFINE_ITERATIONS = 80
#: Stationarity tolerance (relative to the gradient) of a converged solve.
TOLERANCE = 1e-10
#: The barrier problem counts as solved at an error below ``KAPPA_EPS mu``; then ``mu <- min(KAPPA_MU mu, mu^1.5)``.
KAPPA_EPS, KAPPA_MU = 10.0, 0.2
#: A solve whose error stays below this at the smallest barrier parameter while ``e`` stops changing (to 1e-13,
#: relative, over :data:`STALL` iterations)) ends ``optimal_inaccurate``: the rounding floor of the Newton system.
ACCEPTABLE, STALL = 1e-6, 5


class EfficiencyIPM:
    """Maximise ``e = rho v^2 / p`` over one K's collocation limits: a primal-dual interior-point method.

    Parameters
    ----------
    swimmer, limits
        The problem (amplitude, rate and no-contact limits; no power budget).
    harmonics, points
        K and the collocation grid of the rows.
    max_iterations
        Iteration limit of one solve (``optimise.max_iter``, at most :data:`MAX_ITERATIONS`).

    Each iteration solves the Newton system of the barrier problem with the exact Hessian of ``e`` (regularised
    until positive definite, so that the step descends the barrier merit function) and takes a backtracking line
    search within the fraction-to-boundary rule; the barrier parameter falls superlinearly once the barrier
    problem is solved to its own accuracy. Every solve is a pure function of its start.
    """

    def __init__(
        self, swimmer: Forms, limits: Limits, harmonics: int, points: int, max_iterations: int = MAX_ITERATIONS
    ) -> None:
        if limits.power is not None:
            raise ValueError("the efficiency IPM handles linear limits only")
        t0 = time.perf_counter()
        self.swimmer, self.limits, self.harmonics, self.points = swimmer, limits, harmonics, points
        self.max_iterations = max_iterations
        self.q = sp.csr_matrix(velocity_form(swimmer, harmonics))
        self.qp = sp.csr_matrix(power_form(swimmer, harmonics))
        self.qd, self.qpd = self.q.toarray(), self.qp.toarray()
        self.rho = swimmer.rho
        # v <= lam p (the largest generalised eigenvalue), so e <= rho lam^2 p: the objective's scale at a start
        self.lam = float(np.max(np.abs(la.eigh(self.qd, self.qpd, eigvals_only=True))))
        self.n_arms = int(limits.amplitude.size)
        self.width = 2 * harmonics
        self.n = self.n_arms * self.width
        self.low, self.high = limits.amplitude_interval()
        e, d = grid_arm_basis(harmonics, points)
        base = [self.one_sided(e, d, alpha) for alpha in range(self.n_arms)]
        self.g3, self.h3 = np.stack([b[0] for b in base]), np.stack([b[1] for b in base])  # (arms, rows, 2K)
        w, blocks = self.width, np.arange(self.n_arms)
        self.diagonal_blocks = (  # flat indices of the arms' diagonal blocks in an n x n matrix
            (blocks[:, None, None] * w + np.arange(w)[None, :, None]) * self.n
            + blocks[:, None, None] * w
            + np.arange(w)[None, None, :]
        ).ravel()
        self.peaks = PeakRows(self.n_arms, harmonics)
        self.added_rows = 0
        self.peak_rows = 0
        self.build_seconds = time.perf_counter() - t0

    def one_sided(self, e: np.ndarray, d: np.ndarray | None, alpha: int) -> tuple[np.ndarray, np.ndarray]:
        """Rows ``G y <= h`` of one arm from value rows ``e`` and rate rows ``d`` (both bounds of each)."""
        rows, bounds = [e, -e], [np.full(e.shape[0], self.high[alpha]), np.full(e.shape[0], -self.low[alpha])]
        if self.limits.rate is not None and d is not None and d.shape[0]:
            rate = float(self.limits.rate[alpha])
            rows += [d, -d]
            bounds += [np.full(d.shape[0], rate), np.full(d.shape[0], rate)]
        return np.vstack(rows), np.concatenate(bounds)

    def value(self, x: np.ndarray) -> float:
        """``e = rho v^2 / p`` (0 at rest)."""
        v = float(x @ (self.q @ x))
        p = float(x @ (self.qp @ x))
        return self.rho * v * v / p if p > 0 else 0.0

    def derivatives(self, x: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """``e``, its gradient and its Hessian (exact, dense)."""
        gv, gp = 2.0 * (self.qd @ x), 2.0 * (self.qpd @ x)
        v, p = 0.5 * float(x @ gv), 0.5 * float(x @ gp)
        r = self.rho
        grad = r * (2.0 * v * gv / p - v * v * gp / p**2)
        # the forms' part, then the rank-2 part u c u^T, u = [g_v, g_p]
        hess = (4.0 * r * v / p) * self.qd - (2.0 * r * v * v / p**2) * self.qpd
        u = np.stack([gv, gp], axis=1)
        c = r * np.array([[2.0 / p, -2.0 * v / p**2], [-2.0 * v / p**2, 2.0 * v * v / p**3]])
        hess += u @ (c @ u.T)
        return r * v * v / p, grad, hess

    def peak_state(self, y: np.ndarray, tau: np.ndarray) -> tuple[Any, ...]:
        """The tracked peaks moved to their maxima, arm by arm and padded: times, rows, slacks, slopes, curvatures.

        A padding row is zero with slack 1 and no curvature: it changes nothing but the count of rows.
        """
        peaks, w = self.peaks, self.width
        t, r, sl, slope, curv = peaks.at(y, tau)
        arm, slot, count = peaks.arm, peaks.slot, peaks.count
        rows, slopes = np.zeros((self.n_arms, count, w)), np.zeros((self.n_arms, count, w))
        slack, curvature = np.ones((self.n_arms, count)), np.full((self.n_arms, count), np.inf)
        rows[arm, slot], slack[arm, slot], slopes[arm, slot], curvature[arm, slot] = r, sl, slope, curv
        return t, rows, slack, slopes, curvature

    def interior(self, x: np.ndarray, margin: float = 1e-9) -> np.ndarray:
        """``x`` scaled (down only) to lie strictly inside every row and tracked peak, by the relative ``margin``."""
        y = x.reshape(self.n_arms, self.width)
        lhs = np.concatenate([apply(self.g3, y).ravel(), self.peaks.values(y)])
        bound = np.concatenate([self.h3.ravel(), self.peaks.bound])
        positive = lhs > 0  # every bound is positive (the zero stroke is strictly inside)
        scale = float(np.min(bound[positive] / lhs[positive])) if np.any(positive) else 1.0
        return x * min(1.0, scale * (1.0 - margin))

    def objective(self, x: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """What the IPM minimises, with its gradient and Hessian: ``-e`` here."""
        value, grad, hess = self.derivatives(x)
        return -value, -grad, -hess

    def objective_value(self, x: np.ndarray) -> float:
        """The value of :meth:`objective` alone (the line search's)."""
        return -self.value(x)

    def objective_scale(self, x: np.ndarray) -> float:
        """``rho lam^2 p(x) >= e(x)``: the objective over it is of order 1 at a start, even near the saddle v = 0."""
        return max(self.rho * self.lam**2 * float(x @ (self.qp @ x)), 1e-300)

    def constraint(self, x: np.ndarray) -> tuple[float, np.ndarray, np.ndarray] | None:
        """A nonlinear constraint ``sigma(x) > 0`` beside the rows: ``sigma``, its gradient and Hessian (none here)."""
        return None

    def correct(self, trial: np.ndarray, sigma: float) -> np.ndarray:
        """A trial point corrected towards :meth:`constraint`'s predicted value ``sigma`` (unchanged here)."""
        return trial

    def prepare(self, x0: np.ndarray) -> np.ndarray | None:
        """The start made strictly feasible (None when it cannot be): scaled inside every row here."""
        return self.interior(np.asarray(x0, float))

    def ipm(self, x0: np.ndarray, mu0: float = MU_START, limit: int | None = None) -> tuple[np.ndarray, Status, int]:
        """The interior-point solve from ``x0`` (made strictly feasible first): point, status, iterations.

        The rows are the grid's and the tracked peaks (:class:`PeakRows`), each peak row moved to its lobe's
        exact peak at every trial point, with the curvature of the peak value in the Newton matrix. Rows are
        held arm by arm in one array (arms, rows, 2K); :meth:`constraint` adds one nonlinear row.
        """
        w, na = self.width, self.n_arms
        tracked = self.peaks.size > 0
        m = self.h3.size + self.peaks.size
        start = self.prepare(x0)
        if start is None:
            return np.asarray(x0, float), Status.INFEASIBLE, 0
        x = start
        scale = self.objective_scale(x)
        mu_floor = MU_FINAL / m
        mu = max(mu0 / m, mu_floor)

        def rows_at(y: np.ndarray, taus: np.ndarray) -> tuple[np.ndarray, np.ndarray, Any]:
            """Rows (grid, then peaks at their relocated times), slacks and the peaks' state, arm by arm."""
            ya = y.reshape(na, w)
            base = self.h3 - apply(self.g3, ya)
            if not tracked:
                return self.g3, base, None
            state = self.peak_state(ya, taus)
            return np.concatenate([self.g3, state[1]], axis=1), np.concatenate([base, state[2]], axis=1), state

        def merit(y: np.ndarray, sl: np.ndarray, sigma: float) -> float:
            barrier_terms = float(np.sum(np.log(sl))) + (float(np.log(sigma)) if sigma else 0.0)
            return self.objective_value(y) / scale - mu * barrier_terms

        def sigma_of(y: np.ndarray) -> float:
            c = self.constraint(y)
            return 0.0 if c is None else c[0]

        taus = self.peaks.tau.copy()
        g, s, state = rows_at(x, taus)
        for _ in range(20):  # a relocated peak above its bound: scale further in
            if float(np.min(s)) > 0:
                break
            x = x * (1.0 - 1e-6)
            g, s, state = rows_at(x, taus)
        z = mu / s
        nonlinear = self.constraint(x)
        sigma = 0.0 if nonlinear is None else nonlinear[0]
        z_c = mu / sigma if sigma else 0.0
        delta_last = 0.0
        status = Status.NOT_CONVERGED
        iterations = stalled = 0
        last = -np.inf
        limit = self.max_iterations if limit is None else min(limit, self.max_iterations)
        while iterations < limit:
            iterations += 1
            value, grad, hess = self.objective(x)
            at_floor = mu <= mu_floor * (1 + 1e-12)
            stalled = stalled + 1 if at_floor and abs(value - last) <= 1e-13 * abs(value) else 0
            last = value
            grad, hess = grad / scale, hess / scale  # minimise F / scale
            nonlinear = self.constraint(x)
            if nonlinear is not None:  # sigma(x) > 0 with multiplier z_c: the Lagrangian has -z_c sigma
                sigma, g_c, h_c = nonlinear
                hess = hess - z_c * h_c + (z_c / sigma) * np.outer(g_c, g_c)
            dual = grad + transpose_apply(g, z) - (z_c * g_c if nonlinear is not None else 0.0)
            gnorm = max(1.0, float(np.max(np.abs(grad))))
            stationarity = float(np.max(np.abs(dual))) / gnorm
            error0 = max(stationarity, float(np.max(z * s)), z_c * sigma)
            if at_floor and error0 <= TOLERANCE:
                status = Status.OPTIMAL
                break
            if stalled >= STALL and error0 <= ACCEPTABLE:
                status = Status.OPTIMAL_INACCURATE
                break
            centring = max(float(np.max(np.abs(z * s - mu))), abs(z_c * sigma - mu) if nonlinear is not None else 0.0)
            if max(stationarity, centring) <= KAPPA_EPS * mu and mu > mu_floor:
                mu = max(mu_floor, min(KAPPA_MU * mu, mu**1.5))
            barrier = grad + transpose_apply(g, mu / s) - ((mu / sigma) * g_c if nonlinear is not None else 0.0)
            blocks = weighted_gram(g, z / s)
            if state is not None:  # z_j grad^2 c_j of each peak row: the peak moves with the stroke
                count = state[4].shape[1]
                blocks += weighted_gram(state[3], z[:, -count:] / state[4])
            hess.flat[self.diagonal_blocks] += blocks.ravel()
            dx, delta_last = regularised_solve(hess, -barrier, delta_last)
            if dx is None:
                status = Status.SOLVER_ERROR
                break
            ds = -apply(g, dx.reshape(na, w))
            dz = (mu - z * s - z * ds) / s
            fraction = max(0.99, 1.0 - mu)
            alpha_p = min(1.0, boundary_step(s, ds, fraction))
            alpha_d = min(1.0, boundary_step(z, dz, fraction))
            dz_c = 0.0
            if nonlinear is not None:
                d_sigma = float(g_c @ dx)
                dz_c = (mu - z_c * sigma - z_c * d_sigma) / sigma
                alpha_p = min(alpha_p, boundary_step(np.array([sigma]), np.array([d_sigma]), fraction))
                alpha_d = min(alpha_d, boundary_step(np.array([z_c]), np.array([dz_c]), fraction))
            slope = float(barrier @ dx)
            phi = merit(x, s, sigma)
            accepted = False
            moved_taus = taus if state is None else state[0]
            for _ in range(40):
                trial = x + alpha_p * dx
                if nonlinear is not None:  # second-order correction of the nonlinear row (its linear prediction)
                    trial = self.correct(trial, max(sigma + alpha_p * d_sigma, (1.0 - fraction) * sigma))
                g_t, s_t, state_t = rows_at(trial, moved_taus)  # slacks recomputed, peaks relocated
                sigma_t = sigma_of(trial)
                if float(np.min(s_t)) > 0 and (nonlinear is None or sigma_t > 0):
                    armijo = merit(trial, s_t, sigma_t) <= phi + 1e-4 * alpha_p * slope
                    if armijo or abs(alpha_p * slope) < 1e-15 * abs(phi):
                        accepted = True
                        break
                alpha_p *= 0.5
            if not accepted:
                if mu > mu_floor:  # no progress at this barrier parameter: go on with a smaller one
                    mu = max(mu_floor, 0.1 * mu)
                    continue
                status = Status.OPTIMAL_INACCURATE if error0 <= ACCEPTABLE else Status.NOT_CONVERGED
                break
            x, g, s, state = trial, g_t, s_t, state_t
            z = np.clip(z + alpha_d * dz, mu / (1e10 * s), 1e10 * mu / s)
            if nonlinear is not None:
                sigma = sigma_t
                z_c = float(np.clip(z_c + alpha_d * dz_c, mu / (1e10 * sigma), 1e10 * mu / sigma))
        if state is not None:
            self.peaks.tau = state[0]
        return x, status, iterations

    def solve(self, x0: np.ndarray) -> tuple[np.ndarray, Status, str, int, float]:
        """One cold interior-point solve, as a multistart solve: point, status, detail, iterations, seconds."""
        t0 = time.perf_counter()
        x, status, iterations = self.ipm(x0)
        detail = f"interior point: {status} after {iterations} iterations"
        return x, status, detail, iterations, time.perf_counter() - t0

    def add_violated_peaks(self, x: np.ndarray, tolerance: float) -> int:
        """Track, from now on, the exact peak of every lobe of ``lt`` (or ``d lt/d tau``) that breaks a limit."""
        c = np.asarray(x, float).reshape(self.n_arms, self.width)
        scale = np.maximum(np.abs(self.low), np.abs(self.high))
        kinds: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]] = [(0, self.low, self.high, scale)]
        if self.limits.rate is not None:
            kinds.append((1, -self.limits.rate, self.limits.rate, self.limits.rate))
        added = 0
        for order, lo, hi, size in kinds:
            arm, t, value = lobe_extrema(c, order, lo, hi)
            above, below = value > hi[arm] + tolerance * size[arm], value < lo[arm] - tolerance * size[arm]
            for sign, over, bound in ((1.0, above, hi), (-1.0, below, -lo)):
                self.peaks.add(arm[over], order, sign, t[over], bound[arm[over]])
                added += int(over.sum())
        self.added_rows += added
        return added

    def refine(self, x: np.ndarray, scale: Callable[[np.ndarray], float], rounds: int = 6) -> Ascent:
        """Semi-infinite from ``x``: track the exact peak of every lobe that ``x`` breaks and re-solve warm.

        Each round adds a tracked peak row (:class:`PeakRows`) for every lobe that breaks a limit by more than
        1e-12 (relative) and solves again from ``x`` scaled inside every row. ``scale(x)`` brings ``x`` within the
        limits; the value returned is never below that of the scaled ``x``. Stops when no peak breaks a limit,
        when a round gains nothing, or after ``rounds``; each re-solve has :data:`REFINE_ITERATIONS` (a warm
        re-solve takes 15-40; one that zigzags keeps its last point scaled into the limits, if it gains).
        ``raw`` stays None: the collocation optimum (the cross-checks' start) is the grid's, not the semi-infinite
        point.
        """
        t0 = time.perf_counter()
        best = Ascent(x * scale(x), self.value(x * scale(x)), 0, 0.0, Status.OPTIMAL, 0.0)
        iterations = 0
        for _ in range(rounds):
            if self.add_violated_peaks(x, 1e-12) == 0:
                break
            x_new, status, iters = self.ipm(x, MU_WARM, REFINE_ITERATIONS)
            iterations += iters
            if status in (Status.SOLVER_ERROR, Status.INFEASIBLE):
                break
            candidate = x_new * scale(x_new)  # within the limits whatever the status: kept if it gains
            value = self.value(candidate)
            if value <= best.value:
                break
            best = Ascent(candidate, value, 0, 0.0, status, 0.0)  # no raw point: the grid optimum stays the start's
            x = x_new
        best.lps, best.seconds = iterations, time.perf_counter() - t0
        self.peak_rows = self.peaks.size
        return best


class PeakRows:
    """Tracked peak rows of every arm: ``sign * d^order lt_arm / d tau^order (tau_j) <= bound_j`` at a lobe's peak.

    The peak value ``c_j(y) = max_tau sign f(y, tau)`` near ``tau_j`` is convex in the coefficients ``y``: its gradient
    is the row at the peak (envelope theorem), its Hessian ``r r^T / |sign f''|`` with ``r`` the row of the next
    derivative. :meth:`at` moves every peak to its lobe's exact maximum (Newton steps on the derivative).
    """

    def __init__(self, n_arms: int, harmonics: int) -> None:
        self.n_arms = n_arms
        self.k = np.arange(1, harmonics + 1, dtype=float)
        self.arm = np.zeros(0, int)
        self.order = np.zeros(0, int)
        self.sign = np.zeros(0)
        self.tau = np.zeros(0)
        self.bound = np.zeros(0)
        self.slot = np.zeros(0, int)  # position of each peak among its arm's
        self.count = 0  # most peaks of one arm

    @property
    def size(self) -> int:
        """Peaks tracked."""
        return int(self.tau.size)

    def add(self, arm: np.ndarray, order: int, sign: float, tau: np.ndarray, bound: np.ndarray) -> None:
        """Track more peaks (of the given arms, one derivative order and one side)."""
        n = tau.size
        self.arm = np.concatenate([self.arm, arm.astype(int)])
        self.order = np.concatenate([self.order, np.full(n, order)])
        self.sign = np.concatenate([self.sign, np.full(n, sign)])
        self.tau = np.concatenate([self.tau, tau])
        self.bound = np.concatenate([self.bound, bound])
        self.slot = np.zeros(self.arm.size, int)
        for a in range(self.n_arms):
            mine = self.arm == a
            self.slot[mine] = np.arange(int(mine.sum()))
        self.count = int(np.max(np.bincount(self.arm, minlength=self.n_arms))) if self.arm.size else 0

    def basis(self, tau: np.ndarray, extra: int) -> np.ndarray:
        """Rows of the ``order + extra``-th derivative at ``tau``, times the sign."""
        return self.sign[:, None] * derivative_rows(self.k.size, tau, self.order + extra)

    def values(self, y: np.ndarray) -> np.ndarray:
        """``sign f^(order)`` at the tracked times (not moved); ``y`` is (arms, 2K)."""
        return np.sum(self.basis(self.tau, 0) * y[self.arm], axis=1) if self.size else np.zeros(0)

    def at(self, y: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Peaks moved from ``tau`` to their maxima for ``y`` (arms, 2K): times, rows, slacks, slopes, curvatures."""
        coefficients = y[self.arm]
        t = tau.copy()
        h = np.pi / (4 * self.k.size)
        for _ in range(3):
            first = np.sum(self.basis(t, 1) * coefficients, axis=1)
            second = np.sum(self.basis(t, 2) * coefficients, axis=1)
            step = np.where(second < 0, -first / np.where(second < 0, second, -1.0), 0.0)
            t = t + np.clip(step, -h, h)
        rows, slope = self.basis(t, 0), self.basis(t, 1)
        value = np.sum(rows * coefficients, axis=1)
        curvature = -np.sum(self.basis(t, 2) * coefficients, axis=1)  # > 0 at a proper maximum
        curvature = np.where(curvature > 1e-12 * np.max(np.abs(value)), curvature, np.inf)  # flat: no curvature
        return t, rows, self.bound - value, slope, curvature


def apply(g: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Every arm's rows times its coefficients: (arms, rows, 2K) by (arms, 2K) -> (arms, rows)."""
    return np.matmul(g, y[:, :, None])[:, :, 0]


def transpose_apply(g: np.ndarray, z: np.ndarray) -> np.ndarray:
    """``G^T z`` arm by arm, as one coefficient vector."""
    return np.matmul(z[:, None, :], g)[:, 0, :].ravel()


def weighted_gram(g: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """``G^T diag(weight) G`` arm by arm: (arms, 2K, 2K)."""
    return np.matmul(np.swapaxes(g * weight[:, :, None], 1, 2), g)


def boundary_step(v: np.ndarray, dv: np.ndarray, tau: float) -> float:
    """Largest step ``a`` with ``v + a dv >= (1 - tau) v`` (fraction to the boundary)."""
    falling = dv < 0
    return float(np.min(-tau * v[falling] / dv[falling])) if np.any(falling) else np.inf


def regularised_solve(matrix: np.ndarray, rhs: np.ndarray, delta_last: float) -> tuple[np.ndarray | None, float]:
    """Solve ``(M + delta I) d = rhs`` with the least ``delta`` (0 first) that makes it positive definite (Cholesky)."""
    diagonal = np.diag(matrix).copy()
    size = max(float(np.max(np.abs(diagonal))), 1e-300)
    delta = 0.0
    shifted = matrix
    for _ in range(60):
        if delta:
            shifted = matrix.copy()
            shifted.flat[:: matrix.shape[0] + 1] = diagonal + delta
        factor, info = potrf(shifted, lower=False, clean=False, overwrite_a=False)  # LAPACK, no Python checks
        if info != 0:
            delta = max(1e-10 * size, delta_last / 3.0) if delta == 0.0 else 8.0 * delta
            continue
        solution, info = potrs(factor, rhs, lower=False)
        return (solution, delta) if info == 0 else (None, delta)
    return None, delta
