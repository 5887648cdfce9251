"""The examples run, and the factories build the same problems as the shipped files."""

from __future__ import annotations

import runpy
import sys

import pytest
from clihelp import ROOT

from optstroke.io.problem import load_problem
from optstroke.studies.problems import paper_example, paper_sweep, two_over_pi


@pytest.mark.parametrize("name", ["two_over_pi", "phase_sweep", "unequal_swimmer_rpy", "co_design"])
def test_example_runs(name, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    monkeypatch.setattr(sys, "argv", [name])
    runpy.run_path(str(ROOT / "examples" / f"{name}.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert out.strip()
    doc = (ROOT / "examples" / f"{name}.py").read_text()
    for heading in ("Objective", "States", "Controls", "Parameters"):
        assert f"\n{heading}\n" in doc


def test_factories_match_shipped_files():
    for n in (3, 4, 5):
        for objective in ("velocity", "efficiency"):
            shipped = load_problem(ROOT / "problems" / f"paper-N{n}-{objective}.toml")
            built = paper_example(n, objective)
            assert shipped.swimmer == built.swimmer and shipped.optimise == built.optimise
        assert load_problem(ROOT / "problems" / f"paper-sweep-N{n}.toml").swimmer == paper_sweep(n).swimmer
    k15 = load_problem(ROOT / "problems" / "two-over-pi-K15.toml")
    assert k15.optimise.rate == pytest.approx(two_over_pi(15).optimise.rate, rel=1e-15)
    assert k15.optimise.harmonics == two_over_pi(15).optimise.harmonics
