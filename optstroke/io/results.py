"""Reading a result.json back: the swimmer and stroke that ``solve`` stored (docs/commands.md, "evaluate").

Used by ``evaluate RESULT.json``, ``[stroke] from = "..."`` and ``animate``; every defect of the
file becomes one :class:`~optstroke.errors.ProblemError` naming the file and the fix.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from optstroke.errors import ProblemError


def read_result(path: Path, key: str = "") -> dict[str, Any]:
    """The dictionary of a result.json written by ``solve``, with its ``swimmer`` and ``stroke`` blocks checked.

    Parameters
    ----------
    path
        The result.json.
    key
        The problem key that named the file (e.g. ``"stroke.from"``), for error messages.

    Raises
    ------
    ProblemError
        For a missing or unreadable file, text that is not JSON, a JSON file that optstroke
        did not write, a sweep result, or a result that holds no stroke.
    """
    fix = "give the result.json written by optimise-stroke solve"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ProblemError(key, f"{path}: no such file; {fix}") from None
    except IsADirectoryError:
        raise ProblemError(key, f"{path}: is a folder; {fix} (e.g. {path / 'result.json'})") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc).splitlines()[0]
        raise ProblemError(key, f"{path}: not a readable JSON result ({reason}); {fix}") from None
    if not isinstance(data, dict) or "version" not in data:
        raise ProblemError(key, f"{path}: is not a result written by optstroke (no 'version' key); {fix}")
    if "maxima" in data and "stroke" not in data:
        raise ProblemError(key, f"{path}: is a sweep result, which holds no stroke; {fix}")
    if "stroke" not in data or "swimmer" not in data:
        raise ProblemError(key, f"{path}: has no 'stroke' and 'swimmer' blocks; {fix}")
    if data["stroke"] is None:
        status = data.get("status", "unknown")
        raise ProblemError(key, f"{path}: holds no stroke (status {status!r}: no feasible stroke was found); {fix}")
    stroke, swimmer = data["stroke"], data["swimmer"]
    if not isinstance(swimmer, dict) or not isinstance(stroke, dict) or not {"cos", "sin"} <= set(stroke):
        raise ProblemError(key, f"{path}: broken 'swimmer' or 'stroke' block (a stroke needs cos and sin); {fix}")
    return data
