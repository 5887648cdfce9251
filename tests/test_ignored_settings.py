"""What is ignored is said; contradictions are refused (issue 16.8)."""

from __future__ import annotations

import warnings

import pytest
from test_fuzz import run_main

from optstroke import IgnoredSettingWarning, OptimiseSettings, ProblemError, Swimmer
from optstroke.app.solve import solve_problem
from optstroke.io.problem import problem_from_dict

EVALUATE = "[swimmer]\nradii = [1.0, 1.2, 0.9]\narms = [1.0, 1.1]\n{scale}\n[stroke]\nphases = [1.2, 0.0]\n"


@pytest.mark.parametrize("scale, word", [("eps = 0.1", "swimmer.eps is ignored"), ("delta = 0.2", "swimmer.delta")])
def test_eps_or_delta_alone_is_noted(tmp_path, scale, word):
    path = tmp_path / "p.toml"
    path.write_text(EVALUATE.format(scale=scale))
    code, _, err = run_main(["evaluate", str(path)])
    assert code == 0, err
    notes = [line for line in err.splitlines() if line.startswith("note:") and " without " in line]
    assert len(notes) == 1 and word in notes[0] and "give swimmer." in notes[0]
    key, value = scale.split(" = ")
    with pytest.warns(IgnoredSettingWarning, match=word):
        Swimmer((1.0, 1.2, 0.9), (1.0, 1.1), **{key: float(value)})
    # a refusal stays one line, without the note
    path.write_text(EVALUATE.format(scale=scale) + "bogus = 1\n")
    code, _, err = run_main(["evaluate", str(path)])
    assert code == 2 and len(err.strip().splitlines()) == 1, err


def test_eps_and_delta_together_give_no_note():
    with warnings.catch_warnings():
        warnings.simplefilter("error", IgnoredSettingWarning)
        Swimmer((1.0, 1.2, 0.9), (1.0, 1.1), 0.1, 0.2)


def test_continuation_false_with_a_ladder_is_refused():
    with pytest.raises(ProblemError, match=r"optimise\.continuation"):
        OptimiseSettings(harmonics=4, rate=(1.0,), ladder=(2, 4), continuation=False)
    OptimiseSettings(harmonics=4, rate=(1.0,), ladder=(4,), continuation=False)  # one rung: no contradiction


def test_leading_order_solve_near_contact_says_so():
    # a_i = 2 delta R_i / 3: spheres 1-2 touch at l = 0.36 + 0.43; eps = 0.25 brings arm 1 (L = 0.9) close to it
    raw = {
        "swimmer": {"radii": [0.8, 1.1, 1.1], "arms": [0.9, 1.1], "eps": 0.25, "delta": 0.6},
        "optimise": {"objective": "velocity", "harmonics": 1, "amplitude": 1.0, "starts": 1},
    }
    with pytest.warns(IgnoredSettingWarning) as caught:
        data, _ = solve_problem(problem_from_dict(raw), cross_check=False, workers=1)
    notes = data["validity_notes"]
    assert any("come within" in n and "touching" in n for n in notes), notes
    assert [str(w.message) for w in caught if w.category is IgnoredSettingWarning] == notes
    far = {**raw, "swimmer": {**raw["swimmer"], "eps": 0.01, "delta": 0.01}}
    with warnings.catch_warnings():
        warnings.simplefilter("error", IgnoredSettingWarning)
        data, _ = solve_problem(problem_from_dict(far), cross_check=False, workers=1)
    assert "validity_notes" not in data
