"""The step LP of the sequential LP, split by arm: N-1 small HiGHS LPs, semi-infinite by exact peak rows.

Without a power budget every limit (amplitude, rate, no-contact) involves one arm, so ``max c^T y`` over
the polytope is N-1 independent LPs of 2K columns each (issue 17, item 3). With ``cuts`` each arm's LP
holds its limits at every time, not only on its grid: after a solve, the exact peaks of every violated
lobe (:func:`optstroke.optimise.core.limits.lobe_extrema`) become rows and the arm is solved again, warm.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import scipy.sparse as sp

from optstroke.optimise.core.limits import Limits, lobe_extrema
from optstroke.physics.fourier_basis import arm_basis, grid_arm_basis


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


#: Relative excess over a limit, at a peak, above which a peak row is added.
CUT_TOLERANCE = 1e-6
#: Rounds of peak rows per LP solve; what remains is scaled away by the caller.
CUT_ROUNDS = 40
#: Arms from which the arm LPs are solved in threads (HiGHS releases the GIL; each arm has its own instance, so the
#: results do not depend on the thread count). Below it the dispatch costs more than it gives: on the quiet 2-core
#: machine N = 10, K = 32 (9 arms, about 1 ms an LP) took 4.7-4.8 s in threads against 4.3-4.6 s in turn, with 50 %
#: more CPU; N = 64, K = 32 (63 arms) 29 s against 34 s (solver seconds, load 1-1.8).
THREAD_ARMS = 32


def arm_threads() -> int:
    """Threads for the arm LPs: the cores this process may use, at most 4."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    return max(1, min(4, cores))


#: HiGHS simplex strategy of the arm LPs: primal (4), 5-20 % faster than dual (1) here (N = 10, K = 32).
SIMPLEX_STRATEGY = 4
#: Strategy of a re-solve after peak rows were added: dual (1), since the basis stays dual feasible; a third fewer
#: simplex iterations than primal in the 2/pi K = 15 refinement (577 against 878).
CUT_SIMPLEX_STRATEGY = 1


