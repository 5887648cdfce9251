"""Choose the formulation for a problem: the one entry point above the formulations.

The formulations declare the problems they accept (:mod:`optstroke.optimise.formulations`); this module checks
the objective's keys, takes the formulation the registry's rule gives, and solves in units of the largest
amplitude where that formulation's results scale exactly. Nothing below this module imports it.
"""

from __future__ import annotations

from typing import Any

from optstroke.errors import ProblemError
from optstroke.optimise.core import objectives
from optstroke.optimise.core.objective_words import check_keys
from optstroke.optimise.core.objectives import has_twist
from optstroke.optimise.core.result import OptimisationResult
from optstroke.optimise.core.scaling import scaled_problem, unit_of, unscaled_result
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.formulations import Features, Formulation, Request, choose
from optstroke.physics.stroke import FourierStroke


def optimise(
    swimmer: Any,
    settings: OptimiseSettings,
    ladder: list[int] | None = None,
    initial: FourierStroke | None = None,
    workers: int | None = None,
    *,
    forms: Any = None,
    design: Any = None,
) -> OptimisationResult:
    """Best stroke of the problem, by the formulation that accepts it (:mod:`optstroke.optimise.formulations`).

    Parameters
    ----------
    swimmer
        The swimmer: a line :class:`~optstroke.physics.line.swimmer.Swimmer` (its own leading-order forms), a tree's
        geometry with its ``forms``, or a tree's forms alone (leading order).
    settings
        Objective, limits and solver settings.
    ladder
        Optional continuation ladder in K (Fourier strokes at leading order).
    initial
        Optional extra first start, e.g. a stored stroke (``[stroke] from``); kind ``initial``.
    workers
        Worker processes for the multistart (default: 1 at leading order, the cores on a model). The result is
        the same for any number of workers.
    forms
        The leading-order forms of a tree swimmer (:func:`optstroke.optimise.twist.objectives.tree_stroke_forms`);
        None: the swimmer is its own.
    design
        A :class:`~optstroke.optimise.design.settings.DesignSettings`: co-design the geometry too (``extra["design"]``
        holds the :class:`~optstroke.optimise.design.codesign.DesignResult`).

    Raises
    ------
    ProblemError
        For settings that do not fit the swimmer (e.g. one amplitude per arm of another swimmer), an objective it
        does not apply to, a key missing or out of place, or a problem no formulation accepts: one line naming the
        key and the fix, with the messages of the problem-file checks.
    """
    if not isinstance(settings, OptimiseSettings):
        raise ProblemError("optimise", f"must be an optstroke.OptimiseSettings, got {type(settings).__name__}")
    forms = swimmer if forms is None else forms
    settings = settings.for_arms(swimmer.n_arms)
    formulation = formulation_of(forms, settings, design is not None)
    s = unit_of(swimmer, settings) if formulation.scaled else 1.0
    if s != 1.0:  # solve in units of the largest amplitude: the result scales exactly with it (docs/units.md)
        scaled_swimmer, scaled, start = scaled_problem(swimmer, settings, initial, s)
        result = optimise(scaled_swimmer, scaled, ladder, start, workers)
        return unscaled_result(result, s, settings)
    if initial is not None and initial.n_arms != swimmer.n_arms:
        raise ProblemError(
            "stroke", f"has {initial.n_arms} arms, but the swimmer has {swimmer.n_arms}; give a stroke of this swimmer"
        )
    return formulation.run(Request(swimmer, forms, settings, ladder, initial, workers, design, optimise))


def optimise_design(swimmer: Any, settings: OptimiseSettings, design: Any, initial: FourierStroke | None = None) -> Any:
    """Best geometry and stroke together: :func:`optimise` with a ``[design]``, returning its
    :class:`~optstroke.optimise.design.codesign.DesignResult` (``.result`` is the OptimisationResult)."""
    return optimise(swimmer, settings, initial=initial, design=design).extra["design"]


def formulation_of(forms: Any, settings: OptimiseSettings, design: bool = False) -> Formulation:
    """The formulation of a problem, after the objective's refusals (a swimmer it does not apply to, a key it needs
    that is missing, a key it does not take); a one-line ProblemError when none accepts it."""
    twist = has_twist(forms)
    check_keys(objectives.named(settings.objective), vars(settings), twist)
    return choose(Features.of(forms, settings, design))
