"""Geometry co-design: the radii and mean arm lengths optimised together with the stroke.

One IPOPT problem over the stroke coefficients and the free radii ``R_i`` and arms ``L_alpha``
(physics notes, "Geometry co-design"): the triplet weights of eq. (G), the constraint matrix
``C^-1`` of eq. (tilde-xC) and the drag-weighted power are written symbolically in CasADi, at
leading order or on a finite-amplitude model, with multistart over the geometry and a start
from the homogeneous swimmer's optimum (continuation).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from optstroke.errors import ProblemError
from optstroke.optimise.core import objectives
from optstroke.optimise.core.limits import Limits, check_limits, feasible_scale
from optstroke.optimise.core.multistart import run_starts
from optstroke.optimise.core.result import FINE_FACTOR, OptimisationResult, StartRecord, orient_forward
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.core.status import Status
from optstroke.optimise.design.nlp import CONTACT_MARGIN, DesignNLP, leading_order_symbolic, oscillation_map_symbolic
from optstroke.optimise.design.settings import SIZE_MEANING, DesignSettings, check_design
from optstroke.optimise.finite.force_balance import model_sample_function
from optstroke.optimise.finite.validity import valid_scale, validity_record
from optstroke.physics.line.exact import model_validity
from optstroke.physics.line.leading_order import from_vector, to_vector
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke, sample_times

#: A geometry variable within this relative distance of a bound counts as on the bound.
ACTIVE_TOLERANCE = 1e-6
#: Relative tilt of the homogeneous start geometry that breaks its mirror symmetry.
SYMMETRY_TILT = 1e-2


def project_geometry(
    values: np.ndarray, low: np.ndarray, high: np.ndarray, free: np.ndarray, target: float | None, power: int
) -> np.ndarray:
    """Clip to the bounds, then scale the free entries so that ``sum values^power = target`` (bisection)."""
    out = np.clip(values, low, high)
    if target is None or not free.any():
        return out

    def excess(s: float) -> float:
        trial = out.copy()
        trial[free] = np.clip(out[free] * s, low[free], high[free])
        return float(np.sum(trial**power) - target)

    lo_s, hi_s = 1e-6, 1e6
    for _ in range(200):
        mid = math.sqrt(lo_s * hi_s)
        if excess(mid) > 0:
            hi_s = mid
        else:
            lo_s = mid
    out[free] = np.clip(out[free] * math.sqrt(lo_s * hi_s), low[free], high[free])
    return out


def objective_value(swimmer: Swimmer, stroke: FourierStroke, settings: OptimiseSettings, samples: int = 1024) -> float:
    """The objective of ``settings``: ``v`` or ``e`` at leading order, else the model's coefficient."""
    if settings.model == "leading":
        return float(objectives.named(settings.objective).coefficient(swimmer, stroke))
    from optstroke.optimise.finite.line import model_coefficient

    return model_coefficient(swimmer, stroke, settings.model, settings.objective, samples)


