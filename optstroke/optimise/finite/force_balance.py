"""The finite-amplitude force balance at one time as a CasADi function, for the optimisers.

Friction (paper eqs. exact-1 to exact-1B), Oseen and RPY matrices as in
:mod:`optstroke.physics.line.exact`, with the radii and mean arms as symbols.
"""

from __future__ import annotations

from typing import Any


def model_sample_function(n: int, eps: float, delta: float, model: str) -> Any:
    """CasADi function ``(lt, dlt, R, L) -> (x_1t, power)`` at one time on a finite-amplitude model.

    The same force balance as :mod:`optstroke.physics.line.exact` (friction, Oseen or RPY
    matrices), with the radii and mean arms as symbols so that IPOPT can differentiate them.
    """
    import casadi as ca

    r = ca.SX.sym("r", n)
    l = ca.SX.sym("l", n - 1)
    lt = ca.SX.sym("lt", n - 1)
    dlt = ca.SX.sym("dlt", n - 1)
    pos = [ca.SX(0)]
    rate = [ca.SX(0)]
    for alpha in range(n - 1):
        pos.append(pos[-1] + l[alpha] + eps * lt[alpha])
        rate.append(rate[-1] + eps * dlt[alpha])
    shape_rate = ca.vertcat(*rate)
    if model == "friction":
        a_mat = ca.SX(n, n)
        for i in range(n):
            for j in range(n):
                a_mat[i, j] = r[i] if i == j else -delta * r[i] * r[j] / ca.fabs(pos[i] - pos[j])
        row = ca.mtimes(ca.DM.ones(1, n), a_mat)
        x1t = -ca.mtimes(row, shape_rate) / ca.sum2(row)
        xt = x1t + shape_rate
        power = ca.mtimes([xt.T, a_mat, xt])
    else:
        radius = (2 * delta / 3) * r
        mob = ca.SX(n, n)
        for i in range(n):
            for j in range(n):
                if i == j:
                    mob[i, j] = 1 / r[i]
                else:
                    d = ca.fabs(pos[i] - pos[j])
                    corr = 1 - (radius[i] ** 2 + radius[j] ** 2) / (3 * d**2) if model == "rpy" else 1
                    mob[i, j] = delta / d * corr
        w = ca.solve(mob, ca.DM.ones(n, 1))
        x1t = -ca.mtimes(w.T, shape_rate) / ca.sum1(w)
        xt = x1t + shape_rate
        power = ca.mtimes(xt.T, ca.solve(mob, xt))
    return ca.Function("sample", [lt, dlt, r, l], [x1t, power])