class ArmLPs:
    """The step LP of a swimmer's limits as one HiGHS LP per arm.

    Parameters
    ----------
    limits
        Amplitude, rate and no-contact limits (no power budget).
    harmonics
        K.
    points
        Grid of the base rows (the collocation grid).
    cuts
        Add the exact peak rows of every violated lobe after each solve (semi-infinite LP).
    cut_tolerance
        Relative excess at a peak above which a solve adds its row (default :data:`CUT_TOLERANCE`).
        Where the optimum touches a limit tangentially the peaks move at every round and the rows
        converge slowly, so the step LPs stop at this tolerance and the refinement finishes the job.
    """

    def __init__(
        self, limits: Limits, harmonics: int, points: int, cuts: bool = False, cut_tolerance: float | None = None
    ) -> None:
        import highspy

        self.limits, self.harmonics, self.points, self.cuts = limits, harmonics, points, cuts
        self.cut_tolerance = CUT_TOLERANCE if cut_tolerance is None else cut_tolerance
        self.n_arms = int(limits.amplitude.size)
        self.width = 2 * harmonics
        self.low, self.high = limits.amplitude_interval()
        e, d = grid_arm_basis(harmonics, points)
        self.base: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        for alpha in range(self.n_arms):
            rows, lo, hi = [e], [np.full(points, self.low[alpha])], [np.full(points, self.high[alpha])]
            if limits.rate is not None:
                rows.append(d)
                lo.append(np.full(points, -limits.rate[alpha]))
                hi.append(np.full(points, limits.rate[alpha]))
            self.base.append((np.vstack(rows), np.concatenate(lo), np.concatenate(hi)))
        self.extra: list[list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = [[] for _ in range(self.n_arms)]
        self.temporary: list[list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = [[] for _ in range(self.n_arms)]
        self.highs = [new_highs() for _ in range(self.n_arms)]
        for h in self.highs:
            h.setOptionValue("presolve", "off")  # presolve would discard the basis carried between steps
            h.setOptionValue("simplex_strategy", SIMPLEX_STRATEGY)
        self._strategy = [SIMPLEX_STRATEGY] * self.n_arms
        self._models: list[Any] = [None] * self.n_arms  # each arm's HighsLp as :meth:`load` passes it
        self._columns = np.arange(self.width, dtype=np.int32)
        self._optimal = highspy.HighsModelStatus.kOptimal
        self._infeasible = highspy.HighsModelStatus.kInfeasible
        self.status = "optimal"
        self.cut_rows = 0  # peak rows added by the solves since the last load
        self.duals: list[np.ndarray] = [np.zeros(0)] * self.n_arms
        self.load()

    def map(self, solve: Callable[[int], np.ndarray | None], arms: list[int]) -> list[np.ndarray | None]:
        """``solve(alpha)`` for every arm in ``arms``, in threads when there are many arms.

        The threads end with the call: a process with no thread left may fork its workers and cross-checks
        (:func:`optstroke.optimise.core.multistart.fork_is_safe`).
        """
        threads = arm_threads() if self.n_arms >= THREAD_ARMS else 1
        if threads == 1 or len(arms) < 2:
            return [solve(alpha) for alpha in arms]
        with ThreadPoolExecutor(min(threads, len(arms))) as pool:
            return list(pool.map(solve, arms))

    def arm_rows(self, alpha: int, temporary: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Rows, lower and upper bounds of one arm: base, then persistent extra rows, then this solve's cuts."""
        blocks = [self.base[alpha], *self.extra[alpha], *(self.temporary[alpha] if temporary else [])]
        return (
            np.vstack([b[0] for b in blocks]),
            np.concatenate([b[1] for b in blocks]),
            np.concatenate([b[2] for b in blocks]),
        )

    def load(self) -> None:
        """Pass every arm's LP afresh (base and persistent rows), discarding bases and this ascent's cuts."""
        self.temporary = [[] for _ in range(self.n_arms)]
        self.cut_rows = 0
        for alpha, h in enumerate(self.highs):
            if self._models[alpha] is None:  # built again only after persistent rows were added
                self._models[alpha] = self._model(alpha)
            h.passModel(self._models[alpha])

    def _model(self, alpha: int) -> Any:
        """One arm's LP, its base and persistent rows, as a ``highspy.HighsLp`` (zero cost, maximise)."""
        import highspy

        a, lower, upper = self.arm_rows(alpha, temporary=False)
        a = sp.csc_matrix(a)
        lp = highspy.HighsLp()
        lp.num_col_, lp.num_row_ = self.width, a.shape[0]
        lp.col_cost_ = np.zeros(self.width)
        lp.col_lower_ = np.full(self.width, -highspy.kHighsInf)
        lp.col_upper_ = np.full(self.width, highspy.kHighsInf)
        lp.row_lower_, lp.row_upper_ = lower, upper
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = a.indptr, a.indices, a.data
        lp.sense_ = highspy.ObjSense.kMaximize
        return lp

    def add_rows(self, alpha: int, rows: np.ndarray, lower: np.ndarray, upper: np.ndarray, persistent: bool) -> None:
        """Append rows to one arm's LP (kept by :meth:`load` when ``persistent``)."""
        (self.extra if persistent else self.temporary)[alpha].append((rows, lower, upper))
        if persistent:
            self._models[alpha] = None
        m = rows.shape[0]  # dense rows: CSR by hand
        starts = np.arange(m, dtype=np.int32) * self.width
        index = np.tile(np.arange(self.width, dtype=np.int32), m)
        self.highs[alpha].addRows(m, lower, upper, m * self.width, starts, index, np.ascontiguousarray(rows).ravel())

    def _run(self, alpha: int, strategy: int = SIMPLEX_STRATEGY) -> np.ndarray | None:
        h = self.highs[alpha]
        if strategy != self._strategy[alpha]:
            h.setOptionValue("simplex_strategy", strategy)
            self._strategy[alpha] = strategy
        h.run()
        status = h.getModelStatus()
        if status != self._optimal:
            self.status = "infeasible" if status == self._infeasible else "solver_error"
            return None
        sol = h.getSolution()
        self.duals[alpha] = np.array(sol.row_dual)
        return np.array(sol.col_value)

    def maximise(self, c: np.ndarray) -> np.ndarray | None:
        """The vertex maximising ``c^T y``: each arm's LP, then peak rows until every lobe holds (with ``cuts``)."""
        cs = np.asarray(c, float).reshape(self.n_arms, self.width)
        ys = np.zeros((self.n_arms, self.width))

        def first(alpha: int) -> np.ndarray | None:
            self.highs[alpha].changeColsCost(self.width, self._columns, cs[alpha])
            return self._run(alpha)

        solved = self.map(first, list(range(self.n_arms)))
        if any(y is None for y in solved):
            return None
        ys[:] = solved
        if not self.cuts:
            return ys.ravel()
        for _ in range(CUT_ROUNDS):
            bad = self.violated_peak_rows(ys, self.cut_tolerance)
            if not bad:
                break

            def again(alpha: int, bad: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = bad) -> np.ndarray | None:
                rows, lower, upper = bad[alpha]
                self.add_rows(alpha, rows, lower, upper, persistent=False)
                return self._run(alpha, CUT_SIMPLEX_STRATEGY)

            arms = list(bad)
            solved = self.map(again, arms)
            self.cut_rows += sum(bad[alpha][0].shape[0] for alpha in arms)
            if any(y is None for y in solved):
                return None
            ys[arms] = solved
        return ys.ravel()

    def violated_peak_rows(
        self, ys: np.ndarray, tolerance: float = 1e-12
    ) -> dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Per arm, one row at the exact peak of every lobe of ``lt`` or ``dlt/dtau`` that breaks its limit."""
        out: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        n, k = self.n_arms, np.arange(1.0, self.harmonics + 1)
        low, high = self.low, self.high
        size = np.maximum(np.abs(self.low), np.abs(self.high))
        coefficients = ys
        if self.limits.rate is not None:  # the rate's lobes as n more rows: the derivative's coefficients (k b, -k a)
            a, b = ys[:, : self.harmonics], ys[:, self.harmonics :]
            coefficients = np.vstack([ys, np.hstack([b * k, -a * k])])
            low, high = np.concatenate([low, -self.limits.rate]), np.concatenate([high, self.limits.rate])
            size = np.concatenate([size, self.limits.rate])
        row, t, value = lobe_extrema(coefficients, 0, low, high)  # one search for both kinds of lobe
        over = (value > high[row] + tolerance * size[row]) | (value < low[row] - tolerance * size[row])
        found: dict[int, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}
        if np.any(over):
            row, t = row[over], t[over]
            e, d = arm_basis(self.harmonics, t)
            for r in np.unique(row):
                sel = row == r
                alpha, rows = (int(r), e[sel]) if r < n else (int(r) - n, d[sel])
                found.setdefault(alpha, []).append(
                    (rows, np.full(int(sel.sum()), low[r]), np.full(int(sel.sum()), high[r]))
                )
        for alpha, blocks in found.items():
            out[alpha] = (
                np.vstack([b[0] for b in blocks]),
                np.concatenate([b[1] for b in blocks]),
                np.concatenate([b[2] for b in blocks]),
            )
        return out

    def rows(self) -> tuple[sp.csc_matrix, np.ndarray, np.ndarray]:
        """The whole LP as it stands (every arm's rows, block-diagonal, arm by arm), for multipliers and polish."""
        parts = [self.arm_rows(alpha) for alpha in range(self.n_arms)]
        return (
            sp.block_diag([p[0] for p in parts], format="csc"),
            np.concatenate([p[1] for p in parts]),
            np.concatenate([p[2] for p in parts]),
        )

    def row_duals(self) -> np.ndarray:
        """Row duals of the last solve of every arm, in the order of :meth:`rows`."""
        return np.concatenate(self.duals)

    def info(self) -> dict[str, Any]:
        """Rows of the LP now: base, persistent extra rows and this ascent's peak rows."""
        return {
            "base_rows": int(sum(b[0].shape[0] for b in self.base)),
            "extra_rows": int(sum(r[0].shape[0] for rows in self.extra for r in rows)),
            "peak_rows": int(sum(r[0].shape[0] for rows in self.temporary for r in rows)),
        }
