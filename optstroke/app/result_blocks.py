"""The blocks of result.json that every solve writes alike, for a swimmer on a line or a tree."""

from __future__ import annotations

from typing import Any

from optstroke.io.problem import Problem
from optstroke.optimise.core.result import OptimisationResult


def run_blocks(problem: Problem, swimmer: Any, settings: Any, result: OptimisationResult) -> dict[str, Any]:
    """``swimmer``, ``normalisation`` (when the problem was rescaled), ``settings``, ``limits``,
    ``constraint_check`` and ``solver``, in that order."""
    data: dict[str, Any] = {"swimmer": swimmer.to_dict()}
    if problem.normalisation is not None:
        data["normalisation"] = problem.normalisation.to_dict()
    data["settings"] = settings.to_dict()
    data["limits"] = result.limits.to_dict()
    data["constraint_check"] = result.check
    data["solver"] = result.solver_block()
    return data
