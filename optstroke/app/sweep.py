"""Phase sweeps: v, p and e of harmonic strokes over a grid of phase differences.

The grid is evaluated in chunks of flat indices (bounded memory), locally, in worker
processes, or on a Dask cluster; each chunk is a pure function of its index range, so
all three give identical arrays. Maxima found on the grid are refined by a local
optimisation (scipy BFGS) from the best grid point.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
import zipfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from optstroke import interrupt
from optstroke.app.parallel.local_workers import WorkerPlan, run_chunks, shared_array
from optstroke.io.output import write_marker, write_text_atomic
from optstroke.io.problem import SweepSettings
from optstroke.optimise.core import objectives
from optstroke.physics.line.leading_order import harmonic_coefficients
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import phases_from_differences

AXIS_NAMES = ("phi", "psi", "chi")


def axis_names(n_axes: int) -> list[str]:
    """``phi, psi, chi, d4, d5, ...``: the paper's names for the phase differences."""
    return [AXIS_NAMES[j] if j < len(AXIS_NAMES) else f"d{j + 1}" for j in range(n_axes)]


def grid_axes(settings: SweepSettings) -> list[np.ndarray]:
    """Points of each phase-difference axis; a full-period range excludes its end point."""
    axes = []
    for (low, high), n in zip(settings.ranges, settings.resolution, strict=True):
        periodic = math.isclose(high - low, 2 * math.pi, rel_tol=1e-6)
        axes.append(np.linspace(low, high, n, endpoint=not periodic))
    return axes


@dataclass(frozen=True)
class SweepTask:
    """Everything a worker needs to evaluate one chunk (picklable).

    ``pair_weights`` and ``gram`` are the swimmer's coupling matrix ``W`` and Gram matrix
    ``G`` (see :func:`sweep_task`), computed once instead of once per chunk.
    """

    radii: tuple[float, ...]
    arms: tuple[float, ...]
    axes: tuple[np.ndarray, ...]
    amplitudes: np.ndarray  # (R, N-1): one row per amplitude-ratio value (R = 1 without a ratio axis)
    pair_weights: np.ndarray | None = None
    gram: np.ndarray | None = None


def sweep_task(swimmer: Swimmer, settings: SweepSettings) -> SweepTask:
    """The task of a sweep: swimmer, grid axes, amplitude rows and the swimmer's ``W`` and ``G``."""
    return SweepTask(
        swimmer.radii,
        swimmer.arms,
        tuple(grid_axes(settings)),
        amplitude_rows(settings),
        swimmer.coupling_matrix,
        swimmer.gram_matrix,
    )


def evaluate_chunk(task: SweepTask, start: int, stop: int) -> tuple[int, np.ndarray, np.ndarray]:
    """``(start, v, p)`` for flat grid indices ``start:stop`` (ratio axis last).

    The sums of :func:`~optstroke.physics.line.leading_order.harmonic_coefficients`,
    ``v = 1/2 sum_{a<b} W_ab A_a A_b sin(phi_a - phi_b)`` and
    ``p = 1/2 sum_{a,b} G_ab A_a A_b cos(phi_a - phi_b)``, evaluated without a sine or
    cosine per grid point: ``phi_a - phi_b`` is the sum of the phase differences
    ``d_a + ... + d_{b-1}``, so ``exp(i (phi_a - phi_b))`` is a running product of
    ``exp(i d_j)``, looked up from tables on the (short) grid axes.
    """
    if task.pair_weights is None or task.gram is None:
        swimmer = Swimmer(task.radii, task.arms, units="as_given")
        w, g = swimmer.coupling_matrix, swimmer.gram_matrix
    else:
        w, g = task.pair_weights, task.gram
    shape = tuple(a.size for a in task.axes) + (task.amplitudes.shape[0],)
    idx = np.unravel_index(np.arange(start, stop), shape)
    turns = [np.exp(1j * ax)[i] for ax, i in zip(task.axes, idx[:-1], strict=True)]
    rows = task.amplitudes
    ratio = idx[-1] if rows.shape[0] > 1 else 0  # per point only when a ratio axis is swept
    n = stop - start
    v = np.zeros(n)
    p = np.zeros(n) + 0.5 * ((rows**2) @ np.diag(g))[ratio]
    na = len(task.arms)
    for a in range(na):
        rotation = np.ones(n, dtype=complex)
        for b in range(a + 1, na):
            rotation *= turns[b - 1]
            aa = rows[:, a] * rows[:, b]
            if w[a, b] != 0.0:
                v += (0.5 * w[a, b] * aa)[ratio] * rotation.imag
            p += (g[a, b] * aa)[ratio] * rotation.real
    return start, v, p


def chunks(total: int, size: int) -> Iterator[tuple[int, int]]:
    """Consecutive ``(start, stop)`` ranges covering ``range(total)``."""
    for start in range(0, total, size):
        yield start, min(total, start + size)


