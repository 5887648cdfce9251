"""Fastest translation or rotation of a tree swimmer on a finite-amplitude model (Oseen or RPY), on SE(3).

The objective is ``w . mean twist / eps^2`` from the fourth-order Magnus integration of the body twist over one
period, with its exact gradient in reverse mode (:class:`optstroke.physics.tree.sensitivity.PeriodTwist`). The
sequential LP ascends it from the leading-order optimum under the same limits, with a line search that
interpolates the objective along each step.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from optstroke.errors import ContactError, ProblemError
from optstroke.optimise.core.limits import check_limits, continuous_scale
from optstroke.optimise.core.multistart import available_cores, run_starts, scaled_assess
from optstroke.optimise.core.result import FINE_FACTOR, OptimisationResult
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.core.status import Status
from optstroke.optimise.leading.fourier import random_start
from optstroke.optimise.leading.slp import SequentialLP
from optstroke.optimise.twist.objectives import objective_forms, objective_vector, optimise_twist
from optstroke.optimise.twist.reach import objective_weights
from optstroke.physics.forms import StrokeForms
from optstroke.physics.line.leading_order import from_vector, to_vector
from optstroke.physics.stroke import FourierStroke
from optstroke.physics.tree.balance import check_model
from optstroke.physics.tree.exact import check_tree_no_contact, tree_exact
from optstroke.physics.tree.geometry import TreeSwimmer
from optstroke.physics.tree.sensitivity import PeriodTwist

#: Magnus steps per period of the objective, ``max(STEPS, 32 K)`` (the reported value uses the evaluation's finer
#: integration).
STEPS = 128
#: Relative first-order gap at which an ascent that zigzags on a face of the polytope counts as converged: the
#: Frank-Wolfe ascent converges sublinearly there, and its step limit leaves a gain of this order at most.
GAP_TOLERANCE = 1e-6
#: The line search stops once its next ``t`` is this close (relative) to one evaluated: the objective is known to
#: rounding, so its maximiser only to about 1e-8 of its scale, and a step of 1e-6 changes the value by about 1e-12.
LINE_TOLERANCE = 1e-6


class TreeModelObjective:
    """``w . mean twist / eps^2`` of a tree on a finite-amplitude model, with its exact gradient and line search."""

    def __init__(
        self, tree: TreeSwimmer, weights: np.ndarray, model: str, harmonics: int, steps: int | None = None
    ) -> None:
        if tree.eps is None or tree.delta is None:
            raise ProblemError("swimmer.eps", f"model {model!r} needs swimmer.eps and swimmer.delta")
        self.tree, self.weights, self.model, self.harmonics = tree, np.asarray(weights, float), model, harmonics
        self.eps = float(tree.eps)
        self.period = PeriodTwist(tree, model, harmonics, steps or max(STEPS, 32 * harmonics))
        self.evaluations = 0  # objective values computed (the line searches' cost), for the records
        self._last: tuple[bytes, float] = (b"", 0.0)

    def value(self, x: np.ndarray) -> float:
        """The objective at ``x`` (twist-coefficient units); -inf where an arm length reaches 0."""
        x = np.asarray(x, float)
        key = x.tobytes()
        if key == self._last[0]:
            return self._last[1]
        t = self.period.mean_twists(x)
        value = float(self.weights @ t) / self.eps**2 if np.all(np.isfinite(t)) else -np.inf
        self.evaluations += 1
        self._last = (key, value)
        return value

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """The exact gradient (reverse mode through the Magnus product and the force balance)."""
        try:
            _, g = self.period.gradient(np.asarray(x, float), self.weights[None, :])
        except ValueError:  # an arm length reaches 0: no direction is known
            return np.full(self.period.size, np.nan)
        return g[0] / self.eps**2

    def line_search(self, x: np.ndarray, d: np.ndarray, gap: float) -> float:
        """The ``t`` in [0, 1] that maximises the objective along ``x + t d``, from ``f(x)`` and the slope ``gap``.

        Interpolates ``f(x + t d)`` by the cubic through ``f(0)``, ``f'(0) = gap`` and the two latest finite values
        (a quadratic after the first, at ``t = 1``), or, once a trial gained nothing, by the parabola through the
        three best points, and evaluates it at the interpolant's maximum; stops when that lies within
        :data:`LINE_TOLERANCE` of a ``t`` evaluated. A value of -inf (an arm length at 0) halves the step. Returns
        the best ``t`` evaluated (0 when none gains).
        """
        f0 = self.value(x)
        ts, fs = [0.0, 1.0], [f0, self.value(x + d)]
        bracketed = False
        for _ in range(12):
            finite = [i for i in range(1, len(ts)) if np.isfinite(fs[i])]
            if not finite:
                t_new = 0.5 * min(ts[1:])
            elif bracketed:  # the maximum lies between the best point's evaluated neighbours
                best3 = sorted(range(len(ts)), key=lambda i: fs[i])[-3:]
                top = ts[best3[-1]]
                low = max([t for t in ts if t < top], default=0.0)
                high = min([t for t in ts if t > top], default=1.0)
                t_new = parabola_maximum([ts[i] for i in best3], [fs[i] for i in best3], low, high)
            else:
                last = finite[-2:]
                t_new = cubic_maximum(f0, gap, [ts[i] for i in last], [fs[i] for i in last])
            if min(abs(t_new - t) for t in ts) <= LINE_TOLERANCE * t_new:
                break
            best_so_far = max(fs)
            ts.append(t_new)
            fs.append(self.value(x + t_new * d))
            bracketed = bracketed or (np.isfinite(best_so_far) and fs[-1] <= best_so_far and len(ts) >= 3)
        best = int(np.argmax(fs))
        return ts[best] if fs[best] > f0 else 0.0


def parabola_maximum(ts: list[float], fs: list[float], low: float, high: float) -> float:
    """The vertex of the parabola through three points, kept within [low, high] (their best point if not concave)."""
    (t1, t2, t3), (f1, f2, f3) = ts, fs
    num = (t2 - t1) ** 2 * (f2 - f3) - (t2 - t3) ** 2 * (f2 - f1)
    den = (t2 - t1) * (f2 - f3) - (t2 - t3) * (f2 - f1)
    best = ts[int(np.argmax(fs))]
    if den == 0.0:
        return best
    t = t2 - 0.5 * num / den
    curvature = (f1 - f2) / (t1 - t2) - (f2 - f3) / (t2 - t3)  # sign of f'' times (t1 - t3)
    return float(np.clip(t, low, high)) if curvature * (t1 - t3) < 0 else best


def cubic_maximum(f0: float, slope: float, ts: list[float], fs: list[float]) -> float:
    """The maximum in (0, 1] of the cubic through ``f(0) = f0``, ``f'(0) = slope > 0`` and two points ``(t, f)``.

    With one point, the quadratic through it. 1 when the interpolant still rises at 1.
    """
    r = [f - f0 - slope * t for t, f in zip(ts, fs, strict=True)]  # f = f0 + slope t + a t^2 + b t^3
    if len(ts) == 1:
        a, b = r[0] / ts[0] ** 2, 0.0
    else:
        (t1, t2), (r1, r2) = ts, r
        det = t1**2 * t2**3 - t2**2 * t1**3
        a, b = (r1 * t2**3 - r2 * t1**3) / det, (t1**2 * r2 - t2**2 * r1) / det
    if abs(b) <= 1e-12 * abs(a):  # f' = slope + 2 a t + 3 b t^2 vanishes at a maximum (f'' = 2 a + 6 b t < 0)
        roots = [-slope / (2 * a)] if a < 0 else []
    else:
        disc = a * a - 3 * b * slope
        roots = [] if disc < 0 else [(-a + sign * np.sqrt(disc)) / (3 * b) for sign in (1.0, -1.0)]
    inside = [float(t) for t in roots if 0.0 < t < 1.0 and 2 * a + 6 * b * t < 0]
    return min(inside) if inside else 1.0


def first_order_gap(slp: SequentialLP, objective: TreeModelObjective, x: np.ndarray) -> float:
    """Relative Frank-Wolfe gap ``g^T (y - x) / |f|`` at ``x``: the first-order gain left within the limits."""
    g = objective.gradient(x)
    slp.load()
    y = slp.linear_maximiser(g)
    if y is None:
        return float("inf")
    return max(0.0, float(g @ (y - x))) / max(abs(objective.value(x)), 1e-300)


def optimise_tree_exact(
    tree: TreeSwimmer,
    forms: StrokeForms,
    settings: OptimiseSettings,
    initial: FourierStroke | None = None,
    workers: int | None = None,
) -> OptimisationResult:
    """Fastest translation or rotation on ``settings.model`` (``oseen`` or ``rpy``), from the leading-order optimum.

    ``forms`` are the tree's leading-order forms at its delta on that model. Refuses other objectives and a swimmer
    without eps and delta.
    """
    if settings.objective not in ("translation", "rotation"):
        raise ProblemError(
            "optimise.objective",
            f"{settings.objective!r} of a tree swimmer is available at leading order only; set model = 'leading'"
            " (translation and rotation also run on oseen and rpy)",
        )
    check_model(tree, settings.model)
    leading = optimise_twist(forms, replace(settings, model="leading"), initial=initial, workers=workers)
    limits, k = leading.limits, settings.harmonics
    single = objective_forms(forms, settings)
    objective = TreeModelObjective(
        tree, objective_weights(settings.objective, objective_vector(settings)), settings.model, k
    )
    points = settings.collocation_points_for(k)
    t0 = time.perf_counter()
    slp = SequentialLP(single, limits, k, points, min(settings.max_iter, 20), None, objective)
    build = time.perf_counter() - t0
    rng = np.random.default_rng(settings.seed + 1)
    x_leading = to_vector(leading.stroke)
    starts: list[tuple[str, np.ndarray]] = [("leading-order optimum", x_leading)]
    starts += [("random", random_start(single, limits, k, points, rng)) for _ in range(max(0, settings.starts - 1))]
    assess = scaled_assess(single, limits, points, objective.value)
    workers = available_cores() if workers is None else max(1, workers)
    run = run_starts(starts, slp.solve, assess, k, agree=settings.agree, workers=workers)
    best_x, best_value = x_leading, objective.value(x_leading)
    if run.best_x is not None and run.best_value > best_value:
        best_x, best_value = run.best_x, run.best_value
    stroke = from_vector(best_x, tree.n_arms)
    scale = continuous_scale(stroke, limits)
    if scale < 1.0:
        stroke = stroke.scaled(scale)
    status = run.status if run.best_x is not None else Status.NOT_CONVERGED
    gap = first_order_gap(slp, objective, best_x)
    if status == Status.NOT_CONVERGED and gap <= GAP_TOLERANCE:
        status = Status.OPTIMAL  # a face's sublinear ascent, within GAP_TOLERANCE of its first-order optimum
    check: dict[str, Any] = {
        **check_limits(single, stroke, limits, FINE_FACTOR * points).to_dict(),
        "collocation_points": points,
    }
    try:
        check["smallest_sphere_gap"] = check_tree_no_contact(tree, stroke)
    except ContactError as exc:  # spheres on different arms touch: no stroke is reported
        check["smallest_sphere_gap"] = 0.0
        check["largest_violation"] = max(float(check["largest_violation"]), 1.0)
        check["contact"] = str(exc)
    exact = tree_exact(tree, stroke, settings.model)  # the finer integration, with its error estimate
    value = float(objective.weights @ exact.mean_twist) / objective.eps**2
    result = OptimisationResult(
        settings.objective,
        value,
        status,
        stroke,
        limits,
        run.records,
        [{"harmonics": k, "value": value, "status": str(status)}],
        check,
        run.seconds,
        build,
        run.iterations,
        method="slp",
    )
    same = stroke.cos.shape == leading.stroke.cos.shape and np.array_equal(to_vector(stroke), x_leading)
    on_model = exact if same else tree_exact(tree, leading.stroke, settings.model)
    leading_on_model = float(objective.weights @ on_model.mean_twist)
    result.extra["objective_label"] = single.label
    result.extra["leading_order"] = {
        "value": leading.value,
        "value_on_model": leading_on_model / objective.eps**2,
        "gain_on_model": value / (leading_on_model / objective.eps**2) - 1 if leading_on_model else None,
        "seconds": leading.seconds,
    }
    result.extra["first_order_gap"] = gap
    result.extra["integration_error"] = exact.integration_error / objective.eps**2
    result.extra["gradient"] = (
        f"exact (reverse mode through the Magnus product and the force balance), Magnus with"
        f" {objective.period.steps} steps"
    )
    return result
