import os
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

ROOT = Path(__file__).resolve().parent.parent
MYPY = [sys.executable, "-m", "mypy", "optstroke"]
_background: dict[str, subprocess.Popen] = {}


def pytest_collection_finish(session):
    """Start mypy (about 15 s on a fresh clone) beside the rest of the suite when its test was collected."""
    if os.environ.get("PYTEST_XDIST_WORKER"):
        return  # with xdist both cores run tests: the test runs mypy itself
    if any(item.name == "test_mypy_is_clean" for item in session.items):
        _background["mypy"] = subprocess.Popen(
            MYPY, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
        )


def pytest_collection_modifyitems(session, config, items):
    """Under xdist, mypy (about 15 s, run inside its test there) goes first, not last on one worker."""
    if os.environ.get("PYTEST_XDIST_WORKER"):
        items.sort(key=lambda item: item.name != "test_mypy_is_clean")  # stable: the rest keep their order


def pytest_sessionfinish(session):
    proc = _background.pop("mypy", None)
    if proc is not None and proc.poll() is None:
        proc.kill()
        proc.wait()


@pytest.fixture
def mypy_run():
    """``(returncode, output)`` of ``mypy optstroke``: the run started at collection, or one run now."""
    proc = _background.pop("mypy", None)
    if proc is None:
        done = subprocess.run(MYPY, cwd=ROOT, capture_output=True, text=True)
        return done.returncode, done.stdout + done.stderr
    output, _ = proc.communicate()
    return proc.returncode, output
