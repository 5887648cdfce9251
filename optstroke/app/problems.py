"""Shipped problems: listing, and small factory functions shared by tests, examples and reproductions.

Each factory returns a validated :class:`~optstroke.io.problem.Problem`, the same object
``load_problem`` builds from a TOML file; the files in ``problems/`` are the same problems
written out for the CLI.
"""

from __future__ import annotations

import math
from pathlib import Path

from optstroke.errors import ProblemError
from optstroke.io.problem import Problem, load_problem, problem_from_dict
from optstroke.optimise.core import objectives

RATE_FOR_SQUARE = 4 / math.pi  # amplitude 1: the square loop run once at uniform speed


def list_problems(folder: Path) -> list[tuple[str, str]]:
    """``(path, title)`` of every problem file in ``folder``."""
    if not folder.is_dir():
        raise ProblemError("--folder", f"{folder}: no such folder; run from the project root or pass --folder")
    out = []
    for path in sorted(folder.glob("*.toml")):
        try:
            title = load_problem(path).title
        except ProblemError as exc:
            title = f"(invalid: {exc})"
        out.append((str(path), title))
    return out


def _equal(n: int) -> dict[str, list[float]]:
    return {"radii": [1.0] * n, "arms": [1.0] * (n - 1)}


def two_over_pi(harmonics: int = 15, starts: int = 1, ladder: list[int] | None = None) -> Problem:
    """Fastest stroke of three equal spheres under ``|lt| <= 1`` and ``|d lt/d tau| <= 4/pi`` (2/pi optimum)."""
    optimise: dict[str, object] = {
        "objective": "velocity",
        "harmonics": harmonics,
        "amplitude": 1.0,
        "rate": RATE_FOR_SQUARE,
        "starts": starts,
        "seed": 0,
    }
    if ladder is not None:
        optimise["ladder"] = ladder
    return problem_from_dict({"title": f"2/pi optimum, K = {harmonics}", "swimmer": _equal(3), "optimise": optimise})


def paper_example(n: int, objective: str, starts: int = 16) -> Problem:
    """The paper's example: N equal spheres, harmonic strokes of unit amplitude, phases free."""
    return problem_from_dict(
        {
            "title": f"paper example, N = {n}, maximum {objective}",
            "swimmer": _equal(n),
            "optimise": {"objective": objective, "phase_only": True, "amplitude": 1.0, "starts": starts, "seed": 0},
        }
    )


def paper_sweep(n: int, resolution: int = 96) -> Problem:
    """The paper's phase sweep for N equal spheres."""
    return problem_from_dict(
        {"title": f"paper sweep, N = {n}", "swimmer": _equal(n), "sweep": {"resolution": resolution, "amplitudes": 1.0}}
    )


def co_design(
    n: int, objective: str, harmonics: int = 1, model: str = "leading", starts: int = 2, design_starts: int = 3
) -> Problem:
    """Geometry co-design of N spheres: radii in [0.5, 2] (mean 1), arms in [0.5, 1.5] (mean 1), amplitude 1.

    The velocity with K > 1 also has the rate limit 4/pi; a finite-amplitude model uses
    eps = delta = 0.1.
    """
    swimmer: dict[str, object] = dict(_equal(n))
    if model != "leading":
        swimmer.update({"eps": 0.1, "delta": 0.1})
    optimise: dict[str, object] = {
        "objective": objective,
        "harmonics": harmonics,
        "amplitude": 1.0,
        "starts": starts,
        "seed": 0,
        "model": model,
        "samples": 32,
    }
    if objectives.named(objective).grows_with_harmonics and harmonics > 1:  # bounded by a rate
        optimise["rate"] = RATE_FOR_SQUARE
    return problem_from_dict(
        {
            "title": f"co-design, N = {n}, {objective}, K = {harmonics}, {model}",
            "swimmer": swimmer,
            "optimise": optimise,
            "design": {
                "radii": [[0.5, 2.0]] * n,
                "arms": [[0.5, 1.5]] * (n - 1),
                "size": "mean_radius",
                "total_length": "fixed",
                "starts": design_starts,
            },
        }
    )
