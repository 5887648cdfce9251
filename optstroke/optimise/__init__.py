"""The optimisers: limits, IPOPT multistart, one module per formulation, convex cross-checks.

``optimise`` (in :mod:`optstroke.optimise.dispatch`) chooses the formulation; this package is callable as that
function, so ``from optstroke import optimise; optimise(swimmer, settings)`` works. Names resolve lazily.
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import Any

_LAZY = {
    "optimise": "optstroke.optimise.dispatch",
    "optimise_design": "optstroke.optimise.dispatch",
    "OptimiseSettings": "optstroke.optimise.core.settings",
    "check_well_posed": "optstroke.optimise.core.settings",
    "OptimisationResult": "optstroke.optimise.core.result",
    "StartRecord": "optstroke.optimise.core.result",
    "FourierNLP": "optstroke.optimise.leading.fourier",
    "optimise_fourier": "optstroke.optimise.leading.fourier",
    "PhaseNLP": "optstroke.optimise.leading.phase_only",
    "optimise_phases": "optstroke.optimise.leading.phase_only",
    "optimise_min_power": "optstroke.optimise.leading.least_power",
    "optimise_exact": "optstroke.optimise.finite.line",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    """Import ``name`` from its module on first use (PEP 562)."""
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'optstroke.optimise' has no attribute {name!r}")


class _CallablePackage(types.ModuleType):
    """The package, callable as :func:`optstroke.optimise.dispatch.optimise` (``from optstroke import optimise``)."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return importlib.import_module("optstroke.optimise.dispatch").optimise(*args, **kwargs)


sys.modules[__name__].__class__ = _CallablePackage
