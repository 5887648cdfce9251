"""Settings of an optimisation, validated once (the same checks and messages for the API and problem files).

``check_well_posed`` applies the physics notes' pitfall: amplitude bounds alone do not
bound the velocity of strokes with more than one harmonic.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from optstroke.errors import IllPosedError, ProblemError
from optstroke.optimise.core import objectives
from optstroke.physics import ranges
from optstroke.physics.hydro import registry
from optstroke.physics.ranges import check_range
from optstroke.physics.stroke import MAX_AMPLITUDE, MAX_HARMONICS, MIN_AMPLITUDE

#: Phase-only strokes have one harmonic (the refusal of phase_only with harmonics > 1).
PHASES_ARE_HARMONIC = "phase_only strokes are harmonic; set harmonics = 1 or drop it"
#: ``optimise.method``: the sequential LP where it applies (``auto``), or always IPOPT.
METHODS = ("auto", "slp", "ipopt")
#: Relative tolerance within which two starts reached the same optimum.
AGREE_TOLERANCE = 1e-6
#: Largest number of starts (documented limit).
MAX_STARTS = 1000


def model_names() -> tuple[str, ...]:
    """``optimise.model``: ``leading`` (the asymptotic theory) and every registered hydrodynamic model."""
    return (registry.LEADING, *registry.names())


def __getattr__(name: str) -> Any:
    """``MODELS`` (:func:`model_names`), ``OBJECTIVES`` (every registered objective) and ``TWIST_OBJECTIVES``
    (those of trees only), read from their registries when asked, so that they never fall behind them."""
    if name == "MODELS":
        return model_names()
    if name == "OBJECTIVES":
        return objectives.names()
    if name == "TWIST_OBJECTIVES":
        return objectives.names(line=False, tree=True)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def check_number(key: str, value: Any, *, positive: bool = False, nonnegative: bool = False) -> float:
    """``value`` as a finite float, or a ProblemError naming ``key``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ProblemError(key, f"must be a number, got {type(value).__name__}")
    x = float(value)
    if not math.isfinite(x):
        raise ProblemError(key, f"must be finite, got {x!r}")
    if positive and x <= 0:
        raise ProblemError(key, f"must be positive, got {x!r}")
    if nonnegative and x < 0:
        raise ProblemError(key, f"must be non-negative, got {x!r}")
    return x


