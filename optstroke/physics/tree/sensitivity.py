"""Finite-amplitude mean twist of a tree swimmer's strokes with its exact gradient in the Fourier coefficients.

:class:`PeriodTwist` integrates the body twist over one period by the Magnus method of :mod:`.motion`, for a
batch of coefficient vectors at once, and differentiates the mean twist in reverse mode: the adjoint of the Magnus
product gives the mean twist's sensitivity to the twist at every Gauss point, and the adjoint of the force and
torque balance (:mod:`.balance`) carries it to the arm lengths, with the mobility's derivative by complex step (one
complex mobility per arm, no complex solve). Every derivative is exact to rounding, and a gradient costs a few
evaluations of the twist whatever the number of coefficients. :func:`tree_exact_gradient` adds the mean power and
its gradient.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from optstroke.errors import ProblemError
from optstroke.physics.fourier_basis import arm_basis, combine, trig
from optstroke.physics.hydro import registry
from optstroke.physics.hydro.registry import DEFAULT_MODEL
from optstroke.physics.line.leading_order import to_vector
from optstroke.physics.stroke import FourierStroke, sample_times
from optstroke.physics.tree.balance import (
    Connection,
    body_twist,
    check_model,
    connection,
    rigid_map,
    shape_chunk,
    spin_basis,
)
from optstroke.physics.tree.exact import STEPS, check_tree_no_contact
from optstroke.physics.tree.geometry import TreeSwimmer
from optstroke.physics.tree.mobility import mobility_matrices, resistance_matrices
from optstroke.physics.tree.motion import (
    gauss_times,
    magnus_exponents,
    mean_twist_of,
    product,
    se3_exp,
    skew,
    step_exponentials,
)

#: Complex step of the gradients.
STEP = 1e-30
#: The Magnus step's commutator weight: ``Omega = h/2 (xi_1 + xi_2) + C h^2 [xi_1, xi_2]``.
COMMUTATOR = np.sqrt(3.0) / 12.0


def adjoint_matrix(xi: np.ndarray) -> np.ndarray:
    """``ad_xi`` (..., 6, 6) with ``ad_xi y = [xi, y]`` (:func:`~optstroke.physics.tree.motion.bracket`)."""
    u, w = skew(xi[..., :3]), skew(xi[..., 3:])
    return np.concatenate([np.concatenate([w, u], axis=-1), np.concatenate([np.zeros_like(w), w], axis=-1)], axis=-2)


def mean_twist_jacobian(g: np.ndarray) -> np.ndarray:
    """``d mean_twist_of(g) / dg`` (6, 4, 4) at a net motion ``g`` (4, 4), by complex step (the bottom row is 0).

    Through the complex rotation vector, so for net rotations below 0.9 pi per period (ValueError beyond).
    """
    shifts = np.zeros((12, 4, 4), dtype=complex)
    rows, cols = np.divmod(np.arange(12), 4)
    shifts[np.arange(12), rows, cols] = 1j * STEP
    out = np.zeros((6, 4, 4))
    out[:, :3, :] = (mean_twist_of(g[None] + shifts).imag / STEP).T.reshape(6, 3, 4)
    return out


def magnus_adjoint(xi: np.ndarray, h: float, outputs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The net motion of the Magnus product and the sensitivity of ``outputs @ mean twist`` to its twists.

    Parameters
    ----------
    xi
        Twists (S, 2, 6) at the two Gauss points of each of S steps of length ``h``.
    outputs
        (o, 6): the combinations of the mean twist wanted.

    Returns
    -------
    g, lam
        ``g`` (4, 4) as :func:`~optstroke.physics.tree.motion.integrate` gives it, and ``lam`` (o, S, 2, 6),
        ``d (outputs @ mean_twist_of(g)) / d xi``.
    """
    omega = magnus_exponents(xi, h)  # (S, 6)
    e = se3_exp(omega)
    g = product(e)
    de = se3_exp(omega[:, None, :] + 1j * STEP * np.eye(6)).imag / STEP  # (S, 6, 4, 4): d exp / d omega_k
    before, after = np.empty_like(e), np.empty_like(e)  # e_0 ... e_{n-1} and e_{n+1} ... e_{S-1}
    before[0], after[-1] = np.eye(4), np.eye(4)
    for n in range(1, e.shape[0]):
        before[n] = before[n - 1] @ e[n - 1]
        after[-1 - n] = e[-n] @ after[-n]
    w = np.einsum("oj,jab->oab", outputs, mean_twist_jacobian(g))  # d out / d g
    sens = np.einsum("nba,obd,ned->onae", before, w, after)  # d out / d e_n = before_n^T w after_n^T
    lam_omega = np.einsum("onae,nkae->onk", sens, de)  # (o, S, 6)
    x1, x2 = xi[:, 0], xi[:, 1]
    half = 0.5 * h * np.eye(6)
    d1 = half - COMMUTATOR * h**2 * adjoint_matrix(x2)  # d omega / d xi_1, as [xi_1, xi_2] = -ad_xi2 xi_1
    d2 = half + COMMUTATOR * h**2 * adjoint_matrix(x1)
    lam = np.stack([np.einsum("onk,nkj->onj", lam_omega, d1), np.einsum("onk,nkj->onj", lam_omega, d2)], axis=2)
    return g, lam


