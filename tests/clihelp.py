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


def signal_when_ready(
    args: list[str], when: str, sig: int, tmp: Path, cwd: Path | None = None, timeout: float = 120
) -> tuple[int, str, float]:
    """Run the CLI, send ``sig`` once its work is under way (``when``: see ``cli_ready.py``), wait for it to end.

    Returns ``(exit status, stderr, seconds from the signal to the end)``.
    """
    import time

    ready = tmp / f"ready-{time.monotonic_ns()}"
    proc = subprocess.Popen(
        [sys.executable, str(Path(__file__).with_name("cli_ready.py")), str(ready), when, *args],
        cwd=cwd or ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + timeout
        while not ready.exists():
            if proc.poll() is not None:
                _, err = proc.communicate()
                raise AssertionError(f"the run ended (exit {proc.returncode}) before its work was under way: {err}")
            if time.monotonic() > deadline:
                raise AssertionError(f"no sign of work after {timeout} s")
            time.sleep(0.01)
        sent = time.monotonic()
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=timeout)
        return proc.returncode, err, time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


def run_here(*args: str) -> subprocess.CompletedProcess:
    """``optimise-stroke ARGS`` in this process through ``cli.main``, its output captured like :func:`run_cli`'s.

    The same code without an interpreter start (about 0.4 s each): for tables of bad inputs, beside a few
    :func:`run_cli` runs of the real entry point.
    """
    import contextlib
    import io

    from optstroke import cli

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main(list(args))
        except SystemExit as exc:  # argparse
            code = int(exc.code or 0)
    return subprocess.CompletedProcess(["optimise-stroke", *args], code, out.getvalue(), err.getvalue())
