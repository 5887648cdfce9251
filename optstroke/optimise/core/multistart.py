"""IPOPT plumbing and the multistart loop shared by every formulation.

``run_ipopt`` maps a CasADi ``nlpsol`` call onto a named status; ``run_starts`` solves from
every start (in worker processes when asked), keeps the best, stops a rung once enough
starts agree, counts the distinct local optima, and stops quietly on SIGINT/SIGTERM.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from optstroke import interrupt
from optstroke.optimise.core.limits import Limits, feasible_scale
from optstroke.optimise.core.result import FINE_FACTOR, StartRecord
from optstroke.optimise.core.settings import AGREE_TOLERANCE, OptimiseSettings
from optstroke.optimise.core.status import Status, best, from_ipopt
from optstroke.physics.forms import Forms
from optstroke.physics.line.leading_order import from_vector


def ipopt_options(settings: OptimiseSettings, constant: bool) -> dict[str, Any]:
    """IPOPT options of the settings; ``constant`` declares a constant Hessian and Jacobians."""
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


def casadi_sparse(matrix: Any) -> Any:
    """A dense or scipy-sparse matrix as a sparse CasADi ``DM`` (its zeros left out, like ``casadi.sparsify``).

    Built from the CSC arrays: ``casadi.DM`` of a scipy matrix goes through a dense copy, 9 ms for the 368 x 60
    rows of the 2/pi K = 15 polish.
    """
    import casadi as ca
    import scipy.sparse as sp

    m = sp.csc_matrix(matrix, dtype=float)
    m.eliminate_zeros()
    m.sort_indices()
    sparsity = ca.Sparsity(m.shape[0], m.shape[1], m.indptr.tolist(), m.indices.tolist())
    return ca.DM(sparsity, m.data)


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
    stopped_early: bool = False  # enough starts agreed with the best before the list ran out
    usable_values: list[float] = field(default_factory=list)
    by_solver_value: bool = False  # starts agree when the solver's values agree (run_starts' ``agree_by_solver_value``)
    solver_values: list[float] = field(default_factory=list)  # the solver's values of the usable starts
    best_solver_value: float = -np.inf  # the solver's value of the best start

    @property
    def status(self) -> Status:
        """The combined status: interrupted, or the best start's."""
        return Status.INTERRUPTED if self.interrupted else best(self.statuses)

    def agreeing(self) -> int:
        """Usable starts that reached the best start's optimum: their value within :data:`AGREE_TOLERANCE` (relative)
        of the best value, or, with ``by_solver_value``, their solver's value within it of the best start's."""
        if not self.usable_values:
            return 0
        same = _near(np.asarray(self.usable_values), self.best_value)
        if self.by_solver_value:
            same |= _near(np.asarray(self.solver_values), self.best_solver_value)
        return int(np.sum(same))

    def continuation_best(self) -> bool:
        """True when the warm start (from the lower K) reached the best start's optimum (as in :meth:`agreeing`)."""
        for r, st in zip(self.records, self.statuses, strict=True):
            if r.kind != "warm" or not st.success:
                continue
            if r.value >= self.best_value - AGREE_TOLERANCE * max(abs(self.best_value), 1e-300):
                return True
            if self.by_solver_value and r.collocation_value is not None:
                if _near(r.collocation_value, self.best_solver_value):
                    return True
        return False

    @property
    def distinct_optima(self) -> int:
        """Distinct values among the usable starts (the solver's with ``by_solver_value``): values within
        :data:`AGREE_TOLERANCE` count as one."""
        values = np.sort(np.asarray(self.solver_values if self.by_solver_value else self.usable_values))
        if values.size == 0:
            return 0
        steps = np.diff(values) > AGREE_TOLERANCE * np.maximum(np.abs(values[1:]), 1e-300)
        return 1 + int(np.sum(steps))


def _near(values: Any, top: float) -> Any:
    """Whether ``values`` (a number or an array) lie within :data:`AGREE_TOLERANCE` (relative) of ``top``."""
    return np.abs(values - top) <= AGREE_TOLERANCE * max(abs(top), 1e-300)


