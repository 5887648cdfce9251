"""Problem files (TOML): parsing and up-front validation into typed settings.

Every user error becomes a :class:`~optstroke.errors.ProblemError` that names the key
and the fix; nothing else is raised for bad input.
"""

from __future__ import annotations

import difflib
import math
import tomllib
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.errors import IgnoredSettingWarning, ProblemError
from optstroke.io.results import read_result
from optstroke.optimise.design_settings import SIZES, TOTAL_LENGTHS, DesignSettings, check_design
from optstroke.optimise.settings import (
    MAX_STARTS,
    OBJECTIVES,
    TWIST_OBJECTIVES,
    OptimiseSettings,
    check_boolean,
    check_certifiable,
    check_choice,
    check_integer,
    check_number,
    check_per_arm,
)
from optstroke.physics.stroke import MAX_HARMONICS, FourierStroke, harmonic_stroke
from optstroke.physics.swimmer import Swimmer, unit_scale
from optstroke.physics.tree.geometry import TreeSwimmer

#: Largest number of points per sweep axis, and of grid points in one sweep (documented limits).
MAX_RESOLUTION = 4096
MAX_GRID_POINTS = 50_000_000

TOP_KEYS = ("title", "description", "swimmer", "stroke", "optimise", "sweep", "design")
SWIMMER_KEYS = ("radii", "arms", "eps", "delta", "parents", "directions")
#: Keys that make ``[swimmer]`` a tree swimmer in 3D (docs/tree-swimmers.md); without them it is the line.
TREE_KEYS = ("parents", "directions")
STROKE_KEYS = ("phases", "amplitudes", "cos", "sin", "from")
OPTIMISE_KEYS = (
    "objective",
    "harmonics",
    "amplitude",
    "rate",
    "power",
    "phase_only",
    "starts",
    "seed",
    "collocation",
    "model",
    "max_iter",
    "tolerance",
    "continuation",
    "samples",
    "ladder",
    "target_velocity",
    "method",
    "agree",
    "certify",
    "certify_gap",
    "certify_seconds",
    "certify_nodes",
    "direction",
    "axis",
    "target_twist",
)
SWEEP_KEYS = ("resolution", "ranges", "amplitudes", "ratio_arm", "ratios", "chunk")
DESIGN_KEYS = ("radii", "arms", "total_length", "size", "starts")


def _unknown_keys(table: dict[str, Any], allowed: tuple[str, ...], prefix: str) -> None:
    for key in table:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), allowed, n=1, cutoff=0.6)
            hint = f"did you mean '{close[0]}'?" if close else f"allowed keys: {', '.join(allowed)}"
            name = f"{prefix}.{key}" if prefix else str(key)
            raise ProblemError(name, f"unknown key; {hint}")


def _table(raw: dict[str, Any], key: str, required: bool = False) -> dict[str, Any] | None:
    value = raw.get(key)
    if value is None:
        if required:
            raise ProblemError(key, f"missing table; add a [{key}] section")
        return None
    if not isinstance(value, dict):
        raise ProblemError(key, f"must be a table [{key}], got {type(value).__name__}")
    return value


_number, _integer, _boolean = check_number, check_integer, check_boolean


def _per_arm(key: str, value: Any, n_arms: int, *, positive: bool = True) -> tuple[float, ...]:
    """A number, or a list of one number per arm."""
    if isinstance(value, list):
        if len(value) != n_arms:
            raise ProblemError(key, f"needs one value per arm ({n_arms}), got {len(value)}")
        return tuple(_number(f"{key}[{i}]", v, positive=positive) for i, v in enumerate(value))
    return (_number(key, value, positive=positive),) * n_arms


def _matrix(key: str, value: Any, rows: int) -> np.ndarray:
    if not isinstance(value, list) or not value:
        raise ProblemError(key, f"must be a list of {rows} rows (one per arm), each a list of K numbers")
    if len(value) != rows:
        raise ProblemError(key, f"needs {rows} rows (one per arm), got {len(value)}")
    width = None
    out = []
    for i, row in enumerate(value):
        if not isinstance(row, list) or not row:
            raise ProblemError(f"{key}[{i}]", "must be a non-empty list of numbers (one per harmonic)")
        if width is None:
            width = len(row)
        elif len(row) != width:
            raise ProblemError(f"{key}[{i}]", f"has {len(row)} harmonics but row 0 has {width}; rows must be equal")
        out.append([_number(f"{key}[{i}][{j}]", x) for j, x in enumerate(row)])
    assert width is not None
    if width > MAX_HARMONICS:
        raise ProblemError(key, f"at most {MAX_HARMONICS} harmonics are supported, got {width}")
    return np.array(out, dtype=float)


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


