"""SIGINT/SIGTERM handling: stop long runs within seconds and keep what was done.

While :func:`watch` is active (main thread only), SIGINT and SIGTERM set a flag and raise
``KeyboardInterrupt``. CasADi catches that inside IPOPT and returns at once, so the
optimisers also poll :func:`requested` after every solve and stop with status
``interrupted``; the sweep saves a checkpoint to resume from. While it is active, the
warning lines that CasADi prints on an interrupted solve are kept off stderr, so the user
sees only optstroke's one-line message. :func:`die_with_parent` makes forked workers end with their parent.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from types import FrameType
from typing import Any, TextIO

_state = {"requested": False, "depth": 0}


class Interrupted(Exception):  # noqa: N818 - named after the status it reports
    """A run was stopped by SIGINT or SIGTERM; ``partial`` holds what it had done."""

    def __init__(self, message: str, partial: object = None) -> None:
        super().__init__(message)
        self.partial = partial


#: Start of the lines CasADi writes (through ``sys.stderr``) when a signal stops IPOPT.
THIRD_PARTY_PREFIX = "CasADi - "


class QuietStderr:
    """``sys.stderr`` wrapper that drops CasADi's warning lines once an interrupt was requested.

    CasADi writes its ``KeyboardInterruptException`` warning in many small pieces, so text that
    starts a line with :data:`THIRD_PARTY_PREFIX` is held until its line ends; everything else
    passes straight through (progress bars included).
    """

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.pending = ""

    def write(self, text: str) -> int:
        """Pass ``text`` on, holding back a possible CasADi line until it ends."""
        self.pending += text
        out = []
        while self.pending:
            if self.pending.startswith(THIRD_PARTY_PREFIX):
                end = self.pending.find("\n")
                if end < 0:
                    break
                line, self.pending = self.pending[: end + 1], self.pending[end + 1 :]
                if not (requested() and "WARNING" in line):
                    out.append(line)
            elif THIRD_PARTY_PREFIX.startswith(self.pending):
                break  # may still become the prefix
            else:
                cut = [i for i in (self.pending.find("\n"), self.pending.find("\r")) if i >= 0]
                end = min(cut) + 1 if cut else len(self.pending)
                out.append(self.pending[:end])
                self.pending = self.pending[end:]
        if out:
            self.stream.write("".join(out))
        return len(text)

    def flush(self) -> None:
        """Write out anything held back, then flush the stream."""
        if self.pending and not (requested() and self.pending.startswith(THIRD_PARTY_PREFIX)):
            self.stream.write(self.pending)
        self.pending = ""
        self.stream.flush()

    def __getattr__(self, name: str) -> Any:
        return getattr(self.stream, name)


def _handler(signum: int, frame: FrameType | None) -> None:
    _state["requested"] = True
    raise KeyboardInterrupt


def _quiet_unraisable(previous: Any) -> Any:
    """An unraisable-exception hook that drops the KeyboardInterrupt our handler raised inside a
    finaliser or weakref callback (Python would print it as "Exception ignored in ...", with a
    traceback); the flag is set all the same, and every other exception goes to ``previous``."""

    def hook(unraisable: Any) -> None:
        if isinstance(unraisable.exc_value, KeyboardInterrupt):
            _state["requested"] = True
            return
        previous(unraisable)

    return hook


def requested() -> bool:
    """True once SIGINT or SIGTERM arrived during the current :func:`watch`."""
    return bool(_state["requested"])


@contextmanager
def watch() -> Iterator[None]:
    """Route SIGINT and SIGTERM to the interrupt flag for the duration of the block."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if _state["depth"] == 0:
        _state["requested"] = False
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    for s in previous:
        signal.signal(s, _handler)
    quiet = None
    if _state["depth"] == 0 and not isinstance(sys.stderr, QuietStderr):
        quiet = sys.stderr = QuietStderr(sys.stderr)
    hook = sys.unraisablehook
    if _state["depth"] == 0:
        sys.unraisablehook = _quiet_unraisable(hook)
    _state["depth"] += 1
    try:
        yield
    finally:
        _state["depth"] -= 1
        for s, h in previous.items():
            signal.signal(s, h)
        sys.unraisablehook = hook
        if quiet is not None:
            quiet.flush()
            if sys.stderr is quiet:
                sys.stderr = quiet.stream


def _defer(signum: int, frame: FrameType | None) -> None:
    _state["requested"] = True


@contextmanager
def deferred() -> Iterator[None]:
    """A block that a signal does not cut short: SIGINT/SIGTERM only set the flag (:func:`requested`) until it ends.

    For the few steps that must finish once begun: putting a computed result where it is kept (the optimum into the
    command's hands, a folder's final renames, the partial result itself). The caller checks :func:`requested`
    afterwards. Outside the main thread, or outside :func:`watch`, the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread() or _state["depth"] == 0:
        yield
        return
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    for s in previous:
        signal.signal(s, _defer)
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def phases(
    keep: Callable[..., None] | None, held: tuple[Any, ...], shield: ExitStack | None = None
) -> Callable[[str], None]:
    """``phase(name)``: hand what is ``held`` to ``keep(*held, name)`` as the work enters the phase ``name``, then
    stop there (KeyboardInterrupt) if a signal came, so that the caller keeps what it holds.

    ``shield``: a :func:`deferred` block begun when the result was found; it ends at the first phase, once the caller
    holds the result, so a signal between the two waits instead of losing it. Without ``keep`` nothing stops.
    """

    def phase(name: str) -> None:
        if keep is not None:
            keep(*held, name)
        if shield is not None:
            shield.close()
        if keep is not None and requested():
            raise KeyboardInterrupt

    return phase


@contextmanager
def stoppable() -> Iterator[None]:
    """:func:`watch`, ending the block quietly on SIGINT/SIGTERM wherever it lands.

    The caller checks :func:`requested` afterwards and reports what it has so far.
    """
    with watch():
        try:
            yield
        except KeyboardInterrupt:
            _state["requested"] = True


#: ``PR_SET_PDEATHSIG`` of Linux's ``prctl(2)``: the signal the kernel sends a process when its parent dies.
PR_SET_PDEATHSIG = 1
#: Seconds between two looks at the parent by the fallback watch.
PARENT_WATCH_SECONDS = 0.25


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(PARENT_WATCH_SECONDS)
    os._exit(1)


def die_with_parent(parent: int) -> str:
    """In a forked worker: end this process as soon as ``parent`` (the pid that forked it) dies.

    A parent killed with SIGKILL (a scheduler's time limit, the OOM killer) runs no clean-up, so the worker
    sees to it itself: on Linux the kernel sends it SIGKILL (``prctl(PR_SET_PDEATHSIG)``); elsewhere, or if
    that call fails, a daemon thread watches the parent's pid. Returns which (``"pdeathsig"`` or ``"watch"``).
    """
    how = "watch"
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            if libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0:
                how = "pdeathsig"
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)
    if how == "watch":
        threading.Thread(target=_watch_parent, args=(parent,), daemon=True, name="optstroke-parent-watch").start()
    return how
