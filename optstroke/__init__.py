"""optstroke: stroke optimisation for N-sphere low-Reynolds-number micro-swimmers.

The leading-order theory follows V. A. Vladimirov, "On self-propulsion of N-sphere
micro-robot"; conventions are those of the project's physics notes (see README).
"""

from __future__ import annotations

from optstroke.errors import (
    ContactError,
    IllPosedError,
    OptstrokeError,
    OutputExistsError,
    ProblemError,
    SolverError,
)
from optstroke.stroke import FourierStroke, harmonic_stroke
from optstroke.swimmer import Swimmer
from optstroke.theory import (
    efficiency_coefficient,
    power_coefficient,
    velocity_coefficient,
    velocity_coefficient_matrix,
    velocity_coefficient_triplet,
)

__version__ = "0.1.0"

__all__ = [
    "ContactError",
    "FourierStroke",
    "IllPosedError",
    "OptstrokeError",
    "OutputExistsError",
    "ProblemError",
    "SolverError",
    "Swimmer",
    "__version__",
    "efficiency_coefficient",
    "harmonic_stroke",
    "power_coefficient",
    "velocity_coefficient",
    "velocity_coefficient_matrix",
    "velocity_coefficient_triplet",
]