def _divide_numbers(value: Any, scale: float) -> Any:
    """``value`` with every number (in nested lists) divided by ``scale``; other entries are left for validation."""
    if isinstance(value, list):
        return [_divide_numbers(v, scale) for v in value]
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
    _unknown_keys(table, SWIMMER_KEYS, "swimmer")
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
    _unknown_keys(table, STROKE_KEYS, "stroke")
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
        phases = _per_arm("stroke.phases", table["phases"], n_arms, positive=False)
        if not isinstance(table["phases"], list):
            raise ProblemError("stroke.phases", f"must be a list of {n_arms} phases (one per arm)")
        amps = _per_arm("stroke.amplitudes", table.get("amplitudes", 1.0), n_arms, positive=False)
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
    a = _matrix("stroke.cos", table["cos"], n_arms)
    b = _matrix("stroke.sin", table["sin"], n_arms)
    if a.shape != b.shape:
        raise ProblemError("stroke.sin", f"has shape {b.shape} but stroke.cos has {a.shape}; they must match")
    return FourierStroke(a, b)


def _twist_keys(table: dict[str, Any], objective: str, tree: bool) -> dict[str, tuple[float, ...] | None]:
    """``direction``, ``axis`` and ``target_twist`` of a tree swimmer's objective (docs/tree-optimisation.md)."""
    out: dict[str, tuple[float, ...] | None] = {"direction": None, "axis": None, "target_twist": None}
    wanted = {"direction": ("translation", "efficiency"), "axis": ("rotation",), "target_twist": ("power",)}
    if not tree:
        if objective in TWIST_OBJECTIVES:
            raise ProblemError(
                "optimise.objective",
                f"{objective!r} needs a tree swimmer (swimmer.parents and swimmer.directions); for the line use"
                " 'velocity'",
            )
        for key in out:
            if key in table:
                raise ProblemError(f"optimise.{key}", "applies to tree swimmers only (swimmer.parents and directions)")
        return out
    for key, size in (("direction", 3), ("axis", 3), ("target_twist", 6)):
        if key not in table:
            continue
        if objective not in wanted[key]:
            raise ProblemError(
                f"optimise.{key}", f"only applies to objective = {' or '.join(map(repr, wanted[key]))}; drop it"
            )
        value = table[key]
        if not isinstance(value, list) or len(value) != size:
            raise ProblemError(f"optimise.{key}", f"must be a list of {size} numbers, got {value!r}")
        vector = tuple(_number(f"optimise.{key}[{i}]", x) for i, x in enumerate(value))
        if not any(vector):
            raise ProblemError(f"optimise.{key}", "must not be zero")
        out[key] = vector
    if objective == "power" and "target_velocity" in table:
        raise ProblemError(
            "optimise.target_velocity",
            "a tree swimmer's target is optimise.target_twist = [Ux, Uy, Uz, Wx, Wy, Wz]; use it instead",
        )
    for key, objectives in wanted.items():
        if objective in objectives and out[key] is None:
            raise ProblemError(f"optimise.{key}", f"objective = {objective!r} of a tree swimmer needs it; add it")
    if table.get("phase_only", False) is True:
        raise ProblemError("optimise.phase_only", "tree objectives optimise Fourier strokes; set it to false")
    if table.get("certify", False) is True:
        raise ProblemError("optimise.certify", "covers the line swimmer's velocity and efficiency; drop it")
    if objective == "velocity":
        raise ProblemError(
            "optimise.objective",
            "a tree swimmer's objective is 'translation' (with direction), 'rotation' (with axis), 'efficiency' (with"
            " direction) or 'power' (with target_twist)",
        )
    return out


