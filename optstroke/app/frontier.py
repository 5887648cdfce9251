"""Trade-off curve of speed against power: the least power for each target velocity.

From v = 0 to the largest velocity the limits allow, each point is the least-power stroke
(:func:`optstroke.optimise.leading.least_power.optimise_min_power`, warm-started from its neighbour).
Below the velocity where the eigen stroke meets a limit the curve is exact, ``p = v / lambda_max``
(physics notes, "Structure that makes optimisation easy"); the harmonic phase-only frontier
(equal-amplitude strokes of the paper, eq. 3-harm, with a common scale) is drawn beside it.
"""

from __future__ import annotations

import csv
import io
import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from optstroke import interrupt
from optstroke.errors import ProblemError
from optstroke.io.output import staged_output_dir, to_json, write_text_atomic
from optstroke.io.problem import Problem
from optstroke.optimise.core.limits import Limits, feasible_scale
from optstroke.optimise.core.result import FINE_FACTOR, OptimisationResult
from optstroke.optimise.core.settings import OptimiseSettings, check_well_posed
from optstroke.optimise.core.status import Status
from optstroke.optimise.leading.eigen import velocity_per_power_bound
from optstroke.optimise.leading.least_power import PowerNLP, optimise_min_power
from optstroke.physics.line.leading_order import (
    harmonic_coefficients,
    power_coefficient,
    to_vector,
    velocity_coefficient,
)
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke
from optstroke.version import __version__

#: Largest number of phase samples of the harmonic phase-only frontier.
PHASE_SAMPLES = 200_000


