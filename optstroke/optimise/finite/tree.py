"""Fastest translation or rotation of a tree swimmer on a finite-amplitude model (Oseen or RPY), on SE(3).

The objective is ``w . mean twist / eps^2`` from the fourth-order Magnus integration of the body twist over one
period (:mod:`optstroke.physics.tree.motion`); its gradient is by central differences, all perturbed strokes
integrated in one batch. The sequential LP ascends it from the leading-order optimum under the same limits.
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
from optstroke.physics.tree.balance import body_twist, check_model
from optstroke.physics.tree.exact import check_tree_no_contact, tree_exact
from optstroke.physics.tree.geometry import TreeSwimmer
from optstroke.physics.tree.motion import GAUSS_NODES, bracket, mean_twist_of, se3_exp

#: Largest spheres and harmonics of the finite-amplitude tree optimiser (issue 18: N <= 6, K <= 5).
MAX_SPHERES, MAX_HARMONICS = 6, 5
#: Magnus steps per period of the objective (the reported value uses the evaluation's finer integration).
STEPS = 128
#: Relative step of the central differences.
FD_STEP = 1e-5
#: Relative first-order gap at which an ascent on finite-difference gradients counts as converged.
GAP_TOLERANCE = 1e-6


def _batched_product(g: np.ndarray) -> np.ndarray:
    """Ordered products over the first axis of (N, B, 4, 4)."""
    while g.shape[0] > 1:
        if g.shape[0] % 2:
            g = np.concatenate([g, np.broadcast_to(np.eye(4), (1, *g.shape[1:]))], axis=0)
        g = g[0::2] @ g[1::2]
    return g[0]


class TreeModelObjective:
    """``w . mean twist / eps^2`` of a tree on a finite-amplitude model, with its central-difference gradient."""

    def __init__(self, tree: TreeSwimmer, weights: np.ndarray, model: str, harmonics: int, steps: int = STEPS) -> None:
        if tree.eps is None or tree.delta is None:
            raise ProblemError("swimmer.eps", f"model {model!r} needs swimmer.eps and swimmer.delta")
        self.tree, self.weights, self.model, self.harmonics = tree, np.asarray(weights, float), model, harmonics
        self.eps = float(tree.eps)
        h = 2.0 * np.pi / steps
        self.h, self.steps = h, steps
        times = (h * np.arange(steps)[:, None] + h * GAUSS_NODES[None, :]).ravel()
        k = np.arange(1, harmonics + 1)
        phase = np.outer(times, k)
        self.cos, self.sin, self.k = np.cos(phase), np.sin(phase), k  # (M, K)

    def mean_twists(self, xs: np.ndarray) -> np.ndarray:
        """Mean twists (B, 6) of the coefficient vectors ``xs`` (B, n)."""
        m, kk = self.tree.n_arms, self.harmonics
        c = xs.reshape(-1, m, 2 * kk)
        a, b = c[..., :kk], c[..., kk:]
        lt = np.einsum("bak,tk->bta", a, self.cos) + np.einsum("bak,tk->bta", b, self.sin)
        dlt = np.einsum("bak,tk->bta", b * self.k, self.cos) - np.einsum("bak,tk->bta", a * self.k, self.sin)
        lengths = self.tree.arm_array + self.eps * lt
        if np.any(lengths <= 0):
            return np.full((c.shape[0], 6), np.nan)
        twist, _ = body_twist(self.tree, lengths, self.eps * dlt, self.model)  # (B, 2 steps, 6)
        xi = twist.reshape(c.shape[0], self.steps, 2, 6)
        x1, x2 = xi[:, :, 0], xi[:, :, 1]
        omega = 0.5 * self.h * (x1 + x2) + (np.sqrt(3.0) / 12.0) * self.h**2 * bracket(x1, x2)
        g = _batched_product(np.swapaxes(se3_exp(omega), 0, 1))  # (B, 4, 4)
        return np.stack([mean_twist_of(gi) for gi in g])

    def value(self, x: np.ndarray) -> float:
        """The objective at ``x`` (twist-coefficient units); -inf where an arm length reaches 0."""
        t = self.mean_twists(np.asarray(x, float)[None, :])[0]
        return float(self.weights @ t) / self.eps**2 if np.all(np.isfinite(t)) else -np.inf

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """Central differences, every perturbed stroke in one batch."""
        x = np.asarray(x, float)
        n = x.size
        h = FD_STEP * max(1.0, float(np.max(np.abs(x))))
        xs = np.concatenate([x + h * np.eye(n), x - h * np.eye(n)])
        t = self.mean_twists(xs) @ self.weights / self.eps**2
        return (t[:n] - t[n:]) / (2.0 * h)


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

    ``forms`` are the tree's leading-order forms at its delta on that model. Refuses other objectives, more than
    :data:`MAX_SPHERES` spheres or :data:`MAX_HARMONICS` harmonics, and a swimmer without eps and delta.
    """
    if settings.objective not in ("translation", "rotation"):
        raise ProblemError(
            "optimise.objective",
            f"{settings.objective!r} of a tree swimmer is available at leading order only; set model = 'leading'"
            " (translation and rotation also run on oseen and rpy)",
        )
    if tree.n_spheres > MAX_SPHERES or settings.harmonics > MAX_HARMONICS:
        raise ProblemError(
            "optimise.model",
            f"finite-amplitude tree optimisation covers N <= {MAX_SPHERES} spheres and K <= {MAX_HARMONICS}; use"
            " model = 'leading'",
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
        status = Status.OPTIMAL  # converged to the accuracy of the finite-difference gradient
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
    leading_on_model = float(objective.weights @ tree_exact(tree, leading.stroke, settings.model).mean_twist)
    result.extra["objective_label"] = single.label
    result.extra["leading_order"] = {
        "value": leading.value,
        "value_on_model": leading_on_model / objective.eps**2,
        "gain_on_model": value / (leading_on_model / objective.eps**2) - 1 if leading_on_model else None,
        "seconds": leading.seconds,
    }
    result.extra["first_order_gap"] = gap
    result.extra["integration_error"] = exact.integration_error / objective.eps**2
    result.extra["gradient"] = f"central differences (relative step {FD_STEP:g}), Magnus with {STEPS} steps"
    return result
