"""Choose the formulation for a problem: the one entry point above the formulations.

Leading order: Fourier (velocity or efficiency), phase-only, or least power; otherwise a
finite-amplitude model. Nothing below this module imports it.
"""

from __future__ import annotations

import warnings

from optstroke.errors import IgnoredSettingWarning, ProblemError
from optstroke.optimise.core.result import OptimisationResult
from optstroke.optimise.core.scaling import scaled_problem, unit_of, unscaled_result
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.finite.line import optimise_exact
from optstroke.optimise.leading.fourier import optimise_fourier
from optstroke.optimise.leading.least_power import optimise_min_power
from optstroke.optimise.leading.phase_only import optimise_phases
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke


def optimise(
    swimmer: Swimmer,
    settings: OptimiseSettings,
    ladder: list[int] | None = None,
    initial: FourierStroke | None = None,
    workers: int | None = None,
) -> OptimisationResult:
    """Best stroke of the problem: leading order (Fourier, phase-only, least power) or a finite-amplitude model.

    Parameters
    ----------
    swimmer
        The swimmer.
    settings
        Objective, limits and solver settings.
    ladder
        Optional continuation ladder in K (Fourier strokes at leading order).
    initial
        Optional extra first start, e.g. a stored stroke (``[stroke] from``); kind ``initial``.
    workers
        Worker processes for the multistart (default: 1 at leading order, the cores on a model). The result is
        the same for any number of workers.

    Raises
    ------
    ProblemError
        For settings that do not fit the swimmer (e.g. one amplitude per arm of another swimmer), with the
        messages of the problem-file checks.
    """
    if not isinstance(settings, OptimiseSettings):
        raise ProblemError("optimise", f"must be an optstroke.OptimiseSettings, got {type(settings).__name__}")
    settings = settings.for_arms(swimmer.n_arms)
    s = unit_of(swimmer, settings)
    if s != 1.0:  # solve in units of the largest amplitude: the result scales exactly with it (docs/units.md)
        scaled_swimmer, scaled, start = scaled_problem(swimmer, settings, initial, s)
        result = optimise(scaled_swimmer, scaled, ladder, start, workers)
        return unscaled_result(result, s, settings)
    if initial is not None and initial.n_arms != swimmer.n_arms:
        raise ProblemError(
            "stroke", f"has {initial.n_arms} arms, but the swimmer has {swimmer.n_arms}; give a stroke of this swimmer"
        )
    if settings.model != "leading":
        if settings.method == "ipopt":
            warnings.warn(
                "optimise.method = 'ipopt' is ignored on a finite-amplitude model: its solver is the sequential LP"
                " on the model's quadrature, polished by IPOPT and cross-checked by IPOPT from the leading-order"
                " optimum (solver.method says which won)",
                IgnoredSettingWarning,
                stacklevel=2,
            )
        return optimise_exact(swimmer, settings, initial, workers=workers)
    if settings.objective == "power":
        return optimise_min_power(swimmer, settings, initial, workers=workers)
    if settings.phase_only:
        return optimise_phases(swimmer, settings, initial)
    return optimise_fourier(swimmer, settings, ladder, initial, workers=workers)
