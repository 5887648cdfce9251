"""Certified global upper bounds on the leading-order velocity and efficiency (``solve --certify``).

Branch-and-bound over linear relaxations (RLT products of the per-arm collocation limits, HiGHS),
with every node bound recomputed from the LP duals in numpy so that no solver tolerance can make
it false. It uses the bilinear structure of physics notes, "Structure that makes optimisation
easy": ``v = sum_{alpha<beta} x_alpha^T C_ab x_beta``. The argument is in docs/certificates.md.
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from optstroke import interrupt
from optstroke.errors import ProblemError
from optstroke.optimise.eigen import velocity_per_power_bound
from optstroke.optimise.limits import Limits, time_matrices
from optstroke.optimise.settings import OptimiseSettings, check_certifiable
from optstroke.physics.leading_order import power_form, velocity_form
from optstroke.physics.stroke import sample_times
from optstroke.physics.swimmer import Swimmer

METHOD = (
    "branch-and-bound on the coefficients of every arm but the last; node bounds from the RLT linear"
    " relaxation (products of one arm's box with the other arm's collocation limits), solved by HiGHS"
    " and re-derived from its duals in numpy (weak duality, so valid for any multipliers)"
)
ROUNDING_MARGIN = 1e-12  # relative margin on each dual bound for floating-point rounding in numpy
DATA_MARGIN = 1e-9  # relative margin on the final bound for the rounding of the limit rows themselves


def arm_rows(
    harmonics: int, points: int, low: float, high: float, rate: float | None, sector: int | None
) -> tuple[np.ndarray, np.ndarray]:
    """One-sided rows ``c - G x >= 0`` of one arm's limits on ``points`` equally spaced times.

    Parameters
    ----------
    harmonics, points
        K and the number of times.
    low, high
        ``low <= lt(tau_j) <= high``.
    rate
        ``|d lt/d tau (tau_j)| <= rate``, or None.
    sector
        When given (the collocation grid size M), the first harmonic's phase is restricted to
        ``[0, 2 pi / M]``: ``b_1 >= 0`` and ``b_1 cos w - a_1 sin w <= 0`` with ``w = 2 pi / M``.
        A time shift by a multiple of ``2 pi / M`` maps any stroke into this sector and keeps the
        collocation limits, ``v`` and ``p`` (docs/certificates.md, "Symmetry").

    Returns
    -------
    G, c
        ``G`` of shape (rows, 2K) and ``c`` of shape (rows,).
    """
    e, d = time_matrices(harmonics, sample_times(points))
    rows = [e, -e]
    rhs = [np.full(points, high), np.full(points, -low)]
    if rate is not None:
        rows += [d, -d]
        rhs += [np.full(points, rate), np.full(points, rate)]
    if sector is not None:
        w = 2.0 * np.pi / sector
        g = np.zeros((2, 2 * harmonics))
        g[0, harmonics] = -1.0
        g[1, harmonics] = np.cos(w)
        g[1, 0] = -np.sin(w)
        rows.append(g)
        rhs.append(np.zeros(2))
    return np.vstack(rows), np.concatenate(rhs)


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


@dataclass
class Node:
    """A box of the branched arms' coefficients, its bound and what the last LP returned."""

    bound: float
    low: np.ndarray
    high: np.ndarray
    z: np.ndarray | None
    basis: Any = None
    lines: list[tuple[float, float]] = field(default_factory=list)
    t_star: float | None = None


