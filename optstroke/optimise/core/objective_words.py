"""The objective registry in words: the one-line refusals of the keys of each swimmer, the command line's help and
the tables of the docs (tests keep them in step)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from optstroke.errors import ProblemError
from optstroke.optimise.core.objectives import KEYS, REGISTRY, Objective, misplaced


def check_keys(objective: Objective, given: Mapping[str, Any], twist: bool) -> None:
    """Refuse a swimmer the objective does not apply to, a key it needs that is missing, and a key it does not take.

    ``given``: the keys given, with their values (None for a key not given).
    """
    if not objective.applies(twist):
        raise ProblemError("optimise.objective", not_applicable(objective, twist))
    needed = objective.keys(twist)
    for key in KEYS:
        if given.get(key) is not None and key not in needed:
            if twist and key == "target_velocity" and objective.target_key(True):
                target = objective.target_key(True)
                raise ProblemError(
                    "optimise.target_velocity", f"a tree swimmer's target is optimise.{target}; use it instead"
                )
            raise ProblemError(f"optimise.{key}", misplaced(key, twist))
    for key in needed:
        if given.get(key) is None:
            where = " of a tree swimmer" if twist else ""
            raise ProblemError(f"optimise.{key}", f"objective = {objective.name!r}{where} needs {KEYS[key]}; add it")


def not_applicable(objective: Objective, twist: bool) -> str:
    """Why an objective does not apply to this kind of swimmer, and which objectives do."""
    if twist:
        offers = [
            f"{o.name!r}" + (f" (with {', '.join(o.tree_keys)})" if o.tree_keys else "")
            for o in REGISTRY.values()
            if o.on_tree
        ]
        return f"{objective.name!r} does not apply to a tree swimmer; use one of {', '.join(offers)}"
    lines = ", ".join(repr(o.name) for o in REGISTRY.values() if o.on_line)
    return f"{objective.name!r} needs a tree swimmer (swimmer.parents and swimmer.directions); for the line use {lines}"


def help_text() -> str:
    """The objectives in the command line's help: ``velocity (maximise v), ...; tree swimmers also ...``."""
    line = [f"{o.name} ({o.summary})" for o in REGISTRY.values() if o.on_line]
    tree = [f"{o.name} ({o.summary})" for o in REGISTRY.values() if o.on_tree and not o.on_line]
    text = ", ".join(line)
    if tree:
        text += "; tree swimmers also " + (", ".join(tree[:-1]) + " and " if len(tree) > 1 else "") + tree[-1]
    return text


def tree_table() -> str:
    """The table of docs/tree-optimisation.md, "Objectives": the objectives of a tree, the key each needs, its value."""
    rows = ["| objective | key | value reported |", "|---|---|---|"]
    for o in REGISTRY.values():
        if o.on_tree:
            keys = ", ".join(f"`{k}`: {KEYS[k]}" for k in o.tree_keys) or "none"
            rows.append(f"| `{o.name}` | {keys} | `{o.tree_symbol}`: {o.tree_meaning.split(': ', 1)[-1]} |")
    return "\n".join(rows)


def markdown_table() -> str:
    """The table of docs/problem-files.md, "Objectives": every registered objective with its data."""
    rows = [
        "| objective | sense | swimmers | keys (line; tree) | value | degree in the amplitude |",
        "|---|---|---|---|---|---|",
    ]
    for o in REGISTRY.values():
        swimmers = " and ".join(k for k, on in (("line", o.on_line), ("tree", o.on_tree)) if on)
        keys = "; ".join(
            ", ".join(f"`{k}`" for k in o.keys(t)) or "none" for t, on in ((False, o.on_line), (True, o.on_tree)) if on
        )
        symbols = [s for s in (o.symbol if o.on_line else "", o.tree_symbol if o.on_tree else "") if s]
        value = "; ".join(f"`{s}`" for s in dict.fromkeys(symbols))
        sense = "maximise" if o.sense > 0 else "minimise"
        rows.append(f"| {o.name} | {sense} | {swimmers} | {keys} | {value} | {o.degree} |")
    return "\n".join(rows)
