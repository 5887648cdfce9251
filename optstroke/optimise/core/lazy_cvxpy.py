"""cvxpy, imported on first use: its import (about 1 s) stays out of ``evaluate``, ``--help`` and every solve
that runs no cross-check.
"""

from __future__ import annotations

import importlib
from typing import Any


def cvxpy() -> Any:
    """The ``cvxpy`` module, imported the ordinary way when first asked for."""
    return importlib.import_module("cvxpy")