@dataclass
class Certificate:
    """A certified bound on the optimum of the stated K-harmonic problem.

    Attributes
    ----------
    objective
        ``velocity`` or ``efficiency``.
    upper_bound
        ``U``: no stroke with K harmonics that meets the limits on the M collocation points (and so
        no stroke that meets them everywhere) has a larger objective.
    lower_bound
        ``L``: the value of the reported stroke, which meets the limits on the fine grid.
    gap
        ``(U - L) / L``.
    target_gap, target_reached
        The requested gap and whether ``gap <= target_gap``.
    nodes, seconds, open_nodes
        Branch-and-bound nodes solved, wall seconds, nodes still open at the stop.
    stopped_by
        ``gap``, ``time``, ``nodes`` or ``interrupted``.
    history
        ``(nodes, upper bound, seconds)`` after each branching, for the gap-versus-nodes figure.
    """

    objective: str
    upper_bound: float
    lower_bound: float
    gap: float
    target_gap: float
    target_reached: bool
    nodes: int
    seconds: float
    open_nodes: int
    stopped_by: str
    harmonics: int
    collocation_points: int
    relaxation_points: int
    incumbent: float
    history: list[tuple[int, float, float]] = field(default_factory=list)
    method: str = METHOD

    def to_dict(self) -> dict[str, Any]:
        """The ``certificate`` block of result.json."""
        return {
            "upper_bound": self.upper_bound,
            "lower_bound": self.lower_bound,
            "gap": self.gap,
            "target_gap": self.target_gap,
            "target_reached": self.target_reached,
            "method": self.method,
            "objective": self.objective,
            "bounds": (
                f"the {self.objective} of every stroke with K = {self.harmonics} harmonics that meets the limits on"
                f" the {self.collocation_points} collocation points, hence of every stroke meeting them at all times"
            ),
            "nodes": self.nodes,
            "open_nodes": self.open_nodes,
            "seconds": self.seconds,
            "stopped_by": self.stopped_by,
            "collocation_points": self.collocation_points,
            "relaxation_points": self.relaxation_points,
            "incumbent": self.incumbent,
            "history": [list(h) for h in thinned(self.history)],
        }


def thinned(history: list[tuple[int, float, float]], most: int = 300) -> list[tuple[int, float, float]]:
    """At most ``most`` entries of a history, spread evenly in log(nodes), always with the first and last."""
    if len(history) <= most:
        return history
    picks = np.unique(np.geomspace(1, len(history), most).astype(int) - 1)
    return [history[i] for i in picks] + ([history[-1]] if picks[-1] != len(history) - 1 else [])