@dataclass
class FrontierResult:
    """The least-power curve ``p(v)``, the harmonic phase-only curve, and where a limit starts to bind.

    Attributes
    ----------
    velocity, power, efficiency, status
        One entry per point: the stroke's ``v``, ``p``, ``e = rho v^2 / p`` and solver status.
    velocity_per_power
        ``lambda_max``: below ``limit_velocity`` the curve is exactly ``p = v / lambda_max``.
    limit_velocity
        The velocity at which the eigen stroke (scaled up) first meets a limit.
    limit_name
        Which limit that is (``"amplitude"`` or ``"rate"``).
    harmonic_velocity, harmonic_power
        The harmonic phase-only frontier on the same velocities (NaN where out of reach).
    """

    velocity: np.ndarray
    power: np.ndarray
    efficiency: np.ndarray
    status: list[str]
    velocity_per_power: float
    limit_velocity: float
    limit_name: str
    harmonic_power: np.ndarray
    harmonic_max_velocity: float
    max_velocity: float
    max_velocity_status: str
    strokes: list[FourierStroke] = field(default_factory=list, repr=False)
    seconds: float = 0.0
    interrupted: bool = False

    @property
    def overall_status(self) -> Status:
        """``interrupted`` if the curve was stopped; else the worst status along it (the first failure, else
        optimal_inaccurate if any)."""
        if self.interrupted:
            return Status.INTERRUPTED
        statuses = [Status(s) for s in self.status]
        failed = [s for s in statuses if not s.success]
        if failed:
            return failed[0]
        return Status.OPTIMAL_INACCURATE if Status.OPTIMAL_INACCURATE in statuses else Status.OPTIMAL

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (without the strokes)."""
        return {
            "velocity": self.velocity.tolist(),
            "power": self.power.tolist(),
            "efficiency": self.efficiency.tolist(),
            "status": self.status,
            "velocity_per_power_bound": self.velocity_per_power,
            "limit_active_from_velocity": self.limit_velocity,
            "limit_active": self.limit_name,
            "max_velocity": self.max_velocity,
            "max_velocity_status": self.max_velocity_status,
            "harmonic_phase_only_power": self.harmonic_power.tolist(),
            "harmonic_phase_only_max_velocity": self.harmonic_max_velocity,
            "interrupted": self.interrupted,
            "seconds": self.seconds,
        }


def check_frontier(problem: Problem) -> OptimiseSettings:
    """The settings of a frontier problem, or a ProblemError naming what to change."""
    settings = problem.require_optimise()
    if problem.design is not None:
        raise ProblemError("design", "the frontier is drawn for a fixed geometry; drop [design] (or solve it first)")
    if settings.model != "leading":
        raise ProblemError("optimise.model", "the frontier uses the leading-order least-power solver; set 'leading'")
    if settings.phase_only:
        raise ProblemError("optimise.phase_only", "the frontier optimises Fourier strokes; set it to false")
    if settings.power is not None:
        raise ProblemError("optimise.power", "the frontier sweeps the power itself; drop optimise.power")
    check_well_posed(replace(settings, objective="velocity", target_velocity=None))
    return settings


def limit_velocity(swimmer: Swimmer, settings: OptimiseSettings) -> tuple[float, float, str]:
    """``(lambda_max, v*, limit)``: the eigen stroke scaled up meets ``limit`` at ``v = v*``.

    The eigen stroke has ``p = 1`` and ``v = lambda_max``; the largest feasible multiple ``s``
    (fine grid) gives ``v* = s^2 lambda_max``.
    """
    bound = velocity_per_power_bound(swimmer)
    k = settings.harmonics
    limits = Limits.for_swimmer(swimmer, settings.amplitude, settings.rate, None)
    fine = FINE_FACTOR * settings.collocation_points_for(k)
    stroke = bound.stroke.with_harmonics(k)
    s = feasible_scale(swimmer, stroke, limits, fine)
    name = "amplitude"
    if limits.rate is not None:
        s_amp = feasible_scale(swimmer, stroke, Limits(limits.amplitude, None, None, limits.lowest), fine)
        if s < s_amp * (1 - 1e-12):
            name = "rate"
    return bound.velocity_per_power, s**2 * bound.velocity_per_power, name


def harmonic_frontier(
    swimmer: Swimmer, settings: OptimiseSettings, velocities: np.ndarray, seed: int = 0
) -> tuple[np.ndarray, float]:
    """Least power of harmonic strokes ``s A_alpha cos(tau + phi_alpha)``, phases free, ``s <= s_max``.

    A point ``phi`` with ``(v, p)`` at ``s = 1`` reaches velocity ``V`` at power ``V p / v`` when
    ``s^2 = V / v <= s_max^2``; ``s_max`` keeps the rate limit (a harmonic's rate is its amplitude).
    The phases are a full grid for N <= 5 (65536, 256^2 or 64^3 points) and random samples beyond.
    Returns the power at each velocity (NaN where out of reach) and the largest velocity.
    """
    amp = np.asarray(settings.amplitude, float)
    s_max = 1.0 if settings.rate is None else min(1.0, float(np.min(np.asarray(settings.rate) / amp)))
    d = swimmer.n_arms - 1
    if d <= 3:
        res = {1: 65536, 2: 256, 3: 64}[d]
        axes = np.meshgrid(*[np.linspace(0, 2 * np.pi, res, endpoint=False)] * d, indexing="ij")
        diffs = np.stack(axes, -1).reshape(-1, d)
    else:
        diffs = np.random.default_rng(seed).uniform(0, 2 * np.pi, (PHASE_SAMPLES, d))
    phases = np.concatenate([np.cumsum(diffs[:, ::-1], axis=1)[:, ::-1], np.zeros((diffs.shape[0], 1))], axis=1)
    v, p = harmonic_coefficients(swimmer, phases, amp)
    v_reach = np.abs(v) * s_max**2
    ratio = p / np.maximum(np.abs(v), 1e-300)
    order = np.argsort(-v_reach)  # by reach, descending; suffix minimum of p / v over reach >= V
    best_ratio = np.minimum.accumulate(ratio[order])
    reach_sorted = v_reach[order]
    idx = np.searchsorted(-reach_sorted, -velocities, side="right") - 1  # last sample with reach >= V
    out = np.where(idx >= 0, velocities * best_ratio[np.clip(idx, 0, None)], np.nan)
    return out, float(v_reach.max())


def power_frontier(swimmer: Swimmer, settings: OptimiseSettings, points: int = 21) -> FrontierResult:
    """Least power ``p(v)`` on ``points`` velocities from 0 to the largest the limits allow.

    The largest velocity is the velocity optimum of the same settings (the standard solver).
    Each point warm-starts from the stroke of its neighbour below; the top point is the
    velocity optimum's own stroke (its power bounds the least power there from above).
    """
    from optstroke.optimise.dispatch import optimise

    if points < 3:
        raise ProblemError("--points", f"must be at least 3, got {points}")
    t0 = time.perf_counter()
    top: OptimisationResult | None = None
    zero = FourierStroke(np.zeros((swimmer.n_arms, settings.harmonics)), np.zeros((swimmer.n_arms, settings.harmonics)))
    rows: list[tuple[float, float, str, FourierStroke]] = [(0.0, 0.0, "optimal", zero)]
    with interrupt.stoppable():  # SIGINT/SIGTERM ends the curve where it is; each row is appended whole
        top = optimise(swimmer, replace(settings, objective="velocity", target_velocity=None))
        targets = np.linspace(0.0, top.value, points)
        reachable = (float(velocity_coefficient(swimmer, top.stroke)), to_vector(top.stroke))  # the same optimum
        previous: FourierStroke | None = None
        nlp: PowerNLP | None = None  # built by the first point that needs it, then shared by every point
        for target in targets[1:-1]:
            if interrupt.requested():
                break
            power_settings = replace(settings, objective="power", target_velocity=float(target))
            if nlp is None and power_settings.method == "ipopt":  # the interior point builds nothing to share
                nlp = PowerNLP(swimmer, power_settings, Limits.for_swimmer(swimmer, settings.amplitude, settings.rate))
            res = optimise_min_power(swimmer, power_settings, initial=previous, reachable=reachable, nlp=nlp)
            stroke = res.stroke
            rows.append(
                (
                    float(velocity_coefficient(swimmer, stroke)),
                    float(power_coefficient(swimmer, stroke)),
                    str(res.status),
                    stroke,
                )
            )
            if res.status.success:
                previous = stroke
    interrupted = interrupt.requested()
    if top is None:
        raise interrupt.Interrupted(
            "the frontier was stopped before its largest velocity was known; nothing was written"
        )
    with interrupt.deferred():  # the points are in: a signal now waits until the curve is assembled
        return _assembled(swimmer, settings, top, rows, t0, interrupted)


def _assembled(
    swimmer: Swimmer,
    settings: OptimiseSettings,
    top: OptimisationResult,
    rows: list[tuple[float, float, str, FourierStroke]],
    t0: float,
    interrupted: bool,
) -> FrontierResult:
    """The :class:`FrontierResult` of the least-power rows and the velocity optimum ``top``."""
    v_max = top.value
    lam, v_limit, name = limit_velocity(swimmer, settings)
    rows.append(
        (
            float(velocity_coefficient(swimmer, top.stroke)),
            float(power_coefficient(swimmer, top.stroke)),
            str(top.status),
            top.stroke,
        )
    )
    vs, ps = [r[0] for r in rows], [r[1] for r in rows]
    statuses, strokes = [r[2] for r in rows], [r[3] for r in rows]
    v_arr, p_arr = np.array(vs), np.array(ps)
    with np.errstate(divide="ignore", invalid="ignore"):
        e_arr = np.where(p_arr > 0, swimmer.rho * v_arr**2 / np.where(p_arr > 0, p_arr, 1.0), 0.0)
    harmonic, harmonic_max = harmonic_frontier(swimmer, settings, v_arr, settings.seed)
    return FrontierResult(
        v_arr,
        p_arr,
        e_arr,
        statuses,
        lam,
        v_limit,
        name,
        harmonic,
        harmonic_max,
        v_max,
        str(top.status),
        strokes,
        time.perf_counter() - t0,
        interrupted,
    )


def frontier_csv(result: FrontierResult) -> str:
    """CSV text ``v,p,e,status`` (plus the harmonic phase-only power at the same v)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["v", "p", "e", "status", "p_harmonic_phase_only"])
    for v, p, e, s, h in zip(
        result.velocity, result.power, result.efficiency, result.status, result.harmonic_power, strict=True
    ):
        writer.writerow([f"{v:.12g}", f"{p:.12g}", f"{e:.12g}", s, "" if math.isnan(h) else f"{h:.12g}"])
    return buf.getvalue()


