"""Help texts list every subcommand, option and objective that the README documents (issue 10, item 10)."""

from __future__ import annotations

import re

from clihelp import ROOT
from test_fuzz import run_main

from optstroke.optimise.settings import MODELS, OBJECTIVES

HEADING = re.compile(r"^### `optimise-stroke (\w+)([^`]*)`", re.MULTILINE)
OPTION = re.compile(r"--[a-z][a-z-]*")


def _help(*command: str) -> str:
    code, stdout, stderr = run_main([*command, "--help"])
    assert code == 0, stderr
    return stdout


def _usage_options(text: str) -> set[str]:
    """Options in the usage lines of a help text (everything argparse accepts)."""
    usage = text.split("\n\n")[0]
    return set(OPTION.findall(usage)) - {"--help"}


def test_readme_documents_every_subcommand():
    documented = {name for name, _ in HEADING.findall((ROOT / "README.md").read_text())}
    listed = set(re.search(r"\{([a-z,]+)\}", _help()).group(1).split(","))
    assert documented == listed


def test_help_and_readme_list_the_same_options():
    for name, rest in HEADING.findall((ROOT / "README.md").read_text()):
        documented = set(OPTION.findall(rest))
        shown = _usage_options(_help(name))
        assert documented <= shown, (name, "in the README but not in --help", documented - shown)
        assert shown <= documented, (name, "in --help but not in the README heading", shown - documented)


def test_solve_help_lists_every_objective_and_model():
    text = " ".join(_help("solve").split())
    objectives = re.search(r"Objectives \(optimise\.objective\): ([^.]*(\.[a-z_]+[^.]*)*)\.", text)
    assert objectives, text
    for word in OBJECTIVES:  # named as objectives, not merely mentioned (e.g. "a power limit")
        assert re.search(rf"\b{word} \(", objectives.group(1)), word
    assert "target_velocity" in objectives.group(1)
    assert "{" + ",".join(MODELS) + "}" in text
