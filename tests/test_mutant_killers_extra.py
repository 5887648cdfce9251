"""Tests that fail on mutants of tests/mutation/mutants.toml the suite let through (issue 24 item 4).

Each is written against an independent value (a hand computation, numpy on a dense grid, a closed form) and
sits near the edge of the rule it pins: Oseen's validity threshold, the collocation rows' rate bound, the status
of an acceptable-level solve and of a multistart with one failed start, the exact-peak re-check of a written
stroke, the square loop's correlation at an amplitude other than 1, and the output rules (a failed atomic write
leaves nothing; a marked folder holding a folder optstroke did not write is not optstroke's).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from optstroke import OptimiseSettings, Swimmer, optimise
from optstroke.app import solve as solve_module
from optstroke.io.output import MARKER, ownership, remove_owned, write_marker, write_text_atomic
from optstroke.io.problem import problem_from_dict
from optstroke.optimise.core.limits import Limits, linear_constraints
from optstroke.optimise.core.result import FINE_FACTOR
from optstroke.optimise.core.status import Status
from optstroke.optimise.leading.slp import SequentialLP
from optstroke.physics.line.exact import model_validity
from optstroke.physics.stroke import FourierStroke, harmonic_stroke

# N = 3 equal spheres, unit arms: W_12 = 2 R^3 (1/L_12^2 + 1/L_23^2 - 1/L_13^2) / rho^2 = 2 (1 + 1 - 1/4) / 9
W12_EQUAL_THREE = 2 * (1 + 1 - 1 / 4) / 9


def oseen_smallest_eigenvalue(n: int, delta: float) -> float:
    """Smallest eigenvalue of ``I + delta / l_ij`` (equal spheres, unit arms, at rest), by numpy from the formula."""
    x = np.arange(n, dtype=float)
    dist = np.abs(x[:, None] - x[None, :])
    coupling = np.where(dist > 0, delta / np.where(dist > 0, dist, 1.0), 0.0)
    return float(np.linalg.eigvalsh(np.eye(n) + coupling)[0])


@pytest.mark.parametrize("delta, valid", [(0.7021, True), (0.7179, False)])
def test_oseen_is_valid_down_to_a_smallest_eigenvalue_of_one_tenth(delta, valid):
    """Four spheres near contact (c = delta / L < 3/4): Oseen's smallest eigenvalue just above and below 0.1."""
    lam = oseen_smallest_eigenvalue(4, delta)
    assert abs(lam - 0.1) < 0.012 and (lam > 0.1) is valid  # the two cases straddle the documented threshold
    sw = Swimmer.equal(4, 1e-6, delta)  # a stroke of 1e-6 L: the shape stays at rest to 1e-6
    check = model_validity(sw, harmonic_stroke([0.0, 1.0, 2.0]), "oseen")
    assert check.smallest_eigenvalue == pytest.approx(lam, abs=1e-5)
    assert check.valid is valid


@pytest.mark.parametrize(
    "arm, cos, holds",
    [
        (0, (0.0, 0.0, 0.0, 0.0, 0.3), True),  # |lt| 0.3 <= 1, |dlt| 1.5 <= 3: within, though |dlt| > amplitude
        (0, (0.0, 0.0, 0.0, 0.0, 0.7), False),  # |dlt| 3.5 > 3
        (1, (0.0, 0.0, 0.28, 0.0, 0.0), True),  # arm 2: -0.3 <= lt <= 0.5 (contact, amplitude), |dlt| 0.84 <= 1
        (1, (0.0, 0.55, 0.0, 0.0, 0.0), False),  # |lt| 0.55 > 0.5
        (1, (0.0, 0.0, 0.32, 0.0, 0.0), False),  # |lt| 0.32 <= 0.5, |dlt| 0.96 <= 1, but lt < -0.3 (contact)
    ],
)
def test_collocation_rows_hold_exactly_when_the_limits_hold_at_the_points(arm, cos, holds):
    """The rows ``lb <= A x <= ub`` against numpy's lt and dlt at the collocation times, for per-arm limits."""
    points, k = 64, 5
    limits = Limits(np.array([1.0, 0.5]), np.array([3.0, 1.0]), None, np.array([-5.0, -0.3]))
    a = np.zeros((2, k))
    a[arm] = cos
    stroke = FourierStroke(a, np.zeros((2, k)))
    tau = 2 * np.pi * np.arange(points) / points
    lt = np.array([sum(c * np.cos((j + 1) * tau) for j, c in enumerate(row)) for row in a])
    dlt = np.array([sum(-(j + 1) * c * np.sin((j + 1) * tau) for j, c in enumerate(row)) for row in a])
    low = np.maximum(-limits.amplitude, limits.lowest)[:, None]
    independent = bool(
        np.all(lt <= limits.amplitude[:, None] + 1e-12)
        and np.all(lt >= low - 1e-12)
        and np.all(np.abs(dlt) <= limits.rate[:, None] + 1e-12)
    )
    assert independent is holds
    rows, lb, ub = linear_constraints(limits, k, points)
    x = np.concatenate([stroke.cos, stroke.sin], axis=1).ravel()
    values = rows @ x
    assert bool(np.all(values >= lb - 1e-12) and np.all(values <= ub + 1e-12)) is holds


