"""Forked workers end with their parent, even one killed with SIGKILL (issue 16.12)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from clihelp import ROOT

PARENT = textwrap.dedent(
    """
    import os, sys, time
    folder, mode = sys.argv[1], sys.argv[2]

    def busy(*_):
        open(os.path.join(folder, f"pid-{os.getpid()}"), "w").close()
        time.sleep(120)

    if mode == "multistart":
        from optstroke.optimise.core import multistart
        with multistart.start_pool(busy, 2, 2) as pool:
            assert pool is not None, "no pool"
            pool.map_async(multistart._worker_solve, [0, 1])
            time.sleep(120)
    else:
        from optstroke.app.parallel.local_workers import run_chunks
        run_chunks(busy, [0, 1, 2], 2, lambda i: None, helpers=1)
    """
)


def _dead(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return True
    return "State:\tZ" in state  # a zombie has ended; only its entry waits to be reaped


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("mode, workers", [("multistart", 2), ("sweep", 1)])
def test_workers_die_when_the_parent_is_killed(tmp_path, mode, workers):
    script = tmp_path / "parent.py"
    script.write_text(PARENT)
    parent = subprocess.Popen([sys.executable, str(script), str(tmp_path), mode], cwd=ROOT)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            pids = [int(p.name[4:]) for p in tmp_path.glob("pid-*")]
            children = [p for p in pids if p != parent.pid]
            if len(children) >= workers:
                break
            assert parent.poll() is None, "the parent ended early"
            time.sleep(0.1)
        assert len(children) >= workers, pids
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait(10)
        deadline = time.monotonic() + 30  # a wait, not a timing: the kernel ends them at once (PDEATHSIG)
        while time.monotonic() < deadline and not all(_dead(p) for p in children):
            time.sleep(0.05)
        alive = [p for p in children if not _dead(p)]
        for p in alive:  # clean up before failing
            os.kill(p, signal.SIGKILL)
        assert not alive, f"workers {alive} outlived their parent"
    finally:
        if parent.poll() is None:
            parent.kill()
