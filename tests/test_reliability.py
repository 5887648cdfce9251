"""Reliability: solver faults, interruption and resume, determinism."""

from __future__ import annotations

import json
import re
import signal
import sys

import numpy as np
import pytest
from clihelp import run_cli, run_here, signal_when_ready
from test_fuzz import run_main

from optstroke import Swimmer
from optstroke.io.output import ownership, write_marker
from optstroke.io.problem import load_problem
from optstroke.optimise import FourierNLP, optimise
from optstroke.optimise.core.limits import check_limits
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.core.status import Status, from_cvxpy, from_ipopt
from optstroke.optimise.leading.slp import SequentialLP

PROBLEM = """
[swimmer]
radii = [1.0, 1.0, 1.0]
arms = [1.0, 1.0]
[optimise]
objective = "velocity"
harmonics = 3
amplitude = 1.0
rate = 1.2732
starts = 2
"""


def test_status_mapping_is_total():
    assert from_ipopt("Solve_Succeeded") is Status.OPTIMAL
    assert from_ipopt("Solved_To_Acceptable_Level") is Status.OPTIMAL_INACCURATE
    assert from_ipopt("Maximum_Iterations_Exceeded") is Status.NOT_CONVERGED
    assert from_ipopt("Infeasible_Problem_Detected") is Status.INFEASIBLE
    assert from_ipopt("Invalid_Number_Detected") is Status.SOLVER_ERROR
    assert from_ipopt("anything else") is Status.SOLVER_ERROR
    assert from_cvxpy("optimal_inaccurate") is Status.OPTIMAL_INACCURATE
    assert from_cvxpy("infeasible") is Status.INFEASIBLE
    assert from_cvxpy("unbounded") is Status.SOLVER_ERROR


@pytest.mark.parametrize("solver", [FourierNLP, SequentialLP], ids=["ipopt", "slp"])
def test_ipopt_failure_keeps_best_feasible_point(monkeypatch, solver):
    calls = {"n": 0}
    original = solver.solve

    def failing(self, x0):
        calls["n"] += 1
        if self.harmonics == 3:  # the final rung fails outright
            return np.full_like(x0, np.nan), Status.SOLVER_ERROR, "Invalid_Number_Detected", 3, 0.01
        return original(self, x0)

    monkeypatch.setattr(solver, "solve", failing)
    sw = Swimmer.equal(3)
    method = "ipopt" if solver is FourierNLP else "slp"
    settings = OptimiseSettings(harmonics=3, amplitude=(1.0, 1.0), rate=(1.2732, 1.2732), starts=2, method=method)
    r = optimise(sw, settings, workers=1)
    assert r.status is Status.SOLVER_ERROR
    assert r.value == pytest.approx(7 / 36, rel=1e-6)  # the K = 1 optimum, kept and padded
    assert r.stroke.harmonics == 3
    assert check_limits(sw, r.stroke, r.limits, 1000).largest_violation <= 1e-12
    assert calls["n"] >= 3


def test_ipopt_failure_through_cli_exits_3(monkeypatch, tmp_path):
    for solver in (FourierNLP, SequentialLP):
        monkeypatch.setattr(
            solver, "solve", lambda self, x0: (x0, Status.SOLVER_ERROR, "Error_In_Step_Computation", 1, 0.0)
        )
    path = tmp_path / "p.toml"
    path.write_text(PROBLEM)
    code, _, stderr = run_main(["solve", str(path), "--out", str(tmp_path / "o"), "--no-cross-check"])
    assert code == 3 and "solver_error" in stderr and "optimise.seed" in stderr
    data = json.loads((tmp_path / "o" / "result.json").read_text())
    assert data["status"] == "solver_error" and data["success"] is False
    assert data["constraint_check"]["largest_violation"] <= 1e-12  # the feasible start was kept