def available_cores() -> int:
    """Cores this process may run on (the default number of workers)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


Solve = Callable[[np.ndarray], tuple[np.ndarray, Status, str, int, float]]
_POOL_SOLVE: list[Solve] = []  # the solve of the running multistart, inherited by forked workers


def _worker_init(parent: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles interrupts and stops the pool
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    interrupt.die_with_parent(parent)  # a parent killed with SIGKILL takes its workers with it


def _worker_solve(x0: np.ndarray) -> tuple[np.ndarray, Status, str, int, float]:
    return _POOL_SOLVE[0](x0)


def fork_is_safe() -> bool:
    """Whether this process may fork workers: fork exists and the process runs a single thread.

    A fork taken while another thread (a progress monitor, a solver's pool, a test runner's
    helper) holds a lock can leave the child waiting for that lock forever; with more than one
    thread the starts run in this process instead, which gives the same result.
    """
    if "fork" not in multiprocessing.get_all_start_methods():
        return False
    try:
        return len(os.listdir("/proc/self/task")) == 1
    except OSError:  # no procfs: count the Python threads only
        return threading.active_count() == 1


@contextmanager
def start_pool(solve: Solve, workers: int, n_starts: int) -> Iterator[Any]:
    """Worker processes forked after the solver was built (None for one worker or one start).

    Each worker has one BLAS thread (:mod:`optstroke.blas_threads`); every solve is a pure
    function of its start, so the results do not depend on the number of workers.
    """
    if workers <= 1 or n_starts <= 1 or not fork_is_safe():
        yield None
        return
    _POOL_SOLVE[:] = [solve]
    pool = multiprocessing.get_context("fork").Pool(
        min(workers, n_starts), initializer=_worker_init, initargs=(os.getpid(),)
    )
    try:
        yield pool
    finally:
        pool.terminate()
        pool.join()
        _POOL_SOLVE.clear()


Assess = Callable[[str, np.ndarray, np.ndarray], tuple[np.ndarray, float, float | None, float]]


def scaled_assess(
    swimmer: Forms, limits: Limits, points: int, value: Callable[[np.ndarray], float], keep_warm: bool = False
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


@dataclass(frozen=True)
class StartEvent:
    """One finished start of :func:`run_starts`, as announced to an observer (progress displays)."""

    harmonics: int
    index: int  # 0-based index of the start in this run
    total: int  # starts in this run
    kind: str
    status: str
    value: float
    best: float | None  # best usable value of this run so far


_observer: ContextVar[Callable[[StartEvent], None] | None] = ContextVar("start_observer", default=None)


#: ``StartEvent.kind`` of the announcement that a run's best value changed after its starts (refinement, polish).
IMPROVED = "improved after the starts"


def announce_best(harmonics: int, total: int, best_value: float) -> None:
    """Tell the observer the final best value of a run whose best changed after its last start."""
    notify = _observer.get()
    if notify is not None:
        notify(StartEvent(harmonics, total - 1, total, IMPROVED, "optimal", float(best_value), float(best_value)))


@contextmanager
def observe_starts(callback: Callable[[StartEvent], None]) -> Iterator[None]:
    """Call ``callback`` with a :class:`StartEvent` after every start that :func:`run_starts` finishes in the block."""
    token = _observer.set(callback)
    try:
        yield
    finally:
        _observer.reset(token)


def run_starts(
    starts: list[tuple[str, np.ndarray]],
    solve: Solve,
    assess: Assess,
    harmonics: int,
    sense: float = 1.0,
    usable: Callable[[Status], bool] = lambda s: s.success or s == Status.NOT_CONVERGED,
    agree: int = 0,
    workers: int = 1,
    agree_by_solver_value: bool = False,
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
    agree
        Stop once this many usable starts agree with the best value (0: run every start).
        The rule is applied to the starts in their order, so the records are the same for
        any number of workers.
    workers
        Worker processes; starts are solved in batches of this size.
    agree_by_solver_value
        Starts also agree when the values of the solver's own points (``assess``'s collocation values)
        agree, and count as one optimum then, while the best start is still the one with the best
        assessed value. For the sequential LP on its coarse grid: starts that reach the same collocation
        optimum, shifted in time, are scaled into the limits by factors that depend on where the grid
        falls, so their assessed values differ by more than the tolerance although the optimum is one
        (issue 17).
    """
    out = StartsOutcome(by_solver_value=agree_by_solver_value)
    if sense < 0:
        out.best_value = out.fallback_value = out.best_solver_value = np.inf
    with interrupt.stoppable(), start_pool(solve, workers, len(starts)) as pool:
        batch = 1 if pool is None else workers
        for first in range(0, len(starts), batch):
            chunk = starts[first : first + batch]
            t0 = time.perf_counter()
            if pool is None:
                solved = [solve(x0) for _, x0 in chunk]
            else:
                solved = pool.map(_worker_solve, [x0 for _, x0 in chunk])
                out.seconds += time.perf_counter() - t0  # wall time of the batch; the records keep each start's
            done = False
            for index, (kind, x0), (x_raw, status, ret, iters, secs) in zip(
                range(first, first + len(chunk)), chunk, solved, strict=True
            ):
                if interrupt.requested():
                    status = Status.INTERRUPTED
                if pool is None:
                    out.seconds += secs
                out.iterations += iters
                if not np.all(np.isfinite(x_raw)):
                    x_raw = x0  # a failed solve may return garbage: keep the (feasible) start
                x, value, raw_value, scale = assess(kind, x0, x_raw)
                out.records.append(
                    StartRecord(harmonics, index, kind, status, ret, value, iters, secs, raw_value, scale)
                )
                out.statuses.append(status)
                if sense * value > sense * out.fallback_value:
                    out.fallback_x, out.fallback_value = x, value
                if usable(status):
                    out.usable_values.append(value)
                    out.solver_values.append(value if raw_value is None else raw_value)
                    if sense * value > sense * out.best_value:
                        out.best_x, out.best_value, out.best_raw = x, value, x_raw
                        out.best_solver_value = out.solver_values[-1]
                notify = _observer.get()
                if notify is not None:
                    found = float(out.best_value) if out.best_x is not None else None
                    notify(StartEvent(harmonics, index, len(starts), kind, str(status), float(value), found))
                if status == Status.INTERRUPTED:
                    done = True
                    break
                if agree and index + 1 < len(starts) and out.agreeing() >= agree:
                    out.stopped_early = done = True
                    break
            if done:
                break
    out.interrupted = out.interrupted or interrupt.requested()
    return out


def rung_agree(agree: int, top: bool, continuation_won: bool) -> int:
    """Starts that must agree to stop a rung: ``agree``, or one fewer on the top rung of a ladder where the warm
    start reached the best value on the rung below (``continuation_won``: no random start beat the continuation
    there; :meth:`StartsOutcome.continuation_best`; issue 17)."""
    return agree - 1 if top and agree > 2 and continuation_won else agree


def default_ladder(harmonics: int) -> list[int]:
    """Continuation ladder ending at K: K, (K-1)//2, ... down to 1, in increasing order."""
    ladder = [harmonics]
    while ladder[-1] > 1:
        ladder.append(max(1, (ladder[-1] - 1) // 2))
    return sorted(set(ladder))
