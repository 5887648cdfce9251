"""Twist objectives at leading order: the forms of a twist component, the reachable span, the eigen power bound.

The twist coefficient is ``t_j = sum_{a<b} F^j_ab <lt_a dlt_b/dtau>`` (physics notes, "Connection and curvature"),
so each component and any combination ``w . t`` is a quadratic form of the Fourier coefficients, like the line's ``v``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from optstroke.errors import ProblemError
from optstroke.optimise.core import objectives
from optstroke.physics.forms import StrokeForms
from optstroke.physics.line.leading_order import correlation_matrix, power_form, to_vector, velocity_form
from optstroke.physics.ranges import ROUNDING
from optstroke.physics.stroke import FourierStroke

#: Components of a twist, in order: velocity of the reference point, then angular velocity (body frame).
TWIST_COMPONENTS = ("Ux", "Uy", "Uz", "Wx", "Wy", "Wz")
#: Relative singular value below which a direction of the curvature map counts as unreachable.
RANK_TOLERANCE = 1e-9


def objective_weights(objective: str, vector: tuple[float, ...] | np.ndarray) -> np.ndarray:
    """Weights ``w`` of the objective ``w . t``: ``(d, 0)`` for a translation along ``d``, ``(0, n)`` about ``n``.

    The vector is normalised (the value is the twist component along the unit vector); the objective registry
    (:meth:`optstroke.optimise.core.objectives.Objective.weights`) says which half of the twist it picks.
    """
    return objectives.named(objective).weights(vector)


def require_twist(forms: StrokeForms) -> np.ndarray:
    """The (6, m, m) curvature of the forms, or a clear refusal when the swimmer has none."""
    if forms.twist_couplings is None:
        raise ProblemError("optimise.objective", "twist objectives need a swimmer with twist forms (a tree swimmer)")
    return np.asarray(forms.twist_couplings, float)


def twist_coefficient(forms: StrokeForms, stroke: FourierStroke) -> np.ndarray:
    """Twist coefficient ``t`` (..., 6) of a stroke: ``t_j = sum_{a<b} F^j_ab <lt_a dlt_b/dtau>``."""
    f = np.triu(require_twist(forms), 1)
    return np.einsum("jab,...ab->...j", f, correlation_matrix(stroke))


def twist_forms(forms: StrokeForms, harmonics: int) -> np.ndarray:
    """The six quadratic forms ``Q_j`` (6, n, n) with ``t_j = x^T Q_j x``."""
    return np.stack([velocity_form(forms.along(e), harmonics) for e in np.eye(6)])


def curvature_map(forms: StrokeForms) -> np.ndarray:
    """The linear map (6, m(m-1)/2) from the correlations ``C_ab`` (a < b) to the twist coefficient."""
    f = require_twist(forms)
    a, b = np.triu_indices(forms.n_arms, 1)
    return f[:, a, b]


#: Entries of the curvature map within this fraction of its largest are rounding: the map's entries are sums of terms
#: of the largest's size, each rounded to a few units of double precision (a thousand roundings is 2.2e-13).
NOISE = ROUNDING


@dataclass(frozen=True)
class Reach:
    """The span of the twists reachable at leading order: the range of the curvature map.

    The translation and rotation halves of a twist have their own units (``L omega`` and ``omega``) and sizes (a hub
    swimmer's translation is O(delta) while its rotation is O(1)), so the rank is that of the map with each half in
    units of its own largest entry, and whether a twist lies in the span is asked in those units: a swimmer whose
    halves are scaled by any factors has the same reach.

    Attributes
    ----------
    rank
        Dimension of the span (at most 6, at most m(m-1)/2).
    singular_values
        Of the curvature map, largest first.
    basis
        (6, rank) orthonormal basis of the span.
    scales
        (6,) the unit of each component: the largest entry of its half (the map's largest for a half that is 0).
    normalised_basis
        (6, rank) orthonormal basis of the span in the units :attr:`scales`.
    """

    rank: int
    singular_values: np.ndarray
    basis: np.ndarray
    scales: np.ndarray
    normalised_basis: np.ndarray

    def residual(self, target: np.ndarray) -> np.ndarray:
        """The part of ``target`` outside the span, in the units :attr:`scales` of each component."""
        t = np.asarray(target, float) / self.scales
        return t - self.normalised_basis @ (self.normalised_basis.T @ t)

    def to_dict(self) -> dict[str, object]:
        """Plain-data form."""
        return {
            "rank": self.rank,
            "singular_values": self.singular_values.tolist(),
            "basis": self.basis.tolist(),
            "component_scales": self.scales.tolist(),
        }


def reachable_twists(forms: StrokeForms) -> Reach:
    """The span of reachable twists (SVD of :func:`curvature_map`, each half in its own units; relative tolerance
    :data:`RANK_TOLERANCE`, entries below :data:`NOISE` of the largest taken as 0).

    Every antisymmetric correlation matrix is the correlation of some stroke (enough harmonics), so the span is
    exactly the set of leading-order twists; within given limits only a bounded part of it is reached.
    """
    raw = curvature_map(forms)
    s = np.linalg.svd(raw, compute_uv=False)
    s = np.concatenate([s, np.zeros(6 - s.size)]) if s.size < 6 else s[:6]
    largest = float(np.max(np.abs(raw))) if raw.size else 0.0
    f = np.where(np.abs(raw) > NOISE * largest, raw, 0.0)
    scales = np.full(6, largest if largest > 0.0 else 1.0)
    for half in (slice(0, 3), slice(3, 6)):
        size = float(np.max(np.abs(f[half]))) if f.size else 0.0
        if size > 0.0:
            scales[half] = size
    u, sn, _ = np.linalg.svd(f / scales[:, None], full_matrices=True)
    rank = int(np.sum(sn > RANK_TOLERANCE * max(float(sn[0]) if sn.size else 0.0, 1e-300)))
    normalised = u[:, :rank]
    basis = np.linalg.qr(normalised * scales[:, None])[0] if rank else np.zeros((6, 0))
    return Reach(rank, s, basis, scales, normalised)


def reachable_components(reach: Reach) -> list[str]:
    """The twist components the span reaches: those with a part in it above :data:`RANK_TOLERANCE` (relative: the
    basis is orthonormal, so a component's part in the span is at most 1)."""
    parts = np.linalg.norm(reach.normalised_basis, axis=1)  # |B^T e_j|, each component in its own units
    return [name for name, part in zip(TWIST_COMPONENTS, parts, strict=True) if part > RANK_TOLERANCE]


def require_reachable_along(forms: StrokeForms, weights: np.ndarray, key: str) -> Reach:
    """The reach, after refusing an objective ``w . t`` whose unit ``w`` has no part in the span (every stroke gives
    0 there), naming the rank of the curvature map and the components it reaches.

    ``key``: the objective's vector key (``direction`` or ``axis``). The part of ``w`` in the span is compared with
    :data:`RANK_TOLERANCE`, as the rank itself is: both are relative, so a swimmer scaled by any factor has the same
    answer.
    """
    reach = reachable_twists(forms)
    w = np.asarray(weights, float)
    w = w / np.linalg.norm(w)
    along = w / reach.scales  # w . t = (w / scales) . (t * scales): the objective in the units of the span
    if float(np.linalg.norm(reach.normalised_basis.T @ along)) > RANK_TOLERANCE * float(np.linalg.norm(along)):
        return reach
    half = slice(0, 3) if key == "direction" else slice(3, 6)
    vector = ", ".join(f"{x:.6g}" for x in w[half])
    comps = reachable_components(reach)
    mine = [c for c in comps if c in TWIST_COMPONENTS[half]]
    if mine:
        fix = f"give {'a direction' if key == 'direction' else 'an axis'} with a part in {', '.join(mine)}"
    elif key == "direction":  # no translation at all: spheres translate a swimmer only through their interaction
        fix = (
            "no translation is reachable: a swimmer translates only through the hydrodynamic interaction of its"
            " spheres, O(delta); give swimmer.delta if it is missing, or change the geometry"
        )
    else:
        fix = "no rotation is reachable at leading order: change the geometry (e.g. arms out of one line)"
    raise ProblemError(
        f"optimise.{key}",
        f"({vector}) is out of reach: this swimmer's curvature map has rank {reach.rank} of 6 at leading order, and"
        f" no reachable twist has a part along it, so every stroke gives 0 (the reachable components are"
        f" {', '.join(comps) or 'none'}); {fix}",
    )


def require_reachable(forms: StrokeForms, target: np.ndarray) -> Reach:
    """The reach, after refusing a target twist outside it (one line naming the span's rank and the excess)."""
    reach = reachable_twists(forms)
    t = np.asarray(target, float)
    outside = reach.residual(t)  # in each component's own units, as the target's size below
    size = float(np.linalg.norm(t / reach.scales))
    if np.linalg.norm(outside) > 1e-8 * max(size, 1e-300):
        names = [n for n, c in zip(TWIST_COMPONENTS, outside, strict=True) if abs(c) > 1e-8 * size]
        raise ProblemError(
            "optimise.target_twist",
            f"is out of reach: this swimmer's curvature map has rank {reach.rank} of 6 at leading order, and the target"
            f" has {np.linalg.norm(outside) / size:.3g} of its size outside its span (in {', '.join(names)}; the"
            " reachable components are"
            f" {', '.join(reachable_components(reach)) or 'none'}); give a target in the span",
        )
    if not np.any(t):
        raise ProblemError("optimise.target_twist", "is zero: the least-power stroke is rest; give a nonzero twist")
    return reach


def require_one_harmonic_reach(forms: StrokeForms, target: np.ndarray, reach: Reach) -> None:
    """Refuse K = 1 when the only correlation matrix reaching ``target`` has rank above 2.

    A one-harmonic stroke has the correlation ``(a b^T - b a^T) / 2``, of rank 2. When the curvature map is
    one-to-one on the arm pairs (e.g. four arms, rank 6), the correlation reaching ``target`` is unique, and if its
    rank exceeds 2 no one-harmonic stroke reaches the target, whatever the limits.
    """
    m = forms.n_arms
    pairs = m * (m - 1) // 2
    if reach.rank != pairs or m < 4:
        return
    a, b = np.triu_indices(m, 1)
    c = np.zeros((m, m))
    c[a, b] = np.linalg.lstsq(curvature_map(forms), np.asarray(target, float), rcond=None)[0]
    s = np.linalg.svd(c - c.T, compute_uv=False)
    if s[2] > 1e-6 * s[0]:
        raise ProblemError(
            "optimise.harmonics",
            "= 1 cannot reach this target_twist: a one-harmonic stroke has a correlation matrix of rank 2, and the"
            f" only one reaching the target has rank 4 (singular values {s[0]:.3g}, {s[2]:.3g}); set harmonics >= 2",
        )


def correlation_start(forms: StrokeForms, target: np.ndarray, harmonics: int) -> np.ndarray:
    """A stroke whose twist is ``target`` exactly when ``harmonics`` suffice (a start for least power).

    The least-norm correlation ``C`` with ``F(C) = target`` is split into rank-2 pieces
    ``s_i (u_i v_i^T - v_i u_i^T)`` (its real Schur form); piece ``i`` becomes harmonic ``i`` with
    ``a = sqrt(2 s_i / i) u_i``, ``b = sqrt(2 s_i / i) v_i``, whose correlation is that piece. Pieces beyond
    ``harmonics`` are dropped.
    """
    m = forms.n_arms
    a, b = np.triu_indices(m, 1)
    c = np.zeros((m, m))
    c[a, b] = np.linalg.lstsq(curvature_map(forms), np.asarray(target, float), rcond=None)[0]
    t, z = scipy.linalg.schur(c - c.T, output="real")
    cos, sin = np.zeros((m, harmonics)), np.zeros((m, harmonics))
    pieces = sorted(range(0, m - 1), key=lambda i: -abs(t[i, i + 1]))
    k = 0
    for i in pieces:
        small = abs(t[i, i + 1]) <= 1e-12 * max(abs(t).max(), 1e-300)
        if k >= harmonics or small or abs(t[i + 1, i] + t[i, i + 1]) > 1e-9:
            continue
        sigma = t[i, i + 1]  # block [[0, s], [-s, 0]]: C = s (u v^T - v u^T) with u, v the Schur vectors
        u, v = z[:, i], z[:, i + 1]
        if sigma < 0:
            u, v, sigma = v, u, -sigma
        scale = np.sqrt(2.0 * sigma / (k + 1))
        cos[:, k], sin[:, k] = scale * u, scale * v
        k += 1
    return to_vector(FourierStroke(cos, sin))


def one_harmonic_is_degenerate(forms: StrokeForms, harmonics: int) -> bool:
    """True when K = 1 and the curvature map is one-to-one on four or more arms' pairs (e.g. four arms, rank 6).

    Then the correlation reaching a target is unique, the one-harmonic strokes reaching it are one orbit of
    ``SL(2)`` acting on ``(a, b)``, and the twist equalities are degenerate (the rank-2 correlations form a cone of
    lower dimension), so the least power is taken in closed form (:func:`one_harmonic_least_power`).
    """
    m = forms.n_arms
    return harmonics == 1 and m >= 4 and reachable_twists(forms).rank == m * (m - 1) // 2


def one_harmonic_least_power(forms: StrokeForms, target: np.ndarray) -> np.ndarray:
    """The least-power one-harmonic stroke with the unique rank-2 correlation ``C = s (u v^T - v u^T)``.

    With ``[a b] = [u v] N``, ``det N = 2 s`` and ``S = [u v]^T G [u v]``, the power ``tr(N^T S N) / 2`` is least,
    ``2 s sqrt(det S)``, at ``N = sqrt(2 s) det(S)^(1/4) S^(-1/2)``. Call after :func:`require_one_harmonic_reach`.
    """
    x = correlation_start(forms, target, 1)
    stroke_a, stroke_b = x.reshape(forms.n_arms, 2).T
    s = 0.5 * float(np.linalg.norm(stroke_a) * np.linalg.norm(stroke_b))  # the start has a, b orthogonal
    u, v = stroke_a / np.linalg.norm(stroke_a), stroke_b / np.linalg.norm(stroke_b)
    uv = np.column_stack([u, v])
    gram = uv.T @ forms.gram_matrix @ uv
    w, q = np.linalg.eigh(gram)
    n = np.sqrt(2.0 * s) * np.linalg.det(gram) ** 0.25 * (q @ np.diag(w**-0.5) @ q.T)
    ab = uv @ n
    return to_vector(FourierStroke(ab[:, :1], ab[:, 1:]))


@dataclass(frozen=True)
class PowerBound:
    """Lower bound ``p >= (u . t) / lambda_max(Q_u, Q_p)`` on the power of any stroke with twist ``t``.

    Attributes
    ----------
    power
        The bound, maximised over the unit vector ``u`` (any ``u`` gives a valid bound).
    direction
        The maximising ``u`` (6,).
    stroke
        First-harmonic generalised eigenvector of ``(Q_u, Q_p)`` scaled to ``u . t`` (its twist along ``u``).
    """

    power: float
    direction: np.ndarray
    stroke: np.ndarray


def _top_pair(q: np.ndarray, qp: np.ndarray, u: np.ndarray) -> tuple[float, np.ndarray]:
    values, vectors = scipy.linalg.eigh(np.einsum("j,jab->ab", u, q), qp)
    return float(values[-1]), vectors[:, -1]  # the eigenvector has x^T Q_p x = 1


def eigen_power_bound(forms: StrokeForms, target: np.ndarray) -> PowerBound:
    """The largest eigen bound on the least power for the twist ``target`` (no limits; valid for any K).

    For any ``u``, ``u . t(x) <= lambda_max(Q_u, Q_p) p(x)`` (:mod:`optstroke.optimise.leading.eigen`), so with
    ``u . t = 1`` every stroke reaching ``t`` has ``p >= 1 / lambda_max(Q_u, Q_p)``. ``lambda_max`` is convex in
    ``u``: it is minimised over the plane ``u . t = 1`` by BFGS with the gradient ``dlambda/du_j = x^T Q_j x``
    (``x`` the top eigenvector). This is the value of the Shor relaxation (its dual); any ``u`` gives a valid bound.
    """
    from scipy.optimize import minimize

    t = np.asarray(target, float)
    q, qp = twist_forms(forms, 1), power_form(forms, 1)
    u0 = t / float(t @ t)
    null = scipy.linalg.null_space(t[None, :])  # (6, 5)

    def lam(z: np.ndarray) -> tuple[float, np.ndarray]:
        value, x = _top_pair(q, qp, u0 + null @ z)
        return value, null.T @ np.array([x @ qj @ x for qj in q])

    res = minimize(lam, np.zeros(null.shape[1]), jac=True, method="BFGS", options={"gtol": 1e-12, "maxiter": 500})
    z = res.x if res.fun < lam(np.zeros(null.shape[1]))[0] else np.zeros(null.shape[1])
    u = u0 + null @ z
    value, x = _top_pair(q, qp, u)
    if value <= 0.0:
        return PowerBound(0.0, u / np.linalg.norm(u), x)
    along = float(x @ np.einsum("j,jab->ab", u, q) @ x)  # = value
    x = x * np.sqrt(1.0 / along)  # u . t(x) = 1 = u . target
    return PowerBound(1.0 / value, u / np.linalg.norm(u), x)