def _patched_solve(monkeypatch, outcome):
    """SequentialLP.solve through ``outcome(call, x, status, ret, its, secs)``, ``call`` counting from 1."""
    original = SequentialLP.solve
    calls = {"n": 0}

    def solve(self, x0):
        calls["n"] += 1
        return outcome(calls["n"], *original(self, x0))

    monkeypatch.setattr(SequentialLP, "solve", solve)
    return calls


def _three_sphere_k1(starts: int):
    settings = OptimiseSettings(harmonics=1, amplitude=(1.0, 1.0), rate=(4 / math.pi,) * 2, starts=starts)
    return optimise(Swimmer.equal(3), settings, workers=1)


def test_an_acceptable_level_solve_counts_as_success_and_keeps_its_value(monkeypatch):
    _patched_solve(monkeypatch, lambda n, x, st, ret, its, s: (x, Status.OPTIMAL_INACCURATE, "acceptable", its, s))
    r = _three_sphere_k1(starts=2)
    assert r.status is Status.OPTIMAL_INACCURATE and r.status.success  # docs/outputs.md: exit status 0
    # K = 1, rate inactive: the loop lt = A (cos, sin), <lt_1 dlt_2/dtau> = A^2 / 2
    assert r.value == pytest.approx(W12_EQUAL_THREE / 2, rel=1e-9)


def test_the_best_start_decides_the_status(monkeypatch):
    def first_fails(n, x, status, ret, its, secs):
        if n == 1:
            return np.full_like(x, np.nan), Status.SOLVER_ERROR, "Invalid_Number_Detected", its, secs
        return x, status, ret, its, secs

    calls = _patched_solve(monkeypatch, first_fails)
    r = _three_sphere_k1(starts=3)
    assert calls["n"] >= 2 and r.status is Status.OPTIMAL
    assert r.value == pytest.approx(W12_EQUAL_THREE / 2, rel=1e-9)


def test_a_stroke_that_holds_on_the_fine_grid_but_not_between_its_points_is_not_written(monkeypatch):
    """The K = 4 harmonic of amplitude 1 / cos(pi / M) peaking midway between the M fine-grid points."""
    k = 4
    settings = OptimiseSettings(harmonics=k, amplitude=(1.0, 1.0), rate=(100.0, 100.0))
    fine = FINE_FACTOR * settings.collocation_points_for(k)
    shift = k * np.pi / fine  # cos(k tau - shift): the peaks fall at tau = pi / M (mod 2 pi / k), between points
    amp = 1.0 / math.cos(k * np.pi / fine) * (1 - 1e-13)
    cos, sin = np.zeros((2, k)), np.zeros((2, k))
    cos[0, k - 1], sin[0, k - 1] = amp * math.cos(shift), amp * math.sin(shift)
    cos[1, 0] = 0.5
    stroke = FourierStroke(cos, sin)
    tau_fine = 2 * np.pi * np.arange(fine) / fine
    assert np.max(np.abs(amp * np.cos(k * tau_fine - shift))) <= 1.0  # holds at every fine-grid point ...
    dense = np.linspace(0, 2 * np.pi, 2_000_001)
    assert np.max(np.abs(amp * np.cos(k * dense - shift))) - 1 > 2e-5  # ... and breaks the limit between them

    real = solve_module.optimise

    def replaced(swimmer, s, *args, **kwargs):
        result = real(swimmer, s, *args, **kwargs)
        clean = {**result.check, "largest_violation": 0.0}
        return dataclasses.replace(result, stroke=stroke, check=clean)

    monkeypatch.setattr(solve_module, "optimise", replaced)
    raw = {
        "swimmer": {"radii": [1.0, 1.0, 1.0], "arms": [1.0, 1.0]},
        "optimise": {"harmonics": k, "amplitude": 1.0, "rate": 100.0, "starts": 1},
    }
    data, _ = solve_module.solve_problem(problem_from_dict(raw), cross_check=False)
    assert data["constraint_check"]["largest_violation"] <= 1e-9  # the fine grid alone lets it through
    assert data["stroke"] is None and data["status"] == "infeasible" and data["success"] is False


