"""One call run in a forked child while the parent does other work (the main command's cross-check runs
beside its figures); the result comes back pickled through a pipe, an exception is raised again in the parent.
"""

from __future__ import annotations

import ctypes
import os
import pickle
import signal
import sys
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from optstroke.optimise.core.multistart import fork_is_safe

PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    """Linux: SIGKILL this process when its parent dies (a killed command leaves no child behind)."""
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no prctl
            pass


#: Niceness a :class:`Prepared` child adds to its own: it prepares while the parent solves, and on two cores a
#: child at the parent's priority took a third of the machine from the solve (the 2/pi K = 15 solver took 0.40-0.49 s
#: beside the figure and cross-check children against 0.21-0.23 s without them).
PREPARED_NICENESS = 10


def _yield_to_parent() -> None:
    """Lower this process's priority by :data:`PREPARED_NICENESS` (where the platform allows)."""
    try:
        os.nice(PREPARED_NICENESS)
    except (OSError, AttributeError):  # pragma: no cover - no nice
        pass


def _parents_priority(pid: int) -> None:
    """Give child ``pid`` this process's priority again, where it may (root, or ``RLIMIT_NICE`` allows).

    Once its call is sent, the parent waits for it: a child left at +10 beside other busy processes got about a
    hundredth of a core, and an interrupted solve's figures took 100 s under load (0.6 s quiet). Elsewhere the
    child stays niced.
    """
    try:
        os.setpriority(os.PRIO_PROCESS, pid, os.getpriority(os.PRIO_PROCESS, 0))
    except (OSError, AttributeError):  # not permitted, or no setpriority
        pass


class ChildError(RuntimeError):
    """The forked call raised something that does not pickle; the message carries its traceback."""


def _outcome(fn: Callable[..., Any], args: tuple[Any, ...]) -> bytes:
    """In the child: ``fn(*args)`` pickled as ("ok", value), ("raise", exception) or ("error", traceback)."""
    try:
        return pickle.dumps(("ok", fn(*args)))
    except BaseException as exc:  # everything goes back to the parent
        try:
            return pickle.dumps(("raise", exc))
        except Exception:
            return pickle.dumps(("error", traceback.format_exc()))


def _kill(pid: int) -> None:
    """SIGKILL a child and reap it (gone already: nothing to do)."""
    try:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    except (ProcessLookupError, ChildProcessError):
        pass


def _reply(pid: int, fd: int) -> Any:
    """In the parent: read the child's outcome from ``fd``, reap it, return the value or raise its exception.

    An interruption while waiting kills the child and passes on.
    """
    try:
        with os.fdopen(fd, "rb") as pipe:
            payload = pipe.read()
    except BaseException:
        _kill(pid)
        raise
    _, status = os.waitpid(pid, 0)
    if not payload:
        raise ChildError(f"the forked child ended with status {status} and sent nothing")
    kind, value = pickle.loads(payload)
    if kind == "ok":
        return value
    if kind == "raise":
        raise value
    raise ChildError(value)


def _fork(close_in_child: tuple[int, ...], body: Callable[[], None], ignore_sigint: bool = False) -> int:
    """Fork a child that closes ``close_in_child``, dies with this process and runs ``body``; returns its pid.

    The child leaves by ``os._exit`` (status 1 when ``body`` raised), without running this process's clean-up;
    with ``ignore_sigint`` it ignores SIGINT (its parent decides and stops it).
    """
    sys.stdout.flush()
    sys.stderr.flush()
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:
        code = 0
        try:
            for fd in close_in_child:
                os.close(fd)
            if ignore_sigint:
                signal.signal(signal.SIGINT, signal.SIG_IGN)
            _die_with_parent()
            if os.getppid() != parent:
                os._exit(1)
            body()
        except BaseException:
            code = 1
        finally:
            os._exit(code)
    return pid