class Relaxation:
    """The RLT linear relaxation of the K-harmonic problem on a box of the arms' coefficients.

    Columns: the coefficients ``x`` of all arms and one lifted block ``W_ab ~ x_a x_b^T`` per arm
    pair ``a < b`` (with a power row also ``a = b``). Rows: every arm's collocation limits on the M
    points; for every block and every coordinate ``i`` of one arm, the products
    ``(high_i - x_i) g(x_b) >= 0`` and ``(x_i - low_i) g(x_b) >= 0`` with the other arm's limit rows
    ``g >= 0`` (on the relaxation grid) and its box. With a power row ``<Q_p, X> <= t`` the lifted
    matrix ``Z = [[1, x^T], [x, X]]`` must be positive semidefinite, imposed by eigenvector cuts
    ``u^T Z u >= 0`` (each valid for every stroke, so any number of them keeps the bound valid).
    """

    def __init__(
        self,
        swimmer: Swimmer,
        limits: Limits,
        harmonics: int,
        points: int,
        relaxation_points: int,
        with_power: bool,
    ) -> None:
        self.na, self.n = swimmer.n_arms, 2 * harmonics
        na, n = self.na, self.n
        low, high = limits.amplitude_interval()
        rate = limits.rate
        self.full = [
            arm_rows(harmonics, points, low[a], high[a], None if rate is None else rate[a], points if a == 0 else None)
            for a in range(na)
        ]
        self.coarse = [
            arm_rows(
                harmonics,
                relaxation_points,
                low[a],
                high[a],
                None if rate is None else rate[a],
                points if a == 0 else None,
            )
            for a in range(na)
        ]
        qv = velocity_form(swimmer, harmonics)
        qp = power_form(swimmer, harmonics)
        self.qp = qp
        self.with_power = with_power
        self.pairs: list[tuple[int, int]] = []
        self.cv: dict[tuple[int, int], np.ndarray] = {}
        self.cp: dict[tuple[int, int], np.ndarray] = {}
        for a in range(na):
            for b in range(a if with_power else a + 1, na):
                factor = 1.0 if a == b else 2.0
                cv = factor * qv[a * n : (a + 1) * n, b * n : (b + 1) * n]
                cp = factor * qp[a * n : (a + 1) * n, b * n : (b + 1) * n]
                if with_power or np.any(cv != 0.0):
                    self.pairs.append((a, b))
                    self.cv[(a, b)], self.cp[(a, b)] = cv, cp
        self.index = {pair: i for i, pair in enumerate(self.pairs)}
        self.n_cols = na * n + len(self.pairs) * n * n
        self.cuts: list[np.ndarray] = []

    def pair_base(self, index: int) -> int:
        """First column of the lifted block of pair ``index``."""
        return self.na * self.n + index * self.n * self.n

    def velocity(self, x: np.ndarray) -> float:
        """``v`` of the stacked coefficients ``x`` (exact, numpy)."""
        n = self.n
        return float(sum(x[a * n : (a + 1) * n] @ self.cv[(a, b)] @ x[b * n : (b + 1) * n] for a, b in self.pairs))

    def power(self, x: np.ndarray) -> float:
        """``p`` of the stacked coefficients ``x``."""
        return float(x @ self.qp @ x)

    def lifted(self, z: np.ndarray) -> np.ndarray:
        """``Z = [[1, x^T], [x, X]]`` of an LP point, ``X`` symmetrised from the lifted blocks."""
        na, n = self.na, self.n
        size = na * n
        big = np.zeros((size + 1, size + 1))
        big[0, 0] = 1.0
        big[0, 1:] = big[1:, 0] = z[:size]
        for p, (a, b) in enumerate(self.pairs):
            base = self.pair_base(p)
            w = z[base : base + n * n].reshape(n, n)
            if a == b:
                w = 0.5 * (w + w.T)
            big[1 + a * n : 1 + (a + 1) * n, 1 + b * n : 1 + (b + 1) * n] = w
            big[1 + b * n : 1 + (b + 1) * n, 1 + a * n : 1 + (a + 1) * n] = w.T
        return big

    def add_psd_cuts(self, z: np.ndarray, most: int = 4) -> bool:
        """Add eigenvector cuts for the negative eigenvalues of ``Z``; True if any was added."""
        values, vectors = np.linalg.eigh(self.lifted(z))
        scale = 1e-9 * (1.0 + float(np.abs(values).max()))
        added = False
        for k in np.argsort(values)[:most]:
            if values[k] < -scale and len(self.cuts) < 150:
                self.cuts.append(vectors[:, k].copy())
                added = True
        return added

    def cut_rows(self, vectors: list[np.ndarray]) -> tuple[sp.csr_matrix, np.ndarray]:
        """Rows ``u0^2 + 2 u0 u_x^T x + u_x^T X u_x >= 0`` (that is ``u^T Z u >= 0``) for each vector ``u``."""
        na, n = self.na, self.n
        u = np.array(vectors)
        ux = u[:, 1:].reshape(len(u), na, n)
        blocks = [2.0 * u[:, :1] * u[:, 1:]]
        for a, b in self.pairs:
            factor = 1.0 if a == b else 2.0
            blocks.append(factor * np.einsum("ci,cj->cij", ux[:, a], ux[:, b]).reshape(len(u), n * n))
        return sp.csr_matrix(np.hstack(blocks)), -(u[:, 0] ** 2)

    def build(
        self, low: np.ndarray, high: np.ndarray, t: float | None
    ) -> tuple[np.ndarray, sp.csr_matrix, np.ndarray, np.ndarray, np.ndarray, int | None]:
        """The LP ``max cost^T z`` s.t. ``A z >= row_low``, bounds; and the index of the power row (or None)."""
        na, n = self.na, self.n
        ri: list[np.ndarray] = []
        ci: list[np.ndarray] = []
        vals: list[np.ndarray] = []
        rlo: list[np.ndarray] = []
        count = 0

        def add(rows: np.ndarray, cols: np.ndarray, values: np.ndarray, lows: np.ndarray) -> None:
            nonlocal count
            ri.append(rows + count)
            ci.append(cols)
            vals.append(values)
            rlo.append(lows)
            count += len(lows)

        for a in range(na):
            g = sp.coo_matrix(self.full[a][0])
            add(g.row, g.col + a * n, -g.data, -self.full[a][1])
        cost = np.zeros(self.n_cols)
        eye = np.eye(n)
        for p, (a, b) in enumerate(self.pairs):
            base = self.pair_base(p)
            cost[base : base + n * n] = self.cv[(a, b)].ravel()
            orders = ((a, b, False),) if a == b else ((a, b, False), (b, a, True))
            for first, second, transposed in orders:
                g = np.vstack([self.coarse[second][0], eye, -eye])
                c = np.concatenate([self.coarse[second][1], high[second], -low[second]])
                rows_s = len(c)
                ii = np.repeat(np.arange(n), rows_s)
                ss = np.tile(np.arange(rows_s), n)
                gs = g[ss]
                nzr, nzc = np.nonzero(gs)
                for sigma, edge in ((-1.0, high[first]), (1.0, low[first])):
                    # sigma (x_i - edge_i) (c_s - g_s y) >= 0, linear in x_i, y and W_i.
                    rows = [np.arange(n * rows_s), nzr, nzr]
                    cols = [first * n + ii, second * n + nzc]
                    cols.append(base + (nzc * n + ii[nzr] if transposed else ii[nzr] * n + nzc))
                    values = [sigma * c[ss], sigma * edge[ii[nzr]] * gs[nzr, nzc], -sigma * gs[nzr, nzc]]
                    add(np.concatenate(rows), np.concatenate(cols), np.concatenate(values), sigma * edge[ii] * c[ss])
        t_row = None
        if self.with_power:
            cols_list = [self.pair_base(p) + np.arange(n * n) for p in range(len(self.pairs))]
            vals_list = [-self.cp[pair].ravel() for pair in self.pairs]
            t_row = count
            cols_all = np.concatenate(cols_list)
            add(
                np.zeros(len(cols_all), int),
                cols_all,
                np.concatenate(vals_list),
                np.array([-(t if t is not None else 0.0)]),
            )
            if self.cuts:
                cuts, cut_low = self.cut_rows(self.cuts)
                coo = cuts.tocoo()
                add(coo.row, coo.col, coo.data, cut_low)
        a_matrix = sp.csr_matrix(
            (np.concatenate(vals), (np.concatenate(ri), np.concatenate(ci))), shape=(count, self.n_cols)
        )
        col_low, col_high = [low.ravel()], [high.ravel()]
        for a, b in self.pairs:
            corners = np.stack(
                [
                    np.outer(low[a], low[b]),
                    np.outer(low[a], high[b]),
                    np.outer(high[a], low[b]),
                    np.outer(high[a], high[b]),
                ]
            )
            lo_w, hi_w = corners.min(axis=0), corners.max(axis=0)
            if a == b:  # x_i^2 >= 0
                diag = np.diag_indices(n)
                lo_w[diag] = np.where((low[a] < 0) & (high[a] > 0), 0.0, np.minimum(low[a] ** 2, high[a] ** 2))
            col_low.append(lo_w.ravel())
            col_high.append(hi_w.ravel())
        return cost, a_matrix, np.concatenate(rlo), np.concatenate(col_low), np.concatenate(col_high), t_row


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
        """Solve; status ``optimal`` (point and row duals), ``infeasible`` (a dual ray if HiGHS has one) or other."""
        hs = self.hs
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


