"""``optimise-stroke reproduce``: the registry of reproductions regenerated into ``results/`` and its runner.

Every number is recomputed by the engine from the shipped problems; the paper's printed
values (:mod:`optstroke.app.paper_values`) appear only beside them.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from optstroke.io.problem import load_problem
from optstroke.reproductions.certificates import certificates
from optstroke.reproductions.design_reports import co_design_report, frontier_n4_report, gain_vs_n_report
from optstroke.reproductions.nonharmonic_report import nonharmonic_efficiency, nonharmonic_reading
from optstroke.reproductions.paper_reports import TWO_OVER_PI, paper_examples, paper_notes, two_over_pi
from optstroke.reproductions.three_sphere_study import three_sphere_limits
from optstroke.reproductions.tree_reports import planar_steering_report, tetrahedral_report, v_shape_report


def paper_sweep(n: int) -> Callable[[Path, Path, bool], dict[str, Any]]:
    """The paper's phase sweep for N spheres (problems/paper-sweep-N{n}.toml)."""

    def run(problems: Path, out: Path, force: bool) -> dict[str, Any]:
        from optstroke.app.sweep_report import sweep_problem, write_sweep

        problem = load_problem(problems / f"paper-sweep-N{n}.toml")
        data, result = sweep_problem(problem)
        write_sweep(problem, data, result, out, force, readme=f"optimise-stroke reproduce paper-sweep-N{n}")
        return data

    return run


REPRODUCTIONS: dict[str, Callable[[Path, Path, bool], dict[str, Any]]] = {
    "paper-notes": paper_notes,
    "paper-examples": paper_examples,
    "paper-sweep-N3": paper_sweep(3),
    "paper-sweep-N4": paper_sweep(4),
    "paper-sweep-N5": paper_sweep(5),
    "two-over-pi": two_over_pi,
    "nonharmonic-efficiency": nonharmonic_efficiency,
    "certificates": certificates,
    "three-sphere-limits": three_sphere_limits,
    "asymptotics-validation": lambda problems, out, force: _validation("asymptotics_validation", out, force),
    "finite-amplitude": lambda problems, out, force: _validation("finite_amplitude_comparison", out, force),
    "co-design": co_design_report,
    "frontier-N4": frontier_n4_report,
    "gain-vs-N": gain_vs_n_report,
    "tetrahedral-four-sphere": tetrahedral_report,
    "v-shape": v_shape_report,
    "planar-steering": planar_steering_report,
}


def _validation(name: str, out: Path, force: bool) -> dict[str, Any]:
    from optstroke.reproductions import validation

    return getattr(validation, name)(out, force)


def reproduce(names: list[str], problems: Path, results: Path, force: bool) -> dict[str, float]:
    """Run the named reproductions (all when empty) into ``results/NAME``; returns seconds per name."""
    from optstroke.errors import ProblemError

    unknown = [n for n in names if n not in REPRODUCTIONS]
    if unknown:
        raise ProblemError("reproduce", f"unknown reproduction {unknown[0]!r}; choose from {', '.join(REPRODUCTIONS)}")
    chosen = names or list(REPRODUCTIONS)
    from optstroke.io.output import check_output_dir

    for name in chosen:  # every target is checked (and probed for writing) before any work
        check_output_dir(results / name, force, [(problems, "the problems folder")], label="--results")
    seconds = {}
    for name in chosen:
        t0 = time.perf_counter()
        REPRODUCTIONS[name](problems, results / name, force)
        seconds[name] = time.perf_counter() - t0
    return seconds


__all__ = [
    "REPRODUCTIONS",
    "TWO_OVER_PI",
    "nonharmonic_efficiency",
    "nonharmonic_reading",
    "paper_examples",
    "paper_notes",
    "paper_sweep",
    "reproduce",
    "two_over_pi",
]
