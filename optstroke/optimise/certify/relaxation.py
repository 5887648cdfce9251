"""The RLT linear relaxation behind ``solve --certify``: per-arm limit rows, lifted product blocks,
PSD eigenvector cuts and the branching scores (docs/certificates.md).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from optstroke.optimise.core.limits import Limits
from optstroke.physics.fourier_basis import grid_arm_basis
from optstroke.physics.line.leading_order import power_form, velocity_form
from optstroke.physics.line.swimmer import Swimmer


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
    e, d = grid_arm_basis(harmonics, points)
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


__all__ = ["Relaxation", "arm_rows", "branching_scores"]
