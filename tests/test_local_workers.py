"""Sweep kernel and local workers: the running-product kernel against the direct sines, helper processes
that share memory give identical arrays, and helpers start only when they pay (issue 10, item 9)."""

from __future__ import annotations

import os
import time

import numpy as np
import pytest

from optstroke.app.parallel.local_workers import MIN_PARALLEL_SECONDS, plan_helpers, run_chunks, shared_array
from optstroke.app.sweep import evaluate_chunk, grid_axes, grid_values, sweep_task
from optstroke.io.problem import problem_from_dict
from optstroke.physics.line.leading_order import harmonic_coefficients
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import phases_from_differences


@pytest.mark.parametrize(
    ("radii", "arms", "sweep"),
    [
        ([1.0, 1.4, 0.7], [1.0, 1.3], {"resolution": 37, "amplitudes": [1.0, 0.6]}),
        ([1.0, 1.7, 0.6, 1.2], [1.0, 0.8, 1.3], {"resolution": [11, 9], "ratio_arm": 2, "ratios": [0.3, 1.0, 2.5]}),
        ([0.8, 1.1, 1.3, 0.9, 1.0, 0.9], [1.2, 0.7, 1.1, 1.0, 1.0], {"resolution": 6, "amplitudes": 0.7}),
    ],
    ids=["N3", "N4-ratio", "N6"],
)
def test_kernel_equals_direct_sines(radii, arms, sweep):
    """Every grid point against harmonic_coefficients (a sine and cosine per arm pair)."""
    settings = problem_from_dict({"swimmer": {"radii": radii, "arms": arms}, "sweep": sweep}).sweep
    swimmer = Swimmer(radii, arms)
    task = sweep_task(swimmer, settings)
    shape = tuple(a.size for a in task.axes) + (task.amplitudes.shape[0],)
    total = int(np.prod(shape))
    _, v, p = evaluate_chunk(task, 0, total)
    grids = np.meshgrid(*grid_axes(settings), np.arange(shape[-1]), indexing="ij")
    diffs = np.stack([g.ravel() for g in grids[:-1]], axis=-1)
    amps = task.amplitudes[grids[-1].ravel()]
    v_ref, p_ref = harmonic_coefficients(swimmer, phases_from_differences(diffs), amps)
    assert np.abs(v_ref).max() > 0.05  # a grid where the velocity is not trivially zero
    np.testing.assert_allclose(v, v_ref, rtol=0, atol=1e-13)
    np.testing.assert_allclose(p, p_ref, rtol=1e-13)
    # any sub-range gives the same numbers as the whole range
    _, v_part, p_part = evaluate_chunk(task, 5, total - 3)
    np.testing.assert_array_equal(v_part, v[5 : total - 3])
    np.testing.assert_array_equal(p_part, p[5 : total - 3])


@pytest.mark.parametrize("helpers", [1, 2])
def test_forced_helpers_give_identical_arrays(helpers):
    problem = problem_from_dict(
        {"swimmer": {"radii": [1.0, 1.2, 1.0, 0.8, 1.0], "arms": [1.0] * 4}, "sweep": {"resolution": 24, "chunk": 16}}
    )
    one = grid_values(problem.swimmer, problem.sweep)
    many = grid_values(problem.swimmer, problem.sweep, workers=helpers + 1, helpers=helpers)
    assert many.workers.helpers == helpers and one.workers.helpers == 0
    np.testing.assert_array_equal(one.velocity, many.velocity)
    np.testing.assert_array_equal(one.power, many.power)


def test_each_chunk_reported_once_and_a_dead_helper_is_covered():
    parent = os.getpid()
    out = shared_array(40)
    by_helper = shared_array(40, np.uint8)
    died = shared_array(40, np.uint8)

    def compute(i: int) -> None:
        if os.getpid() == parent:
            # the parent's first chunk waits until a helper has died (meanwhile the helpers alone take chunks, in
            # order, up to one of 3, 10, ...), however slowly a loaded machine starts them; 10 minutes at most
            for _ in range(300_000):
                if died.any():
                    break
                time.sleep(0.002)
        else:
            if i % 7 == 3:
                died[i] = 1
                os._exit(1)  # a helper dies before finishing this chunk
            by_helper[i] = 1
        out[i] = i * i + 1

    seen: list[int] = []
    plan = run_chunks(compute, list(range(40)), workers=3, on_done=seen.append, helpers=2)
    assert plan.helpers == 2
    assert by_helper.sum() > 0 and died.sum() > 0  # the helpers did take chunks, and one died
    assert sorted(seen) == list(range(40))
    np.testing.assert_array_equal(out, np.arange(40.0) ** 2 + 1)


def test_helpers_start_only_when_they_pay():
    long = 10 * MIN_PARALLEL_SECONDS
    assert plan_helpers(1, long, 2.0, 100).helpers == 0
    small = plan_helpers(4, 0.5 * MIN_PARALLEL_SECONDS, 2.0, 100)
    assert small.helpers == 0 and "one process" in small.reason
    busy = plan_helpers(4, long, 0.2, 100)
    assert busy.helpers == 0 and "no idle core" in busy.reason
    assert plan_helpers(4, long, 1.0, 100).helpers == 1
    assert plan_helpers(4, long, 8.0, 100).helpers == 3  # at most workers - 1
    assert plan_helpers(4, long, 8.0, 2).helpers == 1  # at most chunks - 1
    assert plan_helpers(2, long, 1.0, 1).helpers == 0


def test_starts_do_not_fork_from_a_multithreaded_process():
    """A fork while another thread holds a lock can hang the child: the multistart then runs in-process."""
    import threading

    from optstroke.optimise.core.multistart import fork_is_safe, start_pool

    stop = threading.Event()
    helper = threading.Thread(target=stop.wait)
    helper.start()
    try:
        assert not fork_is_safe()
        with start_pool(lambda x0: (x0, None, "", 0, 0.0), workers=2, n_starts=4) as pool:  # type: ignore[arg-type]
            assert pool is None
    finally:
        stop.set()
        helper.join()
