"""Checked values of problem files: numbers, integers, booleans, per-arm lists, coefficient matrices,
sub-tables and unknown keys, each refused with a ProblemError that names the key and the fix.
"""

from __future__ import annotations

import difflib
from typing import Any

import numpy as np

from optstroke.errors import ProblemError
from optstroke.optimise.core.settings import check_boolean, check_integer, check_number
from optstroke.physics.stroke import MAX_HARMONICS


def unknown_keys(table: dict[str, Any], allowed: tuple[str, ...], prefix: str) -> None:
    """Refuse a key of ``table`` not in ``allowed``, suggesting the closest allowed one."""
    for key in table:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), allowed, n=1, cutoff=0.6)
            hint = f"did you mean '{close[0]}'?" if close else f"allowed keys: {', '.join(allowed)}"
            name = f"{prefix}.{key}" if prefix else str(key)
            raise ProblemError(name, f"unknown key; {hint}")


def subtable(raw: dict[str, Any], key: str, required: bool = False) -> dict[str, Any] | None:
    """The table ``raw[key]`` (None when absent and not ``required``); anything else is refused."""
    value = raw.get(key)
    if value is None:
        if required:
            raise ProblemError(key, f"missing table; add a [{key}] section")
        return None
    if not isinstance(value, dict):
        raise ProblemError(key, f"must be a table [{key}], got {type(value).__name__}")
    return value


number, integer, boolean = check_number, check_integer, check_boolean


def per_arm(key: str, value: Any, n_arms: int, *, positive: bool = True) -> tuple[float, ...]:
    """A number, or a list of one number per arm."""
    if isinstance(value, list):
        if len(value) != n_arms:
            raise ProblemError(key, f"needs one value per arm ({n_arms}), got {len(value)}")
        return tuple(number(f"{key}[{i}]", v, positive=positive) for i, v in enumerate(value))
    return (number(key, value, positive=positive),) * n_arms


def coefficient_matrix(key: str, value: Any, rows: int) -> np.ndarray:
    """An (arms x K) matrix of Fourier coefficients: ``rows`` equal-length lists of numbers."""
    if not isinstance(value, list) or not value:
        raise ProblemError(key, f"must be a list of {rows} rows (one per arm), each a list of K numbers")
    if len(value) != rows:
        raise ProblemError(key, f"needs {rows} rows (one per arm), got {len(value)}")
    width = None
    out = []
    for i, row in enumerate(value):
        if not isinstance(row, list) or not row:
            raise ProblemError(f"{key}[{i}]", "must be a non-empty list of numbers (one per harmonic)")
        if width is None:
            width = len(row)
        elif len(row) != width:
            raise ProblemError(f"{key}[{i}]", f"has {len(row)} harmonics but row 0 has {width}; rows must be equal")
        out.append([number(f"{key}[{i}][{j}]", x) for j, x in enumerate(row)])
    assert width is not None
    if width > MAX_HARMONICS:
        raise ProblemError(key, f"at most {MAX_HARMONICS} harmonics are supported, got {width}")
    return np.array(out, dtype=float)


__all__ = [
    "boolean",
    "coefficient_matrix",
    "integer",
    "number",
    "per_arm",
    "subtable",
    "unknown_keys",
]
