"""What an optimiser returns: the best stroke, every start's record, and the limit check.

Shared by every formulation; ``orient_forward`` applies the time-reversal symmetry of the
physics notes (``b -> -b`` flips the sign of ``v`` and leaves ``e`` unchanged).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from optstroke.optimise.core.limits import Limits
from optstroke.optimise.core.status import Status
from optstroke.physics.forms import Forms
from optstroke.physics.line.leading_order import velocity_coefficient
from optstroke.physics.stroke import FourierStroke

FINE_FACTOR = 10
"""The limits are checked on a grid this many times finer than the collocation grid."""

METHOD_NAMES = {
    "ipopt": "ipopt (casadi)",
    "slp": "sequential LP (highspy), confirmed by ipopt (casadi)",
    "slp+ipopt": "sequential LP (highspy), polished by ipopt (casadi)",
    "eigen": "generalised eigenvalue problem (scipy): exact, no limit is active",
    "ipm": "primal-dual interior-point method (numpy), exact Hessian, tracked peak rows",
    "ipm+ipopt": "primal-dual interior-point method (numpy), bettered by ipopt's check (casadi)",
}

FEASIBILITY_TOLERANCE = 1e-9
"""Largest relative excess over a limit, on the fine grid, of a stroke that is reported."""


@dataclass
class StartRecord:
    """Outcome of one IPOPT start."""

    harmonics: int
    start: int
    kind: str
    status: Status
    return_status: str
    value: float
    iterations: int
    seconds: float
    collocation_value: float | None = None
    feasibility_scale: float = 1.0

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form."""
        out = dict(self.__dict__)
        out["status"] = str(self.status)
        return out


@dataclass
class OptimisationResult:
    """The best stroke found, with every start's outcome and the limit check."""

    objective: str
    value: float
    status: Status
    stroke: FourierStroke
    limits: Limits
    starts: list[StartRecord]
    ladder: list[dict[str, Any]]
    check: dict[str, Any]
    seconds: float
    build_seconds: float
    iterations: int
    phase_differences: list[float] | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    method: str = "ipopt"
    method_check: dict[str, Any] | None = None
    stroke_found: bool = True  # False: no stroke met every constraint, ``stroke`` is a placeholder

    @property
    def feasible(self) -> bool:
        """True when ``stroke`` is a solution: found, and within every limit on the fine grid."""
        return self.stroke_found and float(self.check.get("largest_violation", np.inf)) <= FEASIBILITY_TOLERANCE

    def solver_block(self) -> dict[str, Any]:
        """The ``solver`` block of result.json.

        ``method`` names what produced the reported optimum: ``ipopt``, ``slp`` (the
        sequential LP, confirmed by IPOPT) or ``slp+ipopt`` (IPOPT's polish improved on it);
        ``method_check`` holds the other method's result as a cross-check.
        """
        return {
            "name": METHOD_NAMES[self.method],
            "method": self.method,
            "method_check": self.method_check,
            "seconds": self.seconds,
            "build_seconds": self.build_seconds,
            "iterations": self.iterations,
            "starts": [s.to_dict() for s in self.starts],
            "ladder": self.ladder,
        }


def orient_forward(stroke: FourierStroke, swimmer: Forms) -> FourierStroke:
    """Time-reverse a stroke (``b -> -b``) if its velocity is negative; efficiency is unchanged."""
    if velocity_coefficient(swimmer, stroke) < 0:
        return FourierStroke(stroke.cos, -stroke.sin)
    return stroke
