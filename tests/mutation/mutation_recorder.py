"""A pytest plugin of the mutation run: each test's outcome and time, one JSON line each, to a file.

Loaded by ``tests/mutation/mutate.py`` as ``-p mutation_recorder``; the file is named by ``OPTSTROKE_MUTATION_RECORD``.
Without that variable it records nothing.
"""

from __future__ import annotations

import json
import os
from typing import Any

RECORD_ENV = "OPTSTROKE_MUTATION_RECORD"


def _write(entry: dict[str, Any]) -> None:
    path = os.environ.get(RECORD_ENV)
    if path:
        with open(path, "a", encoding="utf-8") as handle:
            handle.write(json.dumps(entry) + "\n")


def pytest_runtest_logreport(report: Any) -> None:
    """One line per phase (setup, call, teardown) of each test."""
    _write({"nodeid": report.nodeid, "when": report.when, "outcome": report.outcome, "seconds": report.duration})


def pytest_collectreport(report: Any) -> None:
    """A line for each file or node that fails to collect (a mutant that breaks an import)."""
    if report.failed:
        _write({"nodeid": report.nodeid, "when": "collect", "outcome": "failed", "seconds": 0.0})
