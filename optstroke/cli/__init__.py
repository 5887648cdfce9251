"""The ``optimise-stroke`` command line: parses arguments and calls the library.

Exit status: 0 success; 2 bad input (malformed, unphysical or ill-posed problem, or an
existing output folder); 3 solver trouble (not converged, infeasible, failed); 4 internal
error (a bug); 130 interrupted.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from collections.abc import Sequence

from optstroke import interrupt
from optstroke.cli.commands import EXIT_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_OK, EXIT_SOLVER, resume_path
from optstroke.cli.parser import REPRODUCTION_NAMES, build_parser
from optstroke.errors import IgnoredSettingWarning, OptstrokeError, OutputError, ProblemError, SolverError

__all__ = [
    "EXIT_INPUT",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "EXIT_SOLVER",
    "REPRODUCTION_NAMES",
    "build_parser",
    "main",
    "resume_path",
]


def _fail(message: str, code: int) -> int:
    print("error: " + " ".join(str(message).split()), file=sys.stderr)
    return code


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``optimise-stroke``; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", IgnoredSettingWarning)
        code = _run(args)
    for w in caught:  # what was ignored, one note a line, after the work (a refusal stays a single line)
        if issubclass(w.category, IgnoredSettingWarning):
            if code != EXIT_INPUT:
                print(f"note: {w.message}", file=sys.stderr)
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    return code


def _run(args: argparse.Namespace) -> int:
    """Run the subcommand; every error becomes one line on stderr and an exit status."""
    try:
        with interrupt.watch():
            return int(args.func(args))
    except (ProblemError, OutputError) as exc:
        return _fail(str(exc), EXIT_INPUT)
    except SolverError as exc:
        return _fail(str(exc), EXIT_SOLVER)
    except interrupt.Interrupted as exc:
        return _fail(f"interrupted: {exc}", EXIT_INTERRUPTED)
    except OptstrokeError as exc:
        return _fail(str(exc), EXIT_INPUT)
    except KeyboardInterrupt:
        return _fail("interrupted; nothing was written and earlier results are untouched", EXIT_INTERRUPTED)
    except BrokenPipeError:
        return EXIT_OK
    except Exception as exc:  # a bug, not bad input: one line, a distinct status, and the way to see more
        if os.environ.get("OPTSTROKE_DEBUG"):
            raise
        return _fail(
            f"internal error ({type(exc).__name__}: {exc}); please report it with the problem file,"
            " or set OPTSTROKE_DEBUG=1 for the traceback",
            EXIT_INTERNAL,
        )
