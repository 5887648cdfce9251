"""Optimisation on the finite-amplitude models (``solve --model friction|oseen|rpy``).

The mean velocity and power are quadratures over ``samples`` equally spaced times of one
period; at each time the rigid velocity follows from force balance (translation
invariance), exactly as in :mod:`optstroke.physics.finite_amplitude`. CasADi builds the per-time map once in
SX and maps it over the samples; IPOPT starts from the leading-order optimum (and from
random points), under the same amplitude, rate and no-contact limits.

The reported value is the model's coefficient, ``V / (eps^2 delta)`` for the velocity and
``E / (eps^2 delta^2)`` for the efficiency, so that it compares directly with ``v`` and ``e``.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from optstroke.errors import ProblemError
from optstroke.optimise.fourier import optimise_fourier
from optstroke.optimise.limits import Limits, check_limits, feasible_scale, linear_constraints, time_matrices
from optstroke.optimise.multistart import ipopt_options, run_ipopt, run_starts, scaled_assess
from optstroke.optimise.result import FINE_FACTOR, OptimisationResult, orient_forward
from optstroke.optimise.settings import OptimiseSettings
from optstroke.optimise.status import Status, best
from optstroke.physics.finite_amplitude import exact
from optstroke.physics.leading_order import from_vector, to_vector
from optstroke.physics.stroke import FourierStroke, sample_times
from optstroke.physics.swimmer import Swimmer


def _sample_function(swimmer: Swimmer, model: str) -> Any:
    """CasADi function (lt, dlt) -> (x1t, power) at one time, for arm oscillations of shape (N-1,)."""
    import casadi as ca

    n = swimmer.n_spheres
    eps, delta = swimmer.eps, swimmer.delta
    assert eps is not None and delta is not None
    r = swimmer.radius_array
    lt = ca.SX.sym("lt", n - 1)
    dlt = ca.SX.sym("dlt", n - 1)
    lengths = swimmer.arm_array + eps * lt
    pos = [ca.SX(0)]
    rate = [ca.SX(0)]
    for a in range(n - 1):
        pos.append(pos[-1] + lengths[a])
        rate.append(rate[-1] + eps * dlt[a])
    shape_rate = ca.vertcat(*rate)  # S l_t
    if model == "friction":
        a_mat = ca.SX(n, n)
        for i in range(n):
            for k in range(n):
                a_mat[i, k] = r[i] if i == k else -delta * r[i] * r[k] / ca.fabs(pos[i] - pos[k])
        row = ca.mtimes(ca.DM.ones(1, n), a_mat)
        x1t = -ca.mtimes(row, shape_rate) / ca.sum2(row)
        xt = x1t + shape_rate
        power = ca.mtimes([xt.T, a_mat, xt])
    else:
        radius = (2 * delta / 3) * r
        mob = ca.SX(n, n)
        for i in range(n):
            for k in range(n):
                if i == k:
                    mob[i, k] = 1 / r[i]
                else:
                    d = ca.fabs(pos[i] - pos[k])
                    corr = 1 - (radius[i] ** 2 + radius[k] ** 2) / (3 * d**2) if model == "rpy" else 1
                    mob[i, k] = delta / d * corr
        w = ca.solve(mob, ca.DM.ones(n, 1))  # A^T I = A I (A symmetric)
        x1t = -ca.mtimes(w.T, shape_rate) / ca.sum1(w)
        xt = x1t + shape_rate
        power = ca.mtimes(xt.T, ca.solve(mob, xt))
    return ca.Function("sample", [lt, dlt], [x1t, power])


class ExactNLP:
    """Velocity or efficiency of a finite-amplitude model over Fourier coefficients, built once."""

    def __init__(self, swimmer: Swimmer, settings: OptimiseSettings, limits: Limits) -> None:
        import casadi as ca

        t0 = time.perf_counter()
        self.swimmer, self.settings, self.limits = swimmer, settings, limits
        k = settings.harmonics
        na = swimmer.n_arms
        self.points = settings.collocation_points_for(k)
        m = settings.samples
        e, d = time_matrices(k, sample_times(m))  # (M, 2K)
        x = ca.MX.sym("x", 2 * na * k)
        coeffs = ca.reshape(x, 2 * k, na)  # column alpha = arm alpha
        lt = ca.mtimes(ca.DM(e), coeffs).T  # (N-1, M)
        dlt = ca.mtimes(ca.DM(d), coeffs).T
        fmap = _sample_function(swimmer, settings.model).map(m)
        x1t, power = fmap(lt, dlt)
        eps, delta = swimmer.eps, swimmer.delta
        assert eps is not None and delta is not None
        v_model = ca.sum2(x1t) / m / (eps**2 * delta)
        p_mean = ca.sum2(power) / m
        e_model = swimmer.rho * (ca.sum2(x1t) / m) ** 2 / p_mean / (eps**2 * delta**2)
        f = -v_model if settings.objective == "velocity" else -e_model
        a, self.lbg, self.ubg = linear_constraints(limits, k, self.points)
        g = [ca.mtimes(ca.DM(a), x)]
        if limits.power is not None:
            g.append(p_mean / eps**2)
            self.lbg = np.append(self.lbg, -np.inf)
            self.ubg = np.append(self.ubg, limits.power)
        opts = ipopt_options(settings, False)
        self.solver = ca.nlpsol("exact", "ipopt", {"x": x, "f": f, "g": ca.vertcat(*g)}, opts)
        self.build_seconds = time.perf_counter() - t0

    def value(self, xvec: np.ndarray, samples: int = 1024) -> float:
        """The model coefficient of a coefficient vector (numpy quadrature of the physics layer)."""
        stroke = from_vector(xvec, self.swimmer.n_arms)
        return model_coefficient(self.swimmer, stroke, self.settings.model, self.settings.objective, samples)

    def solve(self, x0: np.ndarray) -> tuple[np.ndarray, Status, str, int, float]:
        """One IPOPT solve from ``x0``."""
        return run_ipopt(self.solver, x0, {"lbg": self.lbg, "ubg": self.ubg})


def model_coefficient(
    swimmer: Swimmer, stroke: FourierStroke, model: str, objective: str, samples: int = 1024
) -> float:
    """``V / (eps^2 delta)`` or ``E / (eps^2 delta^2)`` of a stroke on a finite-amplitude model."""
    eps, delta = swimmer.eps, swimmer.delta
    assert eps is not None and delta is not None
    r = exact(swimmer, stroke, model, samples)
    if objective == "velocity":
        return r.velocity / (eps**2 * delta)
    return r.efficiency / (eps**2 * delta**2)


def optimise_exact(
    swimmer: Swimmer, settings: OptimiseSettings, initial: FourierStroke | None = None
) -> OptimisationResult:
    """Best stroke on a finite-amplitude model, started from the leading-order optimum (and ``initial``)."""
    if not swimmer.has_scales:
        raise ProblemError("swimmer.eps", f"model {settings.model!r} needs swimmer.eps and swimmer.delta")
    if settings.phase_only:
        raise ProblemError("optimise.phase_only", "finite-amplitude models optimise Fourier strokes; set it to false")
    if settings.objective == "power":
        raise ProblemError("optimise.objective", "'power' is available at leading order only; use model = 'leading'")
    leading_settings = replace(settings, model="leading")
    leading = optimise_fourier(swimmer, leading_settings, initial=initial)
    limits = leading.limits
    nlp = ExactNLP(swimmer, settings, limits)
    rng = np.random.default_rng(settings.seed + 1)
    starts: list[tuple[str, np.ndarray]] = [("leading-order optimum", to_vector(leading.stroke))]
    k = settings.harmonics
    if initial is not None:
        starts.insert(0, ("initial", to_vector(initial.with_harmonics(k))))
    for _ in range(max(0, settings.starts - 1)):
        s = FourierStroke(rng.normal(size=(swimmer.n_arms, k)), rng.normal(size=(swimmer.n_arms, k)))
        starts.append(("random", to_vector(s.scaled(0.5 * feasible_scale(swimmer, s, limits, 4 * nlp.points)))))
    if leading.status == Status.INTERRUPTED:  # stopped while finding the start: report it as it is
        starts = []

    run = run_starts(starts, nlp.solve, scaled_assess(swimmer, limits, nlp.points, nlp.value), k)
    records, seconds, iterations = run.records, run.seconds, run.iterations
    statuses = [Status.INTERRUPTED] if leading.status == Status.INTERRUPTED else [run.status]
    best_x, best_value = to_vector(leading.stroke), nlp.value(to_vector(leading.stroke))
    if run.best_x is not None and run.best_value > best_value:
        best_x, best_value = run.best_x, run.best_value
    stroke = orient_forward(from_vector(best_x, swimmer.n_arms), swimmer)
    if settings.objective == "velocity" and model_coefficient(swimmer, stroke, settings.model, "velocity") < 0:
        stroke = FourierStroke(stroke.cos, -stroke.sin)
    check = check_limits(swimmer, stroke, limits, FINE_FACTOR * nlp.points).to_dict()
    check["collocation_points"] = nlp.points
    result = OptimisationResult(
        settings.objective,
        float(best_value),
        best(statuses),
        stroke,
        limits,
        records,
        [{"harmonics": k, "value": float(best_value), "status": str(best(statuses))}],
        check,
        seconds,
        nlp.build_seconds,
        iterations,
    )
    leading_on_model = nlp.value(to_vector(leading.stroke))
    result.extra["quadrature_check"] = {
        "samples": settings.samples,
        "value_at_samples": nlp.value(to_vector(stroke), settings.samples),
        "value_at_1024": nlp.value(to_vector(stroke), 1024),
    }
    result.extra["leading_order_stroke"] = leading.stroke
    result.extra["leading_order"] = {
        "value": leading.value,
        "value_on_model": leading_on_model,
        "gain_on_model": best_value / leading_on_model - 1 if leading_on_model else None,
        "stroke_distance": stroke_distance(stroke, leading.stroke),
        "seconds": leading.seconds,
    }
    return result


def stroke_distance(a: FourierStroke, b: FourierStroke, points: int = 256) -> float:
    """RMS difference of two strokes over a period, minimised over time shifts, relative to the RMS of ``b``.

    A time shift describes the same loop, so it is not counted as a change of stroke.
    """
    tau = sample_times(points)
    la, _ = a.evaluate(tau)
    lb, _ = b.evaluate(tau)
    shifts = (np.arange(points)[:, None] + np.arange(points)[None, :]) % points  # [shift, time]
    diff = la[:, shifts] - lb[:, None, :]  # (N-1, shift, time)
    return float(np.sqrt(np.min(np.mean(diff**2, axis=(0, 2))) / np.mean(lb**2)))
