"""SIGINT/SIGTERM handling: stop long runs within seconds and keep what was done.

While :func:`watch` is active (main thread only), SIGINT and SIGTERM set a flag and raise
``KeyboardInterrupt``. CasADi catches that inside IPOPT and returns at once, so the
optimisers also poll :func:`requested` after every solve and stop with status
``interrupted``; the sweep saves a checkpoint to resume from.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

_state = {"requested": False, "depth": 0}


class Interrupted(Exception):  # noqa: N818 - named after the status it reports
    """A run was stopped by SIGINT or SIGTERM; ``partial`` holds what it had done."""

    def __init__(self, message: str, partial: object = None) -> None:
        super().__init__(message)
        self.partial = partial


def _handler(signum: int, frame: FrameType | None) -> None:
    _state["requested"] = True
    raise KeyboardInterrupt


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
    _state["depth"] += 1
    try:
        yield
    finally:
        _state["depth"] -= 1
        for s, h in previous.items():
            signal.signal(s, h)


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
