"""The ``optimise-stroke`` command line: parses arguments and calls the library.

Exit status: 0 success; 2 bad input (malformed, unphysical or ill-posed problem, or an
existing output folder); 3 solver trouble (not converged, infeasible, failed); 130
interrupted.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from optstroke import __version__
from optstroke.errors import OptstrokeError, OutputExistsError, ProblemError, SolverError

EXIT_OK, EXIT_INPUT, EXIT_SOLVER, EXIT_INTERRUPTED = 0, 2, 3, 130

EPILOG_MAIN = """examples:
  optimise-stroke problems                       list the shipped problems
  optimise-stroke evaluate problems/three-sphere-harmonic.toml
  optimise-stroke solve problems/two-over-pi-K15.toml --out runs/k15
  optimise-stroke sweep problems/paper-sweep-N4.toml --out runs/sweep4

exit status: 0 ok, 2 bad input, 3 solver trouble, 130 interrupted
"""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        self.exit(EXIT_INPUT, f"{self.prog}: error: {message} (see --help)\n")


def _fail(message: str, code: int) -> int:
    print("error: " + " ".join(str(message).split()), file=sys.stderr)
    return code


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from optstroke.evaluation import evaluate_problem, format_evaluation
    from optstroke.output import to_json
    from optstroke.problem import load_problem

    result = evaluate_problem(load_problem(args.problem))
    print(to_json(result) if args.json else format_evaluation(result))
    return EXIT_OK


def _cmd_problems(args: argparse.Namespace) -> int:
    from optstroke.problems import list_problems

    for path, title in list_problems(Path(args.folder)):
        print(f"{path}  {title}")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for documentation and tests)."""
    parser = _Parser(
        prog="optimise-stroke",
        description="Stroke optimisation for N-sphere low-Reynolds-number micro-swimmers.",
        epilog=EPILOG_MAIN,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"optstroke {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    ev = sub.add_parser(
        "evaluate",
        help="v, p and e of a given stroke",
        description="Leading-order velocity, power and efficiency coefficients of the stroke in [stroke];"
        " with swimmer.eps and swimmer.delta also the physical values and the finite-amplitude models.",
        epilog="example:\n  optimise-stroke evaluate problems/three-sphere-harmonic.toml --json",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ev.add_argument("problem", help="problem file (TOML)")
    ev.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    ev.set_defaults(func=_cmd_evaluate)

    pr = sub.add_parser(
        "problems",
        help="list the shipped problems",
        description="List the problem files shipped in problems/ with their titles.",
        epilog="example:\n  optimise-stroke problems",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    pr.add_argument("--folder", default="problems", help="folder to list (default: problems)")
    pr.set_defaults(func=_cmd_problems)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``optimise-stroke``; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except (ProblemError, OutputExistsError) as exc:
        return _fail(str(exc), EXIT_INPUT)
    except SolverError as exc:
        return _fail(str(exc), EXIT_SOLVER)
    except OptstrokeError as exc:
        return _fail(str(exc), EXIT_INPUT)
    except KeyboardInterrupt:
        return _fail("interrupted; no result was written", EXIT_INTERRUPTED)
    except BrokenPipeError:
        return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