def check_integer(key: str, value: Any, low: int, high: int) -> int:
    """``value`` as an int in ``[low, high]``, or a ProblemError naming ``key``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ProblemError(key, f"must be an integer from {low} to {high}, got {value!r}")
    if not low <= value <= high:
        raise ProblemError(key, f"must be an integer from {low} to {high}, got {value}")
    return int(value)


def check_boolean(key: str, value: Any) -> bool:
    """``value`` if it is a bool, or a ProblemError naming ``key``."""
    if not isinstance(value, (bool, np.bool_)):
        raise ProblemError(key, f"must be true or false, got {value!r}")
    return bool(value)


def check_choice(key: str, value: Any, allowed: tuple[str, ...]) -> str:
    """``value`` if it is one of ``allowed``; else a ProblemError with the closest allowed value as a hint."""
    if isinstance(value, str) and value in allowed:
        return value
    close = difflib.get_close_matches(str(value), allowed, n=1, cutoff=0.6) if isinstance(value, str) else []
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise ProblemError(key, f"must be one of {', '.join(allowed)}, got {value!r}{hint}")


def check_per_arm(key: str, value: Any, n_arms: int | None = None) -> tuple[float, ...]:
    """A positive number or one per arm, as a tuple (one entry for a single number when ``n_arms`` is None)."""
    if isinstance(value, (list, tuple, np.ndarray)):
        values = list(value)
        if n_arms is not None and len(values) != n_arms:
            raise ProblemError(key, f"needs one value per arm ({n_arms}), got {len(values)}")
        if not values:
            raise ProblemError(key, "needs a positive number, or one per arm")
        return tuple(_amplitude(f"{key}[{i}]", v) for i, v in enumerate(values))
    return (_amplitude(key, value),) * (n_arms or 1)


def _amplitude(key: str, value: Any) -> float:
    x = check_number(key, value, positive=True)
    if not MIN_AMPLITUDE <= x <= MAX_AMPLITUDE:
        raise ProblemError(
            key,
            f"must lie in [{MIN_AMPLITUDE:g}, {MAX_AMPLITUDE:g}], got {x!r}: beyond, v, p and e (which scale as its"
            " square) leave double precision; solve at amplitude 1 and multiply v, p and e by its square",
        )
    return x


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
        Also compute a certified global upper bound on the optimum (:mod:`optstroke.optimise.certify.branch_and_bound`).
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

    def __post_init__(self) -> None:
        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        objective = objectives.named(self.objective)
        check_choice("optimise.model", self.model, model_names())
        harmonics = check_integer("optimise.harmonics", self.harmonics, 1, MAX_HARMONICS)
        put("harmonics", harmonics)
        phase_only = check_boolean("optimise.phase_only", self.phase_only)
        if phase_only and harmonics != 1:
            raise ProblemError("optimise.harmonics", PHASES_ARE_HARMONIC)
        put("amplitude", check_per_arm("optimise.amplitude", self.amplitude))
        if self.rate is not None:
            put("rate", check_per_arm("optimise.rate", self.rate))
        if self.power is not None:
            put("power", check_range("optimise.power", check_number("optimise.power", self.power, positive=True)))
        for key in ("direction", "axis", "target_twist"):  # tree keys (the problem file checks them with the tree)
            value = getattr(self, key)
            if value is not None:
                if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
                    raise ProblemError(f"optimise.{key}", f"must be a list of numbers, got {value!r}")
                put(key, tuple(check_number(f"optimise.{key}[{i}]", x) for i, x in enumerate(value)))
                if key == "target_twist":  # its norm: the twist grows as the stroke's square
                    check_range("optimise.target_twist", ranges.norm(getattr(self, key)))
        objective.check_settings(self)  # the refusals of its own keys that hold on every swimmer
        if self.target_velocity is not None:
            target = check_number("optimise.target_velocity", self.target_velocity, positive=True)
            put("target_velocity", check_range("optimise.target_velocity", target))
        continuation = check_boolean("optimise.continuation", self.continuation)
        if self.ladder is not None:
            if isinstance(self.ladder, (str, bytes)) or not hasattr(self.ladder, "__len__") or not len(self.ladder):
                raise ProblemError(
                    "optimise.ladder", "must be a list of increasing harmonics ending at optimise.harmonics"
                )
            ladder = tuple(
                check_integer(f"optimise.ladder[{i}]", k, 1, MAX_HARMONICS) for i, k in enumerate(self.ladder)
            )
            if list(ladder) != sorted(set(ladder)) or ladder[-1] != harmonics:
                raise ProblemError(
                    "optimise.ladder", f"must increase strictly and end at harmonics = {harmonics}, got {list(ladder)}"
                )
            if not continuation and len(ladder) > 1:
                raise ProblemError(
                    "optimise.continuation",
                    "is false, but optimise.ladder asks for continuation over several K; drop one of them",
                )
            put("ladder", ladder)
        if self.collocation is not None:
            put("collocation", check_integer("optimise.collocation", self.collocation, 2 * harmonics + 1, 4096))
        method = check_choice("optimise.method", self.method, METHODS)
        leading_lp = (
            objective.shape in (objectives.Shape.QUADRATIC, objectives.Shape.RATIO)
            and self.power is None
            and not phase_only
            and self.model == "leading"
        )
        if method == "slp" and not leading_lp:
            raise ProblemError(
                "optimise.method",
                "'slp' solves the leading-order velocity or efficiency under amplitude and rate limits only (no"
                " power budget, not phase_only); use 'auto' or 'ipopt'",
            )
        put("starts", check_integer("optimise.starts", self.starts, 1, MAX_STARTS))
        put("seed", check_integer("optimise.seed", self.seed, 0, 2**32 - 1))
        put("max_iter", check_integer("optimise.max_iter", self.max_iter, 1, 100_000))
        put("tolerance", check_number("optimise.tolerance", self.tolerance, positive=True))
        put("samples", check_integer("optimise.samples", self.samples, 8, 4096))
        put("agree", check_integer("optimise.agree", self.agree, 0, MAX_STARTS))
        put("certify", check_boolean("optimise.certify", self.certify))
        put("certify_gap", check_number("optimise.certify_gap", self.certify_gap, positive=True))
        put("certify_seconds", check_number("optimise.certify_seconds", self.certify_seconds, positive=True))
        put("certify_nodes", check_integer("optimise.certify_nodes", self.certify_nodes, 1, 10_000_000))
        # whether a certificate applies is checked where the request is known (problem file or --certify flag)

    def for_arms(self, n_arms: int) -> OptimiseSettings:
        """These settings with ``amplitude`` and ``rate`` given per arm of an ``n_arms``-arm swimmer.

        A single value applies to every arm; any other length than 1 or ``n_arms`` is refused.
        """
        for key, value in (("optimise.amplitude", self.amplitude), ("optimise.rate", self.rate)):
            if value is not None and len(value) not in (1, n_arms):
                raise ProblemError(key, f"needs one value per arm ({n_arms}), got {len(value)}")
        amplitude = self.amplitude if len(self.amplitude) == n_arms else self.amplitude * n_arms
        rate = None if self.rate is None else self.rate if len(self.rate) == n_arms else self.rate * n_arms
        if amplitude == self.amplitude and rate == self.rate:
            return self
        return replace(self, amplitude=amplitude, rate=rate)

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
    refusal = ill_posed(
        settings.objective,
        settings.phase_only,
        settings.harmonics > 1,
        settings.rate is not None,
        settings.power is not None,
    )
    if refusal is not None:
        raise refusal


def ill_posed(objective: str, phase_only: bool, several: bool, rate: bool, power: bool) -> IllPosedError | None:
    """The refusal of an objective whose optimum grows without bound with K (several harmonics, amplitude bounds
    alone: no rate limit and no power budget), or None: the one rule, for the settings and the formulations."""
    if objectives.named(objective).grows_with_harmonics and not phase_only and several and not rate and not power:
        return IllPosedError(
            "optimise",
            "the velocity under amplitude bounds alone grows without limit as harmonics grow (a stroke can run"
            " its loop K times per period); add optimise.rate (an actuator speed limit, e.g. 4*amplitude/pi)"
            " or optimise.power (a power budget), or set harmonics = 1",
        )
    return None


#: The shapes of objective the certificate bounds (:mod:`optstroke.optimise.certify.branch_and_bound`).
CERTIFIABLE = (objectives.Shape.QUADRATIC, objectives.Shape.RATIO)


def check_certifiable(settings: OptimiseSettings) -> None:
    """Refuse problems that the certificate (:mod:`optstroke.optimise.certify.branch_and_bound`) does not cover.

    Raises
    ------
    ProblemError
        For finite-amplitude models, phase-only strokes and the least-power objective.
    """
    if settings.model != "leading":
        raise ProblemError(
            "optimise.certify", "covers the leading-order model only; set model = 'leading' or drop certify"
        )
    objective = objectives.named(settings.objective)
    if objective.shape not in CERTIFIABLE or not objective.on_line:
        line = [o for o in objectives.names(line=True) if objectives.named(o).shape in CERTIFIABLE]
        raise ProblemError("optimise.certify", f"covers objective = {' or '.join(map(repr, line))}; drop certify")
    if settings.phase_only:
        raise ProblemError("optimise.certify", "covers Fourier strokes; set phase_only = false or drop certify")
