"""Settings of ``[design]`` (geometry co-design), validated once, and the co-design refusals.

Kept apart from :mod:`optstroke.optimise.design.codesign` so that reading a problem file stays cheap.
Units follow the physics notes, "Geometry co-design": the size normalisation says what R is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from optstroke.errors import IllPosedError, ProblemError
from optstroke.optimise.core import objectives
from optstroke.optimise.core.objectives import Shape
from optstroke.optimise.core.settings import OptimiseSettings, check_well_posed
from optstroke.physics.line.swimmer import Swimmer

SIZES = ("mean_radius", "volume", "none")
TOTAL_LENGTHS = ("fixed", "free")

SIZE_MEANING = {
    "mean_radius": "radii in units of the mean radius: sum R_i = N; delta = 3 R / (2 L) with R the mean radius",
    "volume": "radii in units of the radius whose cube is the mean of R_i^3: sum R_i^3 = N (same material);"
    " delta = 3 R / (2 L) with that R",
    "none": "radii free within their bounds, in the units of swimmer.radii; delta refers to a radius of 1",
}


@dataclass(frozen=True)
class DesignSettings:
    """Settings of ``[design]``, validated once (:func:`optstroke.io.problem.parse_design`).

    Attributes
    ----------
    radii
        ``(low, high)`` per sphere; ``low == high`` fixes the radius.
    arms
        ``(low, high)`` per arm; ``low == high`` fixes the arm, ``low == 0`` means no lower
        bound and ``high == inf`` no upper bound.
    total_length
        ``"fixed"``: ``sum L_alpha = N - 1`` (the mean arm is the unit of length), or ``"free"``.
    size
        ``"mean_radius"`` (``sum R_i = N``), ``"volume"`` (``sum R_i^3 = N``) or ``"none"``.
    starts
        Geometry starts of the joint IPOPT problem: the homogeneous swimmer, the given one, and
        random geometries within the bounds.
    """

    radii: tuple[tuple[float, float], ...]
    arms: tuple[tuple[float, float], ...]
    total_length: str = "fixed"
    size: str = "mean_radius"
    starts: int = 4

    @property
    def free_radii(self) -> np.ndarray:
        """Mask of the radii that the optimiser may change."""
        return np.array([lo < hi for lo, hi in self.radii])

    @property
    def free_arms(self) -> np.ndarray:
        """Mask of the arms that the optimiser may change."""
        return np.array([lo < hi for lo, hi in self.arms])

    @property
    def size_constrained(self) -> bool:
        """True when the size normalisation is imposed (some radius free and ``size != "none"``)."""
        return self.size != "none" and bool(self.free_radii.any())

    @property
    def length_constrained(self) -> bool:
        """True when ``sum L = N - 1`` is imposed (some arm free and ``total_length = "fixed"``)."""
        return self.total_length == "fixed" and bool(self.free_arms.any())

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the geometry vector ``(R_1..R_N, L_1..L_{N-1})``."""
        lo = np.array([b[0] for b in self.radii] + [b[0] for b in self.arms], float)
        hi = np.array([b[1] for b in self.radii] + [b[1] for b in self.arms], float)
        return lo, hi

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (an infinite upper bound becomes None)."""
        return {
            "radii": [list(b) for b in self.radii],
            "arms": [[lo, hi if math.isfinite(hi) else None] for lo, hi in self.arms],
            "total_length": self.total_length,
            "size": self.size,
            "starts": self.starts,
        }


#: The objective shapes co-design optimises (its joint NLP maximises ``f(v, p, rho)`` of a line): v and e.
DESIGN_SHAPES = (Shape.QUADRATIC, Shape.RATIO)


def design_refusal(objective: str, phase_only: bool) -> ProblemError | None:
    """Why co-design does not cover this objective or these strokes (the one rule, for the problem file and the
    co-design formulation's ``accepts``), or None."""
    registered = objectives.named(objective)
    if registered.shape not in DESIGN_SHAPES or not registered.on_line:
        covered = [o for o in objectives.names(line=True) if objectives.named(o).shape in DESIGN_SHAPES]
        return ProblemError(
            "optimise.objective",
            f"co-design optimises {' or '.join(covered)}; for least power use optimise-stroke frontier without"
            " [design]",
        )
    if phase_only:
        return ProblemError("optimise.phase_only", "co-design optimises Fourier strokes; set phase_only = false")
    return None


def check_design(swimmer: Swimmer, settings: OptimiseSettings, design: DesignSettings) -> None:
    """Refuse co-design problems that have no optimum or that co-design does not cover.

    Raises
    ------
    IllPosedError
        For a free arm without a lower bound when the no-contact rule cannot bound the gap
        (no ``swimmer.eps`` and ``swimmer.delta``): the triplet weights grow like ``1/L^2``.
    ProblemError
        For objectives or options that co-design does not support.
    """
    refusal = design_refusal(settings.objective, settings.phase_only)
    if refusal is not None:
        raise refusal
    check_well_posed(settings)
    for alpha, (lo, hi) in enumerate(design.arms):
        if lo < hi and lo <= 0.0 and not swimmer.has_scales:
            raise IllPosedError(
                f"design.arms[{alpha}]",
                "has no lower bound, and shrinking an arm raises the triplet weights like 1/L^2, so the problem has"
                " no optimum; give a bound [low, high] with low > 0, or swimmer.eps and swimmer.delta so that the"
                " no-contact rule bounds the gaps",
            )
    if settings.model != "leading" and not swimmer.has_scales:
        raise ProblemError("swimmer.eps", f"model {settings.model!r} needs swimmer.eps and swimmer.delta")
