"""Every stroke written to a result.json holds every limit on a fine grid; otherwise none is written."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from clihelp import ROOT
from test_fuzz import run_main

from optstroke import ProblemError, Swimmer
from optstroke.app.solve import solve_problem
from optstroke.io.problem import load_problem, problem_from_dict
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.leading.phase_only import optimise_phases
from optstroke.physics.line.leading_order import power_coefficient
from optstroke.physics.stroke import FourierStroke
from optstroke.physics.tree.geometry import TreeSwimmer

PROBLEMS = sorted(p for p in (ROOT / "problems").glob("*.toml") if "[optimise]" in p.read_text())


def assert_holds_every_limit(data: dict, swimmer: Swimmer | TreeSwimmer, settings: OptimiseSettings) -> None:
    """Independent of optstroke's limit check: the written stroke on 20000 times against the settings."""
    if data["stroke"] is None:
        assert data["success"] is False and data["status"] != "optimal"
        return
    stroke = FourierStroke(np.array(data["stroke"]["cos"]), np.array(data["stroke"]["sin"]))
    tau = np.linspace(0, 2 * np.pi, 20000, endpoint=False)
    k = np.arange(1, stroke.harmonics + 1)
    lt = stroke.cos @ np.cos(np.outer(k, tau)) + stroke.sin @ np.sin(np.outer(k, tau))
    dlt = (stroke.sin * k) @ np.cos(np.outer(k, tau)) - (stroke.cos * k) @ np.sin(np.outer(k, tau))
    tol = 1e-9
    assert np.all(np.abs(lt) <= np.asarray(settings.amplitude)[:, None] * (1 + tol))
    if settings.rate is not None:
        assert np.all(np.abs(dlt) <= np.asarray(settings.rate)[:, None] * (1 + tol))
    tree = isinstance(swimmer, TreeSwimmer)
    if settings.power is not None:
        p = data["asymptotic"]["power_coefficient"] if tree else power_coefficient(swimmer, stroke)
        assert p <= settings.power * (1 + tol)
    if swimmer.eps is not None and swimmer.delta is not None:
        a = 2 * swimmer.delta / 3 * np.asarray(swimmer.radii)  # per node (a tree's hubs: 0)
        ends = a[list(swimmer.parents)] + a[1:] if tree else a[:-1] + a[1:]
        gap = np.asarray(swimmer.arms)[:, None] + swimmer.eps * lt - ends[:, None]
        assert gap.min() > 0
    if settings.objective == "power" and settings.target_twist is not None:  # a tree's twist target
        reached = np.asarray(data["asymptotic"]["twist_coefficient"])
        np.testing.assert_allclose(reached, settings.target_twist, atol=1e-7 * np.linalg.norm(settings.target_twist))
    elif settings.objective == "power":
        assert data["asymptotic"]["velocity_coefficient"] >= settings.target_velocity * (1 - 1e-8)


def cheap(settings: OptimiseSettings) -> OptimiseSettings:
    """Fewer harmonics, starts and samples: the same objective path, quickly."""
    finite = settings.model != "leading"
    return dataclasses.replace(
        settings,
        harmonics=min(settings.harmonics, 1 if finite else 2),
        ladder=None,
        starts=min(settings.starts, 1 if finite else 2),
        samples=min(settings.samples, 8),
        collocation=None,
    )


@pytest.mark.parametrize("path", PROBLEMS, ids=[p.stem for p in PROBLEMS])
def test_every_shipped_problem_writes_a_feasible_stroke_or_none(path: Path):
    problem = load_problem(path)
    settings = cheap(problem.require_optimise())
    problem = dataclasses.replace(problem, optimise=settings)
    data, _ = solve_problem(problem, cross_check=False)
    assert_holds_every_limit(data, problem.geometry, settings)


def test_every_objective_path_is_covered():
    paths = set()
    for path in PROBLEMS:
        s = load_problem(path).require_optimise()
        paths.add("power" if s.objective == "power" else "phase" if s.phase_only else s.model)
    assert {"power", "phase", "leading", "rpy"} <= paths


