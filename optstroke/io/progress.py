"""Progress of a long ``solve`` on a terminal: a tqdm bar on stderr fed by the multistart loop, and the line of
``--certify``.

The optimisers only announce finished starts (:func:`optstroke.optimise.core.multistart.observe_starts`);
this module turns them into the rung of the K ladder, the start, the best value and the elapsed time.
"""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any, TextIO

from optstroke.optimise.certify.branch_and_bound import CertifyProgress, observe_certificates
from optstroke.optimise.core import objectives
from optstroke.optimise.core.multistart import IMPROVED, StartEvent, default_ladder, observe_starts
from optstroke.optimise.core.objectives import Shape
from optstroke.optimise.core.settings import OptimiseSettings


def stages(settings: OptimiseSettings) -> list[str]:
    """Names of the multistart runs a solve goes through, in order (``rung 2 of 3, K = 3``, ``model rpy, K = 5``)."""
    if objectives.named(settings.objective).shape is Shape.LEAST_POWER or settings.phase_only:  # one K
        runs = [f"K = {settings.harmonics}"]
    else:
        ladder = list(settings.ladder) if settings.ladder else None
        if ladder is None:
            ladder = default_ladder(settings.harmonics) if settings.continuation else [settings.harmonics]
        runs = [f"rung {i + 1} of {len(ladder)}, K = {k}" for i, k in enumerate(ladder)]
    if settings.model != "leading":
        runs.append(f"model {settings.model}, K = {settings.harmonics}")
    return runs


class SolveProgress:
    """A tqdm bar: ``solve rung 2 of 3, K = 3: 6/12 starts [00:02], start 2/4, best 0.83984288``."""

    def __init__(self, stream: TextIO, names: list[str]) -> None:
        from tqdm import tqdm

        tqdm.monitor_interval = 0  # no monitor thread: the multistart forks workers only from a single thread
        self.names = names
        size = shutil.get_terminal_size((100, 24))
        self.run = 0
        self.bar: Any = tqdm(
            total=0,
            file=stream,
            unit="start",
            leave=False,
            ncols=size.columns,  # given: a terminal that reports no size (0 x 0) would hide the bar
            nrows=size.lines,
            desc="solve",
            mininterval=0,  # one refresh per finished start: each takes milliseconds at least
            bar_format="{desc}: {n_fmt}/{total_fmt} starts [{elapsed}]{postfix}",
        )

    def __call__(self, event: StartEvent) -> None:
        """Show one finished start (or the run's improved best value, without counting a start)."""
        if event.kind == IMPROVED:
            self.bar.set_postfix_str(f"start {event.total}/{event.total}, best {event.value:.8g}")
            return
        if event.index == 0:
            self.run += 1
            self.bar.total += event.total
        name = self.names[self.run - 1] if self.run <= len(self.names) else f"K = {event.harmonics}"
        self.bar.set_description_str(f"solve {name}", refresh=False)
        best = "none yet" if event.best is None else f"{event.best:.8g}"
        self.bar.set_postfix_str(f"start {event.index + 1}/{event.total}, best {best}", refresh=False)
        self.bar.update(1)

    def close(self) -> None:
        """Remove the bar from the terminal."""
        self.bar.close()


@contextmanager
def solve_progress(settings: OptimiseSettings, stream: TextIO, enabled: bool) -> Iterator[None]:
    """Show a progress bar on ``stream`` for the solves inside the block, when ``enabled``."""
    if not enabled:
        yield
        return
    progress = SolveProgress(stream, stages(settings))
    try:
        with observe_starts(progress):
            yield
    finally:
        progress.close()


#: Seconds between two progress lines of a certificate off a terminal (on one, the line is redrawn at every node).
CERTIFY_LINE_SECONDS = 10.0


class CertifyLine:
    """The progress line of ``--certify`` on stderr: redrawn in place on a terminal, else one line every
    :data:`CERTIFY_LINE_SECONDS` at most (a certificate that ends sooner prints none)."""

    def __init__(self, stream: TextIO, tty: bool) -> None:
        self.stream, self.tty = stream, tty
        self.shown = 0.0
        self.width = 0

    def __call__(self, event: CertifyProgress) -> None:
        """Show one step of the certificate."""
        text = event.line()
        if self.tty:
            if event.done:
                self.stream.write("\r" + " " * self.width + "\r")
            else:
                self.stream.write("\r" + text.ljust(self.width))
                self.width = max(self.width, len(text))
            self.stream.flush()
        elif not event.done and event.seconds - self.shown >= CERTIFY_LINE_SECONDS:
            self.shown = event.seconds
            print(text, file=self.stream, flush=True)


@contextmanager
def certify_progress(stream: TextIO, tty: bool) -> Iterator[None]:
    """Show the progress of the certificates inside the block on ``stream`` (:class:`CertifyLine`)."""
    with observe_certificates(CertifyLine(stream, tty)):
        yield
