"""The ``[optimise]`` table: objective, limits and solver settings into :class:`OptimiseSettings`,
with the tree swimmers' twist keys (direction, axis, target_twist).
"""

from __future__ import annotations

from typing import Any

from optstroke import line_only
from optstroke.errors import ProblemError
from optstroke.io.problem.values import number, unknown_keys
from optstroke.optimise.core import objectives
from optstroke.optimise.core.objective_words import check_keys
from optstroke.optimise.core.settings import OptimiseSettings, check_certifiable, check_per_arm

OPTIMISE_KEYS = (
    "objective",
    "harmonics",
    "amplitude",
    "rate",
    "power",
    "phase_only",
    "starts",
    "seed",
    "collocation",
    "model",
    "max_iter",
    "tolerance",
    "continuation",
    "samples",
    "ladder",
    "target_velocity",
    "method",
    "agree",
    "certify",
    "certify_gap",
    "certify_seconds",
    "certify_nodes",
    "direction",
    "axis",
    "target_twist",
)


def _twist_keys(table: dict[str, Any], objective: str, tree: bool) -> dict[str, tuple[float, ...] | None]:
    """``direction``, ``axis`` and ``target_twist`` of a tree swimmer's objective (docs/tree-optimisation.md).

    Which keys an objective needs on which swimmer is the objective registry's
    (:func:`optstroke.optimise.core.objective_words.check_keys`); here the vectors are read and checked.
    """
    out: dict[str, tuple[float, ...] | None] = {"direction": None, "axis": None, "target_twist": None}
    check_keys(objectives.named(objective), table, tree)
    for key, size in (("direction", 3), ("axis", 3), ("target_twist", 6)):
        if key not in table:
            continue
        value = table[key]
        if not isinstance(value, list) or len(value) != size:
            raise ProblemError(f"optimise.{key}", f"must be a list of {size} numbers, got {value!r}")
        vector = tuple(number(f"optimise.{key}[{i}]", x) for i, x in enumerate(value))
        if not any(vector):
            raise ProblemError(f"optimise.{key}", "must not be zero")
        out[key] = vector
    return out


def parse_optimise(table: dict[str, Any], n_arms: int, tree: bool = False) -> OptimiseSettings:
    """Validate the ``[optimise]`` table (``tree``: the swimmer is a tree, with the twist objectives).

    The checks of every setting are :class:`OptimiseSettings`', as in the Python API; here only what needs
    the swimmer: one value per arm, and the tree keys.
    """
    unknown_keys(table, OPTIMISE_KEYS, "optimise")
    if tree:  # a line-only key is named first, before the objective's keys (optstroke.line_only)
        line_only.refuse_on_tree([f"optimise.{k}" for k in OPTIMISE_KEYS if k in table and table[k] is not False])
    given = {key: table[key] for key in OPTIMISE_KEYS if key in table}
    # the objective first, so that a mistyped objective is named before anything that depends on it
    objective = objectives.named(given.get("objective", "velocity")).name
    given.update(_twist_keys(table, objective, tree))
    for key in ("amplitude", "rate"):
        if key in given:
            given[key] = check_per_arm(f"optimise.{key}", given[key], n_arms)
    settings = OptimiseSettings(**given)
    if settings.certify:
        check_certifiable(settings)
    return settings.for_arms(n_arms)


__all__ = [
    "OPTIMISE_KEYS",
    "parse_optimise",
]
