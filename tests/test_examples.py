"""The examples run, and the factories build the same problems as the shipped files."""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
import runpy
import sys

import numpy as np
import pytest
from clihelp import ROOT

from optstroke import Swimmer
from optstroke.app.problems import paper_example, paper_sweep, two_over_pi
from optstroke.io.problem import load_problem
from optstroke.physics.line.leading_order import efficiency_coefficient, velocity_coefficient
from optstroke.physics.stroke import harmonic_stroke, phases_from_differences


def _floats(line: str) -> list[float]:
    return [float(x) for x in re.findall(r"[-+]?\d+\.\d+|[-+]?\d+", line)]


def _check_two_over_pi(out: str) -> None:
    rows = [_floats(line) for line in out.splitlines() if line.startswith("K =")]
    assert [int(r[0]) for r in rows] == [1, 3, 7, 15]
    corr = [r[1] for r in rows]
    assert corr[0] == pytest.approx(0.5, abs=5e-7)  # the best harmonic stroke under |lt| <= 1: A^2 / 2
    assert all(b >= a for a, b in itertools.pairwise(corr)) and corr[-1] <= 2 / math.pi  # never above the square
    for r in rows:  # the printed ratio is the printed correlation over 2/pi
        assert r[3] == pytest.approx(r[1] / (2 / math.pi), abs=1e-5)


def _check_phase_sweep(out: str) -> None:
    sw = Swimmer.equal(4)
    for objective, coefficient in (("velocity", velocity_coefficient), ("efficiency", efficiency_coefficient)):
        line = next(x for x in out.splitlines() if x.startswith(f"max {objective}"))
        value, *phases = _floats(line)
        direct = float(coefficient(sw, harmonic_stroke(phases_from_differences(phases))))  # the triplet sum itself
        assert direct == pytest.approx(value, abs=2e-6), (line, direct)  # phases printed to 1e-4, a flat maximum


def _check_unequal_swimmer_rpy(out: str) -> None:
    lead, model = out.strip().splitlines()[-2:]
    eps = delta = 0.3  # problems/unequal-four-sphere.toml
    v_lead, v_rpy = _floats(lead)
    on_model = v_rpy / (eps**2 * delta)  # the leading stroke's V on RPY in the coefficient's units
    value, gain = _floats(model.replace("^2", ""))[0], _floats(model.split("(")[-1])[0]
    assert gain == pytest.approx(100 * (value / on_model - 1), abs=0.01)
    assert gain >= 0 and v_lead > 0


def _check_co_design(out: str) -> None:
    lines = out.strip().splitlines()
    v, gain = _floats(lines[1].split(";")[0])
    phases = np.linspace(0, 2 * np.pi, 181)
    grid = np.stack(np.meshgrid(phases, phases, indexing="ij"), -1).reshape(-1, 2)
    homogeneous = float(np.max(velocity_coefficient(Swimmer.equal(4), harmonic_stroke(phases_from_differences(grid)))))
    assert v / gain == pytest.approx(homogeneous, rel=2e-3)  # the gain is over the homogeneous K = 1 optimum
    lam, limit = _floats(lines[-1])
    for line in lines[2:-1]:
        vi, pi = _floats(line)
        if vi <= limit:
            assert pi == pytest.approx(vi / lam, abs=1e-4)  # below the kink the frontier is the exact line
        else:
            assert pi > vi / lam - 1e-4  # above it a limit binds: more power than the line


CHECKS = {
    "two_over_pi": _check_two_over_pi,
    "phase_sweep": _check_phase_sweep,
    "unequal_swimmer_rpy": _check_unequal_swimmer_rpy,
    "co_design": _check_co_design,
}


@pytest.mark.parametrize("name", sorted(CHECKS))
def test_example_runs_and_prints_true_values(name, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    monkeypatch.setattr(sys, "argv", [name])
    runpy.run_path(str(ROOT / "examples" / f"{name}.py"), run_name="__main__")
    out = capsys.readouterr().out
    CHECKS[name](out)  # what it prints, against an independent computation
    doc = (ROOT / "examples" / f"{name}.py").read_text()
    for heading in ("Objective", "States", "Controls", "Parameters"):
        assert f"\n{heading}\n" in doc


def test_every_example_is_checked():
    assert {p.stem for p in (ROOT / "examples").glob("*.py")} == set(CHECKS)


def test_factories_match_shipped_files():
    for n in (3, 4, 5):
        for objective in ("velocity", "efficiency"):
            shipped = load_problem(ROOT / "problems" / f"paper-N{n}-{objective}.toml")
            built = paper_example(n, objective)
            assert shipped.swimmer == built.swimmer and shipped.optimise == built.optimise
        assert load_problem(ROOT / "problems" / f"paper-sweep-N{n}.toml").swimmer == paper_sweep(n).swimmer
    k15 = load_problem(ROOT / "problems" / "two-over-pi-K15.toml")
    factory = two_over_pi(15)  # the factory defaults to one start (cheap tests); everything else is the same
    assert k15.optimise == dataclasses.replace(factory.optimise, starts=k15.optimise.starts)
    assert k15.swimmer == factory.swimmer


def test_two_over_pi_rate_is_that_of_the_square_loop():
    """The shipped rate is the speed of the square loop of side 2A run once per period at uniform speed."""
    k15 = load_problem(ROOT / "problems" / "two-over-pi-K15.toml")
    amplitude = k15.optimise.amplitude[0]
    tau = np.linspace(0, 2 * np.pi, 4001)
    corners = amplitude * np.array([[1, 1], [-1, 1], [-1, -1], [1, -1], [1, 1]], float)  # perimeter 8 A
    path = np.stack([np.interp(tau, np.linspace(0, 2 * np.pi, 5), corners[:, i]) for i in range(2)])
    speed = np.abs(np.diff(path, axis=1)).max() / (tau[1] - tau[0])
    assert speed == pytest.approx(k15.optimise.rate[0], rel=1e-9)
    area = 0.5 * np.sum(path[0, :-1] * np.diff(path[1]) - path[1, :-1] * np.diff(path[0]))
    assert area / (2 * np.pi) == pytest.approx(2 * amplitude**2 / np.pi, rel=1e-9)  # the 2/pi correlation
