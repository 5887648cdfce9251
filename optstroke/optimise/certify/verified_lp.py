"""Verified LP bounds for ``solve --certify``: weak-duality bounds re-derived in numpy from any multipliers,
the reusable HiGHS instance, the a-priori coefficient box and the efficiency bound from LP lines.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

from optstroke.errors import ProblemError

ROUNDING_MARGIN = 1e-12  # relative margin on each dual bound for floating-point rounding in numpy


def verified_max(
    cost: np.ndarray,
    a: sp.csr_matrix,
    row_low: np.ndarray,
    col_low: np.ndarray,
    col_high: np.ndarray,
    multipliers: np.ndarray,
    t_row: int | None = None,
) -> tuple[float, float]:
    """Upper bound on ``max cost^T z`` s.t. ``a z >= row_low``, ``col_low <= z <= col_high`` from any multipliers.

    Weak duality: for ``y <= 0``, ``cost^T z = y^T (a z) + r^T z <= y^T row_low + sum_j max(r_j l_j, r_j u_j)``
    with ``r = cost - a^T y``, for every feasible ``z``; positive entries of ``y`` are set to 0. The
    bound is valid whatever the solver's accuracy; a relative margin covers rounding in numpy.

    Returns
    -------
    bound, slope
        The bound, and its derivative with respect to ``row_low[t_row]`` times -1 (the rate at
        which the bound grows when the right-hand side ``t`` of the row ``-(...) >= -t`` grows);
        0 without ``t_row``. The bound is affine in that ``t`` for fixed multipliers.
    """
    y = np.minimum(np.asarray(multipliers, float), 0.0)
    row_terms = y * row_low
    r = cost - a.T @ y
    col_terms = np.maximum(r * col_low, r * col_high)
    total = float(row_terms.sum() + col_terms.sum())
    size = float(np.abs(row_terms).sum() + np.abs(col_terms).sum())
    slope = 0.0 if t_row is None else float(-y[t_row])
    return total + ROUNDING_MARGIN * size + 1e-300, slope


def efficiency_from_lines(lines: list[tuple[float, float]], ratio: float, t_max: float) -> tuple[float, float]:
    """``max_{0 < t <= t_max} max(psi(t), 0)^2 / t`` with ``psi(t) = min(ratio t, min_i a_i + g_i t)``.

    Each line bounds the velocity of every stroke of the node with ``p <= t``; on each linear
    piece of ``psi`` the function ``psi^2 / t`` is convex, so its maximum lies at a breakpoint
    or at ``t_max``. Returns the maximum and where it is attained.
    """
    slopes = np.array([ratio] + [g for _, g in lines])
    heights = np.array([0.0] + [a for a, _ in lines])
    cands = [t_max]
    for i in range(len(slopes)):
        for j in range(i + 1, len(slopes)):
            if slopes[i] != slopes[j]:
                t = (heights[j] - heights[i]) / (slopes[i] - slopes[j])
                if 0.0 < t < t_max:
                    cands.append(float(t))
    ts = np.array(cands)
    psi = np.min(heights[:, None] + slopes[:, None] * ts[None, :], axis=0)
    f = np.maximum(psi, 0.0) ** 2 / ts
    k = int(np.argmax(f))
    return float(f[k]), float(ts[k])


def quiet_highs(highspy: Any) -> Any:
    """A ``highspy.Highs`` instance, built with the C-level stdout silenced (HiGHS prints a banner once)."""
    import ctypes
    import os
    import sys

    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        h = highspy.Highs()
        ctypes.CDLL(None).fflush(None)
    finally:
        os.dup2(saved, 1)
        os.close(devnull)
        os.close(saved)
    return h


class LPSolver:
    """One reusable HiGHS instance holding the current node LP: load, change ``t``, append cut rows, solve.

    It keeps the rows it was given, so that every bound is re-derived in numpy from the LP as solved.
    """

    def __init__(self) -> None:
        import highspy

        self.hs = highspy
        self.h = quiet_highs(highspy)
        self.h.setOptionValue("output_flag", False)
        self.h.setOptionValue("presolve", "off")
        # one thread: a HiGHS thread pool in this process would not survive the fork of the multistart workers
        self.h.setOptionValue("threads", 1)
        self.cost = np.zeros(0)
        self.deadline: float | None = None  # on ``clock``: no LP runs past it (HiGHS stops at it)
        self.clock: Any = None
        self.blocks: list[sp.csr_matrix] = []
        self.row_low = np.zeros(0)
        self.col_low = self.col_high = np.zeros(0)

    def load(
        self,
        cost: np.ndarray,
        a: sp.csr_matrix,
        row_low: np.ndarray,
        col_low: np.ndarray,
        col_high: np.ndarray,
        basis: Any,
    ) -> None:
        """Pass a new model, warm-started from ``basis`` when its shape fits (extra rows start basic)."""
        hs = self.hs
        self.cost, self.blocks, self.row_low = cost, [a], np.array(row_low, float)
        self.col_low, self.col_high = col_low, col_high
        lp = hs.HighsLp()
        csc = a.tocsc()
        lp.num_col_, lp.num_row_ = csc.shape[1], csc.shape[0]
        lp.col_cost_ = -cost
        lp.col_lower_, lp.col_upper_ = col_low, col_high
        lp.row_lower_, lp.row_upper_ = self.row_low, np.full(csc.shape[0], hs.kHighsInf)
        lp.a_matrix_.format_ = hs.MatrixFormat.kColwise
        lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = csc.indptr, csc.indices, csc.data
        self.h.passModel(lp)
        if basis is not None and len(basis.col_status) == csc.shape[1]:
            rows = list(basis.row_status)[: csc.shape[0]]
            rows += [hs.HighsBasisStatus.kBasic] * (csc.shape[0] - len(rows))
            basis.row_status = rows
            self.h.setBasis(basis)

    def set_row_low(self, row: int, value: float) -> None:
        """Change one row's lower bound (the power row's ``-t``)."""
        self.row_low[row] = value
        self.h.changeRowBounds(row, value, self.hs.kHighsInf)

    def append_rows(self, rows: sp.csr_matrix, lows: np.ndarray) -> None:
        """Append rows ``rows z >= lows``; the basis carries over."""
        self.blocks.append(rows)
        self.row_low = np.concatenate([self.row_low, lows])
        k = rows.shape[0]
        self.h.addRows(k, lows, np.full(k, self.hs.kHighsInf), rows.nnz, rows.indptr, rows.indices, rows.data)

    def matrix(self) -> sp.csr_matrix:
        """All rows of the current LP."""
        if len(self.blocks) > 1:
            self.blocks = [sp.vstack(self.blocks, format="csr")]
        return self.blocks[0]

    def run(self) -> tuple[str, np.ndarray | None, np.ndarray | None]:
        """Solve; status ``optimal`` (point and row duals), ``infeasible`` (a dual ray if HiGHS has one) or other.

        With a :attr:`deadline`, an LP begun before it stops at it (status ``time_limit``, no point): HiGHS compares
        its time limit with its run time summed over every run of the instance, so the limit is that sum plus
        the time left.
        """
        hs = self.hs
        if self.deadline is not None:
            left = self.deadline - self.clock()
            if left <= 0.0:
                return "time_limit", None, None
            self.h.setOptionValue("time_limit", float(self.h.getRunTime() + left))
        self.h.run()
        status = self.h.getModelStatus()
        if status == hs.HighsModelStatus.kOptimal:
            sol = self.h.getSolution()
            return "optimal", np.array(sol.col_value), np.array(sol.row_dual)
        if status == hs.HighsModelStatus.kInfeasible:
            _, has_ray, ray = self.h.getDualRay()
            return "infeasible", None, np.array(ray) if has_ray and len(ray) else None
        return str(status), None, None

    def basis(self) -> Any:
        """The current basis (for the children of a node)."""
        return self.h.getBasis()

    def verified(self, y: np.ndarray, t_row: int | None) -> tuple[float, float]:
        """:func:`verified_max` of the current LP for the multipliers ``y`` and ``-y`` (the smaller)."""
        a = self.matrix()
        return min(
            verified_max(self.cost, a, self.row_low, self.col_low, self.col_high, s * y, t_row) for s in (1.0, -1.0)
        )


def global_box(
    rows: tuple[np.ndarray, np.ndarray], solver: LPSolver, amplitude: float
) -> tuple[np.ndarray, np.ndarray]:
    """A box around one arm's collocation polytope: verified LP bounds, 2 per coordinate.

    The a-priori box ``|x_i| <= 2 amplitude`` (``amplitude >= max |lt(tau_j)|``) holds because the
    coefficients are the discrete Fourier transform of the M > 2K samples, ``a_k = (2/M) sum_j
    lt(tau_j) cos(k tau_j)``; inside it each LP bound is re-derived from the duals (:func:`verified_max`).
    """
    g, c = rows
    n = g.shape[1]
    a = sp.csr_matrix(-g)
    prior = np.full(n, 2.0 * amplitude * (1.0 + 1e-9))
    low, high = -prior.copy(), prior.copy()
    for i in range(n):
        for sign in (1.0, -1.0):
            cost = np.zeros(n)
            cost[i] = sign
            solver.load(cost, a, -c, -prior, prior, None)
            status, _, y = solver.run()
            if status == "infeasible":
                raise ProblemError("optimise.amplitude", "the limits leave no room for a stroke; widen them")
            if status != "optimal" or y is None:
                continue  # keep the a-priori bound
            edge, _ = solver.verified(y, None)
            if sign > 0:
                high[i] = min(high[i], edge)
            else:
                low[i] = max(low[i], -edge)
    return low, high


__all__ = ["ROUNDING_MARGIN", "LPSolver", "efficiency_from_lines", "global_box", "quiet_highs", "verified_max"]
