"""What the main command spends besides the solve (issue 17, item 1): forked children, figures kept in step."""

from __future__ import annotations

import functools
import os
import time


def _square(x):
    return x * x


def _fail(message):
    raise ValueError(message)


def _forked_calls() -> None:
    import os

    import pytest

    from optstroke.app.parallel.forked import Forked

    job = Forked(_square, 7)
    assert job.pid is not None and job.pid != os.getpid()  # a child, since this process may fork
    assert job.result() == 49
    with pytest.raises(ValueError, match="from the child"):
        Forked(_fail, "from the child").result()
    job = Forked(_square, 3)
    job.cancel()  # stopped and reaped: nothing left running
    assert job.pid is None


def test_forked_call_returns_its_value_and_raises_its_exception_here():
    from forkhelp import single_threaded

    single_threaded(_forked_calls)


def test_without_a_safe_fork_the_call_runs_here(monkeypatch):
    from optstroke.app.parallel import forked

    monkeypatch.setattr(forked, "fork_is_safe", lambda: False)
    job = forked.Forked(_square, 5)
    assert job.pid is None and job.result() == 25
    assert forked.Prepared(_ready).submit(_square, 4).result() == 16


def test_figures_drawn_beside_the_check_are_redrawn_when_the_caption_changed(tmp_path):
    """write_solution never writes figures whose caption (status, value) no longer matches result.json."""
    from optstroke.app.solve import DrawnFigures, solve_problem, write_solution
    from optstroke.io.problem import problem_from_dict

    problem = problem_from_dict(
        {
            "swimmer": {"radii": [1.0, 1.0, 1.0], "arms": [1.0, 1.0]},
            "optimise": {"objective": "velocity", "harmonics": 2, "amplitude": 1.0, "rate": 2.0, "starts": 2},
        }
    )
    data, result = solve_problem(problem, cross_check=False)
    stale = DrawnFigures(["a stale caption"], {"arms.png": b"stale", "loop.png": b"stale", "positions.png": b"stale"})
    write_solution(problem, data, result, tmp_path / "out", force=False, drawn=stale)
    for name in ("arms.png", "loop.png", "positions.png"):
        assert (tmp_path / "out" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _niceness() -> int:
    return os.nice(0)


def _touch(path: str) -> None:
    open(path, "w").close()


def _ready() -> None:
    import json  # noqa: F401 - a stand-in for the imports a child prepares


def _prepared_calls() -> None:
    import pytest

    from optstroke.app.parallel.forked import Prepared

    child = Prepared(_ready)
    assert child.pid is not None  # a child, since this process may fork
    assert child.submit(_square, 9).result() == 81
    with pytest.raises(ValueError, match="later"):
        Prepared(_ready).submit(_fail, "later").result()
    unused = Prepared(_ready)
    unused.cancel()  # never sent anything: stopped and reaped
    assert unused.pid is None
    # the child prepares at a lower priority than its parent, which solves meanwhile, and runs the call it is sent
    # at the parent's again (the parent waits for it), where the parent may lower a niceness
    import resource
    import tempfile

    from optstroke.app.parallel.forked import PREPARED_NICENESS

    here = os.nice(0)
    with tempfile.TemporaryDirectory() as folder:
        marker = os.path.join(folder, "prepared")
        child = Prepared(functools.partial(_touch, marker))
        for _ in range(300_000):  # until it has prepared (after lowering its priority); 10 minutes at most
            if os.path.exists(marker):
                break
            time.sleep(0.002)
        assert os.getpriority(os.PRIO_PROCESS, child.pid) == min(19, here + PREPARED_NICENESS)
        lowest = 20 - resource.getrlimit(resource.RLIMIT_NICE)[0]  # the lowest niceness allowed without privilege
        may = os.geteuid() == 0 or lowest <= here
        assert child.submit(_niceness).result() == (here if may else min(19, here + PREPARED_NICENESS))


def test_prepared_child_runs_the_call_sent_later_and_raises_its_exception():
    from forkhelp import single_threaded

    single_threaded(_prepared_calls)
