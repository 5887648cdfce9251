"""Every third-party package the code imports is declared in pyproject.toml (issue 16.13)."""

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