def certify(
    swimmer: Swimmer,
    settings: OptimiseSettings,
    lower_bound: float,
    incumbent: float | None = None,
    relaxation_points: int | None = None,
    shrink: float = 0.0,
) -> Certificate:
    """Branch-and-bound for a global upper bound on the leading-order problem of ``settings``.

    Parameters
    ----------
    swimmer, settings
        The problem (``objective`` velocity or efficiency, K = ``settings.harmonics``, the amplitude,
        rate, power and no-contact limits on ``settings.collocation_points_for(K)`` points).
    lower_bound
        Value of a stroke that meets the limits (the reported optimum); the gap is measured from it.
    incumbent
        Value of a stroke that meets the collocation limits, used to prune (default ``lower_bound``);
        the LP points met during the search raise it.
    relaxation_points
        Grid of the limit rows inside the RLT products (default ``min(M, 24)``); any subset of the
        collocation rows keeps the relaxation valid.
    shrink
        For tests only: scale the limits inside the relaxation by ``1 - shrink``, a deliberately
        invalid (too tight) relaxation that the tests must catch. Never set it otherwise.
    """
    check_certifiable(settings)
    t0 = time.perf_counter()
    k = settings.harmonics
    points = settings.collocation_points_for(k)
    coarse = relaxation_points or min(points, 24)
    limits = Limits.for_swimmer(swimmer, settings.amplitude, settings.rate, settings.power)
    if shrink:
        limits = Limits(
            limits.amplitude * (1.0 - shrink),
            None if limits.rate is None else limits.rate * (1.0 - shrink),
            limits.power,
            None if limits.lowest is None else limits.lowest * (1.0 - shrink),
        )
    efficiency = settings.objective == "efficiency"
    with_power = efficiency or limits.power is not None
    relax = Relaxation(swimmer, limits, k, points, coarse, with_power)
    solver = LPSolver()
    low_limit, high_limit = limits.amplitude_interval()
    reach = np.maximum(np.abs(low_limit), np.abs(high_limit))
    boxes = [global_box(relax.full[a], solver, float(reach[a])) for a in range(relax.na)]
    low0 = np.array([b[0] for b in boxes])
    high0 = np.array([b[1] for b in boxes])
    ratio = velocity_per_power_bound(swimmer).velocity_per_power * (1.0 + 1e-12)
    biggest = np.maximum(np.abs(low0), np.abs(high0)).ravel()
    qp_all = power_form(swimmer, k)
    t_max = float(biggest @ np.abs(qp_all) @ biggest) * (1.0 + 1e-9)
    if limits.power is not None:
        t_max = min(t_max, limits.power)
    best = incumbent if incumbent is not None else lower_bound
    nodes = 0
    target = settings.certify_gap
    rho = swimmer.rho

    def value_of(x: np.ndarray) -> float:
        v = relax.velocity(x)
        if not efficiency:
            return v
        p = relax.power(x)
        return rho * v * v / p if p > 0 else 0.0

    def load_node(node: Node) -> tuple[int | None, int]:
        """Build and pass the node's LP (with every cut found so far); the power row index and cut count."""
        t = limits.power if not efficiency else t_max
        cost, a, rlo, clo, chi, t_row = relax.build(node.low, node.high, t)
        solver.load(cost, a, rlo, clo, chi, node.basis)
        return t_row, len(relax.cuts)

    def lp_bound(t_row: int | None, t: float | None, cuts: int) -> tuple[float, float, np.ndarray | None, int]:
        """Verified bound of the loaded LP at power ``t`` (after PSD-cut rounds), its slope in t, point, cut count."""
        nonlocal nodes, best
        nodes += 1
        if t_row is not None and t is not None:
            solver.set_row_low(t_row, -t)
        bound, slope, z = np.inf, 0.0, None
        for _ in range(3 if with_power else 1):
            status, point, y = solver.run()
            if status == "infeasible":
                if y is None:
                    return np.inf, 0.0, None, cuts
                ray_bound, ray_slope = solver.verified(1e8 * y, t_row)
                return min(bound, ray_bound), ray_slope if ray_bound < bound else slope, z, cuts
            if status != "optimal" or point is None or y is None:
                return bound, slope, z, cuts
            z = point
            bound, slope = solver.verified(y, t_row)
            best = max(best, value_of(z[: relax.na * relax.n]))
            if not with_power or not relax.add_psd_cuts(z):
                break
            rows, lows = relax.cut_rows(relax.cuts[cuts:])
            solver.append_rows(rows, lows)
            cuts = len(relax.cuts)
        return bound, slope, z, cuts

    def evaluate(node: Node, rounds: int) -> Node:
        """Bound of a node: the LP bound (velocity) or the efficiency bound from LP lines over t."""
        t_row, cuts = load_node(node)
        if not efficiency:
            bound, _, z, _ = lp_bound(t_row, limits.power, cuts)
            if z is not None:
                node.z, node.basis = z, solver.basis()
            node.bound = min(node.bound, bound)
            return node
        for _ in range(rounds):
            value, t_star = efficiency_from_lines(node.lines, ratio, t_max)
            node.bound = min(node.bound, rho * value)
            if node.bound <= best * (1.0 + 1e-9):
                break
            bound, slope, z, cuts = lp_bound(t_row, t_star, cuts)
            if z is not None:
                node.z, node.basis = z, solver.basis()
            if not np.isfinite(bound):
                break
            node.lines = (node.lines + [(bound - slope * t_star, slope)])[-30:]
            new_value, _ = efficiency_from_lines(node.lines, ratio, t_max)
            if rho * new_value > node.bound * (1.0 - 1e-3):
                node.bound = min(node.bound, rho * new_value)
                break
        value, _ = efficiency_from_lines(node.lines, ratio, t_max)
        node.bound = min(node.bound, rho * value)
        return node

    root = evaluate(Node(np.inf, low0, high0, None), 12)
    heap: list[tuple[float, int, Node]] = [(-root.bound, 0, root)]
    counter = 0
    history = [(nodes, max(root.bound, best), time.perf_counter() - t0)]
    stopped = "gap"
    branched = np.zeros((relax.na, relax.n), bool)
    branched[: max(1, relax.na - 1)] = True
    with interrupt.stoppable():
        while heap:
            top = -heap[0][0]
            if top <= best or top <= lower_bound * (1.0 + target):
                stopped = "gap"
                break
            if time.perf_counter() - t0 > settings.certify_seconds:
                stopped = "time"
                break
            if nodes >= settings.certify_nodes:
                stopped = "nodes"
                break
            if interrupt.requested():
                stopped = "interrupted"
                break
            _, _, node = heapq.heappop(heap)
            if node.z is None:  # a solver failure without a point: split the widest branched coordinate
                score = np.where(branched, node.high - node.low, -1.0)
            else:
                score = branching_scores(relax, node.z, node.lines)
                score = np.where(branched, score * (node.high - node.low > 1e-9), -1.0)
            arm, i = np.unravel_index(int(np.argmax(score)), score.shape)
            middle = 0.5 * (node.low[arm, i] + node.high[arm, i])
            for side in (0, 1):
                low, high = node.low.copy(), node.high.copy()
                if side == 0:
                    high[arm, i] = middle
                else:
                    low[arm, i] = middle
                child = evaluate(Node(node.bound, low, high, None, node.basis, list(node.lines)), 3)
                if child.bound > best:
                    counter += 1
                    heapq.heappush(heap, (-child.bound, counter, child))
            history.append((nodes, max(-heap[0][0], best) if heap else best, time.perf_counter() - t0))
    # the collocation and symmetry rows are floating-point data: a relative 1e-9 covers their rounding
    upper = (max(best, -heap[0][0]) if heap else best) * (1.0 + DATA_MARGIN)
    gap = (upper - lower_bound) / lower_bound if lower_bound > 0 else np.inf
    return Certificate(
        settings.objective,
        float(upper),
        float(lower_bound),
        float(gap),
        target,
        bool(gap <= target),
        nodes,
        time.perf_counter() - t0,
        len(heap),
        stopped,
        k,
        points,
        coarse,
        float(best),
        history,
    )


def branching_scores(relax: Relaxation, z: np.ndarray, lines: list[tuple[float, float]]) -> np.ndarray:
    """Per coordinate, the objective weight of the lifted-product error ``|C (W - x_a x_b^T)|`` it takes part in."""
    na, n = relax.na, relax.n
    x = z[: na * n].reshape(na, n)
    slope = lines[-1][1] if lines else 0.0
    score = np.zeros((na, n))
    for p, (a, b) in enumerate(relax.pairs):
        base = relax.pair_base(p)
        w = z[base : base + n * n].reshape(n, n)
        weight = np.abs(relax.cv[(a, b)]) + slope * np.abs(relax.cp[(a, b)])
        err = weight * np.abs(w - np.outer(x[a], x[b]))
        score[a] += err.sum(axis=1)
        score[b] += err.sum(axis=0)
    return score


__all__ = ["Certificate", "arm_rows", "certify", "efficiency_from_lines", "verified_max"]