@dataclass
class SweepResult:
    """Arrays of a sweep and its maxima.

    Attributes
    ----------
    axes
        Phase-difference axes, and the amplitude ratios when swept.
    velocity, power, efficiency
        ``v``, ``p``, ``e`` on the grid, shape ``resolution (+ ratios)``.
    maxima
        ``{"velocity": {...}, "efficiency": {...}}`` with the grid and refined maxima.
    seconds
        Wall time of the grid evaluation (the maxima refinement is timed separately).
    """

    axes: list[np.ndarray]
    names: list[str]
    velocity: np.ndarray
    power: np.ndarray
    efficiency: np.ndarray
    maxima: dict[str, Any]
    seconds: float
    refine_seconds: float
    ratios: np.ndarray | None = None
    extra: dict[str, Any] = field(default_factory=dict)


def amplitude_rows(settings: SweepSettings) -> np.ndarray:
    """Amplitudes for each value of the ratio axis, shape (R, N-1)."""
    base = np.asarray(settings.amplitudes, float)
    if settings.ratios is None or settings.ratio_arm is None:
        return base[None, :]
    rows = np.repeat(base[None, :], len(settings.ratios), axis=0)
    rows[:, settings.ratio_arm - 1] *= np.asarray(settings.ratios)
    return rows


def fingerprint(task: SweepTask, chunk: int) -> str:
    """Hash of everything that determines the grid values (guards checkpoint reuse)."""
    payload = json.dumps(
        [task.radii, task.arms, [a.tolist() for a in task.axes], task.amplitudes.tolist(), chunk], sort_keys=True
    )
    return hashlib.sha256(payload.encode()).hexdigest()


def _save_checkpoint(path: Path, key: str, v: np.ndarray, p: np.ndarray, done: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, v=v, p=p, done=done, key=np.array(key))
    os.replace(tmp, path)
    info = {
        "status": "interrupted",
        "partial": True,
        "done_chunks": int(done.sum()),
        "total_chunks": int(done.size),
        "note": "a partial sweep; re-run the same command to resume from here",
    }
    write_text_atomic(path.with_name("partial.json"), json.dumps(info, indent=2))
    write_marker(path.parent, [path.name, tmp.name, "partial.json"])  # a later finished run may remove it


@dataclass(frozen=True)
class GridValues:
    """``v`` and ``p`` on the grid (shape ``resolution + (R,)``), and the chunks reused from a checkpoint."""

    velocity: np.ndarray
    power: np.ndarray
    resumed_chunks: int
    workers: WorkerPlan = field(default_factory=lambda: WorkerPlan(0, "one process asked for"))


