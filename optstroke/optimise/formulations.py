"""The formulation registry: each formulation declares the problems it accepts, and dispatch takes the first that does.

A problem is a cell of the problem space, :class:`Features`: the objective, the kind of swimmer (by the capability of
its forms: twist couplings or not), the model, phase-only strokes, a power budget, a rate limit, several harmonics
and a co-design. ``accepts(features)`` returns None, or the reason it does not, as a one-line ProblemError naming
the key and the fix, in the manner of solvers that declare the program features they support.

The rule (docs/solver.md, "Which formulation solves a problem"): the first formulation of :data:`FORMULATIONS` that
accepts a problem solves it (the order is the priority; today no two accept the same problem); when none accepts it,
the refusal is that of the first formulation whose domain covers the problem, each checking first that the objective
applies to the swimmer. Before them, :func:`optstroke.optimise.dispatch.optimise` refuses a key the objective needs
and lacks, or does not take.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from optstroke import line_only
from optstroke.errors import IgnoredSettingWarning, ProblemError
from optstroke.optimise.core import objectives
from optstroke.optimise.core.objective_words import not_applicable
from optstroke.optimise.core.objectives import Shape, budget_refused, has_twist, phases_refused
from optstroke.optimise.core.result import OptimisationResult
from optstroke.optimise.core.settings import PHASES_ARE_HARMONIC, OptimiseSettings, ill_posed
from optstroke.optimise.design.codesign import co_design
from optstroke.optimise.design.settings import design_refusal
from optstroke.optimise.finite.line import optimise_exact
from optstroke.optimise.finite.tree import optimise_tree_exact
from optstroke.optimise.leading.fourier import optimise_fourier
from optstroke.optimise.leading.least_power import optimise_min_power
from optstroke.optimise.leading.phase_only import optimise_phases
from optstroke.optimise.twist.objectives import optimise_twist_fourier, optimise_twist_least_power
from optstroke.physics.stroke import FourierStroke

#: A check of a formulation: None when the problem passes it, else the refusal.
Check = Callable[["Features"], ProblemError | None]


@dataclass(frozen=True)
class Features:
    """The cell of the problem space a problem lies in: what a formulation's ``accepts`` reads.

    Attributes
    ----------
    objective
        Its registered name.
    twist
        The swimmer's forms carry twist couplings (a tree: it translates and rotates).
    model
        ``leading`` or a finite-amplitude model.
    phase_only, power_budget, rate, several_harmonics, design
        Harmonic strokes with free phases; a power limit; a rate limit; K > 1; a geometry co-design.
    """

    objective: str
    twist: bool = False
    model: str = "leading"
    phase_only: bool = False
    power_budget: bool = False
    rate: bool = False
    several_harmonics: bool = False
    design: bool = False

    @classmethod
    def of(cls, forms: Any, settings: OptimiseSettings, design: bool = False) -> Features:
        """The features of a problem: these forms (a line swimmer is its own), these settings, a co-design or not."""
        return cls(
            settings.objective,
            has_twist(forms),
            settings.model,
            bool(settings.phase_only),
            settings.power is not None,
            settings.rate is not None,
            settings.harmonics > 1,
            design,
        )

    @property
    def shape(self) -> Shape:
        """The objective's shape (:class:`~optstroke.optimise.core.objectives.Shape`)."""
        return objectives.named(self.objective).shape

    @property
    def leading(self) -> bool:
        """The leading-order model."""
        return self.model == "leading"


@dataclass(frozen=True)
class Request:
    """What a formulation runs on.

    Attributes
    ----------
    swimmer
        The swimmer: a line :class:`~optstroke.physics.line.swimmer.Swimmer`, or a tree's geometry.
    forms
        Its leading-order forms (a line swimmer is its own; a tree's carry twist couplings).
    settings, ladder, initial, workers, design
        As for :func:`optstroke.optimise.dispatch.optimise`.
    solve
        The whole dispatch, for a formulation that solves other problems on the way (co-design: the homogeneous and
        the fixed-geometry swimmers).
    """

    swimmer: Any
    forms: Any
    settings: OptimiseSettings
    ladder: list[int] | None = None
    initial: FourierStroke | None = None
    workers: int | None = None
    design: Any = None
    solve: Callable[..., OptimisationResult] | None = None


@dataclass(frozen=True)
class Formulation:
    """One formulation: the problems it is about, the checks a problem must pass, and how it is solved.

    Attributes
    ----------
    name, summary
        Its name and what it does, for docs/solver.md.
    domain
        The problems it is about (its refusals are reported for them): in words, and as a predicate.
    checks
        What a problem of its domain must also satisfy, in order; each returns None or the refusal.
    run
        Solve a :class:`Request`.
    scaled
        Solve in units of the largest amplitude limit (:mod:`optstroke.optimise.core.scaling`).
    """

    name: str
    summary: str
    domain_text: str
    domain: Callable[[Features], bool]
    checks: tuple[Check, ...]
    run: Callable[[Request], OptimisationResult]
    scaled: bool = False

    def accepts(self, features: Features) -> ProblemError | None:
        """None when it solves the problem, else why not (one line naming the key and the fix)."""
        if not self.domain(features):
            return ProblemError("optimise", f"the {self.name} formulation solves {self.domain_text} only")
        objective = objectives.named(features.objective)
        if not objective.applies(features.twist):  # first, in every formulation: the objective's own refusal
            return ProblemError("optimise.objective", not_applicable(objective, features.twist))
        for check in self.checks:
            refusal = check(features)
            if refusal is not None:
                return refusal
        return None


