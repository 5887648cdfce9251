"""The README is a map and docs/ the reference, and both stay true: links resolve, commands and options match
``--help``, problem-file keys match the parser, result.json fields match a solve, examples run, and the worked
example prints what the README shows."""

from __future__ import annotations

import os
import re
import tomllib
from pathlib import Path

import pytest
from clihelp import ROOT
from test_fuzz import run_main

from optstroke.io import problem as problem_module
from optstroke.optimise.core.settings import MODELS, OBJECTIVES

README = ROOT / "README.md"
DOCS = ROOT / "docs"
PAGES = sorted(DOCS.glob("*.md"))
HEADING = re.compile(r"^## `optimise-stroke (\w+)([^`]*)`", re.MULTILINE)
OPTION = re.compile(r"--[a-z][a-z-]*")
LINK = re.compile(r"\]\(([^)\s]+)\)")


def _text(path: Path) -> str:
    return path.read_text()


def _block(text: str, marker: str) -> str:
    """The text between ``<!-- marker -->`` and ``<!-- /marker -->``."""
    return text.split(f"<!-- {marker} -->", 1)[1].split(f"<!-- /{marker} -->", 1)[0]


def _help(*command: str) -> str:
    code, stdout, stderr = run_main([*command, "--help"])
    assert code == 0, stderr
    return stdout


def _subcommands() -> set[str]:
    return set(re.search(r"\{([a-z,]+)\}", _help()).group(1).split(","))


def _usage_options(text: str) -> set[str]:
    """Options in the usage lines of a help text (everything argparse accepts)."""
    usage = text.split("\n\n")[0]
    return set(OPTION.findall(usage)) - {"--help"}


def _slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def _anchors(text: str) -> set[str]:
    body = re.sub(r"```.*?```", "", text, flags=re.S)  # '#' lines inside code blocks are not headings
    return {_slug(h) for h in re.findall(r"^#+ (.+)$", body, flags=re.M)}


# ---------------------------------------------------------------- the README is a map


def test_readme_is_a_map():
    lines = _text(README).splitlines()
    assert len(lines) <= 250, len(lines)
    linked = {Path(target.split("#")[0]).name for target in LINK.findall(_text(README)) if target.startswith("docs/")}
    assert {page.name for page in PAGES} <= linked, "every docs/ page is linked from the README"


def test_readme_has_both_marked_commands_on_first_screen():
    text = _text(README)
    head = "\n".join(text.splitlines()[:40])
    for marker in ("<!-- main-command -->", "<!-- test-command -->"):
        assert marker in head
    assert "optimise-stroke solve problems/" in _block(text, "main-command")
    assert "python -m pytest" in _block(text, "test-command")
    ci = (ROOT / ".ci" / "run").read_text()
    assert "main-command" in ci and "test-command" in ci


@pytest.mark.parametrize("page", [README, *PAGES], ids=lambda p: p.name)
def test_links_resolve(page):
    """Every relative link names an existing file, and every #anchor a heading of the page it points to."""
    for target in LINK.findall(_text(page)):
        if re.match(r"[a-z]+://", target):
            continue
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        assert dest.exists(), (page.name, target)
        if anchor:
            assert anchor in _anchors(_text(dest)), (page.name, target, sorted(_anchors(_text(dest))))


def test_results_table_lists_every_results_folder():
    table = _block(_text(README), "results")
    listed = {Path(t).parent.name for t in LINK.findall(table)}
    folders = {p.name for p in (ROOT / "results").iterdir() if p.is_dir()}
    assert listed == folders


def test_worked_example_shows_the_shipped_problem():
    text = _text(README)
    shown = text.split("## Worked example", 1)[1].split("```toml\n", 1)[1].split("```", 1)[0]
    assert shown == (ROOT / "problems" / "two-over-pi-K15.toml").read_text()


NUMBER = re.compile(r"\d+\.\d+(?:e[+-]?\d+)?")


def _at_lowest(package: str) -> bool:
    """Whether ``package`` is installed at the version ``.ci/lowest-constraints.txt`` pins (the oldest run)."""
    from importlib.metadata import version

    from packaging.version import Version

    for line in (ROOT / ".ci" / "lowest-constraints.txt").read_text().splitlines():
        name, _, pin = line.split("#", 1)[0].strip().partition("==")
        if name == package:
            return Version(version(package)) == Version(pin)
    raise AssertionError(f"{package} is not pinned in .ci/lowest-constraints.txt")