class Forked:
    """``fn(*args)`` in a forked child, started at once; :meth:`result` waits for it.

    Without a safe fork (no fork, or more than one thread) the call runs in :meth:`result`, in this process.
    """

    def __init__(self, fn: Callable[..., Any], *args: Any) -> None:
        self.fn, self.args = fn, args
        self.pid: int | None = None
        self.fd: int | None = None
        if not fork_is_safe():
            return
        read, write = os.pipe()

        def child() -> None:  # compute and send
            with os.fdopen(write, "wb") as out:
                out.write(_outcome(fn, args))

        pid = _fork((read,), child)
        os.close(write)
        self.pid, self.fd = pid, read

    def result(self) -> Any:
        """The call's value (waiting for the child); its exception raised here; KeyboardInterrupt passes."""
        if self.pid is None:
            return self.fn(*self.args)
        assert self.fd is not None
        fd, self.fd = self.fd, None
        pid, self.pid = self.pid, None
        return _reply(pid, fd)

    def cancel(self) -> None:
        """Stop the child (SIGKILL) and reap it; nothing is returned."""
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None
        if self.pid is not None:
            _kill(self.pid)
            self.pid = None


class Prepared:
    """A forked child that runs ``prepare()`` at once (imports, say) and then one call sent to it later.

    The main command forks one before its solve: the child imports matplotlib while the parent solves (at
    :data:`PREPARED_NICENESS`), and draws the figures once the optimum is known (at the parent's priority).
    SIGINT is ignored in the child (the parent decides and stops it with :meth:`cancel`). Without a safe fork,
    :meth:`submit` and :meth:`result` run the call here.
    """

    def __init__(self, prepare: Callable[[], None]) -> None:
        self.pid: int | None = None
        self.requests: int | None = None
        self.replies: int | None = None
        self.call: tuple[Callable[..., Any], tuple[Any, ...]] | None = None
        if not fork_is_safe():
            return
        req_read, req_write = os.pipe()
        rep_read, rep_write = os.pipe()

        def child() -> None:  # prepare, then wait for the call, compute and send
            _yield_to_parent()
            try:
                prepare()
            except Exception:  # the call itself will fail and say why
                pass
            with os.fdopen(req_read, "rb") as requests:
                size = int.from_bytes(requests.read(8), "little")
                fn, args = pickle.loads(requests.read(size))
            with os.fdopen(rep_write, "wb") as out:
                out.write(_outcome(fn, args))

        pid = _fork((req_write, rep_read), child, ignore_sigint=True)
        os.close(req_read)
        os.close(rep_write)
        self.pid, self.requests, self.replies = pid, req_write, rep_read

    def submit(self, fn: Callable[..., Any], *args: Any) -> Prepared:
        """Send ``fn(*args)`` to the child (a module-level ``fn``; the arguments are pickled)."""
        if self.pid is None or self.requests is None:
            self.call = (fn, args)
            return self
        payload = pickle.dumps((fn, args))
        _parents_priority(self.pid)  # before the call reaches it: the call runs at the parent's priority
        with os.fdopen(self.requests, "wb") as requests:
            self.requests = None
            requests.write(len(payload).to_bytes(8, "little") + payload)
        return self

    def result(self) -> Any:
        """The value of the submitted call (waiting for it); its exception raised here."""
        if self.pid is None:
            assert self.call is not None, "nothing was submitted"
            fn, args = self.call
            return fn(*args)
        assert self.replies is not None
        fd, self.replies = self.replies, None
        pid, self.pid = self.pid, None
        return _reply(pid, fd)

    def cancel(self) -> None:
        """Stop the child (SIGKILL) and reap it."""
        for fd in (self.requests, self.replies):
            if fd is not None:
                os.close(fd)
        self.requests = self.replies = None
        if self.pid is not None:
            _kill(self.pid)
            self.pid = None


@contextmanager
def prepared_children(*prepares: Callable[[], None] | None) -> Iterator[list[Prepared | None]]:
    """A :class:`Prepared` child for each ``prepare`` (None where it is None), each stopped and reaped on leaving."""
    children = [None if prepare is None else Prepared(prepare) for prepare in prepares]
    try:
        yield children
    finally:
        for child in children:
            if child is not None:
                child.cancel()
