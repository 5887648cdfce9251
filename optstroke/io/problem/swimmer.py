"""The ``[swimmer]`` and ``[stroke]`` tables: line and tree swimmers brought to the README's units
(:class:`Normalisation`), harmonic, Fourier and stored strokes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from optstroke.errors import ProblemError
from optstroke.io.problem.values import coefficient_matrix, per_arm, unknown_keys
from optstroke.io.results import read_result
from optstroke.physics.line.swimmer import Swimmer, unit_scale
from optstroke.physics.stroke import FourierStroke, harmonic_stroke
from optstroke.physics.tree.geometry import TreeSwimmer

SWIMMER_KEYS = ("radii", "arms", "eps", "delta", "parents", "directions")
#: Keys that make ``[swimmer]`` a tree swimmer in 3D (docs/tree-swimmers.md); without them it is the line.
TREE_KEYS = ("parents", "directions")
STROKE_KEYS = ("phases", "amplitudes", "cos", "sin", "from")


@dataclass(frozen=True)
class Normalisation:
    """How the radii and arms of a problem file were brought to the units of the README.

    Radii are in units of a reference radius R (the mean radius; with ``design.size = "volume"``
    the radius whose cube is the mean of ``R_i^3``) and arms in units of the mean arm L. Values
    given in other units are divided by these scales on loading; eps and delta are relative to
    L and R (physics notes), so they keep their meaning.

    Attributes
    ----------
    radii_as_given, arms_as_given
        The values in the problem file.
    radius_scale, arm_scale
        The reference radius and the mean arm in the file's units (1 when already normalised).
    reference
        ``"mean_radius"`` or ``"volume"``.
    """

    radii_as_given: tuple[float, ...]
    arms_as_given: tuple[float, ...]
    radius_scale: float = 1.0
    arm_scale: float = 1.0
    reference: str = "mean_radius"
    direction_norms: tuple[float, ...] = ()
    design_bounds_rescaled: bool = False  # the [design] bounds were divided by the same scales

    @property
    def changed(self) -> bool:
        """True when the file's radii or arms were rescaled (or a tree's directions normalised)."""
        return self.radius_scale != 1.0 or self.arm_scale != 1.0 or any(n != 1.0 for n in self.direction_norms)

    def note(self) -> str:
        """One line for stderr saying what was rescaled (empty when nothing was)."""
        parts = []
        unit = "the mean radius" if self.reference == "mean_radius" else "the radius whose cube is the mean of R_i^3"
        if self.radius_scale != 1.0:
            parts.append(f"swimmer.radii by {unit}, {self.radius_scale:.6g}")
        if self.arm_scale != 1.0:
            parts.append(f"swimmer.arms by the mean arm, {self.arm_scale:.6g}")
        scaled = [f"{k} ({n:.6g})" for k, n in enumerate(self.direction_norms) if n != 1.0]
        if scaled:
            parts.append(f"swimmer.directions {', '.join(scaled)} by their lengths")
        if not parts:
            return ""
        bounds = ""
        if self.design_bounds_rescaled:
            bounds = (
                f"; the [design] bounds were divided by the same scales (radii by {self.radius_scale:.6g},"
                f" arms by {self.arm_scale:.6g}), so result.json reports them in these units"
            )
        return (
            f"note: divided {' and '.join(parts)}: radii are in units of {unit} and arms in units of the mean arm;"
            f" eps and delta keep their meaning (relative to those){bounds}"
        )

    def to_dict(self) -> dict[str, Any]:
        """The ``normalisation`` block of result.json."""
        return {
            "radii_as_given": list(self.radii_as_given),
            "arms_as_given": list(self.arms_as_given),
            "radius_scale": self.radius_scale,
            "arm_scale": self.arm_scale,
            "reference": self.reference,
            **({"direction_norms_as_given": list(self.direction_norms)} if self.direction_norms else {}),
            "design_bounds_rescaled": self.design_bounds_rescaled,
        }


_scale_of = unit_scale


def divide_numbers(value: Any, scale: float) -> Any:
    """``value`` with every number (in nested lists) divided by ``scale``; other entries are left for validation."""
    if isinstance(value, list):
        return [divide_numbers(v, scale) for v in value]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return value / scale
    return value


def normalise_swimmer(swimmer: Swimmer, reference: str = "mean_radius") -> tuple[Swimmer, Normalisation]:
    """The swimmer in the README's units and how it was rescaled (the division itself is :class:`Swimmer`'s)."""
    units = "volume" if reference == "volume" else "mean"
    sw = Swimmer(swimmer.radii_as_given, swimmer.arms_as_given, swimmer.eps, swimmer.delta, units)
    return sw, Normalisation(sw.radii_as_given, sw.arms_as_given, sw.radius_scale, sw.arm_scale, reference)


def _parse_tree(table: dict[str, Any]) -> tuple[TreeSwimmer, Normalisation]:
    """A tree swimmer: radii over the spheres' mean (hubs left out), arms over their mean, directions unit."""
    given = TreeSwimmer(table["radii"], table["arms"], table.get("parents"), table.get("directions"))
    radius_scale = _scale_of(given.sphere_radii)
    arm_scale = _scale_of(given.arm_array)
    norm = Normalisation(given.radii, given.arms, radius_scale, arm_scale, "mean_radius", given.direction_norms)
    radii = tuple(float(r) / radius_scale for r in given.radii)
    arms = tuple(float(a) / arm_scale for a in given.arms)
    tree = TreeSwimmer(
        radii, arms, given.parents, given.directions, table.get("eps"), table.get("delta"),
        direction_norms=given.direction_norms,
    )  # fmt: skip
    return tree, norm