def _agree(shown: str, printed: str, rel: float) -> bool:
    """The same line: words equal, numbers equal to ``rel`` (digit for digit when ``rel`` is 0)."""
    if rel == 0 or NUMBER.split(shown) != NUMBER.split(printed):
        return shown == printed
    pairs = zip(NUMBER.findall(shown), NUMBER.findall(printed), strict=True)
    # to ``rel``, plus one unit in the last digit shown: two values that close may round apart
    return all(abs(float(a) - float(b)) <= rel * abs(float(a)) + _unit(a) for a, b in pairs)


def _unit(number: str) -> float:
    """One unit in the last digit of a printed number."""
    mantissa, _, exponent = number.partition("e")
    return 10.0 ** (int(exponent or 0) - len(mantissa.partition(".")[2]))


def test_worked_example_prints_what_the_readme_shows():
    """The console lines of the README are the ones the main command prints now, digit for digit.

    The README shows what the newest allowed versions print. HiGHS at its lowest allowed version (1.10, the
    ``.ci/oldest`` run) ends the sequential LP on another vertex of the same optimum (v 2.5e-9 and p 9e-8
    apart, relative): there the words are compared as they are and the numbers to 1e-7.
    """
    from optstroke.app.solve import format_solution, solve_problem
    from optstroke.io.problem import load_problem

    data, _ = solve_problem(load_problem(ROOT / "problems" / "two-over-pi-K15.toml"), cross_check=False, workers=1)
    printed = format_solution(data, Path("runs/two-over-pi-K15")).splitlines()
    shown = _block(_text(README), "main-output").split("```")[1].strip("\n").splitlines()
    rel = 1e-7 if _at_lowest("highspy") else 0.0
    assert _agree(shown[0], printed[0], rel), ("README first line is stale; now:", printed[0])
    for line in shown[1:]:
        assert any(_agree(line, now, rel) for now in printed), ("README line not printed now:", line, printed)


# ---------------------------------------------------------------- commands and options


def test_commands_table_and_docs_list_every_subcommand():
    listed = _subcommands()
    table = set(re.findall(r"^\| `optimise-stroke (\w+)", _block(_text(README), "commands"), flags=re.M))
    documented = {name for name, _ in HEADING.findall(_text(DOCS / "commands.md"))}
    assert table == listed
    assert documented == listed


def test_help_and_docs_list_the_same_options():
    for name, rest in HEADING.findall(_text(DOCS / "commands.md")):
        documented = set(OPTION.findall(rest))
        shown = _usage_options(_help(name))
        assert documented <= shown, (name, "in docs/commands.md but not in --help", documented - shown)
        assert shown <= documented, (name, "in --help but not in docs/commands.md", shown - documented)


def test_solve_help_lists_every_objective_and_model():
    text = " ".join(_help("solve").split())
    objectives = re.search(r"Objectives \(optimise\.objective\): ([^.]*(\.[a-z_]+[^.]*)*)\.", text)
    assert objectives, text
    for word in OBJECTIVES:  # named as objectives, not merely mentioned (e.g. "a power limit")
        assert re.search(rf"\b{word} \(", objectives.group(1)), word
    assert "target_velocity" in objectives.group(1)
    assert "{" + ",".join(MODELS) + "}" in text


def test_reproduce_help_names_every_reproduction():
    from optstroke.cli import REPRODUCTION_NAMES
    from optstroke.reproductions.registry import REPRODUCTIONS

    assert REPRODUCTION_NAMES == tuple(REPRODUCTIONS)
    text = " ".join(_help("reproduce").split())
    for name in REPRODUCTIONS:
        assert re.search(rf"\b{re.escape(name)}\b", text), name


# ---------------------------------------------------------------- problem files

TABLES = {
    "": problem_module.TOP_KEYS,
    "swimmer": problem_module.SWIMMER_KEYS,
    "stroke": problem_module.STROKE_KEYS,
    "optimise": problem_module.OPTIMISE_KEYS,
    "sweep": problem_module.SWEEP_KEYS,
    "design": problem_module.DESIGN_KEYS,
}


def _documented_keys() -> dict[str, set[str]]:
    """Keys of the TOML blocks of docs/problem-files.md, alternatives given as comments included."""
    keys: dict[str, set[str]] = {name: set() for name in TABLES}
    for block in re.findall(r"```toml\n(.*?)```", _text(DOCS / "problem-files.md"), flags=re.S):
        tomllib.loads(block)  # each block is valid TOML as shown
        table = ""
        for line in block.splitlines():
            if m := re.match(r"^\[(\w+)\]", line):
                table = m.group(1)
                keys[""].add(table)
            elif m := re.match(r"^#?\s*(\w+)\s*=", line):
                keys[table].add(m.group(1))
    return keys