def test_cvxpy_solver_error_is_reported(monkeypatch, tmp_path):
    import cvxpy as cp

    def broken(self, *args, **kwargs):
        raise cp.error.SolverError("injected failure")

    monkeypatch.setattr(cp.Problem, "solve", broken)
    path = tmp_path / "p.toml"
    path.write_text(PROBLEM)
    code, _, stderr = run_main(["solve", str(path), "--out", str(tmp_path / "o")])
    assert code == 3 and "cross-check" in stderr and "--no-cross-check" in stderr
    data = json.loads((tmp_path / "o" / "result.json").read_text())
    assert data["cross_checks"]["block_ascent"]["status"] == "solver_error"
    assert data["status"] == "optimal"  # IPOPT's own result stands, labelled unconfirmed by the exit status


LONG_SOLVE = """
[swimmer]
radii = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
arms = [1.0, 1.0, 1.0, 1.0, 1.0]
[optimise]
objective = "velocity"
harmonics = 12
amplitude = 1.0
rate = 1.3
starts = 400
agree = 0
"""  # about 17 s on one quiet core: still running long after the signal, sent once its first start is done


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_interrupted_solve_stops_and_labels_partial(tmp_path, sig):
    path = tmp_path / "long.toml"
    path.write_text(LONG_SOLVE)
    work = tmp_path / "work"  # the current folder: --out relative to it, the problem file elsewhere
    out = work / "out"
    out.mkdir(parents=True)
    (out / "stroke.csv").write_text("earlier result")
    write_marker(out, ["stroke.csv"])  # an earlier result that --force may replace
    code, err, _ = signal_when_ready(["solve", str(path), "--out", "out", "--force"], "start", sig, tmp_path, work)
    assert code == 130, err
    assert "Traceback" not in err and "interrupted" in err
    assert len(err.strip().splitlines()) == 1, err  # no CasADi warning, only the promised line
    assert "re-run starts afresh" in err and "re-run to finish" not in err
    assert (out / "stroke.csv").read_text() == "earlier result"  # untouched
    assert not (out / "result.json").exists()
    partial = json.loads((work / "out.partial" / "result.json").read_text())
    assert partial["status"] == "interrupted" and partial["success"] is False and partial["partial"] is True
    # stopped inside the rung it was in (a stop at the rung's end would have recorded all 400 of its starts)
    assert 1 <= len(partial["solver"]["starts"]) < 400, len(partial["solver"]["starts"])
    assert ownership(work / "out.partial") is None  # marked, so that a later finished run removes it
    if sig == signal.SIGINT:
        # the resume hint works from a problem file in any folder (``from`` is relative to the problem file)
        hinted = re.search(r'from = "([^"]+)"', err).group(1)
        elsewhere = tmp_path / "elsewhere"
        elsewhere.mkdir()
        (elsewhere / "resume.toml").write_text(LONG_SOLVE + f'[stroke]\nfrom = "{hinted}"\n')
        assert load_problem(elsewhere / "resume.toml").stroke is not None
        # the hint in the message works: the partial stroke evaluates and can start a solve ...
        code, stdout, stderr = run_main(["evaluate", str(work / "out.partial" / "result.json"), "--json"])
        assert code == 0, stderr
        assert json.loads(stdout)["asymptotic"]["velocity_coefficient"] == pytest.approx(partial["value"], rel=1e-9)
        # ... and a later run that finishes with the same --out removes the partial folder
        quick = tmp_path / "quick.toml"
        quick.write_text(LONG_SOLVE.replace("harmonics = 12", "harmonics = 1").replace("starts = 400", "starts = 1"))
        code, _, stderr = run_main(["solve", str(quick), "--out", str(out), "--force", "--no-cross-check"])
        assert code == 0, stderr
        assert not (work / "out.partial").exists() and (out / "result.json").exists()


LONG_SWEEP = """
[swimmer]
radii = [1.0, 1.2, 0.8, 1.0]
arms = [1.0, 0.9, 1.1]
[sweep]
resolution = 64
chunk = 4
"""  # 1024 chunks of 4 strokes


