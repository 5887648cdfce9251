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
from pathlib import Path
from typing import Any, NoReturn

from optstroke import interrupt
from optstroke.errors import IgnoredSettingWarning, OptstrokeError, OutputError, ProblemError, SolverError
from optstroke.version import __version__

EXIT_OK, EXIT_INPUT, EXIT_SOLVER, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 2, 3, 4, 130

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


def _fail(message: str, code: int) -> int:
    print("error: " + " ".join(str(message).split()), file=sys.stderr)
    return code


def _note_units(problem: Any) -> None:
    """One line on stderr when the problem's radii or arms were rescaled to the README's units.

    Called once the work is done, so that a refusal (exit 2) stays a single line.
    """
    if problem.normalisation is not None and problem.normalisation.changed:
        print(problem.normalisation.note(), file=sys.stderr)


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from optstroke.io.output import to_json
    from optstroke.io.problem import load_problem
    from optstroke.studies.evaluation import evaluate_problem, format_evaluation

    problem = load_problem(args.problem)
    result = evaluate_problem(problem)
    _note_units(problem)
    print(to_json(result) if args.json else format_evaluation(result))
    return EXIT_OK


def _cmd_solve(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from optstroke.io.output import check_run_output
    from optstroke.io.problem import load_problem

    problem = load_problem(args.problem)
    settings = problem.require_optimise()
    out = Path(args.out)
    partial = check_run_output(out, args.force, [(Path(args.problem), "the problem file")])  # before any work

    from optstroke.optimise.settings import check_well_posed
    from optstroke.studies.forked import Prepared
    from optstroke.studies.solve import check_certify_request, prepare_cross_checks, prepare_figures

    if args.model is not None:
        settings = replace(settings, model=args.model)
    if args.certify:
        settings = replace(settings, certify=True)
    check_well_posed(settings)
    check_certify_request(problem, settings, args.model, True if args.certify else None)
    if settings.model != "leading" and not problem.geometry.has_scales:
        raise ProblemError(
            "swimmer.eps", f"--model {settings.model} needs swimmer.eps and swimmer.delta in the problem"
        )
    # two children forked now import matplotlib and cvxpy while the solve runs; once the optimum is known, one
    # draws the figures while the other runs the cross-checks
    artist = None if args.no_figures or problem.is_tree else Prepared(prepare_figures)
    checker = None if args.no_cross_check or problem.is_tree else Prepared(prepare_cross_checks)
    try:
        return _solve_and_write(args, problem, settings, out, partial, artist, checker)
    finally:
        for child in (artist, checker):
            if child is not None:
                child.cancel()


def _solve_and_write(
    args: argparse.Namespace, problem: Any, settings: Any, out: Path, partial: Path, artist: Any, checker: Any
) -> int:
    from optstroke.io.output import remove_owned, to_json
    from optstroke.io.progress import solve_progress
    from optstroke.studies.solve import draw_figures, format_solution, solve_problem, write_solution

    drawn: list[Any] = []

    def draw(data: dict[str, Any], result: Any) -> None:
        if artist is not None and data["stroke"] is not None:
            drawn.append(artist.submit(draw_figures, problem, data, result).result())

    with solve_progress(settings, sys.stderr, enabled=sys.stderr.isatty() and not args.json):
        data, result = solve_problem(
            problem,
            cross_check=not args.no_cross_check,
            model=args.model,
            workers=args.workers,
            certify=True if args.certify else None,
            alongside=draw if artist is not None else None,
            checker=checker,
        )
    _note_units(problem)
    if str(result.status) == "interrupted":
        data["partial"] = True
        write_solution(problem, data, result, partial, force=True, figures=False)  # stop within seconds
        print(
            f"error: interrupted; the best point so far is in {partial} (status 'interrupted', partial); {out} and"
            " earlier results are untouched; a re-run starts afresh (to start from this point, add"
            f' [stroke] from = "{resume_path(partial)}" to the problem)',
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    if artist is not None and not drawn and data["stroke"] is not None:  # no cross-check ran beside them
        drawn.append(artist.submit(draw_figures, problem, data, result).result())
    write_solution(problem, data, result, out, args.force, figures=not args.no_figures, drawn=(drawn or [None])[0])
    remove_owned(partial)  # the finished result supersedes an interrupted one
    print(to_json(data) if args.json else format_solution(data, out))
    if not result.status.success:
        advice = data.get("hint") or _advice(str(result.status))
        print(f"error: solver status {result.status}; {advice}", file=sys.stderr)
        return EXIT_SOLVER
    for name in ("block_ascent", "block_efficiency_ascent"):
        check = data.get("cross_checks", {}).get(name)
        if check is not None and check["status"] not in ("optimal", "optimal_inaccurate"):
            print(
                f"error: the cvxpy {name.replace('_', ' ')} cross-check ended with status {check['status']}; the IPOPT"
                f" optimum in {out} is unconfirmed: re-run, or pass --no-cross-check to skip the check",
                file=sys.stderr,
            )
            return EXIT_SOLVER
    return EXIT_OK


def resume_path(partial: Path) -> str:
    """The partial result.json as a ``[stroke] from`` that works from any problem file: an absolute path
    (``from`` is read relative to the problem file's folder, not the current one)."""
    return (partial.resolve() / "result.json").as_posix()


def _advice(status: str) -> str:
    return {
        "not_converged": "raise optimise.max_iter or loosen optimise.tolerance; the best feasible point was kept",
        "infeasible": "the limits conflict (e.g. no-contact against amplitude); relax amplitude, eps or arms",
        "solver_error": "try other starts (optimise.seed, optimise.starts) or fewer harmonics",
        "interrupted": "the run was stopped; a re-run starts afresh",
    }.get(status, "see result.json")


def _cmd_sweep(args: argparse.Namespace) -> int:
    from optstroke.io.output import check_run_output, remove_owned, to_json
    from optstroke.io.problem import load_problem

    problem = load_problem(args.problem)
    problem.require_sweep()
    if args.workers < 1:
        raise ProblemError("--workers", f"must be at least 1, got {args.workers}")
    out = Path(args.out)
    partial = check_run_output(out, args.force, [(Path(args.problem), "the problem file")])  # before any work

    from optstroke.studies.sweep_report import sweep_problem, write_sweep

    checkpoint = partial / "checkpoint.npz"
    if checkpoint.exists():
        print(f"resuming from {partial}", file=sys.stderr)
    data, result = sweep_problem(problem, args.workers, args.dask, sys.stderr.isatty(), checkpoint)
    _note_units(problem)
    write_sweep(
        problem,
        data,
        result,
        out,
        args.force,
        csv_file=True if args.csv else None,
        float64=True if args.float64 else None,
        progress=sys.stderr if sys.stderr.isatty() else None,
    )
    remove_owned(partial)  # only a folder that optstroke wrote, holding nothing else
    if args.json:
        print(to_json(data))
    else:
        for objective, m in data["maxima"].items():
            diffs = ", ".join(f"{x:.6f}" for x in m["phase_differences"])
            print(f"max {objective:10s} {m['value']:.8g} at ({diffs})")
        print(f"{data['grid_points']} strokes in {data['seconds']:.3f} s; report written to {out}")
        for note in ("csv_note", "dtype_note"):
            if note in data["output"]:
                print(f"  {data['output'][note]}")
    return EXIT_OK


def _cmd_frontier(args: argparse.Namespace) -> int:
    from optstroke.io.output import check_run_output, remove_owned, to_json
    from optstroke.io.problem import load_problem
    from optstroke.studies.frontier import check_frontier, frontier_problem, write_frontier

    problem = load_problem(args.problem, sweeps_target=True)
    check_frontier(problem)
    if not 3 <= args.points <= 1000:
        raise ProblemError("--points", f"must be from 3 to 1000, got {args.points}")
    out = Path(args.out)
    partial = check_run_output(out, args.force, [(Path(args.problem), "the problem file")])  # before any work
    data, result = frontier_problem(problem, args.points)
    if result.interrupted:
        data["partial"] = True
        write_frontier(problem, data, result, partial, force=True, figure=False)  # stop within seconds
        done = sum(1 for s in result.status[1:-1] if s not in ("interrupted",))
        print(
            f"error: interrupted after {done} of {args.points - 2} least-power points; they are in"
            f" {partial / 'frontier.csv'} (status 'interrupted', partial, no figure); {out} and earlier results are"
            " untouched; a re-run starts afresh",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    write_frontier(problem, data, result, out, args.force)
    remove_owned(partial)  # the finished curve supersedes an interrupted one
    if args.json:
        print(to_json(data))
    else:
        f = data["frontier"]
        print(
            f"{len(f['velocity'])} points, v from 0 to {f['max_velocity']:.8g};"
            f" p = v / {f['velocity_per_power_bound']:.8g} exactly up to v = {f['limit_active_from_velocity']:.6g}"
            f" ({f['limit_active']} limit active above);"
            f" status {data['status']}; written to {out}"
        )
    if not result.overall_status.success:
        print(
            f"error: solver status {result.overall_status} on part of the curve; see {out}/frontier.csv",
            file=sys.stderr,
        )
        return EXIT_SOLVER
    return EXIT_OK


def _cmd_animate(args: argparse.Namespace) -> int:
    from optstroke.io.animation import animate

    if not args.periods > 0 or args.periods > 50:
        raise ProblemError("--periods", f"must be in (0, 50], got {args.periods}")
    result = Path(args.result)
    out = Path(args.out) if args.out else result.with_name("animation.gif")
    print(f"animation written to {animate(result, out, args.periods, force=args.force)}")
    return EXIT_OK


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from optstroke.studies.reproduce import reproduce

    seconds = reproduce(args.names, Path(args.problems), Path(args.results), args.force)
    for name, secs in seconds.items():
        print(f"{name}: written to {Path(args.results) / name} in {secs:.1f} s")
    return EXIT_OK


def _cmd_problems(args: argparse.Namespace) -> int:
    from optstroke.studies.problems import list_problems

    for path, title in list_problems(Path(args.folder)):
        print(f"{path}  {title}")
    return EXIT_OK


# the names of optstroke.studies.reproduce.REPRODUCTIONS, kept here so that --help imports nothing heavy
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
    ev.set_defaults(func=_cmd_evaluate)

    so = sub.add_parser(
        "solve",
        help="optimise the stroke of [optimise]",
        description="Optimise the stroke under amplitude, rate, power and no-contact limits (CasADi/IPOPT with"
        " multistart and continuation in K; cvxpy block ascent and the exact eigenvalue bound as cross-checks)."
        " Objectives (optimise.objective): velocity (maximise v), efficiency (maximise e = rho v^2 / p), power"
        " (least p that reaches optimise.target_velocity, or a tree's optimise.target_twist); tree swimmers also"
        " translation (along optimise.direction) and rotation (about optimise.axis), see docs/tree-optimisation.md."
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
        choices=["leading", "friction", "oseen", "rpy"],
        help="optimise on a finite-amplitude model instead of the leading order (needs eps and delta)",
    )
    so.set_defaults(func=_cmd_solve)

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
    sw.set_defaults(func=_cmd_sweep)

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
    an.set_defaults(func=_cmd_animate)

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
    fr.set_defaults(func=_cmd_frontier)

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
    rp.set_defaults(func=_cmd_reproduce)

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


if __name__ == "__main__":
    sys.exit(main())
