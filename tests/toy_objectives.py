"""Toy objectives added as a new module, by the recipe of docs/contributing.md, "Add an objective".

Nothing in optstroke is edited to add them: a test registers one (``objectives.registered(...)``), and every part of
the engine (settings, problem files, dispatch, the Fourier formulation's IPOPT, result.json, ``evaluate``) takes it
from the registry.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from optstroke.optimise.core.objectives import Objective


@dataclass(frozen=True, eq=False)
class VelocityLessPower(Objective):
    """``v - weight p``: speed against the power it costs, as one number (degree 2 in the amplitude)."""

    weight: float = 0.2

    def combine(self, v: Any, p: Any, rho: Any) -> Any:
        """``v - weight p``."""
        return v - self.weight * p

    def partials(self, v: float, p: float, rho: float) -> tuple[float, float]:
        """``(1, -weight)``."""
        return 1.0, -self.weight


@dataclass(frozen=True, eq=False)
class VelocityPerPower(Objective):
    """``v / p``: velocity per power, which does not change with the stroke's size (degree 0)."""

    def combine(self, v: Any, p: Any, rho: Any) -> Any:
        """``v / p``."""
        return v / p

    def partials(self, v: float, p: float, rho: float) -> tuple[float, float]:
        """``(1 / p, -v / p^2)``."""
        return 1.0 / p, -v / p**2


#: ``v - 0.2 p`` of a line swimmer: maximised under the amplitude limits alone at any K (p grows like K^2, v like K).
VELOCITY_LESS_POWER = VelocityLessPower(
    "velocity_less_power",
    "maximise v - 0.2 p",
    symbol="v - 0.2 p",
    noun="velocity less power",
    physical="eps^2 (delta v - 0.2 p) in units of the velocity and the power",
    scales=(2, 0),
    on_model=("V / (eps^2 delta) - 0.2 P / eps^2", "V: mean velocity, P: mean power"),
)

#: ``v / p``, degree 0: its optimum is the same at any amplitude.
VELOCITY_PER_POWER = VelocityPerPower(
    "velocity_per_power",
    "maximise v / p",
    degree=0,
    symbol="v / p",
    noun="velocity per power",
    physical="V0 / P = delta v / p",
    scales=(0, 1),
    on_model=("(V / (eps^2 delta)) / (P / eps^2)", "V: mean velocity, P: mean power"),
)
