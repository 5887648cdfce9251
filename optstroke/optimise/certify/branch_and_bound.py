"""Certified global upper bounds on the leading-order velocity and efficiency (``solve --certify``).

Branch-and-bound over linear relaxations (RLT products of the per-arm collocation limits, HiGHS),
with every node bound recomputed from the LP duals in numpy so that no solver tolerance can make
it false. It uses the bilinear structure of physics notes, "Structure that makes optimisation
easy": ``v = sum_{alpha<beta} x_alpha^T C_ab x_beta``. The argument is in docs/certificates.md.
"""

from __future__ import annotations

import heapq
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from optstroke import interrupt
from optstroke.optimise.certify.relaxation import Relaxation, arm_rows, branching_scores
from optstroke.optimise.certify.verified_lp import LPSolver, efficiency_from_lines, global_box, verified_max
from optstroke.optimise.core import objectives
from optstroke.optimise.core.limits import Limits
from optstroke.optimise.core.objectives import Shape
from optstroke.optimise.core.settings import OptimiseSettings, check_certifiable
from optstroke.optimise.leading.eigen import velocity_per_power_bound
from optstroke.physics.line.leading_order import power_form
from optstroke.physics.line.swimmer import Swimmer

METHOD = (
    "branch-and-bound on the coefficients of every arm but the last; node bounds from the RLT linear"
    " relaxation (products of one arm's box with the other arm's collocation limits), solved by HiGHS"
    " and re-derived from its duals in numpy (weak duality, so valid for any multipliers)"
)
DATA_MARGIN = 1e-9  # relative margin on the final bound for the rounding of the limit rows themselves
#: The bounds a certificate may hold before its search, and what each is.
HELD_BOUNDS = {
    "supremum": "the three-sphere supremum over every K in closed form (physics/line/three_sphere_limits.py)",
    "eigen": "the eigen bound under the power budget P: v <= lambda_max P, e = rho v^2 / p <= rho lambda_max^2 P",
}


@dataclass(frozen=True)
class CertifyProgress:
    """Where a certificate is: nodes solved, the upper bound and gap so far, seconds spent of the budget."""

    nodes: int
    upper_bound: float
    gap: float
    target_gap: float
    seconds: float
    budget_seconds: float
    done: bool = False

    def line(self) -> str:
        """``certify: 12 nodes, bound 0.2051 (gap 0.42 %, target 1 %), 3.1 of 60 s``."""
        gap = "inf" if not np.isfinite(self.gap) else f"{100 * self.gap:.3g}"
        return (
            f"certify: {self.nodes} nodes, bound {self.upper_bound:.6g} (gap {gap} %, target"
            f" {100 * self.target_gap:.3g} %), {self.seconds:.1f} of {self.budget_seconds:g} s"
        )


_observer: ContextVar[Callable[[CertifyProgress], None] | None] = ContextVar("certify_observer", default=None)


@contextmanager
def observe_certificates(callback: Callable[[CertifyProgress], None]) -> Iterator[None]:
    """Call ``callback`` with a :class:`CertifyProgress` as every certificate in the block goes (and when it ends)."""
    token = _observer.set(callback)
    try:
        yield
    finally:
        _observer.reset(token)


