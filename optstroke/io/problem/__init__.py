"""Problem files (TOML): parsing and up-front validation into typed settings.

Every user error becomes a :class:`~optstroke.errors.ProblemError` that names the key
and the fix; nothing else is raised for bad input.
"""

from __future__ import annotations

import tomllib
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from optstroke import line_only
from optstroke.errors import IgnoredSettingWarning, ProblemError
from optstroke.io.problem.optimise import OPTIMISE_KEYS, parse_optimise
from optstroke.io.problem.sweep import (
    DESIGN_KEYS,
    MAX_GRID_POINTS,
    MAX_RESOLUTION,
    SWEEP_KEYS,
    SweepSettings,
    parse_design,
    parse_sweep,
)
from optstroke.io.problem.swimmer import (
    STROKE_KEYS,
    SWIMMER_KEYS,
    TREE_KEYS,
    Normalisation,
    divide_numbers,
    normalise_swimmer,
    parse_stroke,
    parse_swimmer,
    parse_swimmer_units,
    stored_stroke,
)
from optstroke.io.problem.values import subtable, unknown_keys
from optstroke.io.results import read_result
from optstroke.optimise.core import objectives
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.design.settings import DesignSettings, check_design
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke
from optstroke.physics.tree.geometry import TreeSwimmer

TOP_KEYS = ("title", "description", "swimmer", "stroke", "optimise", "sweep", "design")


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
            raise line_only.generic_refusal()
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
        from optstroke.physics.line.exact import check_no_contact

        check_no_contact(swimmer, stroke)


def problem_from_dict(
    raw: dict[str, Any], source: str | None = None, sweeps_target: bool = False, command: str | None = None
) -> Problem:
    """Validate a problem given as nested dictionaries (the TOML structure).

    ``sweeps_target``: the command sweeps the target velocity itself (``frontier``), so ``objective = "power"``
    needs no ``target_velocity`` (one given is ignored, with a warning). ``command``: the command that reads the
    problem; a tree swimmer with a line-only command, table or key (:mod:`optstroke.line_only`) is refused as
    such before anything else of the file is read.
    """
    if not isinstance(raw, dict):
        raise ProblemError("", "a problem must be a table of tables")
    unknown_keys(raw, TOP_KEYS, "")
    title = raw.get("title", "")
    if not isinstance(title, str):
        raise ProblemError("title", "must be a string")
    if "description" in raw and not isinstance(raw["description"], str):
        raise ProblemError("description", "must be a string")
    swimmer_table = subtable(raw, "swimmer", required=True)
    assert swimmer_table is not None
    design_table = subtable(raw, "design")
    reference = "volume" if design_table is not None and design_table.get("size") == "volume" else "mean_radius"
    swimmer, normalisation = parse_swimmer_units(swimmer_table, reference)  # the one place where units are fixed
    if isinstance(swimmer, TreeSwimmer):  # what is line-only is named first, before the keys that depend on it
        line_only.refuse_on_tree([command or "", *(f"[{name}]" for name in ("sweep", "design") if name in raw)])
    n_arms = swimmer.n_arms
    stroke_table = subtable(raw, "stroke")
    folder = None if source is None else Path(source).parent
    stroke = None if stroke_table is None else parse_stroke(stroke_table, n_arms, folder)
    optimise_table = subtable(raw, "optimise")
    frontier_target = (  # the frontier sweeps the target of least power itself
        optimise_table is not None
        and sweeps_target
        and objectives.named(optimise_table.get("objective", "velocity")).target_key(False) == "target_velocity"
    )
    if frontier_target:
        assert optimise_table is not None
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
    sweep_table = subtable(raw, "sweep")
    sweep = None if sweep_table is None else parse_sweep(sweep_table, n_arms)
    if stroke is not None and swimmer.has_scales:
        _check_contact(swimmer, stroke)
    design = None
    if design_table is not None and isinstance(swimmer, Swimmer):
        if normalisation.changed:  # design bounds are in the file's units, like the radii and arms
            design_table = dict(design_table)
            for key, scale in (("radii", normalisation.radius_scale), ("arms", normalisation.arm_scale)):
                if key in design_table:
                    design_table[key] = divide_numbers(design_table[key], scale)
            rescaled = any(key in design_table for key in ("radii", "arms"))
            normalisation = replace(normalisation, design_bounds_rescaled=rescaled)
        if optimise is None:
            raise ProblemError("design", "co-design needs an [optimise] table with the objective and limits; add one")
        design = parse_design(design_table, swimmer)
        check_design(swimmer, optimise, design)
    return Problem(swimmer, stroke, optimise, sweep, title, source, raw, design, normalisation)


def problem_from_result(path: Path, command: str | None = None) -> Problem:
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
    if isinstance(swimmer, TreeSwimmer):
        line_only.refuse_on_tree([command or ""])
    stroke = stored_stroke(path, swimmer.n_arms, "")
    if swimmer.has_scales:
        _check_contact(swimmer, stroke)
    given = data.get("problem")
    title = given.get("title", "") if isinstance(given, dict) else ""
    optimise = None  # the solve's limits, so that evaluate can report the N = 3 supremum under them
    table = given.get("as_given", {}).get("optimise") if isinstance(given, dict) else None
    if isinstance(table, dict):
        try:
            optimise = parse_optimise(table, swimmer.n_arms, tree=isinstance(swimmer, TreeSwimmer))
        except ProblemError:
            optimise = None
    return Problem(swimmer, stroke, optimise, title=title if isinstance(title, str) else "", source=str(path))


def load_problem(path: str | Path, sweeps_target: bool = False, command: str | None = None) -> Problem:
    """Read and validate a TOML problem file, or the result.json of a solve (``*.json``: its swimmer and stroke).

    ``sweeps_target``: for ``frontier``; ``command``: the command that reads it (:func:`problem_from_dict`).

    Raises
    ------
    ProblemError
        For a missing or unreadable file, broken TOML, or any invalid key.
    """
    p = Path(path)
    if p.suffix.lower() == ".json":
        return problem_from_result(p, command)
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
    return problem_from_dict(raw, str(p), sweeps_target, command)


__all__ = [
    "DESIGN_KEYS",
    "MAX_GRID_POINTS",
    "MAX_RESOLUTION",
    "OPTIMISE_KEYS",
    "STROKE_KEYS",
    "SWEEP_KEYS",
    "SWIMMER_KEYS",
    "TOP_KEYS",
    "TREE_KEYS",
    "Normalisation",
    "Problem",
    "SweepSettings",
    "load_problem",
    "normalise_swimmer",
    "parse_design",
    "parse_optimise",
    "parse_stroke",
    "parse_sweep",
    "parse_swimmer",
    "parse_swimmer_units",
    "problem_from_dict",
    "problem_from_result",
    "stored_stroke",
]