def run_grid(
    swimmer: Swimmer,
    settings: SweepSettings,
    workers: int = 1,
    dask_address: str | None = None,
    progress: Callable[[int], None] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """``v`` and ``p`` over the whole grid, chunk by chunk; shape ``resolution + (R,)``."""
    values = grid_values(swimmer, settings, workers, dask_address, progress)
    return values.velocity, values.power


def grid_values(
    swimmer: Swimmer,
    settings: SweepSettings,
    workers: int = 1,
    dask_address: str | None = None,
    progress: Callable[[int], None] | None = None,
    checkpoint: Path | None = None,
    checkpoint_seconds: float = 10.0,
    helpers: int | None = None,
) -> GridValues:
    """``v`` and ``p`` over the whole grid, chunk by chunk, with optional checkpoints.

    With ``checkpoint``, finished chunks are saved there every ``checkpoint_seconds`` and
    on SIGINT/SIGTERM (then :class:`~optstroke.interrupt.Interrupted` is raised); a later
    call with the same problem resumes from the saved chunks. ``workers`` is an upper
    bound: helper processes start only when they pay (see
    :func:`~optstroke.app.parallel.local_workers.plan_helpers`); ``helpers`` forces their
    number (tests).
    """
    task = sweep_task(swimmer, settings)
    shape = tuple(a.size for a in task.axes) + (task.amplitudes.shape[0],)
    total = math.prod(shape)
    ranges = list(chunks(total, settings.chunk))
    key = fingerprint(task, settings.chunk)
    local_parallel = dask_address is None and (workers > 1 or helpers is not None)
    v = shared_array(total) if local_parallel else np.empty(total)
    p = shared_array(total) if local_parallel else np.empty(total)
    done = np.zeros(len(ranges), dtype=bool)
    if checkpoint is not None and checkpoint.exists():
        try:
            with np.load(checkpoint) as saved:
                if str(saved["key"]) == key and saved["done"].size == done.size:
                    v[:], p[:], done[:] = saved["v"], saved["p"], saved["done"]
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
            pass  # unreadable checkpoint: start afresh
    resumed = int(done.sum())
    if progress is not None and resumed:
        progress(sum(b - a for (a, b), d in zip(ranges, done, strict=True) if d))
    last_save = time.monotonic()

    def finished(i: int) -> None:
        nonlocal last_save
        done[i] = True
        if progress is not None:
            progress(ranges[i][1] - ranges[i][0])
        if checkpoint is not None and time.monotonic() - last_save > checkpoint_seconds:
            _save_checkpoint(checkpoint, key, v, p, done)
            last_save = time.monotonic()

    def compute(i: int) -> None:
        a, b = ranges[i]
        _, v[a:b], p[a:b] = evaluate_chunk(task, a, b)

    todo = [i for i, d in enumerate(done) if not d]
    try:
        with interrupt.watch():
            if dask_address is not None:
                plan = _evaluate_dask(task, ranges, todo, v, p, finished, dask_address)
            else:
                plan = run_chunks(compute, todo, workers, finished, helpers)
    except KeyboardInterrupt:
        if checkpoint is not None:
            _save_checkpoint(checkpoint, key, v, p, done)
        raise interrupt.Interrupted(
            f"sweep interrupted after {int(done.sum())} of {done.size} chunks"
            + (f"; saved to {checkpoint.parent}, re-run the same command to resume" if checkpoint else ""),
            partial=checkpoint,
        ) from None
    return GridValues(v.reshape(shape), p.reshape(shape), resumed, plan)


def _evaluate_dask(
    task: SweepTask,
    ranges: list[tuple[int, int]],
    todo: list[int],
    v: np.ndarray,
    p: np.ndarray,
    finished: Callable[[int], None],
    dask_address: str,
) -> WorkerPlan:
    """Evaluate the chunks ``todo`` on a Dask cluster, storing each result as it arrives."""
    if not todo:
        return WorkerPlan(0, "nothing left to evaluate")
    from distributed import Client, as_completed

    with Client(dask_address) as client:
        remote = client.scatter(task, broadcast=True)
        futures = {client.submit(evaluate_chunk, remote, *ranges[i], pure=False): i for i in todo}
        for future in as_completed(futures):
            start, cv, cp = future.result()
            v[start : start + cv.size] = cv
            p[start : start + cp.size] = cp
            finished(futures[future])
    return WorkerPlan(0, f"chunks evaluated on the Dask cluster at {dask_address}")


def refine_maximum(
    swimmer: Swimmer, amplitudes: np.ndarray, start: np.ndarray, objective: str
) -> tuple[np.ndarray, float]:
    """Local maximum of ``v`` or ``e`` over the phase differences from ``start`` (scipy BFGS)."""
    from scipy.optimize import minimize

    def negative(d: np.ndarray) -> float:
        v, p = harmonic_coefficients(swimmer, phases_from_differences(d), amplitudes)
        value = objectives.named(objective).combine(v, p, swimmer.rho)
        return -float(value)

    res = minimize(negative, start, method="BFGS", options={"gtol": 1e-11})
    return np.mod(res.x, 2 * np.pi), -float(res.fun)


def grid_maximum(values: np.ndarray, axes: list[np.ndarray]) -> tuple[float, list[float], int]:
    """Largest grid value, its phase differences and its ratio index."""
    flat = int(np.argmax(values))
    idx = np.unravel_index(flat, values.shape)
    return float(values[idx]), [float(ax[i]) for ax, i in zip(axes, idx[:-1], strict=True)], int(idx[-1])


def run_sweep(
    swimmer: Swimmer,
    settings: SweepSettings,
    workers: int = 1,
    dask_address: str | None = None,
    progress: Callable[[int], None] | None = None,
    checkpoint: Path | None = None,
) -> SweepResult:
    """Sweep the phase differences, then find and refine the maxima of ``v`` and ``e``."""
    t0 = time.perf_counter()
    values = grid_values(swimmer, settings, workers, dask_address, progress, checkpoint)
    v, p, resumed = values.velocity, values.power, values.resumed_chunks
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.where(p > 0, swimmer.rho * v**2 / np.where(p > 0, p, 1.0), 0.0)
    seconds = time.perf_counter() - t0
    axes = grid_axes(settings)
    amps = amplitude_rows(settings)
    t1 = time.perf_counter()
    maxima: dict[str, Any] = {}
    # e is even under time reversal (phases -> -phases, v -> -v): report the forward-swimming twin
    forward_e = np.where(v >= 0, e, -np.inf)
    for objective, field_values in (("velocity", v), ("efficiency", forward_e)):
        gval, gdiff, ridx = grid_maximum(field_values, axes)
        diff, value = refine_maximum(swimmer, amps[ridx], np.array(gdiff), objective)
        entry: dict[str, Any] = {
            "value": value,
            "phase_differences": diff.tolist(),
            "grid_value": gval,
            "grid_phase_differences": gdiff,
        }
        if settings.ratios is not None:
            entry["ratio"] = settings.ratios[ridx]
        maxima[objective] = entry
    refine_seconds = time.perf_counter() - t1
    squeeze = settings.ratios is None
    return SweepResult(
        axes,
        axis_names(len(axes)),
        v[..., 0] if squeeze else v,
        p[..., 0] if squeeze else p,
        e[..., 0] if squeeze else e,
        maxima,
        seconds,
        refine_seconds,
        None if squeeze else np.asarray(settings.ratios),
        extra={"resumed_chunks": resumed, "workers": values.workers},
    )
