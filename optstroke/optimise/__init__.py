"""The optimisers: limits, IPOPT multistart, one module per formulation, convex cross-checks.

``optimise`` (in :mod:`optstroke.optimise.dispatch`) chooses the formulation. Names are
resolved lazily so that importing a submodule does not build the whole layer.
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "optimise": "optstroke.optimise.dispatch",
    "OptimiseSettings": "optstroke.optimise.settings",
    "check_well_posed": "optstroke.optimise.settings",
    "OptimisationResult": "optstroke.optimise.result",
    "StartRecord": "optstroke.optimise.result",
    "FourierNLP": "optstroke.optimise.fourier",
    "optimise_fourier": "optstroke.optimise.fourier",
    "PhaseNLP": "optstroke.optimise.phase_only",
    "optimise_phases": "optstroke.optimise.phase_only",
    "optimise_min_power": "optstroke.optimise.least_power",
    "optimise_exact": "optstroke.optimise.finite_amplitude",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    """Import ``name`` from its module on first use (PEP 562)."""
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'optstroke.optimise' has no attribute {name!r}")
