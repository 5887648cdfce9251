"""Named exceptions of optstroke.

``ProblemError`` and its subclasses mean the input is malformed, unphysical or
ill-posed: the CLI turns them into one line on stderr and exit status 2.
``SolverError`` means a solver failed outright: exit status 3.
"""

from __future__ import annotations


class OptstrokeError(Exception):
    """Base class of every error raised on purpose by optstroke."""


class ProblemError(OptstrokeError, ValueError):
    """A problem is malformed or unphysical.

    Parameters
    ----------
    key
        Dotted name of the offending key, e.g. ``"swimmer.radii"``.
    message
        What is wrong and how to fix it, in one sentence.
    """

    def __init__(self, key: str, message: str) -> None:
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}" if key else message)


class IllPosedError(ProblemError):
    """The optimisation problem has no finite optimum (e.g. velocity under amplitude bounds only)."""


class ContactError(ProblemError):
    """Two neighbouring spheres touch or overlap at some time of the stroke."""


class OutputError(OptstrokeError):
    """An output path that optstroke may not write or replace: a file, a folder it did not write,
    the current, home or problem folder, or a path that cannot be created (exit status 2)."""


class OutputExistsError(OutputError):
    """The output folder exists and ``force`` was not given."""


class SolverError(OptstrokeError):
    """A solver failed in a way that left no usable point."""


class IgnoredSettingWarning(UserWarning):
    """A setting that has no effect as given (e.g. ``eps`` without ``delta``), or a caution about the model's
    validity; the command line prints it as one ``note:`` line on stderr."""
