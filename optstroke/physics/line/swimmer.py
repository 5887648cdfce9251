"""The swimmer: N spheres on a line joined by N-1 arms.

Lengths are in units of the mean arm L, radii in units of the mean radius R (physics notes); radii and
arms given in other units are divided by those means on construction, the one place for API and CLI.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from optstroke.errors import IgnoredSettingWarning, ProblemError
from optstroke.physics.ranges import ROUNDING, check_range

#: Largest number of spheres accepted (documented limit).
MAX_SPHERES = 64
#: How given radii and arms become the engine's units (docs/units.md): divided by the mean radius and the mean
#: arm (``"mean"``), by the radius whose cube is the mean of ``R_i^3`` and the mean arm (``"volume"``), or taken
#: as already in the engine's units (``"as_given"``: stored results, co-design geometries).
UNITS = ("mean", "volume", "as_given")


def unit_scale(values: tuple[float, ...] | np.ndarray, power: int = 1) -> float:
    """Mean (power 1) or root-mean-cube (power 3) of positive values; exactly 1.0 when it is 1 to rounding."""
    scale = float(np.mean(np.asarray(values) ** power) ** (1.0 / power))
    return 1.0 if math.isclose(scale, 1.0, rel_tol=1e-12, abs_tol=0.0) else scale


def _positive_finite_vector(key: str, values: object, min_len: int) -> tuple[float, ...]:
    if isinstance(values, (str, bytes)) or not hasattr(values, "__len__"):
        raise ProblemError(key, f"must be a list of numbers, got {type(values).__name__}")
    out: list[float] = []
    for i, x in enumerate(values):  # type: ignore[arg-type, var-annotated]
        if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
            raise ProblemError(f"{key}[{i}]", f"must be a number, got {type(x).__name__}")
        x = float(x)
        if not math.isfinite(x) or x <= 0.0:
            raise ProblemError(f"{key}[{i}]", f"must be a finite positive number, got {x!r}")
        out.append(x)
    if len(out) < min_len:
        raise ProblemError(key, f"needs at least {min_len} entries, got {len(out)}")
    return tuple(out)


def _optional_small_parameter(key: str, value: object) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ProblemError(key, f"must be a number, got {type(value).__name__}")
    x = float(value)
    if not math.isfinite(x) or x <= 0.0:
        raise ProblemError(key, f"must be a finite positive number, got {x!r}")
    return check_range("swimmer." + key.rsplit(".", 1)[1], x, key)  # eps or delta, under any prefix


@dataclass(frozen=True)
class Swimmer:
    """N spheres on the x axis, joined by N-1 arms.

    Parameters
    ----------
    radii
        Sphere radii ``R_i``, in any unit: divided by their mean (see ``units``); ``N = len(radii) >= 3``.
    arms
        Mean arm lengths ``L_alpha``, in any unit: divided by their mean; ``len(arms) == N - 1``.
    eps
        Optional amplitude parameter ``eps = amplitude / L``.
    delta
        Optional size parameter ``delta = 3 R / (2 L)``.
    units
        One of :data:`UNITS`: ``"mean"`` (default, as problem files), ``"volume"`` (``design.size =
        "volume"``) or ``"as_given"``. ``radii_as_given``, ``arms_as_given``, ``radius_scale`` and
        ``arm_scale`` record what was divided (scales exactly 1.0 when nothing was).

    Raises
    ------
    ProblemError
        If a value is missing, non-finite, non-positive or of the wrong length.
    """

    radii: tuple[float, ...]
    arms: tuple[float, ...]
    eps: float | None = None
    delta: float | None = None
    units: str = field(default="mean", repr=False, compare=False)
    _key: str = field(default="swimmer", repr=False, compare=False)
    radii_as_given: tuple[float, ...] = field(init=False, repr=False, compare=False)
    arms_as_given: tuple[float, ...] = field(init=False, repr=False, compare=False)
    radius_scale: float = field(init=False, repr=False, compare=False)
    arm_scale: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        k = self._key
        radii = _positive_finite_vector(f"{k}.radii", self.radii, 3)
        if len(radii) > MAX_SPHERES:
            raise ProblemError(f"{k}.radii", f"at most {MAX_SPHERES} spheres are supported, got {len(radii)}")
        arms = _positive_finite_vector(f"{k}.arms", self.arms, 1)
        if len(arms) != len(radii) - 1:
            raise ProblemError(
                f"{k}.arms",
                f"needs len(radii) - 1 = {len(radii) - 1} entries (one per arm), got {len(arms)}",
            )
        if self.units not in UNITS:
            raise ProblemError(f"{k}.units", f"must be one of {', '.join(UNITS)}, got {self.units!r}")
        radius_scale = 1.0 if self.units == "as_given" else unit_scale(radii, 3 if self.units == "volume" else 1)
        arm_scale = 1.0 if self.units == "as_given" else unit_scale(arms)
        object.__setattr__(self, "radii_as_given", radii)
        object.__setattr__(self, "arms_as_given", arms)
        object.__setattr__(self, "radius_scale", radius_scale)
        object.__setattr__(self, "arm_scale", arm_scale)
        if radius_scale != 1.0:
            radii = tuple(float(r) for r in np.asarray(radii) / radius_scale)
        if arm_scale != 1.0:
            arms = tuple(float(a) for a in np.asarray(arms) / arm_scale)
        for name, values in (("radii", radii), ("arms", arms)):  # in units of their means: the sizes' range
            for i, x in enumerate(values):
                check_range(f"swimmer.{name}", x, f"{k}.{name}[{i}]")
        object.__setattr__(self, "radii", radii)
        object.__setattr__(self, "arms", arms)
        self._check_power_form()
        object.__setattr__(self, "eps", _optional_small_parameter(f"{k}.eps", self.eps))
        object.__setattr__(self, "delta", _optional_small_parameter(f"{k}.delta", self.delta))
        if (self.eps is None) != (self.delta is None):
            given, missing = ("eps", "delta") if self.delta is None else ("delta", "eps")
            use = "is ignored" if given == "eps" else "only checks that the spheres do not overlap at rest"
            warnings.warn(
                f"{k}.{given} {use} without {k}.{missing}: the physical values, the finite-amplitude models and the"
                f" no-contact limit need both; give {k}.{missing} too, or drop {k}.{given}",
                IgnoredSettingWarning,
                stacklevel=3,
            )
        if self.delta is not None:
            a = (2.0 * self.delta / 3.0) * np.asarray(radii)
            gap = np.asarray(arms) - a[:-1] - a[1:]
            if np.any(gap <= 0):
                alpha = int(np.argmin(gap))
                raise ProblemError(
                    f"{k}.delta",
                    f"spheres {alpha + 1} and {alpha + 2} overlap at rest (arm {alpha + 1} is shorter than the sum"
                    " of their radii, 2 delta/3 (R_i + R_k)); lower delta or lengthen the arm",
                )

    def _check_power_form(self) -> None:
        """Refuse radii that leave the power Gram singular to double precision (its smallest eigenvalue within
        :data:`~optstroke.physics.ranges.ROUNDING` of its largest): some arm motion would cost no power and move
        nothing, as an arm ending at a sphere of radius 0 does, and the eigen bound and every efficiency divide by
        it."""
        w = np.linalg.eigvalsh(self.gram_matrix)
        if w[0] > ROUNDING * w[-1]:
            return
        i = int(np.argmin(self.radius_array))
        raise ProblemError(
            f"{self._key}.radii[{i}]",
            f"{self.radii[i]:.3g} of the mean radius leaves the power form singular to double precision (its smallest"
            f" eigenvalue is {w[0] / w[-1]:.3g} of its largest, below {ROUNDING:.3g}): an arm motion would cost no"
            f" power and move nothing; give sphere {i + 1} a larger radius, or remove it",
        )

    @classmethod
    def equal(cls, n_spheres: int, eps: float | None = None, delta: float | None = None) -> Swimmer:
        """Homogeneous swimmer: ``R_i = 1``, ``L_alpha = 1`` (the paper's examples)."""
        return cls((1.0,) * n_spheres, (1.0,) * (n_spheres - 1), eps, delta)

    @property
    def n_spheres(self) -> int:
        """Number of spheres N."""
        return len(self.radii)

    @property
    def n_arms(self) -> int:
        """Number of arms N - 1."""
        return len(self.arms)

    @cached_property
    def radius_array(self) -> np.ndarray:
        """``R_i`` as an array of shape (N,)."""
        return np.asarray(self.radii, dtype=float)

    @cached_property
    def arm_array(self) -> np.ndarray:
        """``L_alpha`` as an array of shape (N-1,)."""
        return np.asarray(self.arms, dtype=float)

    @property
    def rho(self) -> float:
        """``rho = sum_i R_i`` (eq. M-1)."""
        return float(self.radius_array.sum())

    @property
    def has_scales(self) -> bool:
        """True when both ``eps`` and ``delta`` are given."""
        return self.eps is not None and self.delta is not None

    @cached_property
    def mean_distances(self) -> np.ndarray:
        """``L_ik`` for all sphere pairs, shape (N, N), zero on the diagonal (eq. l-ik)."""
        x = np.concatenate([[0.0], np.cumsum(self.arm_array)])
        return np.abs(x[:, None] - x[None, :])

    @cached_property
    def constraint_matrix(self) -> np.ndarray:
        """The constraint matrix ``C`` (eq. constraints-tilde): neighbour differences, last row radii."""
        n = self.n_spheres
        c = np.zeros((n, n))
        idx = np.arange(n - 1)
        c[idx, idx] = -1.0
        c[idx, idx + 1] = 1.0
        c[-1] = self.radius_array
        return c

    @cached_property
    def oscillation_map(self) -> np.ndarray:
        """``B``, the first N-1 columns of ``C^-1``: ``x1_tau = B dlt/dtau`` (eq. tilde-xC), shape (N, N-1)."""
        return np.linalg.solve(self.constraint_matrix, np.eye(self.n_spheres))[:, :-1]

    @cached_property
    def coupling_matrix(self) -> np.ndarray:
        """Coupling matrix ``W`` (strictly upper triangular, (N-1) x (N-1)).

        ``v = sum_{alpha<beta} W[alpha, beta] <lt_alpha d(lt_beta)/dtau>``; it collects the
        Golestanian functions (eq. G) of every triplet ``i <= alpha < k <= beta < l``
        and includes the factor ``rho^-2`` of eq. (vel-self-prop-final+).
        """
        n = self.n_spheres
        r = self.radius_array
        d = self.mean_distances
        i, k, l = np.meshgrid(np.arange(n), np.arange(n), np.arange(n), indexing="ij")
        valid = (i < k) & (k < l)
        with np.errstate(divide="ignore"):
            inv2 = np.where(d > 0, 1.0 / np.where(d > 0, d, 1.0) ** 2, 0.0)
        weight = 2.0 * r[i] * r[k] * r[l] * (inv2[i, k] + inv2[k, l] - inv2[i, l])
        weight = np.where(valid, weight, 0.0)
        arms = np.arange(n - 1)
        # arm alpha lies in lt_ik iff i <= alpha < k; arm beta lies in lt_kl iff k <= beta < l
        in_first = (arms[:, None, None] >= np.arange(n)[None, :, None]) & (
            arms[:, None, None] < np.arange(n)[None, None, :]
        )  # [alpha, i, k]
        w = np.einsum("aik,bkl,ikl->ab", in_first, in_first, weight, optimize=True)
        return w / self.rho**2

    @cached_property
    def gram_matrix(self) -> np.ndarray:
        """Power Gram matrix ``G = B^T diag(R) B``, so that ``p = <dlt^T G dlt>``.

        For equal spheres this is the physics notes' ``B^T B``; with unequal radii the
        dissipation weights each sphere by its drag ``R_i`` (see results/paper-notes.md).
        """
        b = self.oscillation_map
        return b.T @ (self.radius_array[:, None] * b)

    def sphere_radii_in_arm_units(self) -> np.ndarray:
        """``a_i = (2 delta / 3) R_i``: radii in units of the mean arm (needs ``delta``)."""
        if self.delta is None:
            raise ProblemError(f"{self._key}.delta", "is needed to know the sphere size; give swimmer.delta")
        return (2.0 * self.delta / 3.0) * self.radius_array

    def contact_lowest(self, margin: float) -> np.ndarray | None:
        """Per-arm lower bound on ``lt_alpha`` keeping neighbours ``margin`` apart (``L + eps lt > a + a' + margin``).

        None without ``eps`` and ``delta``. Part of the :class:`optstroke.physics.forms.Forms` protocol.
        """
        if not self.has_scales:
            return None
        a = self.sphere_radii_in_arm_units()
        assert self.eps is not None
        return (a[:-1] + a[1:] + margin - self.arm_array) / self.eps

    def to_dict(self) -> dict[str, object]:
        """Plain-data form, as in problem files and JSON output."""
        out: dict[str, object] = {"radii": list(self.radii), "arms": list(self.arms)}
        if self.eps is not None:
            out["eps"] = self.eps
        if self.delta is not None:
            out["delta"] = self.delta
        return out