def parse_optimise(table: dict[str, Any], n_arms: int, tree: bool = False) -> OptimiseSettings:
    """Validate the ``[optimise]`` table (``tree``: the swimmer is a tree, with the twist objectives).

    The checks of every setting are :class:`OptimiseSettings`', as in the Python API; here only what needs
    the swimmer: one value per arm, and the tree keys.
    """
    _unknown_keys(table, OPTIMISE_KEYS, "optimise")
    given = {key: table[key] for key in OPTIMISE_KEYS if key in table}
    # the objective first, so that a mistyped objective is named before anything that depends on it
    objective = check_choice("optimise.objective", given.get("objective", "velocity"), OBJECTIVES)
    given.update(_twist_keys(table, objective, tree))
    if objective == "power" and tree:
        if "power" in table:
            raise ProblemError("optimise.power", "a power bound and objective = 'power' conflict; drop optimise.power")
    for key in ("amplitude", "rate"):
        if key in given:
            given[key] = check_per_arm(f"optimise.{key}", given[key], n_arms)
    settings = OptimiseSettings(**given)
    if settings.certify:
        check_certifiable(settings)
    return settings.for_arms(n_arms)


@dataclass(frozen=True)
class SweepSettings:
    """Settings of ``[sweep]``, validated once.

    Attributes
    ----------
    resolution
        Points per phase-difference axis (one per axis).
    ranges
        ``(low, high)`` of each phase-difference axis; the end point is excluded when the
        range spans a full period.
    amplitudes
        Amplitudes of the harmonic strokes, one per arm.
    ratio_arm, ratios
        Optional extra axis: the amplitude of arm ``ratio_arm`` (1-based) is multiplied by
        each of ``ratios``.
    chunk
        Grid points evaluated at once (bounds memory).
    """

    resolution: tuple[int, ...]
    ranges: tuple[tuple[float, float], ...]
    amplitudes: tuple[float, ...]
    ratio_arm: int | None = None
    ratios: tuple[float, ...] | None = None
    chunk: int = 65_536

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form."""
        return {
            "resolution": list(self.resolution),
            "ranges": [list(r) for r in self.ranges],
            "amplitudes": list(self.amplitudes),
            "ratio_arm": self.ratio_arm,
            "ratios": None if self.ratios is None else list(self.ratios),
            "chunk": self.chunk,
        }


def parse_sweep(table: dict[str, Any], n_arms: int) -> SweepSettings:
    """Validate the ``[sweep]`` table."""
    _unknown_keys(table, SWEEP_KEYS, "sweep")
    axes = n_arms - 1
    res = table.get("resolution", 96)
    if isinstance(res, list):
        if len(res) != axes:
            raise ProblemError("sweep.resolution", f"needs one value per phase difference ({axes}), got {len(res)}")
        resolution = tuple(_integer(f"sweep.resolution[{i}]", r, 2, MAX_RESOLUTION) for i, r in enumerate(res))
    else:
        resolution = (_integer("sweep.resolution", res, 2, MAX_RESOLUTION),) * axes
    ranges_raw = table.get("ranges", [[0.0, 2 * math.pi]] * axes)
    if not isinstance(ranges_raw, list) or len(ranges_raw) != axes:
        raise ProblemError("sweep.ranges", f"needs one [low, high] pair per phase difference ({axes})")
    ranges = []
    for i, pair in enumerate(ranges_raw):
        if not isinstance(pair, list) or len(pair) != 2:
            raise ProblemError(f"sweep.ranges[{i}]", "must be a pair [low, high]")
        low, high = (_number(f"sweep.ranges[{i}][{j}]", x) for j, x in enumerate(pair))
        if not low < high:
            raise ProblemError(f"sweep.ranges[{i}]", f"needs low < high, got [{low}, {high}]")
        ranges.append((low, high))
    amplitudes = _per_arm("sweep.amplitudes", table.get("amplitudes", 1.0), n_arms)
    ratio_arm = ratios = None
    if ("ratio_arm" in table) != ("ratios" in table):
        raise ProblemError("sweep.ratios", "ratio_arm and ratios go together; give both or neither")
    if "ratio_arm" in table:
        ratio_arm = _integer("sweep.ratio_arm", table["ratio_arm"], 1, n_arms)
        raw = table["ratios"]
        if not isinstance(raw, list) or not raw:
            raise ProblemError("sweep.ratios", "must be a non-empty list of positive numbers")
        ratios = tuple(_number(f"sweep.ratios[{i}]", r, positive=True) for i, r in enumerate(raw))
    total = math.prod(resolution) * (len(ratios) if ratios else 1)
    if total > MAX_GRID_POINTS:
        raise ProblemError("sweep.resolution", f"grid of {total} points exceeds the limit {MAX_GRID_POINTS}; lower it")
    chunk = _integer("sweep.chunk", table.get("chunk", 65_536), 1, 10_000_000)
    return SweepSettings(resolution, tuple(ranges), amplitudes, ratio_arm, ratios, chunk)


def _bounds(key: str, value: Any, count: int, kind: str) -> tuple[tuple[float, float], ...]:
    """One entry per sphere (or arm): a fixed positive number, or ``[low, high]``."""
    if not isinstance(value, list) or len(value) != count:
        raise ProblemError(key, f"needs {count} entries (one per {kind}), each a number (fixed) or [low, high]")
    out = []
    for i, entry in enumerate(value):
        name = f"{key}[{i}]"
        if isinstance(entry, list):
            if len(entry) != 2:
                raise ProblemError(name, "must be a number (fixed) or a pair [low, high]")
            for j, x in enumerate(entry):
                if isinstance(x, bool) or not isinstance(x, (int, float)) or math.isnan(x):
                    raise ProblemError(f"{name}[{j}]", f"must be a number, got {x!r}")
            lo, hi = float(entry[0]), float(entry[1])
            if kind == "sphere" and not (0 < lo and math.isfinite(hi)):
                raise ProblemError(name, f"needs 0 < low and a finite high, got [{lo}, {hi}]")
            if kind == "arm" and not (0 <= lo and math.isfinite(lo)):
                raise ProblemError(name, f"needs a finite low >= 0 (0 means no lower bound), got [{lo}, {hi}]")
            if not lo < hi:
                raise ProblemError(name, f"needs low < high, got [{lo}, {hi}]; give a single number to fix it")
            out.append((lo, hi))
        else:
            x = _number(name, entry, positive=True)
            out.append((x, x))
    return tuple(out)


def parse_design(table: dict[str, Any], swimmer: Swimmer) -> DesignSettings:
    """Validate the ``[design]`` table: which radii and arms are free, and the size normalisation.

    A missing ``radii`` (or ``arms``) keeps every radius (arm) fixed at its ``[swimmer]`` value.
    """
    _unknown_keys(table, DESIGN_KEYS, "design")
    n, na = swimmer.n_spheres, swimmer.n_arms
    if "radii" in table:
        radii = _bounds("design.radii", table["radii"], n, "sphere")
    else:
        radii = tuple((r, r) for r in swimmer.radii)
    arms = _bounds("design.arms", table["arms"], na, "arm") if "arms" in table else tuple((a, a) for a in swimmer.arms)
    size = table.get("size", "mean_radius")
    if size not in SIZES:
        raise ProblemError("design.size", f"must be one of {', '.join(SIZES)}, got {size!r}")
    total = table.get("total_length", "fixed")
    if total not in TOTAL_LENGTHS:
        raise ProblemError("design.total_length", f"must be one of {', '.join(TOTAL_LENGTHS)}, got {total!r}")
    starts = _integer("design.starts", table.get("starts", 4), 1, MAX_STARTS)
    design = DesignSettings(radii, arms, total, size, starts)
    if not (design.free_radii.any() or design.free_arms.any()):
        raise ProblemError("design", "frees no radius and no arm; give design.radii or design.arms as [low, high]")
    if design.size_constrained:
        power = 3 if size == "volume" else 1
        low = sum(lo**power for lo, _ in radii)
        high = sum(hi**power for _, hi in radii)
        what = "sum R_i^3" if size == "volume" else "sum R_i"
        if not low <= n <= high:
            raise ProblemError(
                "design.radii",
                f"bounds give {what} in [{low:g}, {high:g}], which misses N = {n} (design.size = {size!r});"
                " widen the bounds or set design.size = 'none'",
            )
    if design.length_constrained:
        low = sum(lo for lo, _ in arms)
        high = sum(hi for _, hi in arms)
        if not low <= na <= high:
            raise ProblemError(
                "design.arms",
                f"bounds give sum L in [{low:g}, {high:g}], which misses N - 1 = {na} (total_length = 'fixed');"
                " widen the bounds or set design.total_length = 'free'",
            )
    return design


@dataclass(frozen=True)
class Problem:
    """A validated problem file.

    Attributes
    ----------
    geometry
        The swimmer: on a line (:class:`Swimmer`, also :attr:`swimmer`) or a tree in 3D (:class:`TreeSwimmer`).
    stroke
        The given stroke, if any (used by ``evaluate``).
    optimise, sweep
        Settings of ``solve`` and ``sweep``, if present.
    design
        Settings of ``[design]`` (geometry co-design with ``solve``), if present.
    source
        Path of the file, if read from one.
    raw
        The table as read, echoed into results.
    normalisation
        How the file's radii and arms were rescaled to the README's units (:func:`normalise_swimmer`).
    """

    geometry: Swimmer | TreeSwimmer
    stroke: FourierStroke | None = None
    optimise: OptimiseSettings | None = None
    sweep: SweepSettings | None = None
    title: str = ""
    source: str | None = None
    raw: dict[str, Any] = field(default_factory=dict, repr=False)
    design: DesignSettings | None = None
    normalisation: Normalisation | None = None

    @property
    def is_tree(self) -> bool:
        """True for a tree swimmer in 3D (``swimmer.parents`` or ``swimmer.directions`` given)."""
        return isinstance(self.geometry, TreeSwimmer)

    @property
    def swimmer(self) -> Swimmer:
        """The swimmer on a line; a tree swimmer (:attr:`geometry`) is refused with a ProblemError.

        Every command written for the line reads this, so a tree problem there gets one clear line.
        """
        if isinstance(self.geometry, TreeSwimmer):
            raise ProblemError(
                "swimmer.parents",
                "this command takes swimmers on a line only (a tree swimmer works with evaluate, solve and animate);"
                " drop parents and directions",
            )
        return self.geometry

    def require_stroke(self) -> FourierStroke:
        """The stroke, or a ProblemError that says how to add one."""
        if self.stroke is None:
            raise ProblemError("stroke", "missing table; add [stroke] with phases = [...] or cos/sin")
        return self.stroke

    def require_optimise(self) -> OptimiseSettings:
        """The optimise settings, or a ProblemError that says how to add them."""
        if self.optimise is None:
            raise ProblemError("optimise", "missing table; add [optimise] with objective and harmonics")
        return self.optimise

    def require_sweep(self) -> SweepSettings:
        """The sweep settings, or a ProblemError that says how to add them."""
        if self.sweep is None:
            raise ProblemError("sweep", "missing table; add [sweep] with resolution = 96")
        return self.sweep


def _check_contact(swimmer: Swimmer | TreeSwimmer, stroke: FourierStroke) -> None:
    if isinstance(swimmer, TreeSwimmer):
        from optstroke.physics.tree.exact import check_tree_no_contact

        check_tree_no_contact(swimmer, stroke)
    else:
        from optstroke.physics.finite_amplitude import check_no_contact

        check_no_contact(swimmer, stroke)


def problem_from_dict(raw: dict[str, Any], source: str | None = None, sweeps_target: bool = False) -> Problem:
    """Validate a problem given as nested dictionaries (the TOML structure).

    ``sweeps_target``: the command sweeps the target velocity itself (``frontier``), so ``objective = "power"``
    needs no ``target_velocity`` (one given is ignored, with a warning).
    """
    if not isinstance(raw, dict):
        raise ProblemError("", "a problem must be a table of tables")
    _unknown_keys(raw, TOP_KEYS, "")
    title = raw.get("title", "")
    if not isinstance(title, str):
        raise ProblemError("title", "must be a string")
    if "description" in raw and not isinstance(raw["description"], str):
        raise ProblemError("description", "must be a string")
    swimmer_table = _table(raw, "swimmer", required=True)
    assert swimmer_table is not None
    design_table = _table(raw, "design")
    reference = "volume" if design_table is not None and design_table.get("size") == "volume" else "mean_radius"
    swimmer, normalisation = parse_swimmer_units(swimmer_table, reference)  # the one place where units are fixed
    n_arms = swimmer.n_arms
    stroke_table = _table(raw, "stroke")
    folder = None if source is None else Path(source).parent
    stroke = None if stroke_table is None else parse_stroke(stroke_table, n_arms, folder)
    optimise_table = _table(raw, "optimise")
    if optimise_table is not None and sweeps_target and optimise_table.get("objective") == "power":
        if "target_velocity" in optimise_table:
            warnings.warn(
                "optimise.target_velocity is ignored: the frontier sweeps the target velocity itself",
                IgnoredSettingWarning,
                stacklevel=2,
            )
        optimise_table = {k: v for k, v in optimise_table.items() if k not in ("objective", "target_velocity")}
    optimise = (
        None
        if optimise_table is None
        else parse_optimise(optimise_table, n_arms, tree=isinstance(swimmer, TreeSwimmer))
    )
    sweep_table = _table(raw, "sweep")
    sweep = None if sweep_table is None else parse_sweep(sweep_table, n_arms)
    if stroke is not None and swimmer.has_scales:
        _check_contact(swimmer, stroke)
    design = None
    if isinstance(swimmer, TreeSwimmer):
        for name, table in (("sweep", sweep_table), ("design", design_table)):
            if table is not None:
                raise ProblemError(name, f"[{name}] is for swimmers on a line; drop it, or parents and directions")
    if design_table is not None and isinstance(swimmer, Swimmer):
        if normalisation.changed:  # design bounds are in the file's units, like the radii and arms
            design_table = dict(design_table)
            for key, scale in (("radii", normalisation.radius_scale), ("arms", normalisation.arm_scale)):
                if key in design_table:
                    design_table[key] = _divide_numbers(design_table[key], scale)
            rescaled = any(key in design_table for key in ("radii", "arms"))
            normalisation = replace(normalisation, design_bounds_rescaled=rescaled)
        if optimise is None:
            raise ProblemError("design", "co-design needs an [optimise] table with the objective and limits; add one")
        design = parse_design(design_table, swimmer)
        check_design(swimmer, optimise, design)
    return Problem(swimmer, stroke, optimise, sweep, title, source, raw, design, normalisation)


def problem_from_result(path: Path) -> Problem:
    """The swimmer and stroke of a result.json written by ``solve``, as a problem to evaluate.

    Raises
    ------
    ProblemError
        For a missing, unreadable or foreign file, or a result that holds no stroke.
    """
    data = read_result(path)
    block = data["swimmer"]
    stored = {k: block[k] for k in SWIMMER_KEYS if k in block}
    for key in ("radii", "arms"):
        if key not in stored:
            raise ProblemError(f"swimmer.{key}", f"{path} holds no swimmer.{key}; give a result.json written by solve")
    # stored in the engine's units already (a co-design's arms sum to N - 1 only to solver accuracy): as given
    swimmer: Swimmer | TreeSwimmer
    if any(key in stored for key in TREE_KEYS):
        swimmer = parse_swimmer(stored)
    else:
        swimmer = Swimmer(stored["radii"], stored["arms"], stored.get("eps"), stored.get("delta"), "as_given")
    stroke = stored_stroke(path, swimmer.n_arms, "")
    if swimmer.has_scales:
        _check_contact(swimmer, stroke)
    given = data.get("problem")
    title = given.get("title", "") if isinstance(given, dict) else ""
    optimise = None  # the solve's limits, so that evaluate can report the N = 3 supremum under them
    table = given.get("as_given", {}).get("optimise") if isinstance(given, dict) else None
    if isinstance(table, dict):
        try:
            optimise = parse_optimise(table, swimmer.n_arms)
        except ProblemError:
            optimise = None
    return Problem(swimmer, stroke, optimise, title=title if isinstance(title, str) else "", source=str(path))


def load_problem(path: str | Path, sweeps_target: bool = False) -> Problem:
    """Read and validate a TOML problem file, or the result.json of a solve (``*.json``: its swimmer and stroke).

    ``sweeps_target``: for ``frontier`` (:func:`problem_from_dict`).

    Raises
    ------
    ProblemError
        For a missing or unreadable file, broken TOML, or any invalid key.
    """
    p = Path(path)
    if p.suffix.lower() == ".json":
        return problem_from_result(p)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise ProblemError("", f"{p}: no such file; give the path of a problem .toml file") from None
    except IsADirectoryError:
        raise ProblemError("", f"{p}: is a folder; give the path of a problem .toml file") from None
    except OSError as exc:
        raise ProblemError("", f"{p}: cannot be read ({exc.strerror}); check the path and permissions") from None
    try:
        text = data.decode("utf-8")
        raw = tomllib.loads(text)
    except UnicodeDecodeError:
        raise ProblemError("", f"{p}: is not UTF-8 text; a problem file is TOML") from None
    except tomllib.TOMLDecodeError as exc:
        raise ProblemError("", f"{p}: broken TOML ({exc}); fix the syntax") from None
    return problem_from_dict(raw, str(p), sweeps_target)
