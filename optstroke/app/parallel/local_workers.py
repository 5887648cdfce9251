"""Local worker processes for chunked grid work (``sweep --workers``), started only when they pay.

The calling process always works through the chunks itself. Helper processes are forked
only when the rest of the job is long enough and cores are idle; they take chunks from a
shared counter and write into shared memory, so nothing is pickled back (issue 10, item 9).
"""

from __future__ import annotations

import math
import mmap
import multiprocessing
import os
import signal
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from optstroke import interrupt

PROBE_SECONDS = 0.03
"""The calling process times its own chunks for this long before deciding on helpers."""

MIN_PARALLEL_SECONDS = 0.2
"""Helpers are started only when the rest of the job would take longer than this in one process.

Forking and joining a helper costs about 15 ms on the project's machine, and a helper can at
best halve what is left, so shorter jobs stay in one process."""


def shared_array(size: int, dtype: Any = float) -> np.ndarray:
    """A zeroed 1-D array in anonymous shared memory: forked processes write into the same pages."""
    itemsize = np.dtype(dtype).itemsize
    buffer = mmap.mmap(-1, max(1, size * itemsize))
    return np.frombuffer(buffer, dtype=dtype, count=size)


def cores_available() -> int:
    """CPU cores this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def runnable_tasks() -> float:
    """Tasks running or ready to run right now, this process included.

    Linux: the ``running/total`` field of ``/proc/loadavg``; elsewhere the one-minute load
    average plus one.
    """
    try:
        with open("/proc/loadavg", encoding="ascii") as f:
            return float(f.read().split()[3].split("/")[0])
    except (OSError, IndexError, ValueError):
        return os.getloadavg()[0] + 1.0 if hasattr(os, "getloadavg") else 1.0


@dataclass(frozen=True)
class WorkerPlan:
    """How many helper processes a job gets, and why.

    Attributes
    ----------
    helpers
        Processes forked besides the calling one (0: the job runs in one process).
    reason
        One sentence for result.json and the README's benchmark notes.
    """

    helpers: int
    reason: str

    @property
    def processes(self) -> int:
        """Processes that evaluated chunks: the calling one plus the helpers."""
        return 1 + self.helpers


def plan_helpers(workers: int, remaining_seconds: float, idle_cores: float, chunks_left: int) -> WorkerPlan:
    """Helpers for the rest of a job: none unless it is long, chunks are left and cores are idle.

    Parameters
    ----------
    workers
        Processes asked for (``--workers``), the calling one included.
    remaining_seconds
        Estimated time of the rest of the job in one process.
    idle_cores
        Cores with nothing to run (cores minus runnable tasks, this process included).
    chunks_left
        Chunks not yet taken.
    """
    if workers <= 1:
        return WorkerPlan(0, "one process asked for")
    if "fork" not in multiprocessing.get_all_start_methods():
        return WorkerPlan(0, "one process: this platform cannot fork helpers that share memory")
    if chunks_left < 2:
        return WorkerPlan(0, "one process: the job has too few chunks to share")
    if remaining_seconds < MIN_PARALLEL_SECONDS:
        return WorkerPlan(
            0,
            f"one process: the job needs about {remaining_seconds:.2f} s in one process, below the"
            f" {MIN_PARALLEL_SECONDS:g} s that pays for starting helpers",
        )
    helpers = min(workers - 1, chunks_left - 1, max(0, math.floor(idle_cores + 0.5)))
    if helpers == 0:
        return WorkerPlan(0, "one process: no idle core (other processes use the CPUs), so helpers would not run")
    return WorkerPlan(
        helpers,
        f"{1 + helpers} processes: {idle_cores:.0f} idle core(s) and about {remaining_seconds:.2f} s of work"
        " left for one process",
    )


def run_chunks(
    compute: Callable[[int], None],
    todo: Sequence[int],
    workers: int,
    on_done: Callable[[int], None],
    helpers: int | None = None,
) -> WorkerPlan:
    """Run ``compute(i)`` for every chunk ``i`` of ``todo``; ``on_done(i)`` after each, in this process.

    ``compute`` must write its results into :func:`shared_array` memory (helpers are forked
    and share those pages) and be a pure function of ``i``, so that the result does not
    depend on which process ran which chunk. ``helpers`` overrides the plan (tests).
    """
    if not todo:
        return WorkerPlan(0, "nothing left to evaluate")
    if workers <= 1 and helpers is None:
        for i in todo:
            compute(i)
            on_done(i)
        return plan_helpers(1, 0.0, 0.0, len(todo))
    ctx = multiprocessing.get_context("fork")
    counter = ctx.Value("q", 0)
    finished = shared_array(len(todo), np.uint8)
    reported = np.zeros(len(todo), dtype=bool)

    def claim() -> int:
        with counter.get_lock():
            k = int(counter.value)
            counter.value = k + 1
        return k

    def work(k: int) -> None:
        compute(todo[k])
        finished[k] = 1

    def report() -> None:
        for new in np.flatnonzero((finished == 1) & ~reported).tolist():
            reported[new] = True
            on_done(todo[new])

    # probe: time this process's own chunks, then decide (no probe when the caller decided)
    t0 = time.perf_counter()
    taken = 0
    runnable = []
    while helpers is None and time.perf_counter() - t0 < PROBE_SECONDS and (k := claim()) < len(todo):
        work(k)
        reported[k] = True
        on_done(todo[k])
        taken = k + 1
        runnable.append(runnable_tasks())
    left = len(todo) - taken
    if helpers is None:
        per_chunk = (time.perf_counter() - t0) / max(taken, 1)
        idle = cores_available() - float(np.median(runnable)) if runnable else 0.0
        plan = plan_helpers(workers, per_chunk * left, idle, left)
    else:
        plan = WorkerPlan(helpers, f"{1 + helpers} processes (set by the caller)")
    parent = os.getpid()
    procs = [
        ctx.Process(target=_helper, args=(claim, work, len(todo), parent), daemon=True) for _ in range(plan.helpers)
    ]
    try:
        for proc in procs:
            proc.start()
        last = time.monotonic()
        while (k := claim()) < len(todo):
            work(k)
            if time.monotonic() - last > 0.02:
                report()
                last = time.monotonic()
        while any(proc.is_alive() for proc in procs):
            report()
            time.sleep(0.005)
        report()
        for lost in np.flatnonzero(~reported).tolist():  # chunks of a helper that died: do them here
            work(lost)
            reported[lost] = True
            on_done(todo[lost])
    finally:
        for proc in procs:
            if proc.is_alive():
                proc.kill()
            proc.join()
    return plan


def _helper(claim: Callable[[], int], work: Callable[[int], None], n: int, parent: int) -> None:
    """Body of a forked helper: take chunks until none are left; signals are the parent's business, and the
    helper ends with its parent even when that is killed with SIGKILL."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    interrupt.die_with_parent(parent)
    try:
        while (k := claim()) < n:
            work(k)
    except BaseException:  # the parent redoes unfinished chunks and reports any error itself
        os._exit(1)
