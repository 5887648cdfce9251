"""The mutation run's list cannot rot: every snippet occurs once in its file and every listed test exists.

The run itself (``python tests/mutation/mutate.py``, tens of minutes) is not part of the suite; these checks of
its list, and of the runner on a toy project, are.
"""

from __future__ import annotations

import re
import sys
import textwrap
import tomllib

import pytest
from clihelp import ROOT

sys.path.insert(0, str(ROOT / "tests" / "mutation"))  # the runner and its list are modules there, not tests
import mutate


def test_every_snippet_occurs_once_and_every_listed_test_exists():
    mutants = mutate.load_mutants()
    assert mutate.list_problems(mutants) == []
    assert len(mutants) >= 43


def test_the_survivors_of_issue_24_are_on_the_list():
    sources = [m.source for m in mutate.load_mutants()]
    assert sources.count("issue 24") == 14


def test_the_runner_and_its_list_are_not_collected_as_tests():
    ini = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    assert "python_files" not in ini  # pytest's default: test_*.py and *_test.py
    names = [p.name for p in (ROOT / "tests" / "mutation").iterdir() if p.suffix == ".py"]
    assert names and not [n for n in names if n.startswith("test_") or n.endswith("_test.py")]
    assert not (ROOT / "tests" / "mutation" / "__init__.py").exists()


def _toy(tmp_path, mutants: str):
    """A project of one module and one test, with the mutant list ``mutants``."""
    (tmp_path / "tests" / "mutation").mkdir(parents=True)
    (tmp_path / "toy.py").write_text("def area(w, h):\n    return w * h\n\n\ndef twice(x):\n    return 2 * x\n")
    (tmp_path / "tests" / "test_toy.py").write_text(
        "from toy import area, twice\n\n\ndef test_area():\n    assert area(2.0, 3.0) == 6.0\n\n\n"
        "def test_twice():\n    assert twice(1.5) == 3.0\n"
    )
    (tmp_path / "tests" / "mutation" / "mutants.toml").write_text(textwrap.dedent(mutants))
    return tmp_path


TOY_RUN = """
    [[mutant]]
    id = "area-sum"
    file = "toy.py"
    original = "return w * h"
    replacement = "return w + h"
    tests = ["tests/test_toy.py::test_area"]
    description = "area adds"

    [[mutant]]
    id = "twice-reordered"
    file = "toy.py"
    original = "return 2 * x"
    replacement = "return x * 2"
    tests = ["tests/test_toy.py::test_twice"]
    description = "twice multiplies the other way round"
    equivalent = "multiplication by 2 commutes exactly in floating point"
"""
TOY = TOY_RUN + """
    [[mutant]]
    id = "twice-plus"
    file = "toy.py"
    original = "return 2 * x"
    replacement = "return x + x"
    tests = ["tests/test_toy.py::test_twice"]
    description = "twice adds"
"""


def test_a_stale_or_ambiguous_snippet_and_a_missing_test_are_refused(tmp_path):
    toy = _toy(tmp_path, TOY)
    (toy / "toy.py").write_text("def twice(x):\n    return 2 * x\n\n\ndef again(x):\n    return 2 * x\n")
    mutants = mutate.load_mutants(toy / "tests" / "mutation" / "mutants.toml")
    mutants.append(mutate.Mutant("gone", "toy.py", "x", "y", ("tests/test_toy.py::test_gone", "tests/nope.py"), "d"))
    problems = "\n".join(mutate.list_problems(mutants, toy))
    assert "area-sum: its snippet does not occur in toy.py" in problems
    assert "twice-plus: its snippet occurs 2 times in toy.py" in problems
    assert "gone: no test 'test_gone' in tests/test_toy.py" in problems
    assert "gone: no test file tests/nope.py" in problems
    assert mutate.main(["--root", str(toy), "--check"]) == 2


@pytest.mark.parametrize(
    "change, fragment",
    [
        ('id = "area-sum"', 'id = "area-sum"\nequivalnet = "typo"'),
        ('description = "area adds"', 'description = "area\\nadds"'),
        ('replacement = "return w + h"', 'replacement = "return w * h"'),
        ('id = "twice-plus"', 'id = "area-sum"'),
    ],
)
def test_a_malformed_entry_is_refused(tmp_path, change, fragment):
    toy = _toy(tmp_path, TOY.replace(change, fragment))
    with pytest.raises(mutate.ListError, match="area-sum"):
        mutate.load_mutants(toy / "tests" / "mutation" / "mutants.toml")


def test_the_runner_kills_reports_and_leaves_the_project_untouched(tmp_path, capsys):
    toy = _toy(tmp_path / "toy", TOY_RUN)
    before = {p: p.read_bytes() for p in toy.rglob("*") if p.is_file()}
    report = tmp_path / "report.md"
    assert mutate.main(["--root", str(toy), "--report", str(report)]) == 0  # the survivor is argued equivalent
    assert {p: p.read_bytes() for p in toy.rglob("*") if p.is_file()} == before
    page = report.read_text()
    assert "killed by `tests/test_toy.py::test_area`" in page
    assert "**survived** (equivalent)" in page and "multiplication by 2 commutes" in page
    assert "| kill rate | **50.0 %** |" in page and mutate.HOW_TO in page
    assert "killed 1 of 2 (50.0 %" in capsys.readouterr().out


def test_a_survivor_without_an_argument_is_a_defect_and_fails_the_run():
    m = mutate.Mutant("m", "f.py", "a", "b", ("tests/test_x.py",), "what")
    page = mutate.report_text([mutate.Outcome(m, "survived", "", 1.0, 3)], "commit x", "0", 60.0, 10.0)
    assert "**Defect: no argument that this mutant is equivalent.**" in page
    assert "| kill rate | **0.0 %** |" in page


def test_a_timeout_counts_as_killed_and_says_so():
    m = mutate.Mutant("m", "f.py", "a", "b", ("tests/test_x.py",), "what")
    outcomes = [mutate.Outcome(m, "timeout", "timeout after 90 s", 90.0, 3), mutate.Outcome(m, "survived", "", 1, 3)]
    assert mutate.kill_rate(outcomes) == 0.5
    assert "killed: timeout after 90 s" in mutate.report_text(outcomes, "commit x", "0", 60.0, 10.0)


def test_the_union_runs_each_test_once_and_nodes_belong_to_their_files():
    assert mutate.covers("tests/a.py", "tests/a.py::t[1]") and mutate.covers("tests/a.py::t", "tests/a.py::t[1]")
    assert not mutate.covers("tests/a.py::t", "tests/a.py::t2") and not mutate.covers("tests/a.py", "tests/ab.py")
    tests = [("tests/a.py::t", "tests/b.py::u"), ("tests/a.py",)]
    m = [mutate.Mutant(str(i), "f", "a", "b", t, "d") for i, t in enumerate(tests)]
    assert mutate.union(m) == ["tests/a.py", "tests/b.py::u"]


def test_the_report_in_docs_is_the_runners():
    page = (ROOT / "docs" / "mutation.md").read_text()
    assert page.startswith("# Mutation testing\n\n<!-- Written by tests/mutation/mutate.py")
    assert mutate.HOW_TO in page
    reported = set(re.findall(r"^\| `([a-z0-9-]+)` \|", page, flags=re.M))
    assert reported <= {m.id for m in mutate.load_mutants()}, "the report names a mutant no longer listed: re-run"
