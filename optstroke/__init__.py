"""optstroke: stroke optimisation for N-sphere low-Reynolds-number micro-swimmers.

The leading-order theory follows V. A. Vladimirov, "On self-propulsion of N-sphere
micro-robot"; conventions are those of the project's physics notes (see README).
Public names are re-exported here and resolved lazily, so ``import optstroke`` is cheap;
``optstroke.optimise`` is the optimiser package, callable as its ``optimise`` function (docs/units.md).
"""

from __future__ import annotations

import importlib
from typing import Any

from optstroke import blas_threads  # noqa: F401  (first: one BLAS thread before numpy or casadi load)
from optstroke.errors import (
    ContactError,
    IgnoredSettingWarning,
    IllPosedError,
    OptstrokeError,
    OutputExistsError,
    ProblemError,
    SolverError,
)
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke, harmonic_stroke
from optstroke.version import __version__

#: public name -> module that defines it (imported on first use)
_LAZY = {
    "leading_order": "optstroke.physics.line.leading_order",
    "velocity_coefficient": "optstroke.physics.line.leading_order",
    "velocity_coefficient_triplet": "optstroke.physics.line.leading_order",
    "velocity_coefficient_matrix": "optstroke.physics.line.leading_order",
    "power_coefficient": "optstroke.physics.line.leading_order",
    "efficiency_coefficient": "optstroke.physics.line.leading_order",
    "exact": "optstroke.physics.line.exact",
    "trajectories": "optstroke.physics.line.exact",
    "Limits": "optstroke.optimise.core.limits",
    "Status": "optstroke.optimise.core.status",
    "OptimiseSettings": "optstroke.optimise.core.settings",
    "OptimisationResult": "optstroke.optimise.core.result",
    "velocity_per_power_bound": "optstroke.optimise.leading.eigen",
    "block_ascent": "optstroke.optimise.leading.convex",
    "Problem": "optstroke.io.problem",
    "load_problem": "optstroke.io.problem",
    "evaluate_problem": "optstroke.app.evaluation",
    "solve_problem": "optstroke.app.solve",
    "write_solution": "optstroke.app.solve",
    "run_sweep": "optstroke.app.sweep",
    "sweep_problem": "optstroke.app.sweep_report",
    "reproduce": "optstroke.reproductions.registry",
}

__all__ = [
    "ContactError",
    "FourierStroke",
    "IgnoredSettingWarning",
    "IllPosedError",
    "OptstrokeError",
    "OutputExistsError",
    "ProblemError",
    "SolverError",
    "Swimmer",
    "__version__",
    "harmonic_stroke",
    "optimise",
    *sorted(_LAZY),
]


def __getattr__(name: str) -> Any:
    """Import a public name from its module on first use (PEP 562)."""
    if name == "optimise":
        return importlib.import_module("optstroke.optimise")
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'optstroke' has no attribute {name!r}")
