"""IPOPT from the interior point's efficiency optimum: the efficiency's cross-check by the NLP solver.

The interior-point method (:mod:`optstroke.optimise.leading.interior_point`) solves the efficiency; IPOPT (CasADi) then
re-solves the collocation problem from its optimum. Both points are scaled to hold the limits at every time and
compared: IPOPT must find no better stroke (to 1e-6), and a better one it finds is reported instead.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from optstroke.optimise.core.limits import Limits, continuous_scale, feasible_scale
from optstroke.optimise.core.status import Status
from optstroke.physics.forms import Forms
from optstroke.physics.line.leading_order import from_vector

#: IPOPT iterations of the check: from the optimum it needs 5-20 (it starts without the interior point's multipliers).
CHECK_ITERATIONS = 60
#: Relative gain above which IPOPT's point replaces the interior point's.
CHECK_GAIN = 1e-12


class CollocationNLP(Protocol):
    """What the check needs of :class:`optstroke.optimise.leading.fourier.FourierNLP`."""

    build_seconds: float

    def solve(self, x0: np.ndarray) -> tuple[np.ndarray, Status, str, int, float]: ...


def ipopt_check(
    swimmer: Forms,
    limits: Limits,
    nlp: CollocationNLP,
    x_ipm: np.ndarray,
    value: Callable[[np.ndarray], float],
    fine: int,
) -> dict[str, Any]:
    """Re-solve with IPOPT from the interior point's optimum ``x_ipm`` (it holds the limits at every time).

    Returns the ``method_check`` block: IPOPT's value scaled into the limits at every time (on ``fine`` points
    and at the exact peaks) against the interior point's, their relative difference, ``agrees`` (IPOPT finds no
    stroke better by more than 1e-6), ``improves`` (IPOPT's point is better: it is reported), and the points
    ``x`` (scaled) and ``x_raw`` (as solved).
    """
    t0 = time.perf_counter()

    def into(x: np.ndarray) -> float:
        stroke = from_vector(x, swimmer.n_arms)
        return min(feasible_scale(swimmer, stroke, limits, fine), continuous_scale(stroke, limits))

    ipm_value = value(x_ipm * into(x_ipm))
    x_raw, status, ret, iters, secs = nlp.solve(x_ipm)
    if not np.all(np.isfinite(x_raw)):
        x_raw = x_ipm
    x = x_raw * into(x_raw)
    checked = value(x)
    return {
        "method": "ipopt (casadi) on the collocation grid, from the interior point's optimum",
        "value": checked,
        "collocation_value": value(x_raw),
        "interior_point_value": ipm_value,
        **ipopt_verdict(checked, ipm_value, (x_raw, status, ret, iters, secs), CHECK_GAIN),
        "x": x,
        "x_raw": x_raw,
        "build_seconds": nlp.build_seconds,
        "seconds_total": time.perf_counter() - t0,
    }


def ipopt_verdict(
    checked: float, reference: float, solve: tuple[np.ndarray, Status, str, int, float], gain: float
) -> dict[str, Any]:
    """What an IPOPT check says of the solver's value ``reference`` (both within the limits at every time).

    ``solve`` is IPOPT's outcome (point, status, return status, iterations, seconds) and ``checked`` the value of
    its point. ``agrees``: IPOPT finds no stroke better by more than 1e-6; ``improves``: IPOPT converged to a
    stroke better by more than ``gain`` (relative).
    """
    _, status, ret, iters, secs = solve
    difference = (checked - reference) / max(abs(reference), 1e-300)
    return {
        "status": str(status),
        "return_status": ret,
        "iterations": iters,
        "seconds": secs,
        "relative_difference": difference,  # of the values within the limits at every time
        "agrees": bool(difference <= 1e-6),  # IPOPT finds no better stroke within the limits
        "improves": bool(status.success and checked > reference * (1 + gain)),
    }
