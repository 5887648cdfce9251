"""The code base is ruff-clean (style is part of the test suite)."""

import subprocess
import sys

from clihelp import ROOT


def test_ruff_is_clean():
    proc = subprocess.run([sys.executable, "-m", "ruff", "check", "."], cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_mypy_is_clean(mypy_run):
    """mypy over the package (started when the suite was collected, so that it runs beside the other tests)."""
    returncode, output = mypy_run
    assert returncode == 0, output