def parse_swimmer(table: dict[str, Any], reference: str = "mean_radius") -> Swimmer | TreeSwimmer:
    """Build a :class:`Swimmer` from the ``[swimmer]`` table, in the README's units (:func:`parse_swimmer_units`)."""
    return parse_swimmer_units(table, reference)[0]


def parse_swimmer_units(
    table: dict[str, Any], reference: str = "mean_radius"
) -> tuple[Swimmer | TreeSwimmer, Normalisation]:
    """The swimmer of the ``[swimmer]`` table with radii and arms normalised, and how they were.

    The radii and arms are checked first, then rescaled (by :class:`Swimmer`, as in the Python API); eps, delta
    and the no-contact check at rest apply to the rescaled values. With ``parents`` or ``directions`` the
    swimmer is a :class:`TreeSwimmer` (docs/tree-swimmers.md).
    """
    unknown_keys(table, SWIMMER_KEYS, "swimmer")
    for key in ("radii", "arms"):
        if key not in table:
            raise ProblemError(f"swimmer.{key}", "missing; give a list of positive numbers")
    if any(key in table for key in TREE_KEYS):
        return _parse_tree(table)
    units = "volume" if reference == "volume" else "mean"
    sw = Swimmer(table["radii"], table["arms"], table.get("eps"), table.get("delta"), units)
    return sw, Normalisation(sw.radii_as_given, sw.arms_as_given, sw.radius_scale, sw.arm_scale, reference)


def stored_stroke(path: Path, n_arms: int, key: str = "stroke.from") -> FourierStroke:
    """The stroke of a result.json written by ``solve``, for a swimmer with ``n_arms`` arms."""
    data = read_result(path, key)
    rows = data["stroke"]["cos"]
    if not isinstance(rows, list) or len(rows) != n_arms:
        got = len(rows) if isinstance(rows, list) else "no"
        raise ProblemError(
            key, f"{path} holds a stroke for {got} arms, but the swimmer has {n_arms}; give a result of this swimmer"
        )
    return parse_stroke({k: data["stroke"][k] for k in ("cos", "sin")}, n_arms)


def parse_stroke(table: dict[str, Any], n_arms: int, folder: Path | None = None) -> FourierStroke:
    """Build a stroke from the ``[stroke]`` table: harmonic (phases), Fourier (cos, sin) or stored (from).

    ``from`` names a result.json written by ``solve``, relative to ``folder`` (the problem
    file's folder; default the current folder).
    """
    unknown_keys(table, STROKE_KEYS, "stroke")
    if "from" in table:
        others = [k for k in table if k != "from"]
        if others:
            raise ProblemError(f"stroke.{others[0]}", "give either from (a stored stroke) or phases/cos/sin, not both")
        if not isinstance(table["from"], str) or not table["from"]:
            raise ProblemError("stroke.from", 'must be the path of a result.json, e.g. from = "runs/k15/result.json"')
        path = Path(table["from"]).expanduser()
        if not path.is_absolute() and folder is not None:
            path = folder / path
        return stored_stroke(path, n_arms)
    harmonic = "phases" in table
    fourier = "cos" in table or "sin" in table
    if harmonic and fourier:
        raise ProblemError("stroke", "give either phases (harmonic) or cos and sin (Fourier), not both")
    if harmonic:
        phases = per_arm("stroke.phases", table["phases"], n_arms, positive=False)
        if not isinstance(table["phases"], list):
            raise ProblemError("stroke.phases", f"must be a list of {n_arms} phases (one per arm)")
        amps = per_arm("stroke.amplitudes", table.get("amplitudes", 1.0), n_arms, positive=False)
        if any(a < 0 for a in amps):
            raise ProblemError("stroke.amplitudes", "must be non-negative; shift the phase by pi instead")
        return harmonic_stroke(phases, amps)
    if "amplitudes" in table:
        raise ProblemError("stroke.amplitudes", "belongs to a harmonic stroke; give stroke.phases too, or drop it")
    if not fourier:
        raise ProblemError("stroke", "needs phases (harmonic) or cos and sin (Fourier)")
    for key in ("cos", "sin"):
        if key not in table:
            raise ProblemError(f"stroke.{key}", "missing; a Fourier stroke needs both cos and sin, (N-1) x K each")
    a = coefficient_matrix("stroke.cos", table["cos"], n_arms)
    b = coefficient_matrix("stroke.sin", table["sin"], n_arms)
    if a.shape != b.shape:
        raise ProblemError("stroke.sin", f"has shape {b.shape} but stroke.cos has {a.shape}; they must match")
    return FourierStroke(a, b)


__all__ = [
    "STROKE_KEYS",
    "SWIMMER_KEYS",
    "TREE_KEYS",
    "Normalisation",
    "divide_numbers",
    "normalise_swimmer",
    "parse_stroke",
    "parse_swimmer",
    "parse_swimmer_units",
    "stored_stroke",
]
