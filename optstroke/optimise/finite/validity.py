"""Keep finite-amplitude optimisation inside each model's range of validity (docs/models.md).

A model is valid where the smallest eigenvalue of its normalised matrix (resistance for
``friction``, mobility for ``oseen`` and ``rpy``; physics notes, "Finite-amplitude (exact) model")
stays above its validity threshold (:mod:`optstroke.physics.hydro`). IPOPT sees this as
smooth constraints at the quadrature samples; the fine check scales a stroke into the region.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from optstroke.errors import ProblemError
from optstroke.optimise.finite.force_balance import line_matrix
from optstroke.physics.hydro import registry
from optstroke.physics.line.exact import model_validity, smallest_eigenvalues
from optstroke.physics.line.leading_order import from_vector
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke, sample_times

#: Times at which the validity of a reported stroke is checked (as the reported quadrature).
CHECK_SAMPLES = 1024


def constrained(model: str) -> bool:
    """True when the optimiser needs validity constraints (RPY is positive definite wherever spheres do not touch)."""
    return registry.lookup(model).validity_threshold > 0.0


def pivot_function(n: int, eps: float, delta: float, model: str) -> Any:
    """CasADi function ``(lt, R, L) -> pivots (N,)`` for N spheres: all pivots >= 0 iff ``B - threshold I`` is PSD.

    ``B`` is the normalised matrix of :func:`~optstroke.physics.line.exact.normalised_matrices` at the
    shape ``L + eps lt`` with radii ``R``; the pivots are those of its LDL^T factorisation without pivoting
    (Sylvester), smooth functions of the shape and the geometry while the matrix is positive definite.
    """
    import casadi as ca

    threshold = registry.lookup(model).validity_threshold
    lt = ca.SX.sym("lt", n - 1)
    r = ca.SX.sym("r", n)
    arms = ca.SX.sym("l", n - 1)
    full = line_matrix(n, eps, delta, model, lt, r, arms)
    b: list[list[Any]] = [[full[i, k] - (threshold if i == k else 0.0) for k in range(n)] for i in range(n)]
    pivots = []
    for j in range(n):  # Schur complements, in place
        pivots.append(b[j][j])
        for i in range(j + 1, n):
            f = b[i][j] / b[j][j]
            for k in range(j + 1, n):
                b[i][k] = b[i][k] - f * b[j][k]
    return ca.Function("validity_pivots", [lt, r, arms], [ca.vertcat(*pivots)])


def validity_pivots(swimmer: Swimmer, model: str) -> Any:
    """CasADi function ``lt (N-1,) -> pivots (N,)`` of :func:`pivot_function` for this swimmer's geometry."""
    import casadi as ca

    eps, delta = swimmer.eps, swimmer.delta
    if eps is None or delta is None:
        raise ProblemError("swimmer.eps", "the finite-amplitude models need swimmer.eps and swimmer.delta")
    lt = ca.SX.sym("lt", swimmer.n_arms)
    full = pivot_function(swimmer.n_spheres, eps, delta, model)
    return ca.Function("validity_pivots", [lt], [full(lt, ca.DM(swimmer.radius_array), ca.DM(swimmer.arm_array))])


def require_valid_at_rest(swimmer: Swimmer, model: str) -> None:
    """Refuse a model that is outside its range of validity with the spheres at rest.

    Raises
    ------
    ProblemError
        Naming ``swimmer.delta``, the eigenvalue and the threshold.
    """
    rest = FourierStroke(np.zeros((swimmer.n_arms, 1)), np.zeros((swimmer.n_arms, 1)))
    lam = float(smallest_eigenvalues(swimmer, rest, model, np.zeros(1))[0])
    threshold = registry.lookup(model).validity_threshold
    if lam <= threshold:
        raise ProblemError(
            "swimmer.delta",
            f"the {model} model is not valid for this swimmer even at rest (smallest eigenvalue of its normalised"
            f" matrix {lam:.4f}, below {threshold:g}); lower delta, lengthen the arms, or use"
            f" model = {_always_valid()}",
        )


def _always_valid() -> str:
    """The registered models valid wherever spheres do not overlap (threshold 0), as ``'rpy'`` or a list."""
    names = [m.name for m in registry.models() if m.validity_threshold == 0.0 and not m.collinear_only]
    return " or ".join(repr(n) for n in names) if names else "another model"


def valid_scale(swimmer: Swimmer, stroke: FourierStroke, model: str, samples: int = CHECK_SAMPLES) -> float:
    """Largest ``0 <= s <= 1`` (to 1e-9) with ``s * stroke`` valid at ``samples`` times (the rest must be valid)."""
    tau = sample_times(samples)
    threshold = registry.lookup(model).validity_threshold

    def ok(s: float) -> bool:
        return bool(np.min(smallest_eigenvalues(swimmer, stroke.scaled(s), model, tau)) > threshold)

    if ok(1.0):
        return 1.0
    low, high = 0.0, 1.0
    while high - low > 1e-9:
        mid = 0.5 * (low + high)
        low, high = (mid, high) if ok(mid) else (low, mid)
    return low


Assess = Callable[[str, np.ndarray, np.ndarray], tuple[np.ndarray, float, float | None, float]]


def valid_assess(swimmer: Swimmer, model: str, assess: Assess, value: Callable[[np.ndarray], float]) -> Assess:
    """Wrap an assessor of :func:`~optstroke.optimise.core.multistart.run_starts`: scale its point into the valid
    region."""

    def wrapped(kind: str, x0: np.ndarray, x_raw: np.ndarray) -> tuple[np.ndarray, float, float | None, float]:
        x, scored, raw_value, scale = assess(kind, x0, x_raw)
        s = valid_scale(swimmer, from_vector(x, swimmer.n_arms), model)
        if s < 1.0:
            x = x * s
            scored, scale = value(x), scale * s
        return x, scored, raw_value, scale

    return wrapped


def validity_record(swimmer: Swimmer, stroke: FourierStroke, model: str) -> dict[str, object]:
    """The ``model_validity`` block of result.json for a stroke."""
    return {**model_validity(swimmer, stroke, model, CHECK_SAMPLES).to_dict(), "samples": CHECK_SAMPLES}