def test_interrupted_sweep_resumes(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(LONG_SWEEP)
    out = tmp_path / "out"
    code, err, _ = signal_when_ready(["sweep", str(path), "--out", str(out)], "chunk", signal.SIGTERM, tmp_path)
    assert code == 130, err
    assert "resume" in err and "Traceback" not in err
    assert not out.exists()
    info = json.loads((tmp_path / "out.partial" / "partial.json").read_text())
    assert info["partial"] is True and 0 < info["done_chunks"] < info["total_chunks"]
    proc = run_here("sweep", str(path), "--out", str(out), "--json")  # the resumed run: here, the same code
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["resumed_chunks"] == info["done_chunks"]
    assert not (tmp_path / "out.partial").exists()
    # the resumed arrays equal a fresh evaluation at sampled points
    from optstroke.app.sweep import grid_axes
    from optstroke.io.problem import load_problem
    from optstroke.physics.line.leading_order import harmonic_coefficients
    from optstroke.physics.stroke import phases_from_differences

    problem = load_problem(path)
    saved = np.load(out / "sweep.npz")
    axes = grid_axes(problem.sweep)
    rng = np.random.default_rng(0)
    idx = [tuple(int(rng.integers(len(a))) for a in axes) for _ in range(200)]
    diffs = np.array([[axes[j][i[j]] for j in range(len(axes))] for i in idx])
    v, _ = harmonic_coefficients(problem.swimmer, phases_from_differences(diffs))
    # (the sweep's running-product kernel and harmonic_coefficients' sines agree to rounding)
    np.testing.assert_allclose(np.array([saved["velocity"][i] for i in idx]), v, rtol=0, atol=1e-13)


TIMING_KEYS = {"seconds", "build_seconds", "seconds_total", "solver_seconds", "refine_seconds"}


def _strip_timing(value):
    if isinstance(value, dict):
        return {k: _strip_timing(v) for k, v in value.items() if k not in TIMING_KEYS and k != "path"}
    if isinstance(value, list):
        return [_strip_timing(v) for v in value]
    return value


@pytest.mark.parametrize("extra", ["", "objective = 'efficiency'\n"], ids=["velocity", "efficiency"])
def test_same_problem_and_seed_give_same_result(tmp_path, extra):
    path = tmp_path / "p.toml"
    path.write_text(PROBLEM.replace('objective = "velocity"\n', extra or 'objective = "velocity"\n'))
    results = []
    # once in this process and once in a fresh one (another hash seed, no warm caches); figures off:
    # result.json is what must repeat, and the figures cost a second a run
    for i, run in enumerate((run_here, run_cli)):
        proc = run("solve", str(path), "--out", str(tmp_path / f"o{i}"), "--json", "--no-figures")
        assert proc.returncode == 0, proc.stderr
        results.append(_strip_timing(json.loads(proc.stdout)))
    assert results[0] == results[1]


def test_interrupt_between_solves_keeps_best_point(monkeypatch):
    """A signal that lands in Python code between IPOPT solves still yields an interrupted result."""
    import signal as sig

    from optstroke.optimise.core import multistart as opt_module

    original = opt_module.feasible_scale
    calls = {"n": 0}

    def interrupting(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 6:  # after a few starts, raise the signal inside Python bookkeeping
            sig.raise_signal(sig.SIGINT)
        return original(*args, **kwargs)

    monkeypatch.setattr(opt_module, "feasible_scale", interrupting)
    before = sig.getsignal(sig.SIGINT)  # Python's default_int_handler, or SIG_IGN in a job started with `&`
    sw = Swimmer.equal(3)
    settings = OptimiseSettings(harmonics=3, amplitude=(1.0, 1.0), rate=(1.2732, 1.2732), starts=3)
    r = optimise(sw, settings, workers=1)
    assert r.status is Status.INTERRUPTED
    assert r.value > 0.19  # at least the K = 1 optimum survived
    assert check_limits(sw, r.stroke, r.limits, r.check["points"]).largest_violation <= 1e-12  # the check grid
    assert sig.getsignal(sig.SIGINT) is before  # handlers restored


CASADI_PIECES = [  # how CasADi 3.8 writes its warning when a signal stops IPOPT (recorded)
    "CasADi - ", "2026", "-", "12", "-", "15", " ", "02", ":", "50", ":", "54", ' WARNING("',
    "KeyboardInterruptException", '") [', ".../casadi/interfaces/ipopt/ipopt_nlp.cpp:132", "]\n",
]  # fmt: skip


def test_casadi_interrupt_warning_is_kept_off_stderr(monkeypatch):
    import io

    from optstroke import interrupt

    monkeypatch.setitem(interrupt._state, "requested", False)
    sink = io.StringIO()
    quiet = interrupt.QuietStderr(sink)
    quiet.write("\rsolve K = 3  2/8 starts")  # a progress bar passes at once, without a newline
    assert sink.getvalue() == "\rsolve K = 3  2/8 starts"
    for piece in CASADI_PIECES:  # before any signal, CasADi's warnings are shown
        quiet.write(piece)
    assert sink.getvalue().endswith("ipopt_nlp.cpp:132]\n")
    monkeypatch.setitem(interrupt._state, "requested", True)
    sink.seek(0)
    sink.truncate()
    quiet.write("\r")
    for piece in CASADI_PIECES:
        quiet.write(piece)
    quiet.write("error: interrupted; one line\n")
    quiet.flush()
    assert sink.getvalue() == "\rerror: interrupted; one line\n"


def test_watch_installs_and_restores_the_filter():
    from optstroke import interrupt

    before = sys.stderr
    with interrupt.watch():
        assert isinstance(sys.stderr, interrupt.QuietStderr) and sys.stderr.stream is before
        with interrupt.watch():  # nested: one filter
            assert sys.stderr.stream is before
    assert sys.stderr is before


def test_a_signal_inside_a_finaliser_prints_no_traceback(capsys):
    """A signal that lands while Python runs a finaliser (e.g. a weakref callback) is not shown as a traceback."""
    import gc

    from optstroke import interrupt

    class Finalised:
        def __del__(self):
            raise KeyboardInterrupt  # what the signal handler does when the signal lands here

    with interrupt.watch():
        Finalised()
        gc.collect()
        assert interrupt.requested()  # the interrupt is recorded, not lost
    assert "Traceback" not in capsys.readouterr().err


def test_interrupt_during_the_cross_check_keeps_the_optimum(tmp_path, monkeypatch):
    """A signal after the optimisation (in the cvxpy cross-check) still leaves the optimum in OUT.partial."""
    import optstroke.app.solve as solve

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt  # what the signal handler raises when the signal lands here

    monkeypatch.setattr(solve, "cross_checks", interrupted)
    monkeypatch.setattr(solve, "write_solution", lambda problem, data, result, out, force, figures=True: None)
    path = tmp_path / "p.toml"
    path.write_text(PROBLEM.replace("harmonics = 3", "harmonics = 1"))
    written = {}
    original = solve.solve_problem

    def keep(*args, **kwargs):
        written["data"], result = original(*args, **kwargs)
        return written["data"], result

    monkeypatch.setattr(solve, "solve_problem", keep)
    code, _, stderr = run_main(["solve", str(path), "--out", str(tmp_path / "o")])
    assert code == 130, stderr
    assert len(stderr.strip().splitlines()) == 1 and "o.partial" in stderr
    data = written["data"]
    assert data["status"] == "interrupted" and data["cross_checks"] == {"interrupted": True}
    assert data["value"] == pytest.approx(7 / 36, rel=1e-9)  # the K = 1 optimum (closed form), not lost
