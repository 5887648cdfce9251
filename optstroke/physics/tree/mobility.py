"""Grand mobility and resistance of point spheres in 3D, from the model registry (:mod:`optstroke.physics.hydro`).

Code units (physics notes): velocity in ``omega L``, force in ``6 pi mu Rbar omega L``, lengths in L, radii
``R_i`` in Rbar, ``a_i = (2 delta / 3) R_i`` in L. Then ``M_ii = I / R_i`` and each model's pair block is
written once in its own module (``oseen``, ``rpy``, ``friction``, ...) and assembled by
:mod:`optstroke.physics.hydro.matrices`. On a line along ``e`` each reduces to the line models of
:mod:`optstroke.physics.line.exact`. Every function here is complex-safe (no ``abs`` or conjugate), so
complex-step derivatives go through it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from optstroke.errors import ProblemError
from optstroke.physics.hydro import registry
from optstroke.physics.hydro.environment import FREE_SPACE, Environment
from optstroke.physics.hydro.matrices import grand_mobility, grand_resistance, normalised_grand


def __getattr__(name: str) -> Any:
    """``TREE_MODELS``: the registered models' names, read from the registry when asked (kept for the API)."""
    if name == "TREE_MODELS":
        return registry.names()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def normalised_interaction(
    positions: np.ndarray, radii: np.ndarray, delta: float, model: str, environment: Environment = FREE_SPACE
) -> np.ndarray:
    """``D^1/2 M D^1/2`` (a mobility model) or ``D^-1/2 R D^-1/2`` (a resistance model), shape (..., 3s, 3s).

    Far apart this is the identity; its smallest eigenvalue measures how far the interactions have taken
    the model (its validity threshold, :attr:`~optstroke.physics.hydro.model.HydroModel.validity_threshold`).
    """
    return normalised_grand(registry.lookup(model, "model"), positions, radii, delta, environment)


def mobility_matrices(
    positions: np.ndarray, radii: np.ndarray, delta: float, model: str, environment: Environment = FREE_SPACE
) -> np.ndarray:
    """Grand translational mobility ``M`` (..., 3s, 3s) of torque-free spheres (a mobility model)."""
    hydro = registry.lookup(model, "model")
    if hydro.kind != "mobility":
        raise ProblemError("model", f"{model} is a {hydro.kind} model; use resistance_matrices")
    return grand_mobility(hydro, positions, radii, delta, environment)


def resistance_matrices(
    positions: np.ndarray, radii: np.ndarray, delta: float, model: str, environment: Environment = FREE_SPACE
) -> np.ndarray:
    """Grand resistance ``f = R u`` (..., 3s, 3s): ``M^-1`` for a mobility model, the model's own otherwise."""
    return grand_resistance(registry.lookup(model, "model"), positions, radii, delta, environment)
