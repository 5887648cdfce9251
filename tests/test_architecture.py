"""The package's layering holds, read from the code's own imports.

Layers, lowest first: base (errors, interrupt, line_only, version) < physics < optimise < io < app < reproductions
< cli.
A module may import its own layer or any lower one; there are no import cycles between
modules, and no private (``_name``) is imported from another module. Every module opens
with a short docstring.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest
from clihelp import ROOT

PACKAGE = ROOT / "optstroke"
LAYERS = {"base": 0, "physics": 1, "optimise": 2, "io": 3, "app": 4, "reproductions": 5, "cli": 6}
BASE_MODULES = {
    "optstroke.blas_threads",
    "optstroke.errors",
    "optstroke.interrupt",
    "optstroke.line_only",
    "optstroke.version",
}


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def layer_of(module: str) -> int:
    """Layer of a module of the package (the package's own ``__init__`` re-exports from above: top)."""
    if module in BASE_MODULES:
        return LAYERS["base"]
    if module == "optstroke":
        return LAYERS["cli"]
    second = module.split(".")[1]
    if second == "cli":
        return LAYERS["cli"]
    if second not in LAYERS:
        raise AssertionError(f"{module} is in no layer; add it to a subpackage or to BASE_MODULES")
    return LAYERS[second]


def imports_of(path: Path) -> list[tuple[str, list[str], int]]:
    """(imported optstroke module, names imported from it, line) for every import in the file."""
    tree = ast.parse(path.read_text(), filename=str(path))
    found: list[tuple[str, list[str], int]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(a.name, [], node.lineno) for a in node.names if a.name.startswith("optstroke")]
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("optstroke"):
            found.append((node.module, [a.name for a in node.names], node.lineno))
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "import_module" and node.args:
            arg = node.args[0]
            if isinstance(arg, ast.Constant) and str(arg.value).startswith("optstroke"):
                found.append((str(arg.value), [], node.lineno))
    return found


def resolve(module: str, name: str, known: set[str]) -> str:
    """``from package import name``: the submodule if ``name`` is one, else the package."""
    return f"{module}.{name}" if f"{module}.{name}" in known else module


def import_graph(package: Path = PACKAGE) -> tuple[dict[str, set[str]], list[str]]:
    """Edges between the package's modules, and every layering or privacy violation found."""
    files = sorted(package.rglob("*.py"))
    known = {module_name(f, package.parent) for f in files}
    edges: dict[str, set[str]] = {m: set() for m in known}
    problems: list[str] = []
    for f in files:
        me = module_name(f, package.parent)
        lazy_reexport = f.name == "__init__.py"
        for target, names, line in imports_of(f):
            targets = [resolve(target, n, known) for n in names] or [target]
            for t in targets:
                if t not in known:
                    problems.append(f"{me}:{line} imports unknown module {t}")
                    continue
                if t == me:
                    continue
                edges[me].add(t)
                if not lazy_reexport and layer_of(t) > layer_of(me):
                    problems.append(f"{me}:{line} imports {t} from a higher layer")
            private = [n for n in names if n.startswith("_") and not n.startswith("__")]
            if private:
                problems.append(f"{me}:{line} imports private names {private} from {target}")
    return edges, problems


def find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """One import cycle between modules, as a list that starts and ends with the same module."""
    graph = edges
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for t in sorted(graph.get(m, ())):
            if state.get(t) == 1:
                return [*stack[stack.index(t) :], t]
            if t not in state and (c := visit(t)):
                return c
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state and (c := visit(m)):
            return c
    return None


def test_layers_point_downwards_and_no_private_names_cross():
    _, problems = import_graph()
    assert problems == []


def test_no_import_cycles():
    edges, _ = import_graph()
    assert find_cycle(edges) is None


def test_every_module_opens_with_a_short_docstring():
    for f in sorted(PACKAGE.rglob("*.py")):
        doc = ast.get_docstring(ast.parse(f.read_text()))
        assert doc, f"{f} has no module docstring"
        first = doc.split("\n\n")[0]
        assert 1 <= len(first.splitlines()) <= 4, f"{f}: the opening paragraph should be 1-4 lines"


def test_the_checker_catches_a_cycle_and_an_upward_import(tmp_path):
    """The two rules above can fail: a fake package with both defects is caught."""
    pkg = tmp_path / "optstroke"
    for sub in ("physics", "optimise"):
        (pkg / sub).mkdir(parents=True)
        (pkg / sub / "__init__.py").write_text('"""Sub."""\n')
    (pkg / "__init__.py").write_text('"""Top."""\n')
    (pkg / "physics" / "a.py").write_text('"""A."""\nfrom optstroke.optimise.b import f\n')
    (pkg / "optimise" / "b.py").write_text(
        '"""B."""\nfrom optstroke.physics.a import g\nfrom optstroke.physics.a import _h\n'
    )
    edges, problems = import_graph(pkg)
    assert any("higher layer" in p for p in problems)
    assert any("private" in p for p in problems)
    assert find_cycle(edges) is not None


def readme_python_api_names() -> list[tuple[str, str]]:
    """(module, name) for every ``from optstroke... import ...`` line of docs/python-api.md."""
    section = (ROOT / "docs" / "python-api.md").read_text()
    pairs = []
    for module, names in re.findall(r"^from (optstroke[\w.]*) import ([^\n#]+)", section, flags=re.M):
        pairs += [(module, n.strip()) for n in names.strip("() ").split(",") if n.strip()]
    return pairs


def test_readme_api_section_lists_imports():
    assert len(readme_python_api_names()) >= 8


@pytest.mark.parametrize("module,name", readme_python_api_names())
def test_readme_public_names_import(module, name):
    import importlib

    assert hasattr(importlib.import_module(module), name)


def test_top_level_reexports_resolve():
    import optstroke

    for name in optstroke.__all__:
        assert getattr(optstroke, name) is not None


def test_no_folder_holds_more_than_15_modules():
    """Rooms by job: a folder of more than about 15 modules wants sub-rooms (``__init__.py`` not counted)."""
    crowded = {}
    for folder in [PACKAGE, *[p for p in PACKAGE.rglob("*") if p.is_dir() and p.name != "__pycache__"]]:
        modules = [p for p in folder.glob("*.py") if p.name != "__init__.py"]
        if len(modules) > 15:
            crowded[str(folder.relative_to(ROOT))] = len(modules)
    assert not crowded, crowded
