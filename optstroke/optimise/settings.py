"""Settings of an optimisation, validated once, and the well-posedness rule.

``check_well_posed`` applies the physics notes' pitfall: amplitude bounds alone do not
bound the velocity of strokes with more than one harmonic.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from optstroke.errors import IllPosedError, ProblemError

OBJECTIVES = ("velocity", "efficiency", "power", "translation", "rotation")
#: Objectives of a swimmer that translates and rotates (a tree): see docs/tree-optimisation.md.
TWIST_OBJECTIVES = ("translation", "rotation")
MODELS = ("leading", "friction", "oseen", "rpy")
#: ``optimise.method``: the sequential LP where it applies (``auto``), or always IPOPT.
METHODS = ("auto", "slp", "ipopt")
#: Relative tolerance within which two starts reached the same optimum.
AGREE_TOLERANCE = 1e-6


@dataclass(frozen=True)
class OptimiseSettings:
    """Settings of ``[optimise]``, validated once.

    Attributes
    ----------
    objective
        ``"velocity"`` or ``"efficiency"``.
    harmonics
        Number of harmonics K.
    amplitude
        Bound ``|lt_alpha(tau)| <= amplitude_alpha``; with ``phase_only``, the fixed amplitudes.
    rate
        Optional bound ``|d lt_alpha / d tau| <= rate_alpha``.
    power
        Optional bound on the power coefficient ``p``.
    phase_only
        Optimise only the phases of harmonic strokes of the given amplitudes.
    starts, seed
        IPOPT starts per K of the continuation ladder (above the first K, one of them is
        the warm start from the lower K), and the random seed.
    collocation
        Number of collocation points per period (default ``max(16 K, 128)``).
    model
        ``"leading"`` (the asymptotic theory) or a finite-amplitude model.
    max_iter, tolerance
        IPOPT iteration limit and tolerance.
    continuation
        Warm-start K from the optimum at lower K so that the optimum never decreases.
    samples
        Quadrature samples for finite-amplitude models.
    ladder
        Optional increasing list of K for continuation, ending at ``harmonics``.
    target_velocity
        With ``objective = "power"``: the velocity coefficient ``v`` to reach with least power.
    method
        ``"auto"``: the sequential LP (HiGHS) for the velocity under amplitude and rate limits
        (no power budget), polished by IPOPT; IPOPT otherwise. ``"slp"`` demands the sequential
        LP, ``"ipopt"`` always uses IPOPT.
    agree
        A rung of the ladder stops early once this many starts agree with its best value
        (relative difference below :data:`AGREE_TOLERANCE`); 0 runs every start.
    certify
        Also compute a certified global upper bound on the optimum (:mod:`optstroke.optimise.certify`).
    certify_gap, certify_seconds, certify_nodes
        Stop the certificate's branch-and-bound at this relative gap, after this many seconds, or
        after this many node LPs, whichever comes first.
    direction
        Tree swimmers: the body-frame direction of ``objective = "translation"`` or ``"efficiency"``.
    axis
        Tree swimmers: the body-frame axis of ``objective = "rotation"``.
    target_twist
        Tree swimmers, ``objective = "power"``: the twist coefficient ``[Ux, Uy, Uz, Wx, Wy, Wz]`` to reach.
    """

    objective: str = "velocity"
    harmonics: int = 1
    amplitude: tuple[float, ...] = (1.0,)
    rate: tuple[float, ...] | None = None
    power: float | None = None
    phase_only: bool = False
    starts: int = 8
    seed: int = 0
    collocation: int | None = None
    model: str = "leading"
    max_iter: int = 3000
    tolerance: float = 1e-9
    continuation: bool = True
    samples: int = 64
    ladder: tuple[int, ...] | None = None
    target_velocity: float | None = None
    method: str = "auto"
    agree: int = 3
    certify: bool = False
    certify_gap: float = 0.01
    certify_seconds: float = 60.0
    certify_nodes: int = 200_000
    direction: tuple[float, ...] | None = None
    axis: tuple[float, ...] | None = None
    target_twist: tuple[float, ...] | None = None

    def collocation_points_for(self, harmonics: int) -> int:
        """Collocation points used at ``harmonics`` harmonics (default ``max(16 K, 128)``)."""
        return self.collocation or max(16 * harmonics, 128)

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form."""
        out = dict(self.__dict__)
        out["amplitude"] = list(self.amplitude)
        out["rate"] = None if self.rate is None else list(self.rate)
        out["ladder"] = None if self.ladder is None else list(self.ladder)
        for key in ("direction", "axis", "target_twist"):  # tree keys: only when given
            value = out.pop(key)
            if value is not None:
                out[key] = list(value)
        return out


def check_well_posed(settings: OptimiseSettings) -> None:
    """Refuse problems whose optimum is not finite (physics notes, "Pitfall").

    Raises
    ------
    IllPosedError
        For a velocity objective under amplitude bounds alone with more than one harmonic.
    """
    if (
        settings.objective in ("velocity", *TWIST_OBJECTIVES)
        and not settings.phase_only
        and settings.harmonics > 1
        and settings.rate is None
        and settings.power is None
    ):
        raise IllPosedError(
            "optimise",
            "the velocity under amplitude bounds alone grows without limit as harmonics grow (a stroke can run"
            " its loop K times per period); add optimise.rate (an actuator speed limit, e.g. 4*amplitude/pi)"
            " or optimise.power (a power budget), or set harmonics = 1",
        )


def check_certifiable(settings: OptimiseSettings) -> None:
    """Refuse problems that the certificate (:mod:`optstroke.optimise.certify`) does not cover.

    Raises
    ------
    ProblemError
        For finite-amplitude models, phase-only strokes and the least-power objective.
    """
    if settings.model != "leading":
        raise ProblemError(
            "optimise.certify", "covers the leading-order model only; set model = 'leading' or drop certify"
        )
    if settings.objective not in ("velocity", "efficiency"):
        raise ProblemError("optimise.certify", "covers objective = 'velocity' or 'efficiency'; drop certify")
    if settings.phase_only:
        raise ProblemError("optimise.certify", "covers Fourier strokes; set phase_only = false or drop certify")
