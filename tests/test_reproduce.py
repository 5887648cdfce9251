"""Reproductions and shipped problems."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from clihelp import ROOT, run_cli

from optstroke.io.problem import load_problem
from optstroke.reproductions.registry import paper_examples, paper_notes


@pytest.mark.parametrize("path", sorted((ROOT / "problems").glob("*.toml")), ids=lambda p: p.name)
def test_every_shipped_problem_is_valid(path: Path):
    problem = load_problem(path)
    assert problem.title


def test_paper_examples_flag_exactly_the_disagreements(tmp_path):
    summary = paper_examples(ROOT / "problems", tmp_path / "pe", force=False)
    agree = {(r["N"], r["objective"]): r["agrees"] for r in summary["rows"]}
    assert agree == {
        (3, "velocity"): True,
        (3, "efficiency"): False,  # location 1.842, not 1.80
        (4, "velocity"): True,
        (4, "efficiency"): True,
        (5, "velocity"): False,  # 0.726, not 0.77
        (5, "efficiency"): True,
    }
    assert (tmp_path / "pe" / "README.md").read_text().count("|") > 40


def test_paper_notes_evidence(tmp_path):
    notes = paper_notes(ROOT / "problems", tmp_path / "pn", force=False)
    sign = notes["inverse_sign_factor"]
    assert all(v["without_sign_factor"] < 1e-12 for v in sign.values())
    assert sign[4]["with_sign_factor"] > 0.1
    w = notes["power_weighting"]
    assert w["exact_power_over_eps2"] == pytest.approx(w["weighted_p"], rel=3e-4)  # measured 9.5e-5 (eps = 1e-4)
    assert abs(w["unweighted_p"] / w["weighted_p"] - 1) > 0.1


def test_reproduce_refuses_unknown_name_and_existing_folder(tmp_path):
    proc = run_cli("reproduce", "nope", "--results", str(tmp_path))
    assert proc.returncode == 2 and "two-over-pi" in proc.stderr
    (tmp_path / "paper-examples").mkdir()
    proc = run_cli("reproduce", "paper-examples", "--results", str(tmp_path))
    assert proc.returncode == 2 and "--force" in proc.stderr


def test_committed_results_carry_version_and_status():
    for name in ("two-over-pi", "paper-examples", "nonharmonic-efficiency"):
        data = json.loads((ROOT / "results" / name / "result.json").read_text())
        assert data["version"]
        statuses = [r["status"] for r in data.get("runs", [])] + [data.get("status", "optimal")]
        assert all(s == "optimal" for s in statuses)
