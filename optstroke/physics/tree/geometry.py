"""Geometry of a tree swimmer: nodes (spheres or massless hubs) joined by arms of fixed body-frame directions.

Physics notes, "Swimmers beyond the line": ``X_child = X_parent + l_alpha d_alpha``, node 0 at the
origin, reference point ``o`` the drag-weighted centroid of the spheres at rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from optstroke.errors import ProblemError
from optstroke.physics.line.swimmer import MAX_SPHERES, Swimmer
from optstroke.physics.ranges import check_range

#: Directions closer than this to parallel count as parallel; positions this close (in L) to a line are on it.
COLLINEAR_TOLERANCE = 1e-10


def _is_number(x: object) -> bool:
    return not isinstance(x, bool) and isinstance(x, (int, float, np.integer, np.floating))


def _vector(key: str, values: Any, *, zero_ok: bool) -> tuple[float, ...]:
    if isinstance(values, (str, bytes, dict)) or not hasattr(values, "__len__"):
        raise ProblemError(key, f"must be a list of numbers, got {type(values).__name__}")
    out: list[float] = []
    for i, x in enumerate(values):
        if not _is_number(x):
            raise ProblemError(f"{key}[{i}]", f"must be a number, got {type(x).__name__}")
        x = float(x)
        if not math.isfinite(x) or x < 0.0 or (x == 0.0 and not zero_ok):
            need = "a finite number >= 0 (0: a massless hub)" if zero_ok else "a finite positive number"
            raise ProblemError(f"{key}[{i}]", f"must be {need}, got {x!r}")
        out.append(x)
    return tuple(out)


def _parents(key: str, values: Any, n_arms: int) -> tuple[int, ...]:
    if values is None:
        return tuple(range(n_arms))
    if isinstance(values, (str, bytes, dict)) or not hasattr(values, "__len__"):
        raise ProblemError(key, "must be a list of node numbers, one per arm (arm k joins parents[k] to node k + 1)")
    if len(values) != n_arms:
        raise ProblemError(key, f"needs one parent node per arm ({n_arms}), got {len(values)}")
    out: list[int] = []
    for k, p in enumerate(values):
        if isinstance(p, bool) or not isinstance(p, (int, np.integer)) or not 0 <= p <= n_arms:
            raise ProblemError(f"{key}[{k}]", f"must be a node number from 0 to {n_arms}, got {p!r}")
        if p == k + 1:
            raise ProblemError(f"{key}[{k}]", f"arm {k} would join node {k + 1} to itself; give another parent node")
        out.append(int(p))
    # every node must reach node 0 through its parents; a loop means a cycle (a node with two parents)
    for start in range(1, n_arms + 1):
        node, seen = start, [start]
        while node != 0:
            node = out[node - 1]
            if node in seen:
                loop = seen[seen.index(node) :]
                raise ProblemError(
                    key,
                    f"nodes {loop} form a cycle and are not joined to node 0 (a node with two parents);"
                    " a tree needs every node but 0 reached from node 0 through parents",
                )
            seen.append(node)
    return tuple(out)


def _directions(key: str, values: Any, n_arms: int) -> tuple[tuple[tuple[float, float, float], ...], tuple[float, ...]]:
    if values is None:
        return ((1.0, 0.0, 0.0),) * n_arms, (1.0,) * n_arms
    if isinstance(values, (str, bytes, dict)) or not hasattr(values, "__len__"):
        raise ProblemError(key, "must be a list of [x, y, z] unit vectors, one per arm")
    if len(values) != n_arms:
        raise ProblemError(key, f"needs one [x, y, z] direction per arm ({n_arms}), got {len(values)}")
    out: list[tuple[float, float, float]] = []
    norms: list[float] = []
    for k, d in enumerate(values):
        if isinstance(d, (str, bytes, dict)) or not hasattr(d, "__len__") or len(d) != 3:
            raise ProblemError(f"{key}[{k}]", f"must be a list of three numbers [x, y, z], got {d!r}")
        for j, x in enumerate(d):
            if not _is_number(x) or not math.isfinite(float(x)):
                raise ProblemError(f"{key}[{k}][{j}]", f"must be a finite number, got {x!r}")
        v = np.asarray(d, dtype=float)
        norm = float(np.linalg.norm(v))
        if norm == 0.0:
            raise ProblemError(f"{key}[{k}]", "is the zero vector; give the arm's direction as a nonzero [x, y, z]")
        if not math.isfinite(norm):
            raise ProblemError(f"{key}[{k}]", "is too long to normalise; give the direction as a unit [x, y, z]")
        norms.append(1.0 if math.isclose(norm, 1.0, rel_tol=1e-12, abs_tol=0.0) else norm)
        u = v if norms[-1] == 1.0 else v / norm
        out.append((float(u[0]), float(u[1]), float(u[2])))
    return tuple(out), tuple(norms)


@dataclass(frozen=True)
class TreeSwimmer:
    """Spheres and massless hubs at the nodes of a tree of arms with fixed body-frame directions.

    Parameters
    ----------
    radii
        One per node: sphere radius in units of the mean sphere radius, or 0 for a massless hub.
        At least three spheres.
    arms
        Mean arm lengths ``L_alpha`` in units of the mean arm, one per arm; ``len(radii) == len(arms) + 1``.
    parents
        Arm ``k`` joins node ``parents[k]`` to node ``k + 1``; default ``0, 1, ..., m - 1`` (a chain).
    directions
        Unit body-frame direction of each arm, ``X_{k+1} = X_{parents[k]} + l_k d_k``; default ``+x``.
        Nonzero vectors of another length are normalised (:attr:`direction_norms` records the lengths
        given, so a front end can say so); the zero vector is refused.
    eps, delta
        Optional ``eps = amplitude / L`` and ``delta = 3 R / (2 L)``, as for :class:`Swimmer`.

    Raises
    ------
    ProblemError
        For wrong lengths or values, a cycle, too few spheres, spheres that overlap at rest, or spheres on
        one line at rest that leave it when an arm changes length (spin undetermined at rest).
    """

    radii: tuple[float, ...]
    arms: tuple[float, ...]
    parents: tuple[int, ...] | None = None
    directions: tuple[tuple[float, float, float], ...] | None = None
    eps: float | None = None
    delta: float | None = None
    _key: str = field(default="swimmer", repr=False, compare=False)
    direction_norms: tuple[float, ...] = field(default=(), repr=False, compare=False)

    def __post_init__(self) -> None:
        k = self._key
        arms = _vector(f"{k}.arms", self.arms, zero_ok=False)
        if len(arms) < 2:
            raise ProblemError(f"{k}.arms", f"needs at least 2 arms (3 spheres), got {len(arms)}")
        radii = _vector(f"{k}.radii", self.radii, zero_ok=True)
        if len(radii) != len(arms) + 1:
            raise ProblemError(
                f"{k}.radii",
                f"needs one entry per node, len(arms) + 1 = {len(arms) + 1} (0 for a hub), got {len(radii)}",
            )
        if len(radii) > MAX_SPHERES:
            raise ProblemError(f"{k}.radii", f"at most {MAX_SPHERES} nodes are supported, got {len(radii)}")
        if sum(r > 0 for r in radii) < 3:
            raise ProblemError(
                f"{k}.radii",
                "needs at least 3 spheres (radius > 0): two spheres only pull along the line joining them and"
                " cannot swim",
            )
        parents = _parents(f"{k}.parents", self.parents, len(arms))
        directions, norms = _directions(f"{k}.directions", self.directions, len(arms))
        object.__setattr__(self, "radii", radii)
        object.__setattr__(self, "arms", arms)
        object.__setattr__(self, "parents", parents)
        object.__setattr__(self, "directions", directions)
        if not self.direction_norms:
            object.__setattr__(self, "direction_norms", norms)
        for name in ("eps", "delta"):
            value = getattr(self, name)
            if value is not None:
                if not _is_number(value) or not math.isfinite(float(value)) or float(value) <= 0:
                    raise ProblemError(f"{k}.{name}", f"must be a finite positive number, got {value!r}")
                object.__setattr__(self, name, check_range(f"swimmer.{name}", float(value), f"{k}.{name}"))
        self._check_hubs_inside()
        self._check_spheres_apart()
        self._check_spin_axis()

    # ----- structure -------------------------------------------------------------------------------------------
    @property
    def n_nodes(self) -> int:
        """Number of nodes n (spheres and hubs)."""
        return len(self.radii)

    @property
    def n_arms(self) -> int:
        """Number of arms m = n - 1."""
        return len(self.arms)

    @cached_property
    def sphere_nodes(self) -> np.ndarray:
        """Indices of the nodes that carry a sphere (radius > 0), shape (s,)."""
        return np.flatnonzero(np.asarray(self.radii) > 0)

    @property
    def n_spheres(self) -> int:
        """Number of spheres s (hubs left out)."""
        return int(self.sphere_nodes.size)

    @cached_property
    def sphere_radii(self) -> np.ndarray:
        """Radii of the spheres, shape (s,), in units of the mean sphere radius."""
        return np.asarray(self.radii, dtype=float)[self.sphere_nodes]

    @property
    def rho(self) -> float:
        """``rho = sum_i R_i`` over the spheres."""
        return float(self.sphere_radii.sum())

    @cached_property
    def arm_array(self) -> np.ndarray:
        """``L_alpha``, shape (m,)."""
        return np.asarray(self.arms, dtype=float)

    @cached_property
    def direction_array(self) -> np.ndarray:
        """Unit arm directions ``d_alpha``, shape (m, 3)."""
        return np.asarray(self.directions, dtype=float)

    @cached_property
    def path_matrix(self) -> np.ndarray:
        """``T[node, alpha] = 1`` when arm alpha lies on the path from node 0 to the node, shape (n, m)."""
        t = np.zeros((self.n_nodes, self.n_arms))
        assert self.parents is not None
        for node in range(1, self.n_nodes):
            j = node
            while j != 0:
                t[node, j - 1] = 1.0
                j = self.parents[j - 1]
        return t

    @cached_property
    def arm_displacements(self) -> np.ndarray:
        """``E[i, alpha] = dX_i / dl_alpha`` for the spheres, shape (s, m, 3) (constant: X is linear in l)."""
        return self.path_matrix[self.sphere_nodes][:, :, None] * self.direction_array[None, :, :]

    # ----- positions -------------------------------------------------------------------------------------------
    def node_positions(self, lengths: np.ndarray) -> np.ndarray:
        """Node positions (..., n, 3) in the body frame for arm lengths (..., m); node 0 at the origin.

        Works for complex lengths too (complex-step derivatives).
        """
        return np.einsum("na,...a,ad->...nd", self.path_matrix, lengths, self.direction_array)

    def sphere_positions(self, lengths: np.ndarray) -> np.ndarray:
        """Sphere positions (..., s, 3) relative to the reference point :attr:`reference_point`."""
        return np.einsum("iad,...a->...id", self.arm_displacements, lengths) - self.reference_point

    @cached_property
    def rest_positions(self) -> np.ndarray:
        """Node positions at rest (n, 3)."""
        return self.node_positions(self.arm_array)

    @cached_property
    def reference_point(self) -> np.ndarray:
        """``o = sum R_i X_i / sum R_i`` over the spheres at rest (3,), fixed in the body frame."""
        x = self.rest_positions[self.sphere_nodes]
        return (self.sphere_radii[:, None] * x).sum(axis=0) / self.rho

    @cached_property
    def collinear_axis(self) -> np.ndarray | None:
        """Unit axis of the line through all spheres at rest, or None when they are not on one line.

        The spin about this axis is undetermined; the twist sets it to zero.
        """
        x = self.rest_positions[self.sphere_nodes]
        rel = x - x[0]
        far = int(np.argmax(np.einsum("id,id->i", rel, rel)))
        e = rel[far] / np.sqrt(rel[far] @ rel[far])
        off = rel - np.outer(rel @ e, e)
        if np.max(np.sqrt(np.einsum("id,id->i", off, off))) > COLLINEAR_TOLERANCE:
            return None
        return e

    def sphere_radii_in_arm_units(self) -> np.ndarray:
        """``a_i = (2 delta / 3) R_i`` for the spheres (needs ``delta``)."""
        if self.delta is None:
            raise ProblemError(f"{self._key}.delta", "is needed to know the sphere size; give swimmer.delta")
        return (2.0 * self.delta / 3.0) * self.sphere_radii

    @property
    def has_scales(self) -> bool:
        """True when both ``eps`` and ``delta`` are given."""
        return self.eps is not None and self.delta is not None

    # ----- checks ----------------------------------------------------------------------------------------------
    def _check_hubs_inside(self) -> None:
        """Refuse a massless hub at a leaf (a node with one arm): that arm's length moves no sphere, so its stroke
        is undetermined and the power form singular."""
        assert self.parents is not None
        degree = np.bincount(np.asarray(self.parents, int), minlength=self.n_nodes)
        degree[1:] += 1  # every node but 0 hangs from its parent's arm
        for node in range(self.n_nodes):
            if self.radii[node] == 0.0 and degree[node] == 1:
                arm = node - 1 if node > 0 else self.parents.index(0)
                raise ProblemError(
                    f"{self._key}.radii[{node}]",
                    f"node {node} is a massless hub (radius 0) at the end of a single arm (arm {arm}): that arm's"
                    " length moves no sphere relative to the others, so the stroke is undetermined; give node"
                    f" {node} a sphere (radius > 0) or remove arm {arm}",
                )

    def _check_spheres_apart(self) -> None:
        x = self.rest_positions[self.sphere_nodes]
        d = x[:, None, :] - x[None, :, :]
        dist = np.sqrt(np.einsum("ijd,ijd->ij", d, d))
        if self.delta is None:
            size = np.zeros_like(dist)
        else:
            a = self.sphere_radii_in_arm_units()
            size = a[:, None] + a[None, :]
        gap = dist - size
        np.fill_diagonal(gap, np.inf)
        i, j = np.unravel_index(np.argmin(gap), gap.shape)
        if gap[i, j] <= 0:
            first, second = sorted((int(self.sphere_nodes[i]), int(self.sphere_nodes[j])))
            what = "are at the same point" if dist[i, j] == 0 else "overlap at rest (closer than 2 delta/3 (R_i + R_k))"
            raise ProblemError(
                f"{self._key}.delta" if dist[i, j] > 0 else f"{self._key}.directions",
                f"the spheres at nodes {first} and {second} {what}; lower delta, lengthen the arms or change the"
                " directions",
            )

    def _check_spin_axis(self) -> None:
        e = self.collinear_axis
        if e is None:
            return
        # an arm between two spheres that is not along the axis would take the spheres off the line
        t = self.path_matrix[self.sphere_nodes]
        below = t.sum(axis=0)  # spheres beyond each arm
        inner = (below > 0) & (below < self.n_spheres)
        cross = np.cross(self.direction_array, e)
        tilted = inner & (np.sqrt(np.einsum("ad,ad->a", cross, cross)) > COLLINEAR_TOLERANCE)
        if tilted.any():
            k = int(np.flatnonzero(tilted)[0])
            raise ProblemError(
                f"{self._key}.directions",
                f"the spheres lie on one line at rest but arm {k} takes them off it as it changes length, so the"
                " spin about that line is undetermined at rest; tilt a direction so the spheres are not collinear",
            )

    # ----- the line swimmer ------------------------------------------------------------------------------------
    @cached_property
    def chain_direction(self) -> np.ndarray | None:
        """The common direction when this is a line swimmer (chain 0-1-...-m, no hubs, equal directions)."""
        if self.parents != tuple(range(self.n_arms)) or self.n_spheres != self.n_nodes:
            return None
        d = self.direction_array
        if np.max(np.abs(d - d[0])) > COLLINEAR_TOLERANCE:
            return None
        return d[0].copy()

    def line_swimmer(self) -> Swimmer | None:
        """The equivalent :class:`Swimmer` (moving along :attr:`chain_direction`), or None."""
        if self.chain_direction is None:
            return None
        return Swimmer(self.radii, self.arms, self.eps, self.delta, _key=self._key)

    @classmethod
    def from_swimmer(cls, swimmer: Swimmer, direction: tuple[float, float, float] = (1.0, 0.0, 0.0)) -> TreeSwimmer:
        """The line swimmer as a chain along ``direction`` (default ``+x``, the line's convention)."""
        m = swimmer.n_arms
        return cls(swimmer.radii, swimmer.arms, tuple(range(m)), (direction,) * m, swimmer.eps, swimmer.delta)

    def to_dict(self) -> dict[str, object]:
        """Plain-data form, as in problem files and JSON output."""
        out: dict[str, object] = {
            "radii": list(self.radii),
            "arms": list(self.arms),
            "parents": list(self.parents or ()),
            "directions": [list(d) for d in self.directions or ()],
        }
        if self.eps is not None:
            out["eps"] = self.eps
        if self.delta is not None:
            out["delta"] = self.delta
        return out
