"""Objectives of a swimmer that translates and rotates: fastest translation or rotation, efficiency, least power.

Each maps onto the forms-based optimisers: the objective ``w . t`` is a coupling (``StrokeForms.along``), so the
Fourier strokes, K continuation, multistart, sequential LP, cross-checks and fine-grid guarantee are the line's.
"""

from __future__ import annotations

import numpy as np

from optstroke.optimise.core import objectives
from optstroke.optimise.core.objective_words import check_keys
from optstroke.optimise.core.result import OptimisationResult
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.leading.fourier import optimise_fourier
from optstroke.optimise.twist.least_power import optimise_twist_power
from optstroke.optimise.twist.reach import require_reachable_along, require_twist, twist_coefficient
from optstroke.physics.forms import StrokeForms
from optstroke.physics.hydro import registry
from optstroke.physics.stroke import FourierStroke
from optstroke.physics.tree.curvature import tree_forms
from optstroke.physics.tree.geometry import TreeSwimmer

#: Mobility of the leading-order forms of a tree unless the problem names another model.
DEFAULT_FORMS_MODEL = registry.DEFAULT_MODEL


def tree_stroke_forms(tree: TreeSwimmer, model: str = DEFAULT_FORMS_MODEL) -> StrokeForms:
    """The forms of a tree swimmer: its curvature as twist couplings, its power matrix, drag and arm gaps.

    The curvature and power are those of :func:`optstroke.physics.tree.curvature.tree_forms` at the swimmer's
    delta (RPY unless ``model`` names another). The no-contact data are per arm: the mean length minus the radii
    of the two nodes it joins (0 for a hub), when eps and delta are given.
    """
    forms = tree_forms(tree, model)
    gaps, eps = None, None
    if tree.has_scales:
        assert tree.delta is not None
        a = (2.0 * tree.delta / 3.0) * np.asarray(tree.radii, float)  # per node; hubs 0
        parents = np.asarray(tree.parents, int)
        gaps = tree.arm_array - a[parents] - a[np.arange(1, tree.n_nodes)]
        eps = tree.eps
    couplings = np.moveaxis(np.asarray(forms.curvature, float), 2, 0)  # (6, m, m)
    return StrokeForms(np.zeros((tree.n_arms, tree.n_arms)), forms.power_matrix, tree.rho, gaps, eps, "", couplings)


def objective_vector(settings: OptimiseSettings) -> np.ndarray:
    """The body-frame vector of a twist objective (``direction`` or ``axis``), or a one-line refusal."""
    return objectives.named(settings.objective).vector(settings)


def objective_forms(forms: StrokeForms, settings: OptimiseSettings) -> StrokeForms:
    """The forms of the settings' objective: ``w . t`` with ``w`` from :func:`objective_vector`; an objective that
    no reachable twist has a part along is refused (:func:`~optstroke.optimise.twist.reach.require_reachable_along`)."""
    require_twist(forms)
    objective = objectives.named(settings.objective)
    key = objective.vector_key(True)
    if key is not None:
        require_reachable_along(forms, objective.weights(objective.vector(settings)), key)
    projected = objectives.named(settings.objective).forms_for(forms, settings)
    assert isinstance(projected, StrokeForms)
    return projected


def optimise_twist(
    forms: StrokeForms,
    settings: OptimiseSettings,
    ladder: list[int] | None = None,
    initial: FourierStroke | None = None,
    workers: int | None = None,
) -> OptimisationResult:
    """Best stroke at leading order for a twist objective of a swimmer with twist forms.

    ``translation`` (``direction``) and ``rotation`` (``axis``) maximise the twist coefficient along the unit
    vector; ``efficiency`` (``direction``) maximises ``rho (d . t)^2 / p`` (Lighthill efficiency over eps^2);
    ``power`` with ``target_twist`` finds the least power reaching that twist coefficient: the two leading-order
    formulations of a tree (:mod:`optstroke.optimise.formulations`), told apart by whether the objective has a
    target, as their ``accepts`` do. The keys the objective needs are checked first.
    """
    require_twist(forms)
    objective = objectives.named(settings.objective)
    check_keys(objective, vars(settings), twist=True)
    if objective.target_key(True) is not None:
        return optimise_twist_least_power(forms, settings, initial)
    return optimise_twist_fourier(forms, settings, ladder, initial, workers)


def optimise_twist_fourier(
    forms: StrokeForms,
    settings: OptimiseSettings,
    ladder: list[int] | None = None,
    initial: FourierStroke | None = None,
    workers: int | None = None,
) -> OptimisationResult:
    """A twist objective over Fourier strokes: the line's Fourier formulation on the objective's forms ``w . t``,
    with the objective's label and the twist coefficient of the optimum."""
    single = objective_forms(forms, settings)
    result = optimise_fourier(single, settings, ladder, initial, workers=workers)
    result.extra["objective_label"] = single.label
    result.extra["twist_coefficient"] = twist_coefficient(forms, result.stroke).tolist()
    return result


def optimise_twist_least_power(
    forms: StrokeForms, settings: OptimiseSettings, initial: FourierStroke | None = None
) -> OptimisationResult:
    """Least power for ``settings.target_twist`` (:func:`optstroke.optimise.twist.least_power.optimise_twist_power`)."""
    require_twist(forms)
    assert settings.target_twist is not None
    return optimise_twist_power(forms, settings, np.asarray(settings.target_twist, float), initial)
