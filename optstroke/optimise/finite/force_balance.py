"""The finite-amplitude force balance at one time as a CasADi function, for the optimisers.

The model's matrix on a line, entry by entry from its pair term
(:func:`optstroke.physics.hydro.matrices.line_normalised_entries`), as in :mod:`optstroke.physics.line.exact`,
with the radii and mean arms as symbols.
"""

from __future__ import annotations

from typing import Any

from optstroke.physics.hydro import registry
from optstroke.physics.hydro.matrices import line_normalised_entries


def line_matrix(n: int, eps: float, delta: float, model: str, lt: Any, r: Any, arms: Any) -> Any:
    """The normalised matrix ``B`` (N, N) of a model at the shape ``arms + eps lt``, radii ``r`` (CasADi SX)."""
    import casadi as ca

    pos = [ca.SX(0)]
    for alpha in range(n - 1):
        pos.append(pos[-1] + arms[alpha] + eps * lt[alpha])
    entries = line_normalised_entries(registry.lookup(model), [r[i] for i in range(n)], pos, delta)
    b = ca.SX(n, n)
    for i in range(n):
        for j in range(n):
            b[i, j] = entries[i][j]
    return b


def model_sample_function(n: int, eps: float, delta: float, model: str) -> Any:
    """CasADi function ``(lt, dlt, R, L) -> (x_1t, power)`` at one time on a finite-amplitude model.

    The same force balance as :mod:`optstroke.physics.line.exact` (the model's friction matrix
    ``A = D^1/2 B D^1/2`` for a resistance, the mobility ``M = D^-1/2 B D^-1/2`` for a mobility), with the
    radii and mean arms as symbols so that IPOPT can differentiate them.
    """
    import casadi as ca

    r = ca.SX.sym("r", n)
    l = ca.SX.sym("l", n - 1)
    lt = ca.SX.sym("lt", n - 1)
    dlt = ca.SX.sym("dlt", n - 1)
    rate = [ca.SX(0)]
    for alpha in range(n - 1):
        rate.append(rate[-1] + eps * dlt[alpha])
    shape_rate = ca.vertcat(*rate)
    b = line_matrix(n, eps, delta, model, lt, r, l)
    root = ca.sqrt(r)
    if registry.lookup(model).kind == "resistance":
        a_mat = b * ca.mtimes(root, root.T)
        row = ca.mtimes(ca.DM.ones(1, n), a_mat)
        x1t = -ca.mtimes(row, shape_rate) / ca.sum2(row)
        xt = x1t + shape_rate
        power = ca.mtimes([xt.T, a_mat, xt])
    else:
        mob = b / ca.mtimes(root, root.T)
        w = ca.solve(mob, ca.DM.ones(n, 1))
        x1t = -ca.mtimes(w.T, shape_rate) / ca.sum1(w)
        xt = x1t + shape_rate
        power = ca.mtimes(xt.T, ca.solve(mob, xt))
    return ca.Function("sample", [lt, dlt, r, l], [x1t, power])
