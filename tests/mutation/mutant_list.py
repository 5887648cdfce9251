"""The mutant list of the mutation run: its entries, and the checks that keep it in step with the code.

Each ``[[mutant]]`` of ``mutants.toml`` is checked for its keys; :func:`list_problems` refuses a snippet that does
not occur exactly once in its file and a test node that does not exist (``tests/test_mutation_list.py`` runs it in
the default suite; ``mutate.py`` runs it before any work).
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MUTANTS = Path("tests/mutation/mutants.toml")  # relative to the project root
REQUIRED = ("id", "file", "original", "replacement", "tests", "description")
OPTIONAL = ("equivalent", "source")
ID_FORMAT = re.compile(r"^[a-z0-9][a-z0-9-]*$")


class ListError(Exception):
    """The mutant list is refused: every problem found, one per line."""


@dataclass(frozen=True)
class Mutant:
    """One small change to one file, and the tests that should fail on it."""

    id: str
    file: str
    original: str
    replacement: str
    tests: tuple[str, ...]
    description: str
    equivalent: str = ""
    source: str = ""


def load_mutants(path: Path = ROOT / MUTANTS) -> list[Mutant]:
    """The ``[[mutant]]`` tables of ``path``, each checked for its fields (:class:`ListError` lists them all)."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ListError(f"{path}: {exc}") from None
    problems, mutants, seen = [], [], set()
    for n, entry in enumerate(data.get("mutant", []), 1):
        name = entry.get("id", f"mutant #{n}")
        missing = [k for k in REQUIRED if k not in entry]
        unknown = sorted(set(entry) - set(REQUIRED) - set(OPTIONAL))
        if missing or unknown:
            wrong = [f"{what} {', '.join(keys)}" for what, keys in (("missing", missing), ("unknown", unknown)) if keys]
            problems.append(f"{name}: {'; '.join(wrong)} (the keys are {', '.join(REQUIRED + OPTIONAL)})")
            continue
        texts = {k: entry[k] for k in REQUIRED + OPTIONAL if k != "tests" and k in entry}
        tests = entry["tests"]
        if not all(isinstance(v, str) for v in texts.values()) or not isinstance(tests, list) or not tests:
            problems.append(f"{name}: every key is a string but tests, a non-empty list of test nodes")
            continue
        if not ID_FORMAT.match(name) or name in seen:
            problems.append(f"{name}: ids are unique, lower case, digits and '-'")
        if "\n" in entry["description"] or entry["original"] == entry["replacement"]:
            problems.append(f"{name}: the description is one line and the replacement differs from the original")
        seen.add(name)
        mutants.append(Mutant(**{**texts, "tests": tuple(tests)}))
    if "mutant" not in data or set(data) != {"mutant"}:
        problems.append(f"{path}: holds only [[mutant]] tables")
    if problems:
        raise ListError("\n".join(problems))
    return mutants


def node_problem(node: str, root: Path) -> str | None:
    """Why the test node ``file[::Class]::name[params]`` (or a file) does not exist under ``root``; None if it does."""
    file, *names = node.split("::")
    if not file.startswith("tests/") or not (root / file).is_file():
        return f"no test file {file}"
    text = (root / file).read_text(encoding="utf-8")
    for name in names:
        bare = name.split("[")[0]
        if not re.search(rf"^\s*(?:async\s+def|def|class)\s+{re.escape(bare)}\b", text, flags=re.M):
            return f"no test {bare!r} in {file}"
    return None


def list_problems(mutants: list[Mutant], root: Path = ROOT) -> list[str]:
    """Every mutant whose snippet does not occur exactly once in its file, or whose test node is missing."""
    problems = []
    for m in mutants:
        path = root / m.file
        if not path.is_file():
            problems.append(f"{m.id}: no file {m.file}")
            continue
        count = path.read_text(encoding="utf-8").count(m.original)
        if count != 1:
            where = "does not occur" if count == 0 else f"occurs {count} times"
            problems.append(f"{m.id}: its snippet {where} in {m.file}; update it to the code as it is now")
        problems += [f"{m.id}: {why}" for t in m.tests if (why := node_problem(t, root))]
    return problems


def snippet_line(text: str, snippet: str) -> int:
    """Line of ``text`` where ``snippet`` starts (1-based)."""
    return text[: text.index(snippet)].count("\n") + 1
