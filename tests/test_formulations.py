"""The formulation registry covers the problem space: every cell (objective x swimmer kind x model x phase_only x power
budget x rate x several harmonics x design) has exactly one formulation that accepts it, or a one-line refusal naming
the key and the fix; the choice is the one the dispatch rule, written out below as the decision list it replaced,
gives; and where two accept, the first in priority order wins (docs/solver.md, "Formulations")."""

from __future__ import annotations

import itertools
import re
from dataclasses import replace

import pytest

from optstroke.errors import IllPosedError, ProblemError
from optstroke.optimise import formulations
from optstroke.optimise.core import objectives
from optstroke.optimise.core.settings import MODELS
from optstroke.optimise.formulations import FORMULATIONS, Features, choose

AXES = ("twist", "model", "phase_only", "power_budget", "rate", "several_harmonics", "design")
CELLS = [
    Features(objective, twist, model, *flags)
    for objective in objectives.names()
    for twist in (False, True)
    for model in MODELS
    for flags in itertools.product((False, True), repeat=5)
]
FIX = re.compile(r"\b(set|drop|add|use|give|lower|raise|change)\b")


def expected(f: Features) -> str:
    """The decision list of the dispatch before the registry, with the refusals of the settings, the problem files
    and the formulations it called: a formulation's name, or ``refuse KEY``."""
    line, tree = not f.twist, f.twist
    velocity_like = f.objective in ("velocity", "translation", "rotation")  # grows with K under amplitude limits
    ill = velocity_like and f.several_harmonics and not f.rate and not f.power_budget and not f.phase_only
    if (f.objective in ("translation", "rotation") and line) or (f.objective == "velocity" and tree):
        return "refuse optimise.objective"
    if f.design:
        if tree:
            return "refuse design"
        if f.objective not in ("velocity", "efficiency"):
            return "refuse optimise.objective"
        if f.phase_only:
            return "refuse optimise.phase_only"
        return "refuse optimise" if ill else "co-design"
    if f.objective == "power":
        if f.model != "leading":
            return "refuse optimise.objective"
        if f.phase_only:
            return "refuse optimise.phase_only"
        if f.power_budget:
            return "refuse optimise.power"
        return "least-power" if line else "twist-least-power"
    if f.model != "leading":
        if tree and f.objective == "efficiency":
            return "refuse optimise.objective"
        if f.phase_only:
            return "refuse optimise.phase_only"
        if ill:
            return "refuse optimise"
        return "finite-line" if line else "finite-tree"
    if f.phase_only:
        if tree:
            return "refuse optimise.phase_only"
        return "refuse optimise.harmonics" if f.several_harmonics else "phase-only"
    if ill:
        return "refuse optimise"
    return "fourier" if line else "twist-fourier"


def outcome(f: Features) -> tuple[str, ProblemError | None]:
    try:
        return choose(f).name, None
    except ProblemError as err:
        return f"refuse {err.key}", err


def test_the_problem_space_has_a_formulation_or_a_refusal_in_every_cell():
    assert len(CELLS) == len(objectives.names()) * 2 * len(MODELS) * 2**5
    mismatches = [(f, expected(f), outcome(f)[0]) for f in CELLS if expected(f) != outcome(f)[0]]
    assert not mismatches, mismatches[:5]


@pytest.mark.parametrize("cell", CELLS, ids=lambda f: "-".join(str(getattr(f, a)) for a in ("objective", *AXES)))
def test_each_cell_has_exactly_one_formulation_or_a_one_line_refusal_with_a_fix(cell):
    accepting = [form.name for form in FORMULATIONS if form.accepts(cell) is None]
    name, err = outcome(cell)
    if err is None:
        assert accepting == [name]
        return
    assert accepting == []
    message = str(err)
    assert "\n" not in message and err.key.split(".")[0] in ("optimise", "design"), message
    assert FIX.search(err.message), message  # says what to do
    if err.key == "optimise":
        assert isinstance(err, IllPosedError)  # the one refusal of the whole [optimise] table


def test_where_two_formulations_accept_the_first_in_priority_order_wins(monkeypatch):
    cell = Features("velocity")
    assert choose(cell).name == "fourier"
    second = replace(formulations.named("fourier"), name="another-fourier")
    monkeypatch.setattr(formulations, "FORMULATIONS", [*FORMULATIONS, second])
    assert [f.name for f in formulations.FORMULATIONS if f.accepts(cell) is None] == ["fourier", "another-fourier"]
    assert choose(cell).name == "fourier"
    monkeypatch.setattr(formulations, "FORMULATIONS", [second, *FORMULATIONS])
    assert choose(cell).name == "another-fourier"


def test_the_docs_table_of_formulations_is_the_registrys():
    from clihelp import ROOT

    text = (ROOT / "docs" / "solver.md").read_text()
    block = text.split("<!-- formulations -->", 1)[1].split("<!-- /formulations -->", 1)[0]
    assert block.strip() == formulations.markdown_table()


REFUSED = [  # (settings, tree, design, key): the API refuses before any work, with the cell's key
    ({"objective": "efficiency", "model": "rpy", "direction": (1.0, 0.0, 0.0)}, True, False, "optimise.objective"),
    ({"objective": "power", "model": "oseen", "target_velocity": 0.01}, False, False, "optimise.objective"),
    ({"objective": "velocity", "phase_only": True, "model": "rpy"}, False, False, "optimise.phase_only"),
    ({"objective": "velocity", "harmonics": 3}, False, False, "optimise"),
    ({"objective": "rotation", "axis": (0.0, 0.0, 1.0), "harmonics": 2}, True, False, "optimise"),
    ({"objective": "translation", "direction": (1.0, 0.0, 0.0)}, False, False, "optimise.objective"),
    ({"objective": "velocity"}, True, False, "optimise.objective"),
    ({"objective": "efficiency", "direction": (1.0, 0.0, 0.0)}, True, True, "design"),
]


@pytest.mark.parametrize("given, tree, design, key", REFUSED)
def test_the_api_refuses_a_refused_cell_before_any_work(given, tree, design, key, monkeypatch):
    import optstroke
    from optstroke.optimise.twist.objectives import tree_stroke_forms
    from optstroke.physics.tree.geometry import TreeSwimmer

    def work(request):
        raise AssertionError("a formulation ran")

    monkeypatch.setattr(formulations, "FORMULATIONS", [replace(f, run=work) for f in FORMULATIONS])
    settings = optstroke.OptimiseSettings(**given, amplitude=1.0, starts=1)
    if tree:
        directions = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
        swimmer = TreeSwimmer((0.0, 1.0, 1.0, 1.0), (1.0, 1.0, 1.0), (0, 0, 0), directions, 0.05, 0.05)
        forms = tree_stroke_forms(swimmer)
    else:
        swimmer, forms = optstroke.Swimmer((1.0, 0.8, 1.2), (1.0, 1.1), 0.1, 0.1), None
    features = Features.of(forms if tree else swimmer, settings.for_arms(swimmer.n_arms), design)
    assert outcome(features)[0] == f"refuse {key}"
    with pytest.raises(ProblemError) as err:
        optstroke.optimise(swimmer, settings, workers=1, forms=forms, design=object() if design else None)
    assert err.value.key == key
