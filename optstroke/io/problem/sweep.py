"""The ``[sweep]`` and ``[design]`` tables: phase-sweep grids (:class:`SweepSettings`) and the free
radii and arms of geometry co-design.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from optstroke.errors import ProblemError
from optstroke.io.problem.values import integer, number, per_arm, unknown_keys
from optstroke.optimise.core.settings import MAX_STARTS
from optstroke.optimise.design.settings import SIZES, TOTAL_LENGTHS, DesignSettings
from optstroke.physics.line.swimmer import Swimmer

#: Largest number of points per sweep axis, and of grid points in one sweep (documented limits).
MAX_RESOLUTION = 4096
MAX_GRID_POINTS = 50_000_000

SWEEP_KEYS = ("resolution", "ranges", "amplitudes", "ratio_arm", "ratios", "chunk")
DESIGN_KEYS = ("radii", "arms", "total_length", "size", "starts")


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
    unknown_keys(table, SWEEP_KEYS, "sweep")
    axes = n_arms - 1
    res = table.get("resolution", 96)
    if isinstance(res, list):
        if len(res) != axes:
            raise ProblemError("sweep.resolution", f"needs one value per phase difference ({axes}), got {len(res)}")
        resolution = tuple(integer(f"sweep.resolution[{i}]", r, 2, MAX_RESOLUTION) for i, r in enumerate(res))
    else:
        resolution = (integer("sweep.resolution", res, 2, MAX_RESOLUTION),) * axes
    ranges_raw = table.get("ranges", [[0.0, 2 * math.pi]] * axes)
    if not isinstance(ranges_raw, list) or len(ranges_raw) != axes:
        raise ProblemError("sweep.ranges", f"needs one [low, high] pair per phase difference ({axes})")
    ranges = []
    for i, pair in enumerate(ranges_raw):
        if not isinstance(pair, list) or len(pair) != 2:
            raise ProblemError(f"sweep.ranges[{i}]", "must be a pair [low, high]")
        low, high = (number(f"sweep.ranges[{i}][{j}]", x) for j, x in enumerate(pair))
        if not low < high:
            raise ProblemError(f"sweep.ranges[{i}]", f"needs low < high, got [{low}, {high}]")
        ranges.append((low, high))
    amplitudes = per_arm("sweep.amplitudes", table.get("amplitudes", 1.0), n_arms)
    ratio_arm = ratios = None
    if ("ratio_arm" in table) != ("ratios" in table):
        raise ProblemError("sweep.ratios", "ratio_arm and ratios go together; give both or neither")
    if "ratio_arm" in table:
        ratio_arm = integer("sweep.ratio_arm", table["ratio_arm"], 1, n_arms)
        raw = table["ratios"]
        if not isinstance(raw, list) or not raw:
            raise ProblemError("sweep.ratios", "must be a non-empty list of positive numbers")
        ratios = tuple(number(f"sweep.ratios[{i}]", r, positive=True) for i, r in enumerate(raw))
    total = math.prod(resolution) * (len(ratios) if ratios else 1)
    if total > MAX_GRID_POINTS:
        raise ProblemError("sweep.resolution", f"grid of {total} points exceeds the limit {MAX_GRID_POINTS}; lower it")
    chunk = integer("sweep.chunk", table.get("chunk", 65_536), 1, 10_000_000)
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
            x = number(name, entry, positive=True)
            out.append((x, x))
    return tuple(out)


def parse_design(table: dict[str, Any], swimmer: Swimmer) -> DesignSettings:
    """Validate the ``[design]`` table: which radii and arms are free, and the size normalisation.

    A missing ``radii`` (or ``arms``) keeps every radius (arm) fixed at its ``[swimmer]`` value.
    """
    unknown_keys(table, DESIGN_KEYS, "design")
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
    starts = integer("design.starts", table.get("starts", 4), 1, MAX_STARTS)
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


__all__ = [
    "DESIGN_KEYS",
    "MAX_GRID_POINTS",
    "MAX_RESOLUTION",
    "SWEEP_KEYS",
    "SweepSettings",
    "parse_design",
    "parse_sweep",
]
