"""Shipped problems: listing and small factory functions shared by tests, examples and the CLI."""

from __future__ import annotations

from pathlib import Path

from optstroke.errors import ProblemError
from optstroke.problem import load_problem


def list_problems(folder: Path) -> list[tuple[str, str]]:
    """``(path, title)`` of every problem file in ``folder``."""
    if not folder.is_dir():
        raise ProblemError("--folder", f"{folder}: no such folder; run from the project root or pass --folder")
    out = []
    for path in sorted(folder.glob("*.toml")):
        try:
            title = load_problem(path).title
        except ProblemError as exc:
            title = f"(invalid: {exc})"
        out.append((str(path), title))
    return out