def need(holds: Callable[[Features], bool], key: str, message: str) -> Check:
    """A check: the refusal ``key: message`` unless ``holds(features)``."""

    def check(features: Features) -> ProblemError | None:
        return None if holds(features) else ProblemError(key, message)

    return check


def well_posed(features: Features) -> ProblemError | None:
    """The well-posedness rule of :func:`optstroke.optimise.core.settings.ill_posed`."""
    return ill_posed(
        features.objective, features.phase_only, features.several_harmonics, features.rate, features.power_budget
    )


def design_check(features: Features) -> ProblemError | None:
    """The co-design rule of :func:`optstroke.optimise.design.settings.design_refusal`."""
    return design_refusal(features.objective, features.phase_only)


# ---------------------------------------------------------------------- how each one runs


def run_design(r: Request) -> OptimisationResult:
    """Co-design (:func:`optstroke.optimise.design.codesign.co_design`); ``extra["design"]``: the DesignResult."""
    assert r.solve is not None
    design = co_design(r.swimmer, r.settings, r.design, r.initial, r.solve)
    design.result.extra["design"] = design
    design.result.extra["design_swimmer"] = design.swimmer
    return design.result


def run_least_power(r: Request) -> OptimisationResult:
    """:func:`optstroke.optimise.leading.least_power.optimise_min_power`."""
    return optimise_min_power(r.forms, r.settings, r.initial, workers=r.workers)


def run_twist_least_power(r: Request) -> OptimisationResult:
    """:func:`optstroke.optimise.twist.objectives.optimise_twist_least_power`."""
    return optimise_twist_least_power(r.forms, r.settings, r.initial)


def run_finite_line(r: Request) -> OptimisationResult:
    """:func:`optstroke.optimise.finite.line.optimise_exact` (``method = 'ipopt'`` is ignored there, with a note)."""
    if r.settings.method == "ipopt":
        warnings.warn(
            "optimise.method = 'ipopt' is ignored on a finite-amplitude model: its solver is the sequential LP"
            " on the model's quadrature, polished by IPOPT and cross-checked by IPOPT from the leading-order"
            " optimum (solver.method says which won)",
            IgnoredSettingWarning,
            stacklevel=3,
        )
    return optimise_exact(r.swimmer, r.settings, r.initial, workers=r.workers)


def run_finite_tree(r: Request) -> OptimisationResult:
    """:func:`optstroke.optimise.finite.tree.optimise_tree_exact` (it needs the tree's geometry, not only forms)."""
    if r.swimmer is r.forms:
        raise ProblemError("optimise.model", "a finite-amplitude model needs the tree swimmer itself; pass it")
    return optimise_tree_exact(r.swimmer, r.forms, r.settings, initial=r.initial, workers=r.workers)


def run_phases(r: Request) -> OptimisationResult:
    """:func:`optstroke.optimise.leading.phase_only.optimise_phases`."""
    return optimise_phases(r.forms, r.settings, r.initial)


def run_fourier(r: Request) -> OptimisationResult:
    """:func:`optstroke.optimise.leading.fourier.optimise_fourier`."""
    return optimise_fourier(r.forms, r.settings, r.ladder, r.initial, workers=r.workers)


def run_twist_fourier(r: Request) -> OptimisationResult:
    """:func:`optstroke.optimise.twist.objectives.optimise_twist_fourier`."""
    return optimise_twist_fourier(r.forms, r.settings, r.ladder, r.initial, r.workers)


# ---------------------------------------------------------------------- the checks they share


def leading_only(key: str, where: str = "") -> Check:
    """Refuse a finite-amplitude model: the objective is solved at leading order only."""

    def check(f: Features) -> ProblemError | None:
        if f.leading:
            return None
        also = " (translation and rotation also run on oseen and rpy)" if f.twist else ""
        fix = "set model = 'leading'" if f.twist else "use model = 'leading'"
        return ProblemError(key, f"{f.objective!r}{where} is available at leading order only; {fix}{also}")

    return check


def no_power_budget(f: Features) -> ProblemError | None:
    """Refuse a power budget with least power (the power is the objective)."""
    return budget_refused(f.objective) if f.power_budget else None


def not_least_power(f: Features) -> ProblemError | None:
    """Refuse least power (its own formulations solve it)."""
    if f.shape is not Shape.LEAST_POWER:
        return None
    return ProblemError(
        "optimise.objective", f"{f.objective!r} is solved at leading order on Fourier strokes; use model = 'leading'"
    )


