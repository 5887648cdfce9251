"""Objectives of a swimmer that translates and rotates: fastest translation or rotation, efficiency, least power.

Each maps onto the forms-based optimisers: the objective ``w . t`` is a coupling (``StrokeForms.along``), so the
Fourier strokes, K continuation, multistart, sequential LP, cross-checks and fine-grid guarantee are the line's.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from optstroke.errors import ProblemError
from optstroke.optimise.core.result import OptimisationResult
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.leading.fourier import optimise_fourier
from optstroke.optimise.twist.least_power import optimise_twist_power
from optstroke.optimise.twist.reach import (
    VECTOR_KEYS,
    objective_label,
    objective_weights,
    require_twist,
    twist_coefficient,
)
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
    key = VECTOR_KEYS[settings.objective]
    vector = settings.direction if key == "direction" else settings.axis
    if vector is None:
        raise ProblemError(f"optimise.{key}", f"objective = {settings.objective!r} of a tree swimmer needs it; add it")
    return np.asarray(vector, float)


def objective_forms(forms: StrokeForms, settings: OptimiseSettings) -> StrokeForms:
    """The forms of the settings' objective: ``w . t`` with ``w`` from :func:`objective_vector`."""
    require_twist(forms)
    vector = objective_vector(settings)
    return forms.along(objective_weights(settings.objective, vector), objective_label(settings.objective, vector))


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
    ``power`` with ``target_twist`` finds the least power reaching that twist coefficient.
    """
    if settings.objective == "power":
        if settings.target_twist is None:
            raise ProblemError("optimise.target_twist", "objective = 'power' of a tree swimmer needs it; add it")
        return optimise_twist_power(forms, settings, np.asarray(settings.target_twist, float), initial)
    if settings.objective not in VECTOR_KEYS:
        raise ProblemError(
            "optimise.objective",
            f"{settings.objective!r} is no tree objective; use translation, rotation, efficiency or power",
        )
    single = objective_forms(forms, settings)
    inner = replace(settings, objective="efficiency" if settings.objective == "efficiency" else "velocity")
    result = optimise_fourier(single, inner, ladder, initial, workers=workers)
    result.objective = settings.objective
    result.extra["objective_label"] = single.label
    result.extra["twist_coefficient"] = twist_coefficient(forms, result.stroke).tolist()
    return result
