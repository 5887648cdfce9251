"""``python -m optstroke.cli ARGS`` that touches a file once its work is under way (interrupt tests only).

Usage: ``python tests/cli_ready.py READY WHEN ARGS...``. The CLI runs unchanged; READY is created

- ``start``: after the first start of a multistart finishes (the observer the progress bar uses), so a
  signal sent then lands inside the solve, wherever it happens to be;
- ``row``: after the first least-power row of a frontier is solved;
- ``chunk``: after the first chunk of a sweep is done; the next chunk then waits for the signal (however late
  a loaded machine lets the test send it), so that it surely comes before the last one (the resumed run in
  the test is a plain, unslowed CLI run).

and, for the phases after a result exists, READY is created and the run then waits there for the signal (so that
the signal surely lands in that phase, whatever the machine's speed):

- ``optimum``: ``solve``, as the command first holds the optimum (a signal there waits for it);
- ``figures``: ``solve``, while the figures are drawn (in the figure child);
- ``write``: ``solve``, while result.json is written into the staging folder of OUT;
- ``frontier-write``: ``frontier``, after its last least-power point, as it starts to write;
- ``frontier-draw``: ``frontier``, while frontier.png is drawn.

A test waits for READY instead of sleeping for a guessed time, then sends its signal.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path


def _ready(path: Path) -> None:
    if not path.exists():
        path.write_text("ready\n")


READY: list[Path] = []  # the READY file of this run, for the hooks (module level: the figure child unpickles them)


def _wait_for_the_signal() -> None:
    """Create READY, then wait until the signal arrives (raised here, or recorded while a block defers it)."""
    from optstroke import interrupt

    first = not READY[0].exists()
    _ready(READY[0])
    while first and not interrupt.requested():
        time.sleep(0.005)


def _until_the_signal() -> None:
    """Return once SIGINT or SIGTERM was requested (its handler raises in the sleep); 10 minutes at most."""
    from optstroke import interrupt

    for _ in range(300_000):
        if interrupt.requested():
            return
        time.sleep(0.002)


def _once(fn):
    """``fn``, which the first time announces READY and waits for the signal after it runs."""

    def hooked(*args, **kwargs):
        if READY[0].exists():
            return fn(*args, **kwargs)
        value = fn(*args, **kwargs)
        _wait_for_the_signal()
        return value

    return hooked


def announce_figures(*args, **kwargs):
    """The figures of solve, drawn in the figure child: READY, then wait (the parent gets the signal and stops it)."""
    _ready(READY[0])
    while True:
        time.sleep(0.01)


def _hook(module, name: str, wrapper) -> None:
    setattr(module, name, wrapper(getattr(module, name)))


def _before(fn):
    """``fn``, which the first time announces READY and waits for the signal before running."""

    def hooked(*args, **kwargs):
        _wait_for_the_signal()
        return fn(*args, **kwargs)

    return hooked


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
                    _until_the_signal()
                on_done(i)
                _ready(ready)

            return run_chunks(compute, todo, workers, done, helpers)

        sweep.run_chunks = announcing_chunks
        return cli.main(args)
    READY.append(ready)
    if when == "optimum":
        from optstroke.cli import commands

        _hook(commands.Held, "keep", _once)  # the command holds the optimum: the first thing it gets
        return cli.main(args)
    if when == "figures":
        from optstroke.app import solve

        solve.draw_figures = announce_figures
        return cli.main(args)
    if when == "write":
        from optstroke.app import solve_output, tree_solve

        write = solve_output.write_text_atomic

        def writing(path: Path, text: str) -> None:
            if path.name == "result.json" and ".partial-" in path.parent.name and ".partial." not in path.parent.name:
                _wait_for_the_signal()  # OUT's staging folder, not OUT.partial's
            write(path, text)

        solve_output.write_text_atomic = tree_solve.write_text_atomic = writing
        return cli.main(args)
    if when in ("frontier-write", "frontier-draw"):
        from optstroke.app import frontier

        _hook(frontier, "write_frontier" if when == "frontier-write" else "frontier_figure", _before)
        return cli.main(args)
    raise SystemExit(f"unknown WHEN {when!r}")


if __name__ == "__main__":
    sys.exit(main())
