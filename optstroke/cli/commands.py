"""The subcommands of ``optimise-stroke``: each reads its arguments and calls the library."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from optstroke.errors import ProblemError

EXIT_OK, EXIT_INPUT, EXIT_SOLVER, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 2, 3, 4, 130


def _note_units(problem: Any) -> None:
    """One line on stderr when the problem's radii or arms were rescaled to the README's units.

    Called once the work is done, so that a refusal (exit 2) stays a single line.
    """
    if problem.normalisation is not None and problem.normalisation.changed:
        print(problem.normalisation.note(), file=sys.stderr)


def cmd_evaluate(args: argparse.Namespace) -> int:
    from optstroke.app.evaluation import evaluate_problem, format_evaluation
    from optstroke.io.output import to_json
    from optstroke.io.problem import load_problem

    problem = load_problem(args.problem)
    result = evaluate_problem(problem)
    _note_units(problem)
    print(to_json(result) if args.json else format_evaluation(result))
    return EXIT_OK


def cmd_solve(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from optstroke.io.output import check_run_output
    from optstroke.io.problem import load_problem

    problem = load_problem(args.problem)
    settings = problem.require_optimise()
    out = Path(args.out)
    partial = check_run_output(out, args.force, [(Path(args.problem), "the problem file")])  # before any work

    from optstroke.app.parallel.forked import prepared_children
    from optstroke.app.solve import check_certify_request, prepare_cross_checks, prepare_figures
    from optstroke.optimise.core.settings import check_well_posed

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
    figures = None if args.no_figures or problem.is_tree else prepare_figures
    checks = None if args.no_cross_check or problem.is_tree else prepare_cross_checks
    from optstroke.io.progress import certify_progress

    with prepared_children(figures, checks) as (artist, checker), certify_progress(sys.stderr, sys.stderr.isatty()):
        return _solve_and_write(args, problem, settings, out, partial, artist, checker)


class Held:
    """What a command has computed so far, kept in ``OUT.partial`` if a signal stops it (docs/outputs.md).

    ``keep(data, result, phase)`` is what :func:`optstroke.app.solve.solve_problem` calls from the moment it has an
    optimum; :attr:`phase` names where the command is, for the message and result.json.
    """

    def __init__(self) -> None:
        self.items: tuple[Any, Any] | None = None
        self.phase = "the solve"

    def keep(self, data: Any, result: Any, phase: str) -> None:
        """Hold ``data`` and ``result`` as the command enters ``phase``."""
        self.items, self.phase = (data, result), phase


def _solve_and_write(
    args: argparse.Namespace, problem: Any, settings: Any, out: Path, partial: Path, artist: Any, checker: Any
) -> int:
    from optstroke import interrupt
    from optstroke.app.solve import draw_figures, format_solution, solve_problem, write_solution
    from optstroke.io.output import remove_owned, to_json
    from optstroke.io.progress import solve_progress

    drawn: list[Any] = []
    held = Held()

    def draw(data: dict[str, Any], result: Any) -> None:
        if artist is not None and data["stroke"] is not None:
            drawn.append(artist.submit(draw_figures, problem, data, result).result())

    try:
        with solve_progress(settings, sys.stderr, enabled=sys.stderr.isatty() and not args.json):
            data, result = solve_problem(
                problem,
                cross_check=not args.no_cross_check,
                model=args.model,
                workers=args.workers,
                certify=True if args.certify else None,
                alongside=draw if artist is not None else None,
                checker=checker,
                keep=held.keep,
            )
        _note_units(problem)
        held.keep(data, result, held.phase)
        if str(result.status) == "interrupted" or interrupt.requested():
            return _keep_solve(problem, settings, data, result, out, partial, held.phase)
        if artist is not None and not drawn and data["stroke"] is not None:  # no cross-check ran beside them
            held.phase = "the figures"
            drawn.append(artist.submit(draw_figures, problem, data, result).result())
        if interrupt.requested():
            return _keep_solve(problem, settings, data, result, out, partial, held.phase)
        held.phase = "writing the result"
        figures = not args.no_figures
        write_solution(problem, data, result, out, args.force, figures=figures, drawn=(drawn or [None])[0])
        held.items = None  # in OUT now
    except (KeyboardInterrupt, interrupt.Interrupted):
        if held.items is None:
            raise
        return _keep_solve(problem, settings, *held.items, out, partial, held.phase)
    remove_owned(partial)  # the finished result supersedes an interrupted one
    if interrupt.requested():  # a signal during OUT's final renames, which finish once begun: OUT is whole
        print(f"error: interrupted once {out} was written in full; the result there is complete", file=sys.stderr)
        return EXIT_INTERRUPTED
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


def _keep_solve(
    problem: Any, settings: Any, data: dict[str, Any], result: Any, out: Path, partial: Path, phase: str
) -> int:
    """Write what a stopped solve holds into ``partial`` (status ``interrupted``, ``partial``), without figures,
    a second signal waiting until it is written; the one line that says where it is."""
    from optstroke import interrupt
    from optstroke.app.result_blocks import run_blocks
    from optstroke.app.solve import write_solution
    from optstroke.optimise.core.status import Status

    with interrupt.deferred():
        before = str(data.get("status_before_interrupt", data.get("status", "interrupted")))
        if "swimmer" not in data:  # stopped before the blocks every result carries (a resume reads the swimmer)
            data.update(run_blocks(problem, problem.geometry, settings, result))
        data.update(status="interrupted", success=False)
        data["partial"], data["interrupted_during"] = True, phase
        reason = f"interrupted during {phase}"
        if before != "interrupted":
            data["status_before_interrupt"] = before
            reason += f"; the solver's own status was {before}"
        data["status_reason"] = reason
        result.status = Status.INTERRUPTED
        write_solution(problem, data, result, partial, force=True, figures=False)  # stop within seconds
    own = "" if before == "interrupted" else f"; the solver's own status was {before}"
    print(
        f"error: interrupted during {phase}; the best point so far is in {partial} (status 'interrupted',"
        f" partial{own}); {out} and earlier results are untouched; a re-run starts afresh (to start from this point,"
        f' add [stroke] from = "{resume_path(partial)}" to the problem)',
        file=sys.stderr,
    )
    return EXIT_INTERRUPTED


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


def cmd_sweep(args: argparse.Namespace) -> int:
    from optstroke.io.output import check_run_output, remove_owned, to_json
    from optstroke.io.problem import load_problem

    problem = load_problem(args.problem, command="sweep")
    problem.require_sweep()
    if args.workers < 1:
        raise ProblemError("--workers", f"must be at least 1, got {args.workers}")
    out = Path(args.out)
    partial = check_run_output(out, args.force, [(Path(args.problem), "the problem file")])  # before any work

    from optstroke.app.parallel.forked import prepared_children
    from optstroke.app.solve_output import prepare_figures
    from optstroke.app.sweep_report import sweep_problem, write_sweep

    checkpoint = partial / "checkpoint.npz"
    if checkpoint.exists():
        print(f"resuming from {partial}", file=sys.stderr)
    with prepared_children(prepare_figures, prepare_figures) as artists:  # matplotlib imported during the sweep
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
            artists=[a for a in artists if a is not None],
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


def _keep_frontier(
    problem: Any, data: dict[str, Any], result: Any, out: Path, partial: Path, points: int, phase: str
) -> int:
    """Write the points a stopped frontier holds into ``partial`` (status ``interrupted``, no figure), a second signal
    waiting until they are written; the one line that says where they are."""
    from optstroke import interrupt
    from optstroke.app.frontier import write_frontier

    with interrupt.deferred():
        result.interrupted = True
        data["frontier"]["interrupted"] = True
        data.update(status=str(result.overall_status), partial=True, interrupted_during=phase)
        data["status_reason"] = f"interrupted during {phase}"
        write_frontier(problem, data, result, partial, force=True, figure=False)  # stop within seconds
    done = sum(1 for s in result.status[1:-1] if s not in ("interrupted",))
    print(
        f"error: interrupted during {phase}, after {done} of {points - 2} least-power points; they are in"
        f" {partial / 'frontier.csv'} (status 'interrupted', partial, no figure); {out} and earlier results are"
        " untouched; a re-run starts afresh",
        file=sys.stderr,
    )
    return EXIT_INTERRUPTED


def cmd_frontier(args: argparse.Namespace) -> int:
    from optstroke import interrupt
    from optstroke.app.frontier import check_frontier, frontier_problem, write_frontier
    from optstroke.io.output import check_run_output, remove_owned, to_json
    from optstroke.io.problem import load_problem

    problem = load_problem(args.problem, sweeps_target=True, command="frontier")
    check_frontier(problem)
    if not 3 <= args.points <= 1000:
        raise ProblemError("--points", f"must be from 3 to 1000, got {args.points}")
    out = Path(args.out)
    partial = check_run_output(out, args.force, [(Path(args.problem), "the problem file")])  # before any work
    data, result = frontier_problem(problem, args.points)
    try:
        if result.interrupted or interrupt.requested():
            return _keep_frontier(problem, data, result, out, partial, args.points, "the least-power points")
        write_frontier(problem, data, result, out, args.force)
    except KeyboardInterrupt:
        return _keep_frontier(problem, data, result, out, partial, args.points, "drawing and writing the frontier")
    remove_owned(partial)  # the finished curve supersedes an interrupted one
    if interrupt.requested():  # a signal during OUT's final renames, which finish once begun: OUT is whole
        print(f"error: interrupted once {out} was written in full; the curve there is complete", file=sys.stderr)
        return EXIT_INTERRUPTED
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


def cmd_animate(args: argparse.Namespace) -> int:
    from optstroke.io.plots.animation import animate

    if not args.periods > 0 or args.periods > 50:
        raise ProblemError("--periods", f"must be in (0, 50], got {args.periods}")
    result = Path(args.result)
    out = Path(args.out) if args.out else result.with_name("animation.gif")
    print(f"animation written to {animate(result, out, args.periods, force=args.force)}")
    return EXIT_OK


def cmd_reproduce(args: argparse.Namespace) -> int:
    from optstroke.reproductions.registry import reproduce

    seconds = reproduce(args.names, Path(args.problems), Path(args.results), args.force)
    for name, secs in seconds.items():
        print(f"{name}: written to {Path(args.results) / name} in {secs:.1f} s")
    return EXIT_OK


def cmd_problems(args: argparse.Namespace) -> int:
    from optstroke.app.problems import list_problems

    for path, title in list_problems(Path(args.folder)):
        print(f"{path}  {title}")
    return EXIT_OK
