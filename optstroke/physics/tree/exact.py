"""Finite amplitude of a tree swimmer: net rigid motion over a period, mean twist, mean power, validity, contact.

The twist ``A(l) dl/dt`` is evaluated on all Gauss points of the period at once and integrated on SE(3) by
the fourth-order Magnus method (:mod:`.motion`); the error is estimated from a run at half the steps.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from optstroke.errors import ContactError, ProblemError
from optstroke.physics.hydro import registry
from optstroke.physics.hydro.registry import DEFAULT_MODEL
from optstroke.physics.line.exact import ModelValidity
from optstroke.physics.stroke import FourierStroke, sample_times
from optstroke.physics.tree.balance import body_twist, check_model
from optstroke.physics.tree.geometry import TreeSwimmer
from optstroke.physics.tree.mobility import normalised_interaction
from optstroke.physics.tree.motion import integrate, mean_twist_of, path

#: Default number of Magnus steps per period: ``max(STEPS, 32 K)``.
STEPS = 512


def _scales(tree: TreeSwimmer) -> tuple[float, float]:
    if tree.eps is None or tree.delta is None:
        missing = "swimmer.eps" if tree.eps is None else "swimmer.delta"
        raise ProblemError(missing, "is needed by the finite-amplitude models; add it to [swimmer]")
    return tree.eps, tree.delta


def _check_stroke(tree: TreeSwimmer, stroke: FourierStroke) -> None:
    if stroke.n_arms != tree.n_arms:
        raise ProblemError(
            "stroke", f"has {stroke.n_arms} arms but the swimmer has {tree.n_arms}; give one row per arm"
        )


def shape_at(tree: TreeSwimmer, stroke: FourierStroke, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Arm lengths ``L + eps lt`` and rates ``eps dlt/dtau``, each (M, m), at times ``tau`` (M,)."""
    eps, _ = _scales(tree)
    lt, dlt = stroke.evaluate(tau)
    return (tree.arm_array[:, None] + eps * lt).T, (eps * dlt).T


def check_tree_no_contact(tree: TreeSwimmer, stroke: FourierStroke, samples: int = 2048) -> float:
    """Smallest gap ``|X_i - X_j| - a_i - a_j`` over all sphere pairs and ``samples`` times, in units of L.

    Raises
    ------
    ContactError
        If two spheres touch or overlap at some time, naming the nodes and the time.
    """
    _check_stroke(tree, stroke)
    tau = sample_times(samples)
    lengths, _ = shape_at(tree, stroke, tau)
    if np.any(lengths <= 0):
        m, k = np.unravel_index(np.argmin(lengths), lengths.shape)
        raise ContactError(
            "stroke", f"arm {k} reaches length {lengths[m, k]:.3g} L <= 0 at tau = {tau[m]:.4f}; reduce swimmer.eps"
        )
    x = tree.sphere_positions(lengths)
    d = x[:, :, None, :] - x[:, None, :, :]
    a = tree.sphere_radii_in_arm_units()
    gap = np.sqrt(np.einsum("mijd,mijd->mij", d, d)) - (a[:, None] + a[None, :])
    s = tree.n_spheres
    gap[:, np.arange(s), np.arange(s)] = np.inf
    m, i, j = np.unravel_index(np.argmin(gap), gap.shape)
    smallest = float(gap[m, i, j])
    if smallest <= 0.0:
        ni, nj = sorted((int(tree.sphere_nodes[i]), int(tree.sphere_nodes[j])))
        raise ContactError(
            "stroke",
            f"the spheres at nodes {ni} and {nj} touch at tau = {tau[m]:.4f} (gap {smallest:.3g} L); reduce"
            " swimmer.eps or the amplitudes, or lengthen swimmer.arms",
        )
    return smallest