no_phases = need(lambda f: not f.phase_only, "optimise.phase_only", line_only.refusal("optimise.phase_only").message)
no_design = need(lambda f: not f.design, "design", "this formulation keeps the geometry fixed; drop [design]")

# ---------------------------------------------------------------------- the registry, in priority order

FORMULATIONS: list[Formulation] = [
    Formulation(
        "co-design",
        "stroke, radii and arms of a line swimmer in one NLP, with a fixed-geometry check",
        "problems with a [design] table",
        lambda f: f.design,
        (
            need(lambda f: not f.twist, "design", line_only.refusal("[design]").message),
            design_check,
            well_posed,
        ),
        run_design,
    ),
    Formulation(
        "least-power",
        "least power for a target velocity: the eigenvector, else the interior point (or IPOPT)",
        "least power on a line",
        lambda f: f.shape is Shape.LEAST_POWER and not f.twist,
        (
            leading_only("optimise.objective"),
            lambda f: phases_refused(f.objective) if f.phase_only else None,
            no_power_budget,
            no_design,
        ),
        run_least_power,
        scaled=True,
    ),
    Formulation(
        "twist-least-power",
        "least power for a target twist coefficient: six quadratic equalities by IPOPT from the eigen bound",
        "least power on a tree",
        lambda f: f.shape is Shape.LEAST_POWER and f.twist,
        (leading_only("optimise.objective", " of a tree swimmer"), no_phases, no_power_budget, no_design),
        run_twist_least_power,
    ),
    Formulation(
        "finite-line",
        "a finite-amplitude model of a line: the sequential LP on its quadrature from the leading-order optimum",
        "a line on a finite-amplitude model",
        lambda f: not f.twist and not f.leading,
        (
            not_least_power,
            need(
                lambda f: not f.phase_only,
                "optimise.phase_only",
                "finite-amplitude models optimise Fourier strokes; set it to false",
            ),
            no_design,
            well_posed,
        ),
        run_finite_line,
    ),
    Formulation(
        "finite-tree",
        "a tree's translation or rotation on Oseen or RPY, on SE(3), from the leading-order optimum",
        "a tree on a finite-amplitude model",
        lambda f: f.twist and not f.leading,
        (
            not_least_power,
            lambda f: (
                None if f.shape is Shape.QUADRATIC else leading_only("optimise.objective", " of a tree swimmer")(f)
            ),
            no_phases,
            no_design,
            well_posed,
        ),
        run_finite_tree,
    ),
    Formulation(
        "phase-only",
        "harmonic strokes of fixed amplitudes, phases free, by IPOPT on their closed forms",
        "phase-only strokes of a line at leading order",
        lambda f: f.phase_only and not f.twist and f.leading,
        (
            not_least_power,
            need(lambda f: not f.several_harmonics, "optimise.harmonics", PHASES_ARE_HARMONIC),
            no_design,
        ),
        run_phases,
        scaled=True,
    ),
    Formulation(
        "fourier",
        "all Fourier coefficients of a line with continuation in K: the sequential LP (v), the interior point (e),"
        " IPOPT (under a power budget, and for any other objective)",
        "a line at leading order",
        lambda f: not f.twist and f.leading,
        (
            need(lambda f: not f.phase_only, "optimise.phase_only", "the phase-only formulation solves it"),
            not_least_power,
            no_design,
            well_posed,
        ),
        run_fourier,
        scaled=True,
    ),
    Formulation(
        "twist-fourier",
        "a tree's translation, rotation or efficiency: the Fourier formulation on the objective's forms w . t",
        "a tree at leading order",
        lambda f: f.twist and f.leading,
        (no_phases, not_least_power, no_design, well_posed),
        run_twist_fourier,
    ),
]


def choose(features: Features) -> Formulation:
    """The formulation of a problem by the rule of this module, or its one-line refusal (ProblemError).

    The first formulation, in priority order, that accepts the problem; else the refusal of the first whose domain
    covers it (every formulation refuses an objective on a swimmer it does not apply to first).
    """
    refusal: ProblemError | None = None
    for formulation in FORMULATIONS:
        reason = formulation.accepts(features)
        if reason is None:
            return formulation
        if refusal is None and formulation.domain(features):
            refusal = reason
    raise refusal or ProblemError("optimise", "no formulation solves this problem; see docs/solver.md, Formulations")


def named(name: str) -> Formulation:
    """The formulation of this name (a ValueError with the names for another)."""
    for formulation in FORMULATIONS:
        if formulation.name == name:
            return formulation
    raise ValueError(f"no formulation {name!r}; the formulations are {', '.join(f.name for f in FORMULATIONS)}")


def markdown_table() -> str:
    """The table of docs/solver.md, "Formulations": each formulation in priority order, with its domain."""
    rows = ["| formulation | problems | how |", "|---|---|---|"]
    rows += [f"| `{f.name}` | {f.domain_text} | {f.summary} |" for f in FORMULATIONS]
    return "\n".join(rows)
