"""The sequential-LP velocity solver: KKT conditions checked in numpy, agreement with IPOPT,
fine-grid constraint generation, early-stopping multistart, and results independent of workers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optstroke import Swimmer
from optstroke.errors import ProblemError
from optstroke.io.problem import problem_from_dict
from optstroke.optimise import optimise
from optstroke.optimise.core.limits import Limits, check_limits, continuous_scale, peak_values
from optstroke.optimise.core.multistart import StartsOutcome
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.core.status import Status
from optstroke.optimise.leading.fourier import random_start
from optstroke.optimise.leading.slp import SequentialLP
from optstroke.physics.line.leading_order import from_vector, velocity_coefficient
from optstroke.physics.stroke import FourierStroke

RATE = 4 / math.pi


def settings(n_arms: int, **kw) -> OptimiseSettings:
    kw.setdefault("amplitude", (1.0,) * n_arms)
    kw.setdefault("rate", (RATE,) * n_arms)
    return OptimiseSettings(objective="velocity", **kw)


@pytest.fixture(scope="module")
def four_sphere_ascent():
    """One converged ascent of N = 4, K = 3 under amplitude 1 and rate 4/pi, 96 collocation points."""
    sw = Swimmer.equal(4)
    limits = Limits.for_swimmer(sw, (1.0,) * 3, (RATE,) * 3)
    slp = SequentialLP(sw, limits, 3, 96)
    x0 = random_start(sw, limits, 3, 96, np.random.default_rng(1))
    return sw, limits, slp, x0, slp.ascend(x0)


def test_ascent_ends_at_a_kkt_point_checked_in_numpy(four_sphere_ascent):
    sw, _, slp, x0, r = four_sphere_ascent
    assert r.status == Status.OPTIMAL
    assert r.value > velocity_coefficient(sw, from_vector(x0, 3)) > 0
    assert r.value == pytest.approx(float(velocity_coefficient(sw, from_vector(r.x, 3))), rel=1e-12)
    lam, residual = slp.multipliers(r.x)
    a, lower, upper = slp.rows()
    ax = a @ r.x
    scale = np.maximum(np.abs(lower), np.abs(upper))
    assert np.all(ax <= upper + 1e-9 * scale) and np.all(ax >= lower - 1e-9 * scale)  # feasible
    # stationarity A^T lam = 2 Q_v x, signs and complementarity: the first-order conditions of the maximisation
    assert residual <= 1e-9
    at_upper, at_lower = ax >= upper - 1e-9 * scale, ax <= lower + 1e-9 * scale
    tol = 1e-9 * np.max(np.abs(lam))
    assert np.all(lam[at_upper & ~at_lower] >= -tol) and np.all(lam[at_lower & ~at_upper] <= tol)
    assert np.all(np.abs(lam[~at_upper & ~at_lower]) <= tol)
    # a vertex: at least as many active rows as variables
    assert np.count_nonzero(at_upper | at_lower) >= r.x.size


def test_ascent_beats_every_feasible_point_nearby(four_sphere_ascent):
    # brute force: random feasible perturbations of the optimum never raise v
    *_, slp, _, r = four_sphere_ascent
    rng = np.random.default_rng(0)
    for _ in range(200):
        y = r.x + 1e-3 * rng.normal(size=r.x.size)
        a, lower, upper = slp.rows()
        ay = a @ y
        s = min(
            1.0,
            float(np.min(np.where(ay > 0, upper / np.maximum(ay, 1e-300), lower / np.minimum(ay, -1e-300)))),
        )
        assert slp.value(s * y) <= r.value * (1 + 1e-12)


def test_refinement_holds_the_limits_at_every_time_and_beats_scaling(four_sphere_ascent):
    sw, limits, slp, _, r = four_sphere_ascent

    def scale(x):
        return continuous_scale(from_vector(x, 3), limits)

    scaled = slp.value(r.x * scale(r.x))
    refined = slp.refine(r.x, scale)
    assert 0 < slp.added_rows <= 3 * 2 * 2 * 3  # one row per violated lobe: at most 2K lobes per arm and limit
    lt_peak, dlt_peak = peak_values(from_vector(refined.x, 3), points=20000)
    assert np.max(lt_peak) <= 1 + 1e-12 and np.max(dlt_peak) <= RATE * (1 + 1e-12)
    assert check_limits(sw, from_vector(refined.x, 3), limits, 9600).largest_violation <= 1e-12
    assert scaled < refined.value <= r.value


@pytest.mark.parametrize("n, k", [(3, 1), (4, 3)])
def test_slp_and_ipopt_agree_and_the_result_records_both(n, k):
    sw = Swimmer.equal(n)
    s = settings(n - 1, harmonics=k, starts=3)
    r = optimise(sw, s, workers=1)
    assert r.method in ("slp", "slp+ipopt")
    check = r.method_check
    assert check is not None and check["agrees"] and check["kkt_residual"] <= 1e-9
    # both scaled to hold the limits at every time: IPOPT on the collocation grid finds no better stroke
    assert check["value"] <= check["sequential_lp_value"] * (1 + 1e-6)
    assert check["relative_difference"] <= 1e-6
    ipopt = optimise(sw, OptimiseSettings(**{**s.__dict__, "method": "ipopt"}), workers=1)
    assert ipopt.method == "ipopt" and ipopt.method_check is None
    assert r.value >= ipopt.value * (1 - 1e-8)  # equal to the solvers' tolerance, or higher after the refinement
    if k == 1:  # N = 3, K = 1: v = W_12 A^2 / 2 = 7/36 with the rate inactive (physics notes)
        assert r.value == pytest.approx(7 / 36, abs=1e-9)
    block = r.solver_block()
    assert block["method"] == r.method and block["method_check"] is check


def test_rung_stops_once_starts_agree_and_counts_distinct_optima():
    sw = Swimmer.equal(3)
    r = optimise(sw, settings(2, harmonics=1, starts=8, agree=2), workers=1)
    assert r.ladder[0]["stopped_early"] and r.ladder[0]["starts"] == len(r.starts) == 2
    assert r.ladder[0]["distinct_optima"] == 1
    full = optimise(sw, settings(2, harmonics=1, starts=8, agree=0), workers=1)
    assert len(full.starts) == 8 and not full.ladder[0]["stopped_early"]
    assert full.value == pytest.approx(r.value, rel=1e-12)
    out = StartsOutcome(best_value=3.0, usable_values=[3.0, 3.0 * (1 - 1e-8), 2.5, 2.5 * (1 + 1e-7), 1.0])
    assert out.distinct_optima == 3 and out.agreeing() == 2


def test_starts_that_reach_one_collocation_optimum_agree_though_their_scaled_values_differ():
    from optstroke.optimise.core.result import StartRecord

    def outcome(starts, by_solver_value=True):  # (kind, scaled value, collocation value), in order
        out = StartsOutcome(by_solver_value=by_solver_value)
        for i, (kind, value, raw) in enumerate(starts):
            out.records.append(StartRecord(3, i, kind, Status.OPTIMAL, "", value, 1, 0.0, raw))
            out.statuses.append(Status.OPTIMAL)
            out.usable_values.append(value)
            out.solver_values.append(raw)
            if value > out.best_value:
                out.best_value, out.best_solver_value = value, raw
        return out

    # time-shifted copies of one collocation optimum (0.2454), scaled by factors that depend on the grid
    shifted = [("warm", 0.2382, 0.2454), ("random", 0.2337, 0.2454), ("random", 0.2396, 0.24526)]
    out = outcome(shifted)
    assert out.best_value == 0.2396 and out.best_solver_value == 0.24526  # the best start is the best scaled one
    assert out.agreeing() == 1 and out.distinct_optima == 2 and not out.continuation_best()
    out = outcome(shifted[:2])
    assert out.agreeing() == 2 and out.distinct_optima == 1 and out.continuation_best()
    assert outcome(shifted[:2], by_solver_value=False).agreeing() == 1  # by the scaled values alone: no agreement
    # equal scaled values agree as before, whatever their collocation values
    assert outcome([("random", 0.19444, 0.19444), ("random", 0.19444, 0.20214)]).agreeing() == 2


def test_the_2_over_pi_rungs_stop_early_without_losing_the_optimum():
    """With 8 starts per rung (the default), the K = 7 and K = 15 rungs stopped only when their list ran out."""
    sw = Swimmer.equal(3)
    early = optimise(sw, settings(2, harmonics=15), workers=1)
    assert [r["starts"] for r in early.ladder][2:] == [5, 2] and all(r["stopped_early"] for r in early.ladder)
    every = optimise(sw, settings(2, harmonics=15, agree=0), workers=1)
    assert [r["starts"] for r in every.ladder] == [8, 8, 8, 8]
    assert early.value >= every.value * (1 - 1e-9)


def _one_and_two_workers(objective: str) -> tuple[list, list, int]:
    """Solve with one worker and with two (forked), in a process that may fork; the pools really started."""
    from contextlib import contextmanager

    from optstroke.optimise.core import multistart

    pools = []
    start_pool = multistart.start_pool

    @contextmanager
    def recording(*args, **kwargs):
        with start_pool(*args, **kwargs) as pool:
            pools.append(pool)
            yield pool

    sw = Swimmer.equal(4)
    rate = (RATE,) * 3 if objective == "velocity" else None
    s = OptimiseSettings(objective=objective, harmonics=2, amplitude=(1.0,) * 3, rate=rate, starts=4, agree=0)
    one = optimise(sw, s, workers=1)
    multistart.start_pool = recording
    try:
        two = optimise(sw, s, workers=2)
    finally:
        multistart.start_pool = start_pool
    runs = [
        (r.value, r.stroke.cos.tolist(), r.stroke.sin.tolist(), [x.value for x in r.starts])
        + ([x.iterations for x in r.starts],)
        for r in (one, two)
    ]
    return runs[0], runs[1], sum(pool is not None for pool in pools)


def _by_workers() -> dict[str, tuple[list, list, int]]:
    return {objective: _one_and_two_workers(objective) for objective in ("velocity", "efficiency")}


@pytest.fixture(scope="module")
def by_workers():
    """Both objectives solved in one single-threaded process (one interpreter start under xdist)."""
    from forkhelp import single_threaded

    return single_threaded(_by_workers)


@pytest.mark.parametrize("objective", ["velocity", "efficiency"])
def test_results_do_not_depend_on_the_number_of_workers(by_workers, objective):
    one, two, forked = by_workers[objective]
    assert forked >= 1  # the two-worker solve did run its starts in forked workers
    assert one == two  # value, stroke, and every start's value and iterations, exactly


def test_method_and_agree_keys_are_validated():
    base = {"swimmer": {"radii": [1.0] * 3, "arms": [1.0] * 2}}
    p = problem_from_dict({**base, "optimise": {"harmonics": 2, "rate": 1.3, "method": "ipopt", "agree": 0}})
    assert p.optimise is not None and p.optimise.method == "ipopt" and p.optimise.agree == 0
    with pytest.raises(ProblemError, match=r"optimise\.method"):
        problem_from_dict({**base, "optimise": {"method": "simplex"}})
    with pytest.raises(ProblemError, match=r"optimise\.method"):
        problem_from_dict({**base, "optimise": {"objective": "efficiency", "power": 1.0, "method": "slp"}})
    with pytest.raises(ProblemError, match=r"optimise\.agree"):
        problem_from_dict({**base, "optimise": {"agree": -1}})


def test_peak_values_find_the_maxima_between_grid_points():
    rng = np.random.default_rng(3)
    stroke = FourierStroke(rng.normal(size=(2, 6)), rng.normal(size=(2, 6)))
    lt_peak, dlt_peak = peak_values(stroke, points=64)  # a coarse grid: the Newton steps find the peaks
    lt, dlt = stroke.evaluate(np.linspace(0, 2 * np.pi, 400_000, endpoint=False))  # brute force
    assert lt_peak == pytest.approx(np.abs(lt).max(axis=1), rel=1e-9)
    assert dlt_peak == pytest.approx(np.abs(dlt).max(axis=1), rel=1e-9)
    assert np.all(lt_peak >= np.abs(lt).max(axis=1)) and np.all(dlt_peak >= np.abs(dlt).max(axis=1))


def test_arm_lps_in_threads_give_bitwise_the_same_solve(monkeypatch):
    """Nine spheres (8 arms, threads with the threshold lowered) against every arm LP in turn, and 2 workers."""
    from optstroke.optimise.leading import arm_lp

    sw = Swimmer((1.0, 1.2, 0.9, 1.1, 1.0, 0.8, 1.3, 1.0, 0.9), (1.0, 1.1, 0.9, 1.2, 1.0, 1.0, 0.8, 1.1))
    s = settings(8, harmonics=3, starts=3)
    import threading

    monkeypatch.setattr(arm_lp, "arm_threads", lambda: 2)
    monkeypatch.setattr(arm_lp, "THREAD_ARMS", 8)  # the threaded route at 8 arms
    before = threading.active_count()
    threaded = optimise(sw, s, workers=1)
    assert threading.active_count() == before  # no thread outlives its LPs: the process may still fork
    forked = optimise(sw, s, workers=2)
    monkeypatch.setattr(arm_lp, "THREAD_ARMS", 10**6)
    serial = optimise(sw, s, workers=1)
    for r in (threaded, forked):
        assert r.value == serial.value and str(r.status) == "optimal"
        assert np.array_equal(r.stroke.cos, serial.stroke.cos) and np.array_equal(r.stroke.sin, serial.stroke.sin)
        assert [x.iterations for x in r.starts] == [x.iterations for x in serial.starts]
        assert [g["peak_rows_added"] for g in r.ladder] == [g["peak_rows_added"] for g in serial.ladder]


def test_the_top_rung_needs_one_agreeing_start_fewer_after_a_winning_continuation():
    from optstroke.optimise.core.multistart import rung_agree
    from optstroke.optimise.core.result import StartRecord

    def outcome(kinds_values):
        out = StartsOutcome()
        for i, (kind, value) in enumerate(kinds_values):
            out.records.append(StartRecord(3, i, kind, Status.OPTIMAL, "", value, 1, 0.0))
            out.statuses.append(Status.OPTIMAL)
            out.usable_values.append(value)
            out.best_value = max(out.best_value, value)
        return out

    won = outcome([("warm", 2.0), ("random", 1.5), ("random", 2.0 * (1 - 1e-7))])
    lost = outcome([("warm", 2.0), ("random", 2.0 * (1 + 1e-5))])
    assert won.continuation_best() and not lost.continuation_best()
    assert not outcome([("random", 2.0)]).continuation_best()  # the first rung has no warm start
    assert rung_agree(3, True, True) == 2 and rung_agree(3, False, True) == 3 and rung_agree(3, True, False) == 3
    assert rung_agree(2, True, True) == 2 and rung_agree(0, True, True) == 0
    # in a solve: ten equal spheres, K = 7 (ladder 1, 3, 7) records the rule it applied per rung
    r = optimise(Swimmer.equal(10), settings(9, harmonics=7))
    assert [g["agree"] for g in r.ladder[:-1]] == [3, 3]
    below = [x for x in r.starts if x.harmonics == 3]
    best = max(x.value for x in below)
    warm_won = any(x.kind == "warm" and x.value >= best * (1 - 1e-6) for x in below)
    assert r.ladder[-1]["agree"] == (2 if warm_won else 3)


@pytest.mark.parametrize("n, k", [(3, 15), (6, 4)])
def test_sparse_forms_are_the_dense_forms_entry_for_entry(n, k):
    import scipy.sparse as sp

    from optstroke.optimise.leading.slp import csr_forms
    from optstroke.physics.line.leading_order import power_form, velocity_form

    sw = Swimmer(tuple(np.linspace(0.8, 1.3, n)), tuple(np.linspace(1.2, 0.9, n - 1)))
    for built, dense in zip(csr_forms(sw, k), (velocity_form(sw, k), power_form(sw, k)), strict=True):
        ref = sp.csr_matrix(dense)
        assert np.array_equal(built.indptr, ref.indptr) and np.array_equal(built.indices, ref.indices)
        assert np.array_equal(built.data, ref.data)  # bitwise: the solver's sums are unchanged
