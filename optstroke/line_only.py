"""What takes swimmers on a line only: one table, and the one refusal every command and loader gives a tree.

A tree swimmer (``swimmer.parents`` or ``swimmer.directions``) that meets any entry of :data:`LINE_ONLY` is
refused by :func:`refusal` before anything else is read, so the message names the real cause (the line-only
command, flag, table or key) first, whatever else the file holds. docs/tree-optimisation.md lists the table
(:func:`markdown_table`; a test keeps it in step).
"""

from __future__ import annotations

from dataclasses import dataclass

from optstroke.errors import ProblemError

#: The commands that take a tree swimmer.
TREE_COMMANDS = ("evaluate", "solve", "animate")


@dataclass(frozen=True)
class LineOnly:
    """One thing that takes swimmers on a line only.

    Attributes
    ----------
    key
        What the refusal names first: a command, a flag, a table or a key.
    kind
        ``"command"``, ``"flag"``, ``"table"`` or ``"key"``.
    fix
        What to do instead with a tree swimmer.
    """

    key: str
    kind: str
    fix: str

    def message(self) -> str:
        """The refusal's text after its key: that it is line-only, what a tree works with, the fix."""
        return (
            f"this {self.kind} takes swimmers on a line only, and this swimmer is a tree (swimmer.parents or"
            f" swimmer.directions); a tree works with {', '.join(TREE_COMMANDS)}: {self.fix}"
        )


_DROP_TREE = "drop parents and directions for a line swimmer"

#: Everything that takes swimmers on a line only, by the name the user wrote.
LINE_ONLY: dict[str, LineOnly] = {
    entry.key: entry
    for entry in (
        LineOnly("frontier", "command", f"solve one objective = 'power' with target_twist per point, or {_DROP_TREE}"),
        LineOnly("sweep", "command", f"solve the tree with solve, or {_DROP_TREE}"),
        LineOnly("--certify", "flag", f"drop --certify, or {_DROP_TREE}"),
        LineOnly("[sweep]", "table", f"drop [sweep], or {_DROP_TREE}"),
        LineOnly("[design]", "table", f"drop [design], or {_DROP_TREE}"),
        LineOnly("optimise.certify", "key", f"drop optimise.certify, or {_DROP_TREE}"),
        LineOnly("optimise.certify_gap", "key", f"drop optimise.certify_gap, or {_DROP_TREE}"),
        LineOnly("optimise.certify_seconds", "key", f"drop optimise.certify_seconds, or {_DROP_TREE}"),
        LineOnly("optimise.certify_nodes", "key", f"drop optimise.certify_nodes, or {_DROP_TREE}"),
        LineOnly(
            "optimise.phase_only",
            "key",
            f"tree objectives optimise Fourier strokes: drop optimise.phase_only, or {_DROP_TREE}",
        ),
    )
}


def refusal(name: str) -> ProblemError:
    """The one-line refusal of the line-only ``name`` (a key of :data:`LINE_ONLY`) on a tree swimmer."""
    entry = LINE_ONLY[name]
    return ProblemError(entry.key.strip("[]"), entry.message())  # a table by its name, as every refusal names it


def generic_refusal() -> ProblemError:
    """The refusal of a tree swimmer by code written for the line that no entry of :data:`LINE_ONLY` names
    (the last guard, :attr:`optstroke.io.problem.Problem.swimmer`)."""
    return ProblemError(
        "swimmer.parents",
        f"this takes swimmers on a line only, and this swimmer is a tree; a tree works with {', '.join(TREE_COMMANDS)}:"
        f" {_DROP_TREE}",
    )


def refuse_on_tree(names: list[str] | tuple[str, ...]) -> None:
    """Raise :func:`refusal` for the first of ``names`` (what a tree problem uses) that is line-only."""
    for name in names:
        if name in LINE_ONLY:
            raise refusal(name)


def markdown_table() -> str:
    """The table of docs/tree-optimisation.md, "Line only": what takes swimmers on a line only, and the fix."""
    rows = ["| line only | kind | with a tree swimmer |", "|---|---|---|"]
    rows += [f"| `{e.key}` | {e.kind} | {e.fix} |" for e in LINE_ONLY.values()]
    return "\n".join(rows)
