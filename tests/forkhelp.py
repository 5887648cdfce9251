"""Run a test's body in a process with a single thread, where optstroke may fork (its workers, its figure child).

Under pytest-xdist a worker has a second thread (execnet's), so ``fork_is_safe()`` is false there and the
code would quietly take its in-process path; a test of the forked path then runs its body in a fresh
interpreter instead (a ``spawn`` child, which has one thread) and checks that the fork really happened.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable
from typing import Any


def _child(conn: Any, fn: Callable[..., Any], args: tuple[Any, ...]) -> None:
    import traceback

    try:
        conn.send(("value", fn(*args)))
    except BaseException:
        conn.send(("error", traceback.format_exc()))
    finally:
        conn.close()


def single_threaded(fn: Callable[..., Any], *args: Any) -> Any:
    """``fn(*args)`` here when this process may fork, else in a fresh single-threaded interpreter.

    ``fn`` must be a module-level function of a test module; an exception in the child fails the test here with
    the child's traceback.
    """
    from optstroke.optimise.core.multistart import fork_is_safe

    if fork_is_safe():
        return fn(*args)
    ctx = multiprocessing.get_context("spawn")
    here, there = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_child, args=(there, fn, args))  # not a daemon: it may start workers of its own
    child.start()
    there.close()
    try:
        kind, value = here.recv()
    except EOFError:
        kind, value = "error", "the child ended without a reply"
    child.join()
    if kind == "error":
        raise AssertionError(f"in a single-threaded child:\n{value}")
    return value