@dataclass
class DesignResult:
    """The co-designed swimmer, its stroke, the homogeneous swimmer's optimum and the gain.

    Attributes
    ----------
    swimmer
        The optimal swimmer (radii and arms from the joint optimum, eps and delta as given).
    result
        The optimum at that geometry, in the form every optimiser returns.
    homogeneous
        The optimum of the homogeneous swimmer (all ``R_i = L_alpha = 1``) with the same limits.
    gain
        ``result.value / homogeneous.value``.
    active_bounds
        Geometry bounds and stroke limits that hold with equality at the optimum.
    fixed_geometry
        The standard optimiser re-run at the optimal geometry: its value and status, a check
        that the joint optimum's stroke is optimal for its geometry.
    """

    design: DesignSettings
    given: Swimmer
    swimmer: Swimmer
    result: OptimisationResult
    homogeneous: OptimisationResult
    gain: float
    active_bounds: list[str]
    fixed_geometry: dict[str, Any]
    seconds: float
    leading_order: dict[str, Any] | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The ``design`` block of result.json."""
        d = self.design
        meaning = SIZE_MEANING[d.size] if d.free_radii.any() else "radii fixed as given in swimmer.radii"
        out: dict[str, Any] = {
            "radii": list(self.swimmer.radii),
            "arms": list(self.swimmer.arms),
            "size": d.size,
            "size_meaning": meaning,
            "total_length": d.total_length,
            "active_bounds": self.active_bounds,
            "value": self.result.value,
            "homogeneous": {
                "radii": [1.0] * self.swimmer.n_spheres,
                "arms": [1.0] * self.swimmer.n_arms,
                "value": self.homogeneous.value,
                "status": str(self.homogeneous.status),
            },
            "gain": self.gain,
            "gain_meaning": "value / homogeneous value, the same limits and model",
            "fixed_geometry_check": self.fixed_geometry,
            "given_swimmer": self.given.to_dict(),
            "settings": d.to_dict(),
            "seconds": self.seconds,
        }
        if self.leading_order is not None:
            out["leading_order_design"] = self.leading_order
        return out


def _geometry_starts(
    swimmer: Swimmer, design: DesignSettings, rng: np.random.Generator
) -> list[tuple[str, np.ndarray]]:
    """Homogeneous geometry, the given one, then random geometries, each projected onto the normalisations."""
    n, na = swimmer.n_spheres, swimmer.n_arms
    lo, hi = design.bounds()
    free = np.concatenate([design.free_radii, design.free_arms])
    r_target = float(n) if design.size_constrained else None
    l_target = float(na) if design.length_constrained else None
    power = 3 if design.size == "volume" else 1

    def project(g: np.ndarray) -> np.ndarray:
        r = project_geometry(g[:n], lo[:n], hi[:n], free[:n], r_target, power)
        arms = project_geometry(g[n:], lo[n:], hi[n:], free[n:], l_target, 1)
        return np.concatenate([r, arms])

    given = np.concatenate([swimmer.radius_array, swimmer.arm_array])
    fixed = ~free
    base = np.ones(n + na)
    # the homogeneous geometry is a stationary point by symmetry (e.g. N = 3: sum of 1/L^2 is least at
    # equal arms): a small deterministic tilt lets IPOPT leave it
    tilt = 1.0 + SYMMETRY_TILT * np.linspace(-1.0, 1.0, n + na)
    base = np.where(fixed, given, base * tilt)
    starts = [("homogeneous geometry (tilted 1 %)", project(base))]
    if not np.allclose(given, 1.0):  # a given geometry that is not the homogeneous one
        starts.append(("given geometry", project(given)))
    high_eff = np.where(np.isfinite(hi), hi, np.maximum(3 * lo, 2.0))
    while len(starts) < design.starts:
        g = np.where(free, rng.uniform(lo, high_eff), given)
        starts.append(("random geometry", project(g)))
    return starts[: max(design.starts, 1)]


def active_bounds(
    swimmer: Swimmer, stroke: FourierStroke, limits: Limits, design: DesignSettings, points: int
) -> list[str]:
    """Names of the geometry bounds and stroke limits that are active (within a small tolerance)."""
    out: list[str] = []
    groups = (("radii", swimmer.radius_array, design.radii), ("arms", swimmer.arm_array, design.arms))
    for name, values, bounds in groups:
        for i, (value, (lo, hi)) in enumerate(zip(values, bounds, strict=True)):
            if lo == hi:
                continue
            if value - lo <= ACTIVE_TOLERANCE * max(1.0, abs(lo)):
                out.append(f"{name}[{i}] >= {lo:g}")
            elif math.isfinite(hi) and hi - value <= ACTIVE_TOLERANCE * max(1.0, abs(hi)):
                out.append(f"{name}[{i}] <= {hi:g}")
    check = check_limits(swimmer, stroke, limits, points)
    lt, dlt = stroke.evaluate(sample_times(points))
    for alpha in range(swimmer.n_arms):
        if np.max(np.abs(lt[alpha])) >= (1 - 1e-4) * limits.amplitude[alpha]:
            out.append(f"amplitude arm {alpha}")
        if limits.rate is not None and np.max(np.abs(dlt[alpha])) >= (1 - 1e-4) * limits.rate[alpha]:
            out.append(f"rate arm {alpha}")
        if limits.lowest is not None and np.min(lt[alpha]) <= limits.lowest[alpha] + 1e-4:
            out.append(f"no-contact arm {alpha}")
    if check.power_ratio is not None and check.power_ratio >= 1 - 1e-4:
        out.append("power")
    return out


def co_design(
    swimmer: Swimmer,
    settings: OptimiseSettings,
    design: DesignSettings,
    initial: FourierStroke | None,
    solve: Callable[[Swimmer, OptimiseSettings], OptimisationResult],
) -> DesignResult:
    """Best geometry and stroke together (IPOPT on the joint NLP, multistart over the geometry).

    Steps: the homogeneous swimmer's optimum (the standard optimiser); on a finite-amplitude
    model also the leading-order co-design; the joint NLP from the homogeneous stroke on each
    start geometry (and from the leading-order design); every point is scored after scaling
    its stroke into the limits on the fine grid; finally the standard optimiser is re-run at
    the best geometry as a check (its stroke is taken if it is better). ``initial`` (e.g. the
    ``[stroke]`` of the problem) is an extra start on the given geometry. ``solve`` is the standard optimiser of a
    fixed swimmer (:func:`optstroke.optimise.dispatch.optimise`, which runs this co-design for a ``[design]``;
    :func:`optstroke.optimise.dispatch.optimise_design` is the entry point).
    """
    settings = settings.for_arms(swimmer.n_arms)
    check_design(swimmer, settings, design)
    t_start = time.perf_counter()
    n, na, k = swimmer.n_spheres, swimmer.n_arms, settings.harmonics
    homogeneous_swimmer = Swimmer.equal(n, swimmer.eps, swimmer.delta)
    homogeneous = solve(homogeneous_swimmer, settings)
    lead: DesignResult | None = None
    if settings.model != "leading":
        lead = co_design(swimmer, replace(settings, model="leading"), design, None, solve)
    nlp = DesignNLP(swimmer, settings, design)
    fine = FINE_FACTOR * nlp.points
    rng = np.random.default_rng(settings.seed)
    x_base = to_vector(homogeneous.stroke)

    def limits_of(sw: Swimmer) -> Limits:
        return Limits.for_swimmer(sw, settings.amplitude, settings.rate, settings.power)

    def at(geometry: np.ndarray) -> Swimmer | None:
        try:
            return Swimmer(tuple(geometry[:n]), tuple(geometry[n:]), swimmer.eps, swimmer.delta, "as_given")
        except ProblemError:  # spheres overlap at rest: not a usable geometry
            return None

    starts: list[tuple[str, np.ndarray]] = []
    if lead is not None:
        lead_z = [to_vector(lead.result.stroke), lead.swimmer.radius_array, lead.swimmer.arm_array]
        starts.append(("leading-order co-design", np.concatenate(lead_z)))
    for kind, geometry in _geometry_starts(swimmer, design, rng):
        sw = at(geometry)
        scale = 0.5 if sw is None else feasible_scale(sw, homogeneous.stroke, limits_of(sw), fine)
        starts.append((kind, np.concatenate([x_base * max(scale, 1e-2), geometry])))
    lo, hi = design.bounds()
    if initial is not None:
        given = np.clip(np.concatenate([swimmer.radius_array, swimmer.arm_array]), lo, hi)
        starts.insert(
            0, ("initial stroke, given geometry", np.concatenate([to_vector(initial.with_harmonics(k)), given]))
        )

    def assess(kind: str, z0: np.ndarray, z_raw: np.ndarray) -> tuple[np.ndarray, float, float | None, float]:
        x, r, arms = nlp.split(z_raw)
        geometry = np.clip(np.concatenate([r, arms]), lo, hi)
        sw = at(geometry)
        if sw is None or not _normalised(geometry, n, design):
            return np.concatenate([x, geometry]), -np.inf, None, 0.0
        stroke = from_vector(x, na)
        scale = feasible_scale(sw, stroke, limits_of(sw), fine)
        if settings.model != "leading":  # and into the model's range of validity (the rest must be valid)
            if not model_validity(sw, FourierStroke(0 * stroke.cos, 0 * stroke.sin), settings.model, 1).valid:
                return np.concatenate([x, geometry]), -np.inf, None, 0.0
            scale *= valid_scale(sw, stroke.scaled(scale), settings.model)
        try:
            value = objective_value(sw, stroke.scaled(scale), settings)
        except ProblemError:
            return np.concatenate([x, geometry]), -np.inf, None, 0.0
        return np.concatenate([x * scale, geometry]), value, None, scale

    run = run_starts(starts, nlp.solve, assess, k)
    status = run.status
    z = run.best_x if run.best_x is not None else run.fallback_x
    if z is None or not np.isfinite(run.best_value if run.best_x is not None else run.fallback_value):
        z = np.concatenate([x_base, np.ones(n + na)])
        status = Status.SOLVER_ERROR if status.success else status
    x, r, arms = nlp.split(z)
    best_swimmer = at(np.concatenate([r, arms])) or homogeneous_swimmer
    limits = limits_of(best_swimmer)
    stroke = from_vector(x, na)
    if settings.model == "leading":
        stroke = orient_forward(stroke, best_swimmer)
    elif objective_value(best_swimmer, stroke, replace(settings, objective="velocity")) < 0:
        stroke = FourierStroke(stroke.cos, -stroke.sin)  # time reversal: e unchanged, V > 0
    value = objective_value(best_swimmer, stroke, settings)
    # the standard optimiser at the optimal geometry: is the joint stroke optimal for it?
    fixed = solve(best_swimmer, settings)
    # on the same quadrature as the joint optimum; any stroke found that holds the limits and does better is
    # reported instead, whatever its solver status: co-design never reports less than a stroke it has found
    fixed_value = objective_value(best_swimmer, fixed.stroke, settings) if fixed.feasible else -math.inf
    improved = bool(fixed_value > value)
    fixed_check = {
        "value": fixed.value,
        "value_same_quadrature": fixed_value if math.isfinite(fixed_value) else None,
        "status": str(fixed.status),
        "relative_difference": (fixed.value - value) / abs(value) if value else None,
        "agrees": bool(abs(fixed.value - value) <= 1e-5 * max(abs(value), 1e-12)),
        "stroke_replaced": improved,
    }
    if improved:
        stroke, value = fixed.stroke, fixed_value
        if fixed.status.success and not status.success:
            status = fixed.status  # the reported stroke is the fixed-geometry optimum's
    check = check_limits(best_swimmer, stroke, limits, fine).to_dict()
    check["collocation_points"] = nlp.points
    records: list[StartRecord] = run.records
    result = OptimisationResult(
        settings.objective,
        float(value),
        status,
        stroke,
        limits,
        records,
        [{"harmonics": k, "value": float(value), "status": str(status)}],
        check,
        run.seconds,
        nlp.build_seconds,
        run.iterations,
    )
    result.extra["method"] = "ipopt: joint stroke and geometry (co-design)"
    if settings.model != "leading":
        from optstroke.optimise.finite.line import stroke_distance

        # against the leading-order optimum at the same geometry (found by the fixed-geometry run)
        lo_stroke = fixed.extra["leading_order_stroke"]
        lo_on_model = objective_value(best_swimmer, lo_stroke, settings)
        result.extra["leading_order"] = {
            "value": fixed.extra["leading_order"]["value"],
            "value_on_model": lo_on_model,
            "gain_on_model": value / lo_on_model - 1 if lo_on_model else None,
            "stroke_distance": stroke_distance(stroke, lo_stroke),
        }
        result.extra["quadrature_check"] = {
            "samples": settings.samples,
            "value_at_samples": objective_value(best_swimmer, stroke, settings, settings.samples),
            "value_at_1024": value,
        }
        result.extra["model_validity"] = validity_record(best_swimmer, stroke, settings.model)
    leading_block = None
    if lead is not None:
        leading_block = {
            "radii": list(lead.swimmer.radii),
            "arms": list(lead.swimmer.arms),
            "value": lead.result.value,
            "value_on_model": objective_value(lead.swimmer, lead.result.stroke, settings),
            "gain": lead.gain,
        }
    return DesignResult(
        design,
        swimmer,
        best_swimmer,
        result,
        homogeneous,
        float(value / homogeneous.value) if homogeneous.value else math.nan,
        active_bounds(best_swimmer, stroke, limits, design, fine),
        fixed_check,
        time.perf_counter() - t_start,
        leading_block,
    )


def _normalised(geometry: np.ndarray, n: int, design: DesignSettings, tolerance: float = 1e-6) -> bool:
    """True when the geometry meets the size and total-length normalisations."""
    r, arms = geometry[:n], geometry[n:]
    if design.size_constrained:
        total = np.sum(r) if design.size == "mean_radius" else np.sum(r**3)
        if abs(total - n) > tolerance * n:
            return False
    return not (design.length_constrained and abs(np.sum(arms) - (n - 1)) > tolerance * (n - 1))


__all__ = [
    "ACTIVE_TOLERANCE",
    "CONTACT_MARGIN",
    "SYMMETRY_TILT",
    "DesignNLP",
    "DesignResult",
    "active_bounds",
    "co_design",
    "leading_order_symbolic",
    "model_sample_function",
    "objective_value",
    "oscillation_map_symbolic",
    "project_geometry",
]
