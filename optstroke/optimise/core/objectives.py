"""The objective registry: one object per objective, and the only place that knows what each objective is.

An objective is ``f(v, p, rho)`` of the forms' coupling ``v`` (on a tree, projected on its direction or axis), the
power ``p`` and the drag ``rho``; its object carries sense, degree, swimmers, keys, value, gradient, CasADi
expression and words. Recipe: docs/contributing.md, "Add an objective"; conformance: app/objective_conformance.py.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np

from optstroke.errors import ProblemError
from optstroke.optimise.core.vector_objectives import QuadraticObjective, RatioObjective, VectorObjective
from optstroke.physics.forms import Forms, StrokeForms
from optstroke.physics.line.leading_order import (
    efficiency_coefficient,
    from_vector,
    power_coefficient,
    power_form,
    velocity_coefficient,
    velocity_form,
)
from optstroke.physics.stroke import FourierStroke

MAXIMISE, MINIMISE = 1.0, -1.0

#: The settings keys an objective may need, and what each gives (for "objective = X needs ...; add it").
KEYS = {
    "target_velocity": "the velocity to reach",
    "direction": "the body-frame direction [dx, dy, dz]",
    "axis": "the body-frame axis [nx, ny, nz]",
    "target_twist": "the twist coefficient [Ux, Uy, Uz, Wx, Wy, Wz] to reach",
}


class Shape(Enum):
    """The structure an objective has on the leading-order forms, which decides the solver of a formulation."""

    QUADRATIC = "the coupling form v = x^T Q_v x itself (optima at vertices: the sequential LP)"
    RATIO = "rho v^2 / p (the interior point)"
    LEAST_POWER = "least p for a target (the least-power formulations)"
    GENERAL = "any smooth f(v, p, rho) (IPOPT)"


def has_twist(forms: Any) -> bool:
    """True when the forms carry twist couplings (a swimmer that translates and rotates: a tree)."""
    return getattr(forms, "twist_couplings", None) is not None


def kind_of(twist: bool) -> str:
    """``tree`` or ``line``: the words for a swimmer with or without twist couplings."""
    return "tree" if twist else "line"


@dataclass(frozen=True, eq=False)
class Objective:
    """One objective. Subclass it and override :meth:`combine` and :meth:`partials` (and the words) to add one.

    Attributes
    ----------
    name
        The value of ``optimise.objective``.
    summary
        A few words for the command line's help, e.g. ``maximise v``.
    sense
        :data:`MAXIMISE` or :data:`MINIMISE`.
    degree
        ``f(s x) = s^degree f(x)`` for a stroke scaled by ``s`` (v, p and e = rho v^2 / p: 2; v / p would be 0).
    shape
        Its structure on the forms (:class:`Shape`), which picks the solver.
    on_line, on_tree
        Whether it applies to swimmers without and with twist couplings.
    line_keys, tree_keys
        The settings keys (of :data:`KEYS`) it needs on each.
    twist_offset
        On a tree: the half of the twist its vector picks, 0 (translation, ``U``) or 3 (rotation, ``W``); None when
        it uses no vector.
    grows_with_harmonics
        Its optimum under amplitude limits alone grows without bound as K grows (a loop run K times per period).
    signed
        Its value may be negative (figures centre their colours on zero).
    symbol, noun, physical, units
        Words: ``v``, ``velocity coefficient``, ``V0 = eps^2 delta v``, `` (units of omega L)``.
    quantity, unit
        The physical quantity's symbol and unit for tables: ``V0``, `` omega L``.
    scales
        ``(a, b)``: the physical value is ``eps^a delta^b`` times the coefficient (on a line).
    on_model
        How its value reads on a finite-amplitude model, e.g. ``V / (eps^2 delta)``, and what that is.
    tree_symbol, tree_meaning, tree_label
        Words on a tree: the value (``d . t``), its meaning, and the label with ``{v}`` for the unit vector.
    """

    name: str
    summary: str
    sense: float = MAXIMISE
    degree: int = 2
    shape: Shape = Shape.GENERAL
    on_line: bool = True
    on_tree: bool = False
    line_keys: tuple[str, ...] = ()
    tree_keys: tuple[str, ...] = ()
    twist_offset: int | None = None
    grows_with_harmonics: bool = False
    signed: bool = True
    symbol: str = "f"
    noun: str = ""
    physical: str = ""
    units: str = ""
    quantity: str = ""
    unit: str = ""
    scales: tuple[int, int] = (2, 1)
    on_model: tuple[str, str] = ("", "")
    tree_symbol: str = ""
    tree_meaning: str = ""
    tree_label: str = ""

    # ------------------------------------------------------------------ the mathematics

    def combine(self, v: Any, p: Any, rho: Any) -> Any:
        """The value from ``v``, ``p`` and ``rho``: numpy numbers or arrays, or CasADi expressions alike."""
        raise NotImplementedError(f"objective {self.name!r} defines no combine(v, p, rho)")

    def partials(self, v: float, p: float, rho: float) -> tuple[float, float]:
        """``(df/dv, df/dp)`` at ``(v, p)``."""
        raise NotImplementedError(f"objective {self.name!r} defines no partials(v, p, rho)")

    def coefficient(self, forms: Forms, stroke: FourierStroke) -> Any:
        """The value of strokes (any batch shape) on objective forms (:meth:`forms_for`), in numpy."""
        v = velocity_coefficient(forms, stroke)
        p = power_coefficient(forms, stroke)
        return self.combine(v, p, forms.rho)

    def value(self, forms: Forms, x: np.ndarray) -> float:
        """The value of a coefficient vector (layout of :func:`~optstroke.physics.line.leading_order.to_vector`)."""
        return float(self.coefficient(forms, from_vector(x, forms.n_arms)))

    def gradient(self, forms: Forms, x: np.ndarray) -> np.ndarray:
        """The gradient of :meth:`value` in the coefficient vector (through ``v = x^T Q_v x``, ``p = x^T Q_p x``)."""
        x = np.asarray(x, float)
        harmonics = x.size // (2 * forms.n_arms)
        gv, gp = 2.0 * (velocity_form(forms, harmonics) @ x), 2.0 * (power_form(forms, harmonics) @ x)
        dv, dp = self.partials(0.5 * float(x @ gv), 0.5 * float(x @ gp), forms.rho)
        return dv * gv + dp * gp

    def minimised(self, v: Any, p: Any, rho: Any) -> Any:
        """What a minimiser (IPOPT) is given: ``-f`` for a maximum, ``f`` for a minimum (CasADi or numpy)."""
        f = self.combine(v, p, rho)
        return -f if self.sense > 0 else f

    def on_forms(self, q: Any, qp: Any, rho: float) -> VectorObjective:
        """The objective on a coefficient vector, given the forms ``Q_v`` and ``Q_p`` (dense or sparse)."""
        return VectorObjective(self, q, qp, rho)

    def forms_for(self, forms: Any, settings: Any) -> Any:
        """The forms whose coupling is this objective's ``v``: the forms themselves, or on a swimmer with twist
        couplings their contraction with :meth:`weights` (idempotent: projecting projected forms changes nothing)."""
        if self.twist_offset is None or not has_twist(forms):
            return forms
        vector = self.vector(settings)
        assert isinstance(forms, StrokeForms)
        return forms.along(self.weights(vector), self.label(settings, True))

    def model_value(self, velocity: Any, power: Any, rho: Any, eps: float, delta: float) -> Any:
        """The value on a finite-amplitude model of a line from its mean velocity ``V`` and mean power ``P``:
        :meth:`combine` of the coefficients ``V / (eps^2 delta)`` and ``P / eps^2`` (numpy or CasADi)."""
        return self.combine(velocity / (eps**2 * delta), power / eps**2, rho)

    def better_reversed(self, v: float, p: float, rho: float) -> bool:
        """Whether the time-reversed stroke (``v -> -v``, ``p`` unchanged) has the better value (False at rest)."""
        fv, fp = np.float64(v), np.float64(p)
        with np.errstate(divide="ignore", invalid="ignore"):
            return bool(self.sense * (self.combine(-fv, fp, rho) - self.combine(fv, fp, rho)) > 0)

    # ------------------------------------------------------------------ the swimmers and settings

    def applies(self, twist: bool) -> bool:
        """Whether it applies to a swimmer with (``twist``) or without twist couplings."""
        return self.on_tree if twist else self.on_line

    def keys(self, twist: bool) -> tuple[str, ...]:
        """The settings keys it needs on a swimmer with or without twist couplings."""
        return self.tree_keys if twist else self.line_keys

    def target_key(self, twist: bool) -> str | None:
        """The key of its target (least power), or None."""
        return next((k for k in self.keys(twist) if k.startswith("target_")), None)

    def vector_key(self, twist: bool = True) -> str | None:
        """The key of its body-frame vector on a tree (``direction`` or ``axis``), or None."""
        return next((k for k in self.keys(twist) if k in ("direction", "axis")), None) if twist else None

    def vector(self, settings: Any) -> np.ndarray:
        """Its body-frame vector from the settings, or a one-line refusal when it is missing."""
        key = self.vector_key(True)
        value = None if key is None else getattr(settings, key, None)
        if key is None or value is None:
            key = key or "direction"
            raise ProblemError(f"optimise.{key}", f"objective = {self.name!r} of a tree swimmer needs it; add it")
        return np.asarray(value, float)

    def weights(self, vector: Any) -> np.ndarray:
        """Weights ``w`` of ``w . t`` on the six twist components: the unit vector in its half of the twist."""
        key = self.vector_key(True) or "direction"
        v = np.asarray(vector, float)
        if self.twist_offset is None or v.shape != (3,) or not np.all(np.isfinite(v)) or np.linalg.norm(v) == 0.0:
            raise ProblemError(f"optimise.{key}", "must be three finite numbers, not all 0")
        w = np.zeros(6)
        w[self.twist_offset : self.twist_offset + 3] = v / np.linalg.norm(v)
        return w

    def check_settings(self, settings: Any) -> None:
        """The refusals that hold on every swimmer (run by ``OptimiseSettings``): a target it does not take."""
        if getattr(settings, "target_velocity", None) is not None and "target_velocity" not in self.line_keys:
            raise ProblemError("optimise.target_velocity", misplaced("target_velocity", twist=False))

    # ------------------------------------------------------------------ words

    def label(self, settings: Any, twist: bool) -> str:
        """What is optimised, e.g. ``velocity coefficient v`` or ``translation along (1, 0, 0)``."""
        if twist and self.tree_label:
            v = self.vector(settings)
            text = ", ".join(f"{c:.4g}" for c in v / np.linalg.norm(v))
            return self.tree_label.format(v=text)
        return f"{self.noun} {self.symbol}".strip()

    def meaning(self, twist: bool, leading: bool = True) -> str:
        """``value_meaning`` of result.json: what the value is, in words and units."""
        if twist:
            return self.tree_meaning + ("" if leading else " on the model")
        if not leading:
            return f"{self.on_model[0]} on the model"
        return f"{self.symbol}: {self.noun}, {self.physical}{self.units}"

    def physical_value(self, value: float, eps: float, delta: float) -> float:
        """The physical value of a coefficient on a line: ``eps^a delta^b value`` (``scales = (a, b)``)."""
        a, b = self.scales
        return float(eps**a * delta**b * value)

    def value_text(
        self, value: float, model: str | None = None, eps: float | None = None, delta: float | None = None
    ) -> str:
        """The value with its meaning, e.g. ``v = 0.2444: velocity coefficient, V0 = eps^2 delta v (units of omega
        L) = 0.0049``; ``model``: the name of a finite-amplitude model it was computed on."""
        if model is not None:
            return f"{self.on_model[0]} = {value:.6g} on the {model} ({self.on_model[1]})"
        text = f"{self.symbol} = {value:.6g}: {self.noun}, {self.physical}{self.units}"
        if eps is not None and delta is not None:
            text += f" = {self.physical_value(value, eps, delta):.4g}"
        return text

    def task(self, settings: Any) -> str:
        """``maximise velocity``: the task in a caption."""
        return f"{'maximise' if self.sense > 0 else 'minimise'} {self.name}"


class Velocity(Objective):
    """``v``, the forms' coupling itself: a line's velocity coefficient (``V0 = eps^2 delta v``), or on a tree the
    twist coefficient along a unit direction (translation) or about a unit axis (rotation), ``w . t``."""

    def combine(self, v: Any, p: Any, rho: Any) -> Any:
        """``v``."""
        return v

    def partials(self, v: float, p: float, rho: float) -> tuple[float, float]:
        """``(1, 0)``."""
        return 1.0, 0.0

    def coefficient(self, forms: Forms, stroke: FourierStroke) -> Any:
        """:func:`~optstroke.physics.line.leading_order.velocity_coefficient`."""
        return velocity_coefficient(forms, stroke)

    def on_forms(self, q: Any, qp: Any, rho: float) -> VectorObjective:
        """With the exact line search of the quadratic."""
        return QuadraticObjective(self, q, qp, rho)


class Efficiency(Objective):
    """``e = rho v^2 / p``: Lighthill efficiency over ``eps^2 delta^2`` (a line), or of a translation (a tree)."""

    def combine(self, v: Any, p: Any, rho: Any) -> Any:
        """``rho v^2 / p``."""
        return rho * v**2 / p

    def partials(self, v: float, p: float, rho: float) -> tuple[float, float]:
        """``(2 rho v / p, -rho v^2 / p^2)``."""
        return 2.0 * rho * v / p, -rho * v * v / p**2

    def coefficient(self, forms: Forms, stroke: FourierStroke) -> Any:
        """:func:`~optstroke.physics.line.leading_order.efficiency_coefficient` (0 at rest)."""
        return efficiency_coefficient(forms, stroke)

    def on_forms(self, q: Any, qp: Any, rho: float) -> VectorObjective:
        """With the exact line search of the rational function."""
        return RatioObjective(self, q, qp, rho)

    def model_value(self, velocity: Any, power: Any, rho: Any, eps: float, delta: float) -> Any:
        """``E / (eps^2 delta^2)`` with ``E = rho V^2 / P`` (0 at rest)."""
        if isinstance(power, (int, float)) and not power > 0:
            return 0.0
        return rho * velocity**2 / power / (eps**2 * delta**2)


class LeastPower(Objective):
    """``p``: least power for a target velocity (a line) or twist coefficient (a tree)."""

    def combine(self, v: Any, p: Any, rho: Any) -> Any:
        """``p``."""
        return p

    def partials(self, v: float, p: float, rho: float) -> tuple[float, float]:
        """``(0, 1)``."""
        return 0.0, 1.0

    def coefficient(self, forms: Forms, stroke: FourierStroke) -> Any:
        """:func:`~optstroke.physics.line.leading_order.power_coefficient`."""
        return power_coefficient(forms, stroke)

    def check_settings(self, settings: Any) -> None:
        """A target (``target_twist`` for a tree, else ``target_velocity``), and no power budget or phases."""
        if settings.target_twist is not None:
            if settings.target_velocity is not None:
                raise ProblemError(
                    "optimise.target_velocity", "a tree swimmer's target is optimise.target_twist; use it"
                )
        elif settings.target_velocity is None:
            raise ProblemError(
                "optimise.target_velocity", f"objective = {self.name!r} needs {KEYS['target_velocity']}; add it"
            )
        elif settings.phase_only:
            raise phases_refused(self.name)
        if settings.power is not None:
            raise budget_refused(self.name)

    def label(self, settings: Any, twist: bool) -> str:
        """``least power for the twist coefficient [...]`` on a tree."""
        if twist:
            target = getattr(settings, "target_twist", None) or ()
            return "least power for the twist coefficient [" + ", ".join(f"{x:g}" for x in target) + "]"
        return super().label(settings, twist)

    def value_text(
        self, value: float, model: str | None = None, eps: float | None = None, delta: float | None = None
    ) -> str:
        """``p = 1.2: power coefficient, mean power eps^2 p`` (no physical value: the power's unit is not one)."""
        return super().value_text(value, model)

    def task(self, settings: Any) -> str:
        """``minimise the power for v >= 0.3``."""
        target = settings["target_velocity"] if isinstance(settings, Mapping) else settings.target_velocity
        return f"minimise the power for v >= {float(target):.4g}"


# ---------------------------------------------------------------------- the registry

VELOCITY = Velocity(
    "velocity",
    "maximise v",
    shape=Shape.QUADRATIC,
    grows_with_harmonics=True,
    symbol="v",
    noun="velocity coefficient",
    physical="V0 = eps^2 delta v",
    units=" (units of omega L)",
    quantity="V0",
    unit=" omega L",
    scales=(2, 1),
    on_model=("V / (eps^2 delta)", "V: mean velocity, units of omega L"),
)
EFFICIENCY = Efficiency(
    "efficiency",
    "maximise e = rho v^2 / p",
    shape=Shape.RATIO,
    on_tree=True,
    tree_keys=("direction",),
    twist_offset=0,
    signed=False,
    symbol="e",
    noun="efficiency coefficient",
    physical="E = eps^2 delta^2 e",
    quantity="E",
    scales=(2, 2),
    on_model=("E / (eps^2 delta^2)", "E: Lighthill efficiency"),
    tree_symbol="rho (d . t)^2 / p",
    tree_meaning="rho (d . t)^2 / p: Lighthill efficiency of translation along d over eps^2",
    tree_label="efficiency of translation along ({v})",
)
POWER = LeastPower(
    "power",
    "least p that reaches optimise.target_velocity, or a tree's optimise.target_twist",
    sense=MINIMISE,
    shape=Shape.LEAST_POWER,
    on_tree=True,
    line_keys=("target_velocity",),
    tree_keys=("target_twist",),
    signed=False,
    symbol="p",
    noun="power coefficient",
    physical="mean power eps^2 p",
    scales=(2, 0),
    on_model=("P / eps^2", "P: mean power"),
    tree_symbol="p",
    tree_meaning="p: power coefficient (mean power over eps^2, units 6 pi mu Rbar omega^2 L^2)",
)
TRANSLATION = Velocity(
    "translation",
    "along optimise.direction",
    shape=Shape.QUADRATIC,
    on_line=False,
    on_tree=True,
    tree_keys=("direction",),
    twist_offset=0,
    grows_with_harmonics=True,
    symbol="d . t",
    noun="translation coefficient",
    tree_symbol="d . t",
    tree_meaning="d . t: velocity of the reference point along the unit direction d over eps^2 (units omega L)",
    tree_label="translation along ({v})",
)
ROTATION = Velocity(
    "rotation",
    "about optimise.axis",
    shape=Shape.QUADRATIC,
    on_line=False,
    on_tree=True,
    tree_keys=("axis",),
    twist_offset=3,
    grows_with_harmonics=True,
    symbol="n . t",
    noun="rotation coefficient",
    tree_symbol="n . t",
    tree_meaning="n . t: rotation rate about the unit axis n over eps^2 (units omega)",
    tree_label="rotation about ({v})",
)

REGISTRY: dict[str, Objective] = {o.name: o for o in (VELOCITY, EFFICIENCY, POWER, TRANSLATION, ROTATION)}


def names(line: bool | None = None, tree: bool | None = None) -> tuple[str, ...]:
    """The registered names, in order; ``line``/``tree``: only those that do (True) or do not (False) apply there."""
    return tuple(
        o.name for o in REGISTRY.values() if (line is None or o.on_line == line) and (tree is None or o.on_tree == tree)
    )


def named(name: Any, key: str = "optimise.objective") -> Objective:
    """The objective of this name, or a one-line refusal with the list of names and the closest one as a hint."""
    if isinstance(name, str) and name in REGISTRY:
        return REGISTRY[name]
    close = difflib.get_close_matches(str(name), list(REGISTRY), n=1, cutoff=0.6) if isinstance(name, str) else []
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise ProblemError(key, f"must be one of {', '.join(REGISTRY)}, got {name!r}{hint}")


def register(objective: Objective) -> Objective:
    """Add an objective to the registry (refused if its name is taken); returns it."""
    if not isinstance(objective, Objective):
        raise TypeError(f"an objective must be an optstroke Objective, got {type(objective).__name__}")
    if objective.name in REGISTRY:
        raise ValueError(f"an objective named {objective.name!r} is registered already")
    REGISTRY[objective.name] = objective
    return objective


@contextmanager
def registered(objective: Objective) -> Iterator[Objective]:
    """The objective registered for the duration of a ``with`` block (tests, plug-ins tried out)."""
    register(objective)
    try:
        yield objective
    finally:
        REGISTRY.pop(objective.name, None)


# ---------------------------------------------------------------------- the settings keys of each swimmer


def phases_refused(name: str) -> ProblemError:
    """The refusal of phase-only strokes for an objective solved over Fourier strokes only (least power)."""
    return ProblemError("optimise.phase_only", f"objective = {name!r} optimises Fourier strokes; set it to false")


def budget_refused(name: str) -> ProblemError:
    """The refusal of a power budget with an objective that is the power (least power)."""
    return ProblemError("optimise.power", f"a power bound and objective = {name!r} conflict; drop optimise.power")


def misplaced(key: str, twist: bool) -> str:
    """The refusal of a key that the objective does not take, naming the objectives that do."""
    users = [o.name for o in REGISTRY.values() if o.applies(twist) and key in o.keys(twist)]
    if not users:
        other = [o.name for o in REGISTRY.values() if o.applies(not twist) and key in o.keys(not twist)]
        if twist:
            return f"applies to line swimmers only (for objective = {' or '.join(map(repr, other))}); drop it"
        return "applies to tree swimmers only (swimmer.parents and directions)"
    return f"only applies to objective = {' or '.join(map(repr, users))}; drop it or change objective"