def tree_model_validity(tree: TreeSwimmer, stroke: FourierStroke, model: str, samples: int = 1024) -> ModelValidity:
    """Smallest eigenvalue of the model's normalised 3D matrix over ``samples`` times (the line's rule)."""
    _, delta = _scales(tree)
    tau = sample_times(samples)
    lengths, _ = shape_at(tree, stroke, tau)
    b = normalised_interaction(tree.sphere_positions(lengths), tree.sphere_radii, delta, model)
    lam = np.linalg.eigvalsh(b)[..., 0]
    m = int(np.argmin(lam))
    return ModelValidity(model, float(lam[m]), float(tau[m]), registry.lookup(model).validity_threshold, samples)


def _twist_function(tree: TreeSwimmer, stroke: FourierStroke, model: str) -> Any:
    def twist(tau: np.ndarray) -> np.ndarray:
        lengths, rates = shape_at(tree, stroke, tau)
        return body_twist(tree, lengths, rates, model)[0]

    return twist


@dataclass(frozen=True)
class TreeExactResult:
    """Net motion, mean twist and mean power of one stroke on one finite-amplitude model.

    Attributes
    ----------
    model
        The model.
    mean_twist
        ``(c, rotation vector of Q) / (2 pi)`` (6,), initial body frame; velocity in omega L, rotation in omega.
    power
        Mean power ``<sum u_i . f_i>`` in units of ``6 pi mu Rbar omega^2 L^2``.
    net_motion
        ``g(2 pi)`` (4, 4): rotation ``Q`` and translation ``c`` of the reference point over one period.
    integration_error
        Largest difference of the mean twist from a run at half the steps, divided by 15 (Richardson).
    steps, samples
        Magnus steps of the integration; equally spaced samples of the power average.
    """

    model: str
    mean_twist: np.ndarray
    power: float
    net_motion: np.ndarray
    integration_error: float
    steps: int
    samples: int

    def to_dict(self) -> dict[str, Any]:
        """JSON form."""
        return {
            "mean_twist": [float(x) for x in self.mean_twist],
            "power": self.power,
            "net_rotation": self.net_motion[:3, :3].tolist(),
            "net_translation": self.net_motion[:3, 3].tolist(),
            "integration_error": self.integration_error,
            "steps": self.steps,
        }


def tree_exact(
    tree: TreeSwimmer, stroke: FourierStroke, model: str = DEFAULT_MODEL, samples: int = 1024, steps: int | None = None
) -> TreeExactResult:
    """Mean twist and mean power of a stroke at the swimmer's eps and delta (contact checked first)."""
    check_model(tree, model)
    check_tree_no_contact(tree, stroke)
    n = steps or max(STEPS, 32 * stroke.harmonics)
    twist = _twist_function(tree, stroke, model)
    g = integrate(twist, 0.0, 2.0 * np.pi, n)
    coarse = integrate(twist, 0.0, 2.0 * np.pi, n // 2)
    mean = mean_twist_of(g)
    error = float(np.max(np.abs(mean - mean_twist_of(coarse)))) / 15.0
    lengths, rates = shape_at(tree, stroke, sample_times(samples))
    power = float(body_twist(tree, lengths, rates, model)[1].mean())
    return TreeExactResult(model, mean, power, g, error, n, samples)


def tree_motion(
    tree: TreeSwimmer, stroke: FourierStroke, model: str = DEFAULT_MODEL, periods: int = 3, steps_per_period: int = 256
) -> tuple[np.ndarray, np.ndarray]:
    """Rigid motion over whole periods: times (P,) and ``g(tau)`` (P, 4, 4), ``P = periods * steps + 1``.

    ``g(k 2 pi + t) = g(2 pi)^k g(t)``, since the twist is periodic. The reference point's path is
    ``g[:, :3, 3]``; the orientation ``g[:, :3, :3]`` maps body to world (world = initial body frame).
    """
    check_model(tree, model)
    check_tree_no_contact(tree, stroke)
    one = path(_twist_function(tree, stroke, model), 0.0, 2.0 * np.pi, steps_per_period)
    out = [one[:1]]
    start = np.eye(4)
    for _ in range(periods):
        out.append(start @ one[1:])
        start = start @ one[-1]
    g = np.concatenate(out, axis=0)
    tau = np.linspace(0.0, 2.0 * np.pi * periods, g.shape[0])
    return tau, g