def square_loop_correlation(side: float, samples: int = 4000) -> float:
    """``<x dy/dtau>`` of the square of side ``side`` centred at 0, run once counter-clockwise at uniform speed.

    Piecewise linear: the midpoint rule on samples that split every edge is exact.
    """
    h = side / 2
    corners = np.array([[h, -h], [h, h], [-h, h], [-h, -h], [h, -h]])
    t = (np.arange(samples) + 0.5) / samples * 4  # edge index plus fraction, at the midpoints
    edge, frac = t.astype(int), t % 1
    xy = corners[edge] + frac[:, None] * (corners[edge + 1] - corners[edge])
    velocity = (corners[edge + 1] - corners[edge]) * 4 / (2 * np.pi)  # each edge takes a quarter of 2 pi
    return float(np.mean(xy[:, 0] * velocity[:, 1]))


@pytest.mark.parametrize("amplitude", [0.5, 2.0])
def test_square_loop_correlation_at_an_amplitude_other_than_one(amplitude):
    raw = {
        "swimmer": {"radii": [1.0, 1.0, 1.0], "arms": [1.0, 1.0]},
        "optimise": {"harmonics": 1, "amplitude": amplitude, "rate": 4 * amplitude / math.pi},
    }
    problem = problem_from_dict(raw)
    stroke = harmonic_stroke([0.0, -math.pi / 2], amplitude)  # lt = A (cos, sin): <lt_1 dlt_2/dtau> = A^2 / 2
    block = solve_module.square_loop_comparison(problem, problem.require_optimise(), stroke)
    assert block is not None
    square = square_loop_correlation(2 * amplitude)
    assert block["square_loop_correlation"] == pytest.approx(square, rel=1e-12)
    tau = np.linspace(0, 2 * np.pi, 4096, endpoint=False)
    assert block["correlation"] == pytest.approx(np.mean(amplitude * np.cos(tau) * amplitude * np.cos(tau)), rel=1e-12)
    assert block["ratio"] == pytest.approx(amplitude**2 / 2 / square, rel=1e-12)  # pi / 4, whatever A


def test_a_failed_atomic_write_leaves_no_temporary_file_and_the_old_file(tmp_path):
    target = tmp_path / "result.json"
    target.write_text("old")
    with pytest.raises(UnicodeEncodeError):
        write_text_atomic(target, "new \udc80")  # a lone surrogate cannot be written as UTF-8
    assert [p.name for p in tmp_path.iterdir()] == ["result.json"] and target.read_text() == "old"


def test_a_marked_folder_holding_a_folder_optstroke_did_not_write_is_not_replaced(tmp_path):
    out = tmp_path / "out"
    (out / "figures").mkdir(parents=True)
    (out / "result.json").write_text("{}")
    (out / "figures" / "arms.png").write_text("")
    write_marker(out, ["result.json", "figures/arms.png"])
    assert ownership(out) is None
    (out / "thesis").mkdir()  # empty, and not listed by the marker
    assert "'thesis'" in (ownership(out) or "")
    assert not remove_owned(out) and (out / "thesis").is_dir() and (out / MARKER).exists()
