"""The joint co-design NLP: stroke coefficients, radii and mean arms in one CasADi/IPOPT problem.

The leading-order velocity and power are written symbolically (eqs. G, tilde-xC; physics notes,
"Geometry co-design"); finite-amplitude models enter through their per-sample force balance.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from optstroke.optimise.core import objectives
from optstroke.optimise.core.limits import Limits, linear_constraints
from optstroke.optimise.core.multistart import casadi_sparse, ipopt_options, run_ipopt
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.core.status import Status
from optstroke.optimise.design.settings import DesignSettings
from optstroke.optimise.finite.force_balance import model_sample_function
from optstroke.optimise.finite.validity import constrained, pivot_function
from optstroke.physics.fourier_basis import grid_arm_basis
from optstroke.physics.line.swimmer import Swimmer

#: Gap kept between neighbouring spheres by the no-contact rule (units of L), as in :class:`Limits`.
CONTACT_MARGIN = 1e-3
#: Iteration cap of one joint IPOPT solve (starts that stall near a saddle are cut short).
MAX_JOINT_ITERATIONS = 500


def oscillation_map_symbolic(r: Any) -> Any:
    """``B``, the first N-1 columns of ``C^-1``, in closed form: ``B[i, a] = (P_a - rho [a >= i]) / rho``.

    ``P_a = R_1 + ... + R_a`` and ``rho = sum R_i`` (0-based ``i``, ``a``; eq. M-1 without its
    sign factor, results/paper-notes). Works on numpy arrays and CasADi symbols alike.
    """
    import casadi as ca

    n = r.shape[0]
    cum = ca.cumsum(r)
    rho = cum[n - 1]
    rows = []
    for i in range(n):
        rows.append(ca.horzcat(*[(cum[a] - (rho if a >= i else 0)) / rho for a in range(n - 1)]))
    return ca.vertcat(*rows)


def leading_order_symbolic(x: Any, r: Any, l: Any, harmonics: int) -> tuple[Any, Any, Any]:
    """CasADi ``(v, p, rho)`` of the coefficient vector ``x`` for radii ``r`` and arms ``l``.

    ``v = rho^-2 sum_{i<k<l} 2 R_i R_k R_l (1/L_ik^2 + 1/L_kl^2 - 1/L_il^2) <lt_ik d(lt_kl)/dtau>``
    (eqs. vel-self-prop-final+, G), with the correlations of the sphere offsets
    ``X_j = lt_1 + ... + lt_{j-1}`` in closed form; ``p = 1/2 sum_k k^2 sum_i R_i |B (a_k, b_k)|_i^2``.
    """
    import casadi as ca

    n = r.shape[0]
    na = n - 1
    k = harmonics
    coeff = ca.reshape(x, 2 * k, na).T  # row alpha: [a_1..a_K, b_1..b_K]
    a, b = coeff[:, :k], coeff[:, k:]
    offsets = ca.DM(np.tril(np.ones((n, na)), -1))
    xa, xb = ca.mtimes(offsets, a), ca.mtimes(offsets, b)
    kd = ca.DM(np.diag(np.arange(1.0, k + 1)))
    corr = 0.5 * (ca.mtimes([xa, kd, xb.T]) - ca.mtimes([xb, kd, xa.T]))  # <X_j dX_m/dtau>
    pos = [0]
    for alpha in range(na):
        pos.append(pos[-1] + l[alpha])
    rho = ca.sum1(r)
    v = 0
    for i in range(n):
        for j in range(i + 1, n):
            for m in range(j + 1, n):
                w = 1 / (pos[j] - pos[i]) ** 2 + 1 / (pos[m] - pos[j]) ** 2 - 1 / (pos[m] - pos[i]) ** 2
                # <lt_ij d(lt_jm)/dtau> = <(X_j - X_i) d(X_m - X_j)/dtau>, and <X_j dX_j/dtau> = 0
                v += 2 * r[i] * r[j] * r[m] * w * (corr[j, m] - corr[i, m] + corr[i, j])
    v = v / rho**2
    bmap = oscillation_map_symbolic(r)
    ya, yb = ca.mtimes(bmap, a), ca.mtimes(bmap, b)
    k2 = ca.DM(np.arange(1.0, k + 1) ** 2)
    p = 0.5 * ca.sum1(r * ca.mtimes(ya**2 + yb**2, k2))
    return v, p, rho


class DesignNLP:
    """The joint NLP over ``z = (x, R, L)``: stroke coefficients, radii and mean arms, built once.

    Constraints: the amplitude and rate limits on the collocation grid; with eps and delta the
    no-contact rule ``L_alpha + eps lt_alpha(tau_j) - (2 delta / 3)(R_alpha + R_{alpha+1}) >= margin``
    (linear in ``z``); the power budget; and the size and total-length normalisations.
    """

    def __init__(self, swimmer: Swimmer, settings: OptimiseSettings, design: DesignSettings) -> None:
        import casadi as ca

        t0 = time.perf_counter()
        self.swimmer, self.settings, self.design = swimmer, settings, design
        n, na, k = swimmer.n_spheres, swimmer.n_arms, settings.harmonics
        self.n_stroke = 2 * na * k
        self.points = settings.collocation_points_for(k)
        x = ca.MX.sym("x", self.n_stroke)
        r = ca.MX.sym("r", n)
        l = ca.MX.sym("l", na)
        if settings.model == "leading":
            xs, rs, ls = ca.SX.sym("x", self.n_stroke), ca.SX.sym("r", n), ca.SX.sym("l", na)
            v_s, p_s, rho_s = leading_order_symbolic(xs, rs, ls, k)
            v, p, rho = ca.Function("vp", [xs, rs, ls], [v_s, p_s, rho_s])(x, r, l)
            velocity, power_coeff = v, p
        else:
            eps, delta = swimmer.eps, swimmer.delta
            assert eps is not None and delta is not None
            m = settings.samples
            e, d = grid_arm_basis(k, m)
            coeffs = ca.reshape(x, 2 * k, na)
            lt = ca.mtimes(ca.DM(e), coeffs).T
            dlt = ca.mtimes(ca.DM(d), coeffs).T
            fmap = model_sample_function(n, eps, delta, settings.model).map(m)
            x1t, pw = fmap(lt, dlt, ca.repmat(r, 1, m), ca.repmat(l, 1, m))
            if constrained(settings.model):  # stay inside the model's range of validity at every sample
                pivots = pivot_function(n, eps, delta, settings.model).map(m)(
                    lt, ca.repmat(r, 1, m), ca.repmat(l, 1, m)
                )
                validity_rows = ca.reshape(pivots, -1, 1)
            mean_v, mean_p = ca.sum2(x1t) / m, ca.sum2(pw) / m
            rho = ca.sum1(r)
            velocity = mean_v / (eps**2 * delta)
            power_coeff = mean_p / eps**2
        rate = None if settings.rate is None else np.asarray(settings.rate, float)
        # amplitude and rate rows; the no-contact rows depend on the geometry and follow below
        a_mat, lbg, ubg = linear_constraints(Limits(np.asarray(settings.amplitude, float), rate), k, self.points)
        g = [ca.mtimes(casadi_sparse(a_mat), x)]
        lb: list[Any] = [lbg]
        ub: list[Any] = [ubg]
        if swimmer.has_scales:
            eps, delta = swimmer.eps, swimmer.delta
            assert eps is not None and delta is not None
            values = ca.DM(grid_arm_basis(k, self.points)[0])
            for alpha in range(na):
                lt_alpha = ca.mtimes(values, x[2 * k * alpha : 2 * k * (alpha + 1)])
                g.append(eps * lt_alpha + l[alpha] - (2 * delta / 3) * (r[alpha] + r[alpha + 1]))
                lb.append(np.full(self.points, CONTACT_MARGIN))
                ub.append(np.full(self.points, np.inf))
        if settings.power is not None:
            g.append(power_coeff)
            lb.append([-np.inf])
            ub.append([settings.power])
        if settings.model != "leading" and constrained(settings.model):
            g.append(validity_rows)
            lb.append(np.zeros(validity_rows.numel()))
            ub.append(np.full(validity_rows.numel(), np.inf))
        if design.size_constrained:
            g.append(ca.sum1(r) if design.size == "mean_radius" else ca.sum1(r**3))
            lb.append([float(n)])
            ub.append([float(n)])
        if design.length_constrained:
            g.append(ca.sum1(l))
            lb.append([float(na)])
            ub.append([float(na)])
        f = objectives.named(settings.objective).minimised(velocity, power_coeff, rho)
        z = ca.vertcat(x, r, l)
        opts = ipopt_options(settings, False)
        opts["ipopt.max_iter"] = min(settings.max_iter, MAX_JOINT_ITERATIONS)
        self.solver = ca.nlpsol("design", "ipopt", {"x": z, "f": f, "g": ca.vertcat(*g)}, opts)
        glo, ghi = design.bounds()
        self.lbx = np.concatenate([np.full(self.n_stroke, -np.inf), glo])
        self.ubx = np.concatenate([np.full(self.n_stroke, np.inf), ghi])
        self.lbg, self.ubg = np.concatenate(lb), np.concatenate(ub)
        self.build_seconds = time.perf_counter() - t0

    def split(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(x, R, L)`` of a joint vector."""
        n = self.swimmer.n_spheres
        return z[: self.n_stroke], z[self.n_stroke : self.n_stroke + n], z[self.n_stroke + n :]

    def solve(self, z0: np.ndarray) -> tuple[np.ndarray, Status, str, int, float]:
        """One IPOPT solve from ``z0``."""
        return run_ipopt(self.solver, z0, {"lbx": self.lbx, "ubx": self.ubx, "lbg": self.lbg, "ubg": self.ubg})


__all__ = ["CONTACT_MARGIN", "MAX_JOINT_ITERATIONS", "DesignNLP", "leading_order_symbolic", "oscillation_map_symbolic"]
