"""The argument parser of ``optimise-stroke`` (its subcommands are in :mod:`optstroke.cli.commands`)."""

from __future__ import annotations

import argparse
from typing import NoReturn

from optstroke.cli.commands import (
    EXIT_INPUT,
    cmd_animate,
    cmd_evaluate,
    cmd_frontier,
    cmd_problems,
    cmd_reproduce,
    cmd_solve,
    cmd_sweep,
)
from optstroke.optimise.core.objective_words import help_text
from optstroke.optimise.core.settings import model_names
from optstroke.version import __version__

EPILOG_MAIN = """examples:
  optimise-stroke problems                       list the shipped problems
  optimise-stroke evaluate problems/three-sphere-harmonic.toml
  optimise-stroke solve problems/two-over-pi-K15.toml --out runs/k15
  optimise-stroke sweep problems/paper-sweep-N4.toml --out runs/sweep4

exit status: 0 ok, 2 bad input, 3 solver trouble, 4 internal error, 130 interrupted
"""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, exit 2
        self.exit(EXIT_INPUT, f"{self.prog}: error: {message} (see --help)\n")


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {value}")
    return value


# the names of optstroke.reproductions.registry.REPRODUCTIONS, kept here so that --help imports nothing heavy
# (tests/test_docs.py checks that the two agree)
REPRODUCTION_NAMES = (
    "paper-notes",
    "paper-examples",
    "paper-sweep-N3",
    "paper-sweep-N4",
    "paper-sweep-N5",
    "two-over-pi",
    "nonharmonic-efficiency",
    "certificates",
    "three-sphere-limits",
    "asymptotics-validation",
    "finite-amplitude",
    "co-design",
    "frontier-N4",
    "gain-vs-N",
    "tetrahedral-four-sphere",
    "v-shape",
    "planar-steering",
)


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
        description="Leading-order velocity, power and efficiency coefficients of the stroke in [stroke]"
        " (phases, cos/sin, or from = a stored result.json); with swimmer.eps and swimmer.delta also the"
        " physical values and the finite-amplitude models. Given a result.json written by solve, re-evaluates"
        " its stroke on its swimmer.",
        epilog="example:\n  optimise-stroke evaluate problems/three-sphere-harmonic.toml --json\n"
        "  optimise-stroke evaluate runs/k15/result.json",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ev.add_argument("problem", help="problem file (TOML), or a result.json written by solve")
    ev.add_argument("--json", action="store_true", help="print exactly one JSON object on stdout")
    ev.set_defaults(func=cmd_evaluate)

    so = sub.add_parser(
        "solve",
        help="optimise the stroke of [optimise]",
        description="Optimise the stroke under amplitude, rate, power and no-contact limits (a sequential LP for"
        " the velocity, an interior point for the efficiency and least power, IPOPT (CasADi) where they do not"
        " apply and as their check; multistart and continuation in K; cvxpy block ascent and the exact"
        " eigenvalue bound as cross-checks)."
        f" Objectives (optimise.objective): {help_text()}, see docs/problem-files.md."
        " A [stroke] table is the first start. Writes"
        " result.json, stroke.csv and figures to --out; a progress bar is shown on a terminal.",
        epilog="example:\n  optimise-stroke solve problems/two-over-pi-K15.toml --out runs/k15\n"
        "  optimise-stroke solve problems/paper-N4-efficiency.toml --out runs/n4e --json\n"
        "  optimise-stroke solve problems/unequal-four-sphere.toml --out runs/rpy --model rpy",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    so.add_argument("problem", help="problem file (TOML) with an [optimise] table")
    so.add_argument("--out", required=True, help="output folder (refused if it exists, unless --force); checked first")
    so.add_argument("--json", action="store_true", help="print result.json on stdout")
    so.add_argument("--force", action="store_true", help="replace an output folder that optstroke wrote (only that)")
    so.add_argument("--no-cross-check", action="store_true", help="skip the cvxpy block-ascent cross-check")
    so.add_argument("--no-figures", action="store_true", help="write result.json and stroke.csv only (faster)")
    so.add_argument(
        "--workers",
        type=_positive_int,
        default=None,
        help="processes for the starts (default: 1 at leading order, the available cores on a finite-amplitude model); "
        "the result does not depend on it",
    )
    so.add_argument(
        "--certify",
        action="store_true",
        help="also compute a certified global upper bound and the gap (branch-and-bound; optimise.certify_*)",
    )
    so.add_argument(
        "--model",
        choices=model_names(),
        help="optimise on a finite-amplitude model instead of the leading order (needs eps and delta)",
    )
    so.set_defaults(func=cmd_solve)

    sw = sub.add_parser(
        "sweep",
        help="maps of v and e over the phase differences of harmonic strokes",
        description="Evaluate v, p and e of harmonic strokes on a grid of the N-2 phase differences"
        " ([sweep] table), find and refine the maxima, and write data, figures and a report to --out.",
        epilog="example:\n  optimise-stroke sweep problems/paper-sweep-N4.toml --out runs/sweep4\n"
        "  optimise-stroke sweep problems/paper-sweep-N5.toml --out runs/sweep5 --workers 2",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sw.add_argument("problem", help="problem file (TOML) with a [sweep] table")
    sw.add_argument("--out", required=True, help="output folder (refused if it exists, unless --force)")
    sw.add_argument("--json", action="store_true", help="print result.json on stdout")
    sw.add_argument("--force", action="store_true", help="replace an output folder that optstroke wrote (only that)")
    sw.add_argument("--workers", type=int, default=1, help="local worker processes (default 1)")
    sw.add_argument("--dask", metavar="ADDRESS", help="run the chunks on an existing Dask cluster")
    sw.add_argument(
        "--csv", action="store_true", help="write sweep.csv at any size (default: up to 1e6 rows, two axes)"
    )
    sw.add_argument(
        "--float64", action="store_true", help="store the arrays as float64 at any size (default: float32 above 4e6)"
    )
    sw.set_defaults(func=cmd_sweep)

    an = sub.add_parser(
        "animate",
        help="animated GIF of a solved swimmer",
        description="Animate the swimmer of a result.json over a few periods: spheres drawn to scale, arms,"
        " and the net displacement of the drag-weighted centre (RPY model when eps and delta are known).",
        epilog="example:\n  optimise-stroke animate runs/two-over-pi-K15/result.json --out runs/swim.gif",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    an.add_argument("result", help="result.json written by solve")
    an.add_argument("--out", help="GIF file (default: animation.gif beside the result)")
    an.add_argument("--periods", type=float, default=3.0, help="periods to show (default 3)")
    an.add_argument("--force", action="store_true", help="replace a GIF that optstroke wrote (only that)")
    an.set_defaults(func=cmd_animate)

    fr = sub.add_parser(
        "frontier",
        help="least power for each target velocity (speed against power)",
        description="The trade-off curve at leading order: the least power coefficient p for each target"
        " velocity v from 0 to the largest velocity the limits of [optimise] allow (least-power solver,"
        " warm-started from the neighbouring point), beside the harmonic phase-only frontier. Writes"
        " frontier.csv (v, p, e, status), frontier.png and result.json to --out.",
        epilog="example:\n  optimise-stroke frontier problems/frontier-N4.toml --out runs/frontier4",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    fr.add_argument("problem", help="problem file (TOML) with an [optimise] table (harmonics and limits)")
    fr.add_argument("--out", required=True, help="output folder (refused if it exists, unless --force)")
    fr.add_argument("--points", type=int, default=21, help="points on the curve, 3..1000 (default 21)")
    fr.add_argument("--json", action="store_true", help="print result.json on stdout")
    fr.add_argument("--force", action="store_true", help="replace an existing output folder")
    fr.set_defaults(func=cmd_frontier)

    rp = sub.add_parser(
        "reproduce",
        help="regenerate the reproductions in results/",
        description="Regenerate results/ from the problems shipped in problems/: "
        + ", ".join(REPRODUCTION_NAMES)
        + " (all when no name is given).",
        epilog="example:\n  optimise-stroke reproduce --force\n  optimise-stroke reproduce two-over-pi --force",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    rp.add_argument("names", nargs="*", help="reproductions to run (default: all)")
    rp.add_argument("--problems", default="problems", help="folder of shipped problems (default: problems)")
    rp.add_argument("--results", default="results", help="results folder (default: results)")
    rp.add_argument("--force", action="store_true", help="replace result folders that optstroke wrote (only those)")
    rp.set_defaults(func=cmd_reproduce)

    pr = sub.add_parser(
        "problems",
        help="list the shipped problems",
        description="List the problem files shipped in problems/ with their titles.",
        epilog="example:\n  optimise-stroke problems",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    pr.add_argument("--folder", default="problems", help="folder to list (default: problems)")
    pr.set_defaults(func=cmd_problems)
    return parser