def test_unreachable_target_writes_no_stroke_and_names_the_reachable_velocity(tmp_path):
    raw = {
        "swimmer": {"radii": [1.0, 1.5, 0.8, 1.2], "arms": [1.0, 1.2, 0.9]},
        "optimise": {"objective": "power", "target_velocity": 0.3, "harmonics": 1, "amplitude": 0.6, "starts": 2},
    }
    path = tmp_path / "p.toml"
    path.write_text(
        "[swimmer]\nradii = [1.0, 1.5, 0.8, 1.2]\narms = [1.0, 1.2, 0.9]\n[optimise]\nobjective = 'power'\n"
        "target_velocity = 0.3\nharmonics = 1\namplitude = 0.6\nstarts = 2\n"
    )
    code, _, stderr = run_main(["solve", str(path), "--out", str(tmp_path / "o")])
    assert code == 3
    data = json.loads((tmp_path / "o" / "result.json").read_text())
    assert data["stroke"] is None and data["status"] == "infeasible" and data["value"] is None
    assert sorted(p.name for p in (tmp_path / "o").iterdir() if not p.name.startswith(".")) == ["result.json"]
    # independent: at K = 1 the fastest stroke under |lt| <= 0.6 is the phase-only optimum with amplitudes 0.6
    swimmer = problem_from_dict(raw).swimmer
    phases = optimise_phases(swimmer, OptimiseSettings(phase_only=True, amplitude=(0.6,) * 3, starts=8))
    assert data["largest_reachable_velocity"] == pytest.approx(phases.value, rel=3e-6)  # measured 9.2e-7 below
    assert data["largest_reachable_velocity"] <= phases.value * (1 + 1e-9)
    assert "optimise.target_velocity" in stderr and f"{data['largest_reachable_velocity']:.6g}" in stderr


def test_reachable_target_with_active_limits_reaches_it_inside_the_limits():
    raw = {
        "swimmer": {"radii": [1.0, 1.5, 0.8, 1.2], "arms": [1.0, 1.2, 0.9]},
        "optimise": {"objective": "power", "target_velocity": 0.15, "harmonics": 1, "amplitude": 0.6, "starts": 2},
    }
    problem = problem_from_dict(raw)
    data, _ = solve_problem(problem, cross_check=False)
    assert data["success"] and data["velocity_reached"] >= 0.15 * (1 - 1e-8)
    assert data["value"] > data["unconstrained_minimum_power"]  # the amplitude limit is active
    assert_holds_every_limit(data, problem.swimmer, problem.require_optimise())


def test_phase_only_with_an_unmeetable_power_budget_writes_no_stroke():
    raw = {
        "swimmer": {"radii": [1.0, 1.0, 1.0], "arms": [1.0, 1.0]},
        "optimise": {"objective": "velocity", "phase_only": True, "amplitude": 1.0, "power": 0.01, "starts": 2},
    }
    data, _ = solve_problem(problem_from_dict(raw), cross_check=False)
    assert data["stroke"] is None and data["success"] is False


def test_phase_only_amplitude_that_makes_spheres_touch_is_refused():
    sw = Swimmer.equal(3, 0.5, 0.6)  # a = 0.4: neighbours touch when an arm shrinks by 0.2, lt = -0.4
    with pytest.raises(ProblemError, match=r"optimise\.amplitude"):
        optimise_phases(sw, OptimiseSettings(phase_only=True, amplitude=(1.0, 1.0), starts=1))
    assert math.isfinite(optimise_phases(sw, OptimiseSettings(phase_only=True, amplitude=(0.3, 0.3), starts=1)).value)


@pytest.mark.parametrize("factor,written", [(1.0 + 1e-6, False), (1.0 + 1e-11, True)])
def test_solve_never_reports_a_limit_breaking_stroke(monkeypatch, factor, written):
    # defence in depth: whatever an optimiser returns, and whatever its own check says, solve re-checks the
    # stroke it writes and writes none that breaks a limit
    import optstroke.app.solve as solve_module

    real = solve_module.optimise

    def broken(swimmer, settings, *args, **kwargs):
        result = real(swimmer, settings, *args, **kwargs)
        clean = {**result.check, "largest_violation": 0.0, "amplitude_ratio": 1.0}  # a check that claims all is well
        return dataclasses.replace(result, stroke=result.stroke.scaled(factor), check=clean)

    monkeypatch.setattr(solve_module, "optimise", broken)
    raw = {"swimmer": {"radii": [1.0, 1.0, 1.0], "arms": [1.0, 1.0]}, "optimise": {"harmonics": 1, "starts": 1}}
    data, _ = solve_problem(problem_from_dict(raw), cross_check=False)
    if written:  # 1e-11 above the limit is within the promised 1e-9: written, and the check says how much
        assert data["stroke"] is not None and data["success"] is True
        assert 0 < data["constraint_check"]["largest_violation"] <= 1e-9
    else:  # 1e-6 above it is not, although the optimiser's check said 0
        assert data["stroke"] is None and data["status"] == "infeasible" and data["success"] is False
        assert data["constraint_check"]["largest_violation"] > 1e-9
