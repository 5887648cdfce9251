"""Every registered objective passes the conformance kit, and the kit rejects broken objectives, naming what broke;
the registry refuses unknown names and is the one list of objectives (settings, problem files, help, docs)."""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from typing import Any

import pytest
from clihelp import ROOT
from test_fuzz import run_main

from optstroke.app.objective_conformance import ConformanceError, check_objective
from optstroke.errors import ProblemError
from optstroke.optimise.core import objective_words, objectives, settings
from optstroke.optimise.core.objectives import Efficiency, Velocity


@pytest.mark.parametrize("name", objectives.names())
def test_every_registered_objective_conforms(name):
    passed = check_objective(objectives.named(name))
    objective = objectives.named(name)
    kinds = [kind for kind, on in (("line", objective.on_line), ("tree", objective.on_tree)) if on]
    for kind in kinds:  # every check ran on every swimmer it applies to
        for check in ("gradient", "degree", "casadi", "vector form", "round trip"):
            assert f"{check} ({kind})" in passed


@dataclass(frozen=True, eq=False)
class WrongGradient(Velocity):
    """``v`` whose partial derivative is off by 10 %."""

    def partials(self, v: float, p: float, rho: float) -> tuple[float, float]:
        return 1.1, 0.0


@dataclass(frozen=True, eq=False)
class WrongSign(Efficiency):
    """``e`` whose CasADi expression is maximised where IPOPT minimises (the sign of ``minimised`` lost)."""

    def minimised(self, v: Any, p: Any, rho: Any) -> Any:
        return self.combine(v, p, rho)


BROKEN = [
    (WrongGradient("wrong_gradient", "maximise v", symbol="v", noun="n", physical="x"), "gradient differs"),
    (replace(objectives.VELOCITY, name="wrong_degree", degree=0), "degree 0 is wrong"),
    (replace(objectives.EFFICIENCY, name="no_label", noun=""), "empty words: noun"),
    (replace(objectives.TRANSLATION, name="no_tree_meaning", tree_meaning=" "), "empty words: tree_meaning"),
    (WrongSign("wrong_sign", "maximise e", symbol="e", noun="n", physical="x"), "CasADi expression gives"),
]


@pytest.mark.parametrize("broken, message", BROKEN, ids=[b.name for b, _ in BROKEN])
def test_the_kit_rejects_a_broken_objective_naming_what_broke(broken, message):
    with pytest.raises(ConformanceError, match=re.escape(message)) as err:
        check_objective(broken, round_trip=False)
    assert repr(broken.name) in str(err.value) and len(str(err.value).splitlines()) == 1


def test_an_unknown_objective_is_refused_with_the_names_and_a_hint():
    with pytest.raises(ProblemError, match=r"must be one of velocity, efficiency, power, translation, rotation"):
        objectives.named("speed")
    with pytest.raises(ProblemError, match=r"did you mean 'rotation'\?"):
        objectives.named("rotaton")
    with pytest.raises(ValueError, match="registered already"):
        objectives.register(replace(objectives.VELOCITY))


def test_the_registry_is_the_one_list_of_objectives():
    assert settings.OBJECTIVES == objectives.names() == ("velocity", "efficiency", "power", "translation", "rotation")
    assert settings.TWIST_OBJECTIVES == ("translation", "rotation")
    toy = replace(objectives.VELOCITY, name="toy_velocity", summary="the velocity again")
    with objectives.registered(toy):
        assert "toy_velocity" in settings.OBJECTIVES
        code, out, _ = run_main(["solve", "--help"])
        assert code == 0 and "toy_velocity (the velocity again)" in " ".join(out.split())
    assert "toy_velocity" not in settings.OBJECTIVES


@pytest.mark.parametrize(
    "page, marker, generator",
    [
        ("problem-files.md", "objectives", objective_words.markdown_table),
        ("tree-optimisation.md", "tree-objectives", objective_words.tree_table),
    ],
)
def test_the_docs_tables_of_objectives_are_the_registrys(page, marker, generator):
    text = (ROOT / "docs" / page).read_text()
    block = text.split(f"<!-- {marker} -->", 1)[1].split(f"<!-- /{marker} -->", 1)[0]
    assert block.strip() == generator()


def test_keys_an_objective_needs_or_does_not_take_are_refused_in_one_line():
    line, tree = False, True
    with pytest.raises(ProblemError, match=r"optimise\.direction: objective = 'translation' of a tree swimmer needs"):
        objective_words.check_keys(objectives.TRANSLATION, {}, tree)
    with pytest.raises(ProblemError, match=r"optimise\.axis: only applies to objective = 'rotation'"):
        objective_words.check_keys(objectives.TRANSLATION, {"direction": (1, 0, 0), "axis": (0, 0, 1)}, tree)
    with pytest.raises(ProblemError, match=r"optimise\.direction: applies to tree swimmers only"):
        objective_words.check_keys(objectives.VELOCITY, {"direction": (1, 0, 0)}, line)
    with pytest.raises(ProblemError, match=r"optimise\.objective: 'rotation' needs a tree swimmer"):
        objective_words.check_keys(objectives.ROTATION, {"axis": (0, 0, 1)}, line)
    with pytest.raises(ProblemError, match=r"optimise\.objective: 'velocity' does not apply to a tree swimmer"):
        objective_words.check_keys(objectives.VELOCITY, {}, tree)
    with pytest.raises(ProblemError, match=r"target is optimise\.target_twist"):
        objective_words.check_keys(objectives.POWER, {"target_velocity": 0.1, "target_twist": (1, 0, 0, 0, 0, 0)}, tree)