@pytest.mark.parametrize("table", sorted(TABLES))
def test_problem_file_keys_match_the_parser(table):
    documented = _documented_keys()[table]
    allowed = set(TABLES[table])
    name = table or "top level"
    assert documented <= allowed, (name, "documented but refused by the parser", documented - allowed)
    assert allowed <= documented, (name, "allowed by the parser but not documented", allowed - documented)


def test_problem_file_key_table_names_parser_keys():
    rows = re.findall(r"^\| `([\w.]+)`(?:, `([\w.]+)`)?", _text(DOCS / "problem-files.md"), flags=re.M)
    assert rows
    for row in rows:
        for key in filter(None, row):
            table, _, name = key.rpartition(".")
            assert name in TABLES[table], key


# ---------------------------------------------------------------- result.json of solve


def _field_table() -> dict[str, str]:
    section = _text(DOCS / "outputs.md").split("### result.json of `solve`", 1)[1].split("\n#", 1)[0]
    fields = {}
    for first, when in re.findall(r"^\| (`[^|]+`) \| ([^|]+) \|", section, flags=re.M):
        for name in re.findall(r"`(\w+)`", first):
            fields[name] = when.strip()
    return fields


def test_result_json_fields_are_documented_both_ways(tmp_path):
    """A cheap solve writes only documented fields, and every documented field is one the code writes."""
    from optstroke.app.solve import solve_problem
    from optstroke.io.problem import load_problem

    fields = _field_table()
    assert len(fields) >= 25
    path = tmp_path / "p.toml"
    path.write_text(
        "[swimmer]\nradii = [2.0, 2.0, 2.0]\narms = [1.0, 1.0]\neps = 0.1\ndelta = 0.1\n"
        '[optimise]\nobjective = "velocity"\nharmonics = 1\namplitude = 1.0\nrate = 1.2732395447351628\nstarts = 1\n'
    )
    data, _ = solve_problem(load_problem(path), workers=1)
    assert set(data) <= set(fields), set(data) - set(fields)
    for always in (name for name, when in fields.items() if when == "always"):
        assert always in data, always
    assert {"square_loop", "exact", "cross_checks", "normalisation", "asymptotic"} <= set(data)
    source = "".join(
        (ROOT / "optstroke" / name).read_text()
        for name in (
            "app/solve.py",
            "app/solve_output.py",
            "app/evaluation.py",
            "app/result_blocks.py",
            "cli/commands.py",
        )
    )
    for name in fields:
        assert f'"{name}"' in source, (name, "documented but never written")


# ---------------------------------------------------------------- Python API


def test_python_api_example_runs():
    text = _text(DOCS / "python-api.md")
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        for block in blocks:
            exec(compile(block, "docs/python-api.md", "exec"), {})
    finally:
        os.chdir(cwd)


def architecture_tree() -> set[str]:
    """The module paths (relative to optstroke/) that docs/architecture.md lists in its package tree."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    block = text.split("\noptstroke/\n", 1)[1].split("```", 1)[0]
    found, folders = set(), []
    for line in block.splitlines():
        if not line.strip():
            continue
        depth = (len(line) - len(line.lstrip(" "))) // 2 - 1
        name = line.split()[0]
        folders = folders[:depth]
        if name.endswith("/"):
            folders.append(name.rstrip("/"))
        elif name.endswith(".py"):
            found.add("/".join([*folders, name]))
    return found


#: package files the tree names although they are ``__init__``: those holding code, not only a docstring
CODE_INITS = {"__init__.py", "io/problem/__init__.py", "cli/__init__.py"}


def test_architecture_names_every_module_and_only_modules_that_exist():
    actual = set()
    for path in (ROOT / "optstroke").rglob("*.py"):
        rel = str(path.relative_to(ROOT / "optstroke"))
        if path.name != "__init__.py" or rel in CODE_INITS:
            actual.add(rel)
    listed = architecture_tree()
    assert not actual - listed, f"modules missing from docs/architecture.md: {sorted(actual - listed)}"
    assert not listed - actual, f"docs/architecture.md names modules that do not exist: {sorted(listed - actual)}"
