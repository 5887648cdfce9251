"""Run the CLI in a subprocess, as a user would."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def run_cli(*args: str, cwd: Path | None = None, timeout: float = 600) -> subprocess.CompletedProcess:
    """``optimise-stroke ARGS`` through ``python -m optstroke.cli``."""
    return subprocess.run(
        [sys.executable, "-m", "optstroke.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd or ROOT,
        timeout=timeout,
    )


def assert_refused(proc: subprocess.CompletedProcess, *fragments: str) -> None:
    """Exit 2, one line on stderr mentioning every fragment, nothing on stdout, no traceback."""
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stdout == ""
    for frag in fragments:
        assert frag in lines[0], (frag, lines[0])