def frontier_figure(swimmer: Swimmer, settings: OptimiseSettings, result: FrontierResult, path: Path) -> None:
    """``p`` against ``v`` and ``e`` against ``v``: the K-harmonic frontier, the eigen line, the harmonic curve."""
    from optstroke.io.plots.figures import pyplot

    plt = pyplot()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.3))
    v, p, e = result.velocity, result.power, result.efficiency
    k = settings.harmonics
    limits = f"amplitude {', '.join(f'{a:g}' for a in sorted(set(settings.amplitude)))}"
    if settings.rate is not None:
        limits += f", rate {', '.join(f'{r:.4g}' for r in sorted(set(settings.rate)))}"
    vv = np.linspace(0, result.max_velocity, 200)
    hp, _ = harmonic_frontier(swimmer, settings, vv, settings.seed)
    solved = np.array([Status(s).success for s in result.status])  # stopped or failed rows are no frontier points
    on = solved.copy()
    on[-1] = False
    top = "velocity optimum (v_max)"
    last = int(np.flatnonzero(on)[-1]) if on.any() else 0  # the top point joins the last solved one
    ax1.plot(v[on], p[on], "o-", ms=4, label=f"least power, K = {k}")
    if solved[-1]:
        ax1.plot(v[[last, -1]], p[[last, -1]], "--", color="C0")
        ax1.plot(v[-1:], p[-1:], "s", ms=6, color="C0", mfc="white", label=f"{top}: least p there <= its p")
    if not solved.all():
        bad = sorted({s for s, ok in zip(result.status, solved, strict=True) if not ok})
        label = f"{', '.join(bad)}: not on the frontier (p is only an upper bound)"
        ax1.plot(v[~solved], p[~solved], "x", ms=7, color="C3", ls="none", label=label)
    ax1.plot(vv, hp, "--", color="C1", label="harmonic, phases free (equal-amplitude scale)")
    ax1.plot(vv, vv / result.velocity_per_power, ":", color="k", label=r"$p = v/\lambda_{max}$ (no limit active)")
    middle = on.copy()
    middle[0] = False
    ax2.plot(v[middle], e[middle], "o-", ms=4, label=f"K = {k}")
    if solved[-1]:
        ax2.plot(v[[last, -1]], e[[last, -1]], "--", color="C0")  # drawn as in the power panel
        ax2.plot(v[-1:], e[-1:], "s", ms=6, color="C0", mfc="white", label=f"{top}: best e there >= its e")
    ax2.plot(vv[1:], swimmer.rho * vv[1:] ** 2 / hp[1:], "--", color="C1", label="harmonic, phases free")
    from matplotlib.ticker import MaxNLocator

    for ax in (ax1, ax2):
        ax.xaxis.set_major_locator(MaxNLocator(nbins=6, steps=[1, 2, 5, 10]))  # labels like 0.025 apart
        ax.axvline(result.limit_velocity, color="0.5", lw=0.8)
        ax.set_xlabel("velocity coefficient v  (V0 = eps^2 delta v)")
        ax.grid(alpha=0.3)
    ax1.text(
        result.limit_velocity,
        0.02 * max(p),
        f" {result.limit_name} limit\n active from v = {result.limit_velocity:.3g}",
        fontsize=7,
        va="bottom",
    )
    ax1.set_ylabel("power coefficient p  (mean power eps^2 p)")
    ax2.set_ylabel("efficiency coefficient e = rho v^2 / p")
    ax1.legend(fontsize=7, loc="upper left")
    ax2.legend(fontsize=7, loc="upper left")
    radii = (
        "equal spheres"
        if len(set(swimmer.radii)) == 1 and len(set(swimmer.arms)) == 1
        else (f"R = {', '.join(f'{r:g}' for r in swimmer.radii)}, L = {', '.join(f'{a:g}' for a in swimmer.arms)}")
    )
    fig.suptitle(
        f"N = {swimmer.n_spheres} ({radii}), leading order, least power for each v: K = {k}, {limits};"
        f" v up to {result.max_velocity:.4g}",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def frontier_problem(problem: Problem, points: int = 21) -> tuple[dict[str, Any], FrontierResult]:
    """Run the frontier of a problem and build its ``result.json`` dictionary."""
    settings = check_frontier(problem)
    result = power_frontier(problem.swimmer, settings, points)
    with interrupt.deferred():  # the curve is computed: a signal waits until the caller holds it
        return _frontier_data(problem, settings, result), result


def _frontier_data(problem: Problem, settings: OptimiseSettings, result: FrontierResult) -> dict[str, Any]:
    """The ``result.json`` dictionary of a frontier."""
    data = {
        "version": __version__,
        "problem": {"path": problem.source, "title": problem.title, "as_given": problem.raw},
        "swimmer": problem.swimmer.to_dict(),
        "settings": settings.to_dict(),
        "status": str(result.overall_status),
        "frontier": result.to_dict(),
        "seconds_total": result.seconds,
    }
    return data


def write_frontier(
    problem: Problem, data: dict[str, Any], result: FrontierResult, out: Path, force: bool, figure: bool = True
) -> None:
    """frontier.csv, frontier.png (unless ``figure`` is false) and result.json into ``out``, atomically."""
    settings = problem.require_optimise()
    with staged_output_dir(out, force) as stage:
        write_text_atomic(stage / "frontier.csv", frontier_csv(result))
        if figure:
            frontier_figure(problem.swimmer, settings, result, stage / "frontier.png")
        write_text_atomic(stage / "result.json", to_json(data))