def held_eigen_bound(swimmer: Swimmer, settings: OptimiseSettings) -> float | None:
    """The eigen bound of the objective under a power budget ``P`` (None without one): ``v <= lambda_max p``, so
    ``v <= lambda_max P`` and ``e = rho v^2 / p <= rho lambda_max^2 p <= rho lambda_max^2 P``."""
    if settings.power is None:
        return None
    ratio = velocity_per_power_bound(swimmer).velocity_per_power * (1.0 + 1e-12)
    if objectives.named(settings.objective).shape is Shape.RATIO:
        return float(swimmer.rho * ratio**2 * settings.power)
    return float(ratio * settings.power)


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
    closed_by
        The bound that :attr:`upper_bound` is: ``branch_and_bound``, or a bound held before the search
        (:data:`HELD_BOUNDS`: ``supremum``, ``eigen``) when it is the smaller.
    held
        The bounds held before the search, by name.
    budget_seconds
        ``certify_seconds``: the search stops at it, within one LP (HiGHS stops an LP at it too).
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
    closed_by: str = "branch_and_bound"
    held: dict[str, float] = field(default_factory=dict)
    budget_seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """The ``certificate`` block of result.json."""
        bounds = (
            f"the {self.objective} of every stroke with K = {self.harmonics} harmonics that meets the limits on"
            f" the {self.collocation_points} collocation points, hence of every stroke meeting them at all times"
        )
        if self.closed_by in HELD_BOUNDS:
            bounds = f"the {self.objective} of every stroke meeting the limits at all times"
            bounds += f": {HELD_BOUNDS[self.closed_by]}"
        return {
            "upper_bound": self.upper_bound,
            "lower_bound": self.lower_bound,
            "gap": self.gap,
            "target_gap": self.target_gap,
            "target_reached": self.target_reached,
            "method": self.method if self.closed_by == "branch_and_bound" else HELD_BOUNDS[self.closed_by],
            "objective": self.objective,
            "bounds": bounds,
            "closed_by": self.closed_by,
            "held_bounds": self.held,
            "budget_seconds": self.budget_seconds,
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


def certify(
    swimmer: Swimmer,
    settings: OptimiseSettings,
    lower_bound: float,
    incumbent: float | None = None,
    relaxation_points: int | None = None,
    shrink: float = 0.0,
    bounds: dict[str, float | None] | None = None,
    clock: Callable[[], float] = time.perf_counter,
) -> Certificate:
    """Branch-and-bound for a global upper bound on the leading-order problem of ``settings``.

    The whole run keeps ``settings.certify_seconds``: no LP runs past it. It stops at once when a bound it holds
    (``bounds``, e.g. the N = 3 supremum over every K, and the eigen bound under a power budget,
    :func:`held_eigen_bound`) meets ``settings.certify_gap``, before any LP, and the certificate says which bound
    closed it; otherwise the smaller of the search's bound and the held ones is reported.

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
    bounds
        Upper bounds on the objective of every stroke meeting the limits at all times, known before the search,
        by name (a key of :data:`HELD_BOUNDS`; None or infinite: not held).
    clock
        Seconds, for the budget (tests inject one).
    """
    check_certifiable(settings)
    t0 = clock()
    deadline = t0 + settings.certify_seconds
    k = settings.harmonics
    points = settings.collocation_points_for(k)
    coarse = relaxation_points or min(points, 24)
    target = settings.certify_gap
    given = {**(bounds or {}), "eigen": held_eigen_bound(swimmer, settings)}
    held = {n: float(v) * (1.0 + DATA_MARGIN) for n, v in given.items() if v is not None and np.isfinite(float(v))}
    unknown = set(held) - set(HELD_BOUNDS)
    if unknown:
        raise ValueError(f"unknown held bounds {sorted(unknown)}; known: {', '.join(HELD_BOUNDS)}")
    first = min(held, key=held.__getitem__) if held else None

    def gap_of(upper: float) -> float:
        return (upper - lower_bound) / lower_bound if lower_bound > 0 else np.inf

    def report(nodes: int, upper: float, done: bool = False) -> None:
        notify = _observer.get()
        if notify is not None:
            seconds = clock() - t0
            notify(CertifyProgress(nodes, upper, gap_of(upper), target, seconds, settings.certify_seconds, done))

    if first is not None and gap_of(held[first]) <= target:  # a bound held already closes the gap: no search
        report(0, held[first], done=True)
        return Certificate(
            settings.objective, held[first], float(lower_bound), gap_of(held[first]), target, True, 0, clock() - t0,
            0, "gap", k, points, coarse, float(incumbent if incumbent is not None else lower_bound),
            [(0, held[first], clock() - t0)], closed_by=first, held=held, budget_seconds=settings.certify_seconds,
        )  # fmt: skip
    limits = Limits.for_swimmer(swimmer, settings.amplitude, settings.rate, settings.power)
    if shrink:
        limits = Limits(
            limits.amplitude * (1.0 - shrink),
            None if limits.rate is None else limits.rate * (1.0 - shrink),
            limits.power,
            None if limits.lowest is None else limits.lowest * (1.0 - shrink),
        )
    efficiency = objectives.named(settings.objective).shape is Shape.RATIO  # else the velocity, v itself
    with_power = efficiency or limits.power is not None
    relax = Relaxation(swimmer, limits, k, points, coarse, with_power)
    solver = LPSolver()
    solver.deadline, solver.clock = deadline, clock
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
    rho = swimmer.rho
    ceiling = held[first] if first is not None else np.inf  # the search's bound is reported only below it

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
            if clock() >= deadline:
                break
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
    history = [(nodes, min(max(root.bound, best), ceiling), clock() - t0)]
    report(nodes, history[-1][1])
    stopped = "gap"
    branched = np.zeros((relax.na, relax.n), bool)
    branched[: max(1, relax.na - 1)] = True
    with interrupt.stoppable():
        while heap:
            top = min(-heap[0][0], ceiling)
            if top <= best or top <= lower_bound * (1.0 + target):
                stopped = "gap"
                break
            if clock() >= deadline:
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
            history.append((nodes, min(max(-heap[0][0], best) if heap else best, ceiling), clock() - t0))
            report(nodes, history[-1][1])
    # the collocation and symmetry rows are floating-point data: a relative 1e-9 covers their rounding
    upper = (max(best, -heap[0][0]) if heap else best) * (1.0 + DATA_MARGIN)
    closed_by = "branch_and_bound"
    if first is not None and held[first] < upper:
        upper, closed_by = held[first], first
    gap = gap_of(upper)
    report(nodes, upper, done=True)
    return Certificate(
        settings.objective,
        float(upper),
        float(lower_bound),
        float(gap),
        target,
        bool(gap <= target),
        nodes,
        clock() - t0,
        len(heap),
        stopped,
        k,
        points,
        coarse,
        float(best),
        history,
        closed_by=closed_by,
        held=held,
        budget_seconds=settings.certify_seconds,
    )


__all__ = [
    "HELD_BOUNDS",
    "Certificate",
    "CertifyProgress",
    "arm_rows",
    "certify",
    "efficiency_from_lines",
    "held_eigen_bound",
    "observe_certificates",
    "verified_max",
]
