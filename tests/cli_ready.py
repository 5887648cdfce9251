"""``python -m optstroke.cli ARGS`` that touches a file once its work is under way (interrupt tests only).

Usage: ``python tests/cli_ready.py READY WHEN ARGS...``. The CLI runs unchanged; READY is created

- ``start``: after the first start of a multistart finishes (the observer the progress bar uses), so a
  signal sent then lands inside the solve, wherever it happens to be;
- ``row``: after the first least-power row of a frontier is solved;
- ``chunk``: after the first chunk of a sweep is done; the next chunk then waits for the signal (however late
  a loaded machine lets the test send it), so that it surely comes before the last one (the resumed run in
  the test is a plain, unslowed CLI run).

A test waits for READY instead of sleeping for a guessed time, then sends its signal.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path


def _ready(path: Path) -> None:
    if not path.exists():
        path.write_text("ready\n")


def _wait_for_the_signal() -> None:
    """Return once SIGINT or SIGTERM was requested (its handler raises in the sleep); 10 minutes at most."""
    from optstroke import interrupt

    for _ in range(300_000):
        if interrupt.requested():
            return
        time.sleep(0.002)


def main() -> int:
    ready, when, args = Path(sys.argv[1]), sys.argv[2], sys.argv[3:]
    from optstroke import cli

    if when == "start":
        from optstroke.optimise.core.multistart import observe_starts

        with observe_starts(lambda event: _ready(ready)):
            return cli.main(args)
    if when == "row":
        from optstroke.app import frontier

        solve_row = frontier.optimise_min_power

        def announcing(*a, **kw):
            res = solve_row(*a, **kw)
            _ready(ready)
            return res

        frontier.optimise_min_power = announcing
        return cli.main(args)
    if when == "chunk":
        from optstroke.app import sweep

        run_chunks = sweep.run_chunks

        def announcing_chunks(compute, todo, workers, on_done, helpers=None):
            def done(i: int) -> None:
                if ready.exists():
                    _wait_for_the_signal()
                on_done(i)
                _ready(ready)

            return run_chunks(compute, todo, workers, done, helpers)

        sweep.run_chunks = announcing_chunks
        return cli.main(args)
    raise SystemExit(f"unknown WHEN {when!r}")


if __name__ == "__main__":
    sys.exit(main())