def astuple_connection(c: Connection) -> tuple[np.ndarray, ...]:
    """The arrays of a :class:`~optstroke.physics.tree.balance.Connection`, in its fields' order."""
    return tuple(getattr(c, f.name) for f in fields(c))


class PeriodTwist:
    """Mean twist over one period of strokes with K harmonics on a finite-amplitude model, and its gradient.

    Coefficient vectors ``x`` are in :func:`optstroke.physics.line.leading_order.to_vector`'s layout (arm by arm
    ``[a_1..a_K, b_1..b_K]``); the body twist is integrated by ``steps`` Magnus steps, exactly as
    :func:`optstroke.physics.tree.exact.tree_exact` does with that many steps.

    Parameters
    ----------
    tree
        The swimmer, with eps and delta.
    model, harmonics, steps
        The model, K and the Magnus steps per period.
    """

    def __init__(self, tree: TreeSwimmer, model: str, harmonics: int, steps: int) -> None:
        check_model(tree, model)
        if tree.eps is None or tree.delta is None:
            raise ProblemError("swimmer.eps", f"model {model!r} needs swimmer.eps and swimmer.delta")
        self.tree, self.model, self.harmonics, self.steps = tree, model, harmonics, steps
        #: The model is a grand resistance (``f = R u``, e.g. friction), not a mobility.
        self.resistance = registry.lookup(model).kind == "resistance"
        self.eps, self.delta = float(tree.eps), float(tree.delta)
        self.h = 2.0 * np.pi / steps
        self.tau = gauss_times(0.0, 2.0 * np.pi, steps)
        self.trig = trig(harmonics, self.tau)  # (K, M) each
        self.rows = arm_basis(harmonics, self.tau)  # (M, 2K) each
        self.basis = spin_basis(tree)  # (6, q)
        self.size = 2 * tree.n_arms * harmonics
        #: Whether the model's pair blocks depend on the separation alone and its self blocks on nothing (free
        #: space); a model whose blocks depend on the position (near a wall) sets False.
        self.translation_invariant = True
        self.chunk = shape_chunk(tree)  # shapes per batch of the connection
        self.keep = self.tau.size <= 4 * self.chunk  # keep the connection at every time for the gradient
        self._forward_cache: tuple[bytes, tuple[np.ndarray, np.ndarray, list[Connection], np.ndarray]] | None = None

    def shapes(self, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Arm lengths ``L + eps lt`` and rates ``eps dlt`` (..., M, m) at the Gauss times of coefficients (..., n)."""
        xs = np.asarray(xs)
        k = self.harmonics
        c = xs.reshape(xs.shape[:-1] + (self.tree.n_arms, 2 * k))
        lt, dlt = combine(c[..., :k], c[..., k:], *self.trig)  # (..., m, M)
        lengths = self.tree.arm_array[:, None] + self.eps * lt
        return np.swapaxes(lengths, -1, -2), np.swapaxes(self.eps * dlt, -1, -2)

    def mean_twists(self, xs: np.ndarray) -> np.ndarray:
        """Mean twists (..., 6) of coefficient vectors (..., n); NaN where an arm length reaches 0.

        Complex-safe (complex-step derivatives), for net rotations below 0.9 pi per period.
        """
        xs = np.asarray(xs)
        if xs.ndim == 1 and not np.iscomplexobj(xs):  # one stroke: the gradient's forward pass, kept for it
            lengths, _, _, xi = self._forward(xs.astype(float))
            if np.any(lengths <= 0):
                return np.full(6, np.nan)
            return mean_twist_of(product(step_exponentials(xi.reshape(self.steps, 2, 6), self.h)))
        flat = xs.reshape(-1, self.size)
        lengths, rates = self.shapes(flat)
        ok = np.all(lengths.real > 0, axis=(1, 2))
        out = np.full((flat.shape[0], 6), np.nan, dtype=np.result_type(xs, float))
        if np.any(ok):
            xi, _ = body_twist(self.tree, lengths[ok], rates[ok], self.model)  # (b, M, 6)
            out[ok] = mean_twist_of(product(step_exponentials(xi.reshape(-1, self.steps, 2, 6), self.h)))
        return out.reshape(xs.shape[:-1] + (6,))

    def gradient(self, x: np.ndarray, outputs: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Mean twist (6,) of one coefficient vector and the gradient (o, n) of ``outputs @ mean twist``.

        ``outputs`` (o, 6) defaults to the identity (the Jacobian). Raises ValueError where an arm length
        reaches 0.
        """
        lengths, rates, kept, xi = self._forward(np.asarray(x, dtype=float))
        if np.any(lengths <= 0):
            raise ValueError("an arm length reaches 0: the stroke has no finite-amplitude motion")
        out = np.eye(6) if outputs is None else np.atleast_2d(np.asarray(outputs, dtype=float))
        g, lam = magnus_adjoint(xi.reshape(self.steps, 2, 6), self.h, out)
        lam = lam.reshape(out.shape[0], -1, 6)  # (o, M, 6)
        grad = np.zeros((out.shape[0], self.tree.n_arms, 2 * self.harmonics))
        # the adjoint's complex mobilities: three (or one per arm) for each shape of a batch
        steps = shape_chunk(self.tree, 16 if self.translation_invariant else 4 * self.tree.n_arms + 4)
        for i, span in enumerate(self._spans()):
            c = kept[i] if self.keep else connection(self.tree, lengths[span], self.model)
            for j in range(span.start, min(span.stop, self.tau.size), steps):
                sub = slice(j, min(j + steps, span.stop, self.tau.size))
                part = slice(sub.start - span.start, sub.stop - span.start)
                piece = Connection(*(np.asarray(a)[part] for a in astuple_connection(c)))
                grad += self._balance_adjoint(piece, lengths[sub], rates[sub], lam[:, sub], sub)
        return mean_twist_of(g), self.eps * grad.reshape(out.shape[0], self.size)

    def _spans(self) -> list[slice]:
        return [slice(i, i + self.chunk) for i in range(0, self.tau.size, self.chunk)]

    def _forward(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[Connection], np.ndarray]:
        """Lengths, rates, the connection per batch (when kept) and the twists (M, 6) of one stroke; cached."""
        key = x.tobytes()
        if self._forward_cache is not None and self._forward_cache[0] == key:
            return self._forward_cache[1]
        lengths, rates = self.shapes(x)  # (M, m)
        kept: list[Connection] = []
        xi = np.full((lengths.shape[0], 6), np.nan)
        if np.all(lengths > 0):
            for span in self._spans():
                c = connection(self.tree, lengths[span], self.model)
                xi[span] = np.einsum("tja,ta->tj", c.twist, rates[span])
                if self.keep:
                    kept.append(c)
        self._forward_cache = (key, (lengths, rates, kept, xi))
        return lengths, rates, kept, xi

    def _balance_adjoint(
        self, c: Connection, lengths: np.ndarray, rates: np.ndarray, lam: np.ndarray, span: slice
    ) -> np.ndarray:
        """``sum_t lam_t . d xi_t / d(coefficients)`` over the times of ``span``, without the factor eps: (o, m, 2K).

        With ``xi = A(l) ldot``, ``d xi = dA ldot + A dldot``. For ``dA``: the twist solves ``H w = -K^T R E ldot``
        (``H = K^T R K``, forces ``f = R u`` with ``K^T f = 0``), so ``lam . dA/dl_a ldot = -f . (dK_a nu)
        - (K nu) . dR_a u - p . (dK_a w)`` with ``nu = H^-1 basis^T lam`` and ``p = R K nu``; ``dK_a`` turns a
        rotation W into ``W x e_ia`` (``e_ia = dX_i/dl_a``), and ``dR = -R dM R`` for a mobility model.
        """
        tree, t = self.tree, lengths.shape[0]
        s, o = tree.n_spheres, lam.shape[0]
        f = np.einsum("tia,ta->ti", c.force, rates)  # (t, 3s)
        omega = np.einsum("tja,ta->tj", c.twist[:, 3:, :], rates)  # (t, 3)
        mu = np.einsum("otj,jq->tqo", lam, self.basis)
        nu = np.linalg.solve(c.rigid_resistance, mu)  # (t, q, o)
        p = c.rigid_force @ nu  # (t, 3s, o)
        w_nu = np.einsum("jq,tqo->toj", self.basis[3:], nu)  # (t, o, 3): the rotation of basis nu
        p3 = np.moveaxis(p.reshape(t, s, 3, o), -1, 1)  # (t, o, s, 3)
        cross = np.cross(f.reshape(t, 1, s, 3), w_nu[:, :, None, :]) + np.cross(p3, omega[:, None, None, :])
        disp = tree.arm_displacements  # (s, m, 3)
        sens = -np.einsum("tosd,sad->ota", cross, disp)  # the rigid map's part, e . (f x W_nu) + e . (p x Omega)
        rel = tree.sphere_positions(lengths)
        if self.resistance:  # - (K nu) . dR_a u
            k_nu = rigid_map(rel) @ np.einsum("jq,tqo->tjo", self.basis, nu)  # (t, 3s, o)
            sens -= self._matrix_derivative(rel, k_nu, np.einsum("tia,ta->ti", c.velocity, rates))
        else:  # + p . dM_a f
            sens += self._matrix_derivative(rel, p, f)
        along = np.einsum("otj,tja->ota", lam, c.twist)  # lam . A_a, the coefficient of dldot_a
        e_rows, d_rows = self.rows[0][span], self.rows[1][span]
        return np.einsum("ota,tk->oak", sens, e_rows) + np.einsum("ota,tk->oak", along, d_rows)

    def _matrix(self, positions: np.ndarray) -> np.ndarray:
        """The model's grand mobility (its grand resistance for a resistance model) at (complex) sphere positions."""
        tree = self.tree
        if self.resistance:
            return resistance_matrices(positions, tree.sphere_radii, self.delta, self.model)
        return mobility_matrices(positions, tree.sphere_radii, self.delta, self.model)

    def _matrix_derivative(self, rel: np.ndarray, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        """``left^T (d matrix / dl_a) right`` (o, t, m) at positions ``rel`` (t, s, 3); left (t, 3s, o), right (t, 3s).

        With :attr:`translation_invariant` (free space: pair blocks of the separation alone, constant self
        blocks), three complex steps give every pair block's derivative in the separation: sphere i moved by
        ``i h`` times ``c_i`` along x, y or z, with distinct ``c_i``, changes block ij by ``(c_i - c_j) h dM_ij/dr``;
        arm a then moves the pairs it separates along its direction. Otherwise one complex step per arm.
        """
        tree, t, o = self.tree, rel.shape[0], left.shape[-1]
        if not self.translation_invariant:
            shifted = rel[None] + 1j * STEP * np.moveaxis(tree.arm_displacements, 1, 0)[:, None]  # (m, t, s, 3)
            return np.einsum("tio,atij,tj->ota", left, self._matrix(shifted).imag / STEP, right)
        s = tree.n_spheres
        c = np.arange(s, dtype=float)
        shifted = rel[None] + 1j * STEP * c[None, None, :, None] * np.eye(3)[:, None, None, :]  # (3, t, s, 3)
        d = (self._matrix(shifted).imag / STEP).reshape(3, t, s, 3, s, 3)  # (c_i - c_j) dM_ij / dr_d
        q = np.einsum("tiao,ntiajb,tjb->notij", left.reshape(t, s, 3, o), d, right.reshape(t, s, 3))
        apart = c[:, None] - c[None, :]
        np.fill_diagonal(apart, 1.0)  # the self blocks do not change
        q /= apart
        beyond = tree.path_matrix[tree.sphere_nodes]  # (s, m): sphere i moves with arm a
        return np.einsum("ad,dots,sa->ota", tree.direction_array, q.sum(axis=-1) - q.sum(axis=-2), beyond)


@dataclass(frozen=True)
class TreeExactGradient:
    """Finite-amplitude mean twist and power of one stroke, with gradients in the coefficient vector x.

    Attributes
    ----------
    model
        The model.
    mean_twist
        (6,) as :class:`~optstroke.physics.tree.exact.TreeExactResult`.
    twist_gradient
        (6, n): ``d mean_twist / dx``, x in :func:`optstroke.physics.line.leading_order.to_vector`'s layout.
    power, power_gradient
        Mean power and its gradient (n,).
    """

    model: str
    mean_twist: np.ndarray
    twist_gradient: np.ndarray
    power: float
    power_gradient: np.ndarray


def tree_exact_gradient(
    tree: TreeSwimmer, stroke: FourierStroke, model: str = DEFAULT_MODEL, steps: int | None = None, samples: int = 256
) -> TreeExactGradient:
    """Mean twist and mean power at the swimmer's eps and delta, and their gradients in the coefficients.

    ``steps`` Magnus steps (default as :func:`~optstroke.physics.tree.exact.tree_exact`) and ``samples``
    equally spaced times for the power (the default 256 suits K <= 16). Contact is checked first. The power's
    gradient takes the power matrix's shape derivative by complex step through the connection.
    """
    check_model(tree, model)
    check_tree_no_contact(tree, stroke)
    k = stroke.harmonics
    mean, jacobian = PeriodTwist(tree, model, k, steps or max(STEPS, 32 * k)).gradient(to_vector(stroke))
    assert tree.eps is not None
    eps, m = tree.eps, tree.n_arms
    tau = sample_times(samples)
    lt, dlt = stroke.evaluate(tau)
    lengths, rates = (tree.arm_array[:, None] + eps * lt).T, (eps * dlt).T
    shifted = lengths[None, :, :] + 1j * STEP * np.eye(m)[:, None, :]  # (m, M, m): one complex shape per arm
    g = connection(tree, shifted, model).power_matrix()
    gram, d_gram = g[0].real, g.imag / STEP
    g_rate = np.einsum("tab,tb->ta", gram, rates)
    power = float(np.einsum("ta,ta->", rates, g_rate)) / samples
    quad = np.einsum("tb,atbc,tc->at", rates, d_gram, rates)  # ldot^T dG/dl_alpha ldot
    e_rows, d_rows = arm_basis(k, tau)
    d_power = eps * (quad @ e_rows + 2.0 * g_rate.T @ d_rows) / samples
    return TreeExactGradient(model, mean, jacobian, power, d_power.ravel())


def coefficient_vector(stroke: FourierStroke) -> np.ndarray:
    """The stroke's coefficient vector x (the layout of the gradients)."""
    return to_vector(stroke)
