"""Every third-party package the code imports is declared in pyproject.toml (issue 16.13); the oldest-versions
run (``.ci/oldest``) pins exactly the declared lower bounds (issue 24)."""

from __future__ import annotations

import ast
import re
import sys
import tomllib
from importlib.metadata import packages_distributions

from clihelp import ROOT

OPTIONAL = {"dask", "distributed"}  # the [dask] extra, imported only with --dask


def declared() -> set[str]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    names = set()
    for spec in project["dependencies"]:
        names.add(re.split(r"[\[<>=!~; ]", spec, maxsplit=1)[0].lower().replace("_", "-"))
    return names


def imported_top_levels() -> dict[str, str]:
    """Top-level module -> first file importing it, for every non-stdlib, non-optstroke import."""
    found: dict[str, str] = {}
    for path in sorted((ROOT / "optstroke").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            for name in names:
                top = name.split(".")[0]
                if top != "optstroke" and top not in sys.stdlib_module_names and top != "__future__":
                    found.setdefault(top, str(path.relative_to(ROOT)))
    return found


def test_every_imported_package_is_a_declared_dependency():
    dists = packages_distributions()
    need = declared()
    missing = []
    for top, where in imported_top_levels().items():
        if top in OPTIONAL:
            continue
        owners = {d.lower().replace("_", "-") for d in dists.get(top, [top])}
        if not owners & need:
            missing.append(f"{top} (imported in {where})")
    assert not missing, f"imported but not in [project] dependencies: {missing}"


def lower_bounds() -> dict[str, str]:
    """Package -> its ``>=`` bound, over [project] dependencies and the extras .ci/oldest installs (one bound per
    package): all but [wall-check], whose pystokes builds from source and is checked by .ci/pystokes instead."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    specs = list(project["dependencies"])
    for name, extra in project["optional-dependencies"].items():
        if name != "wall-check":
            specs += extra
    bounds: dict[str, str] = {}
    for spec in specs:
        name, rest = re.fullmatch(r"([A-Za-z0-9_.-]+)(?:\[[^\]]*\])?\s*(.*)", spec).groups()
        name = name.lower().replace("_", "-")
        low = [s.strip()[2:].strip() for s in rest.split(",") if s.strip().startswith(">=")]
        assert len(low) == 1, f"{spec!r}: every dependency needs one lower bound (>=) for the oldest run"
        assert bounds.setdefault(name, low[0]) == low[0], f"{name} has two lower bounds: {bounds[name]}, {low[0]}"
    return bounds


def test_lowest_constraints_pin_exactly_the_declared_lower_bounds():
    pins: dict[str, str] = {}
    for line in (ROOT / ".ci" / "lowest-constraints.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, version = line.split("==")
            pins[name.strip().lower().replace("_", "-")] = version.strip()
    assert pins == lower_bounds()
