"""Phase-only optimisation: harmonic strokes of fixed amplitudes, phases free.

The velocity and power of harmonic strokes are closed forms in the phase differences
(paper eqs. 3-vel-phase, V04, V05, generalised through the coupling matrix W and Gram matrix G).
"""

from __future__ import annotations

import time

import numpy as np

from optstroke.errors import ProblemError
from optstroke.optimise.core import objectives
from optstroke.optimise.core.limits import Limits, check_limits
from optstroke.optimise.core.multistart import ipopt_options, run_ipopt, run_starts
from optstroke.optimise.core.result import OptimisationResult
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.core.status import Status
from optstroke.physics.forms import Forms
from optstroke.physics.line.leading_order import harmonic_coefficients, velocity_coefficient
from optstroke.physics.stroke import FourierStroke, harmonic_stroke


class PhaseNLP:
    """Phases of harmonic strokes with fixed amplitudes; ``phi_{N-1} = 0`` fixes the time origin."""

    def __init__(self, swimmer: Forms, settings: OptimiseSettings) -> None:
        import casadi as ca

        t0 = time.perf_counter()
        self.swimmer, self.settings = swimmer, settings
        na = swimmer.n_arms
        amp = np.asarray(settings.amplitude)
        phi = ca.SX.sym("phi", na)
        w, g = swimmer.coupling_matrix, swimmer.gram_matrix
        v = 0
        p = 0.5 * float(np.sum(np.diag(g) * amp**2))
        for a in range(na):
            for b in range(a + 1, na):
                v += 0.5 * w[a, b] * amp[a] * amp[b] * ca.sin(phi[a] - phi[b])
                p += g[a, b] * amp[a] * amp[b] * ca.cos(phi[a] - phi[b])
        self.objective = objectives.named(settings.objective)
        f = self.objective.minimised(v, p, swimmer.rho)
        cons = []
        self.lbg, self.ubg = [], []
        if settings.power is not None:
            cons.append(p)
            self.lbg, self.ubg = [-np.inf], [settings.power]
        nlp = {"x": phi, "f": f, "g": ca.vertcat(*cons) if cons else ca.SX(0, 1)}
        self.solver = ca.nlpsol("phases", "ipopt", nlp, ipopt_options(settings, False))
        self.lbx = np.full(na, -np.inf)
        self.ubx = np.full(na, np.inf)
        self.lbx[-1] = self.ubx[-1] = 0.0
        self.build_seconds = time.perf_counter() - t0

    def value(self, phases: np.ndarray) -> float:
        """Objective of harmonic strokes with these phases."""
        v, p = harmonic_coefficients(self.swimmer, phases, self.settings.amplitude)
        return float(self.objective.combine(v, p, self.swimmer.rho))

    def solve(self, x0: np.ndarray) -> tuple[np.ndarray, Status, str, int, float]:
        """One IPOPT solve from phases ``x0``."""
        return run_ipopt(self.solver, x0, {"lbx": self.lbx, "ubx": self.ubx, "lbg": self.lbg, "ubg": self.ubg})


def wrap_phase(x: np.ndarray) -> np.ndarray:
    """Phases wrapped into [0, 2 pi)."""
    return np.mod(x, 2 * np.pi)


def optimise_phases(
    swimmer: Forms, settings: OptimiseSettings, initial: FourierStroke | None = None
) -> OptimisationResult:
    """The best phases of harmonic strokes of fixed amplitudes for the objective (velocity, efficiency, ...).

    ``initial`` (a stored stroke) adds a start at the phases of its first harmonic.
    """
    amp = np.asarray(settings.amplitude)
    if settings.rate is not None and np.any(amp > np.asarray(settings.rate)):
        raise ProblemError(
            "optimise.rate", "a harmonic stroke of amplitude A has rate A; raise rate to at least the amplitudes"
        )
    limits = Limits.for_swimmer(swimmer, settings.amplitude, settings.rate, settings.power)
    if limits.lowest is not None and np.any(amp > -limits.lowest):
        alpha = int(np.argmax(amp + limits.lowest))
        raise ProblemError(
            "optimise.amplitude",
            f"a harmonic stroke of amplitude {amp[alpha]:g} on arm {alpha + 1} makes spheres {alpha + 1} and"
            f" {alpha + 2} touch (at most {-limits.lowest[alpha]:.6g} keeps them apart); lower it, or swimmer.eps",
        )
    nlp = PhaseNLP(swimmer, settings)
    rng = np.random.default_rng(settings.seed)
    starts = []
    for _ in range(settings.starts):
        x0 = rng.uniform(0, 2 * np.pi, swimmer.n_arms)
        x0[-1] = 0.0
        starts.append(("random", x0))
    if initial is not None:  # a cos(tau + phi) = A cos phi cos tau - A sin phi sin tau
        phi = np.arctan2(-initial.sin[:, 0], initial.cos[:, 0])
        starts.insert(0, ("initial", phi - phi[-1]))
    run = run_starts(starts, nlp.solve, lambda kind, x0, x: (x, nlp.value(x), None, 1.0), 1)
    best_phi, best_value = run.best_x, run.best_value
    if best_phi is None:
        best_phi, best_value = np.zeros(swimmer.n_arms), 0.0
    stroke = harmonic_stroke(best_phi, amp)
    if velocity_coefficient(swimmer, stroke) < 0:  # time reversal: phases -> -phases
        best_phi = -best_phi
        stroke = harmonic_stroke(best_phi, amp)
    diffs = wrap_phase(best_phi[:-1] - best_phi[1:])
    check = check_limits(swimmer, stroke, limits, 320).to_dict()
    check["collocation_points"] = None
    return OptimisationResult(
        settings.objective,
        float(best_value),
        run.status,
        stroke,
        limits,
        run.records,
        [{"harmonics": 1, "value": float(best_value), "status": str(run.status)}],
        check,
        run.seconds,
        nlp.build_seconds,
        run.iterations,
        phase_differences=diffs.tolist(),
    )
