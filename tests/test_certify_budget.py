"""Certificates keep their budget (issue 26, item 7): no LP runs past ``certify_seconds`` (an injected clock counts it,
never the wall), and a bound the certificate holds before its search (the N = 3 supremum over every K; the eigen
bound under a power budget) closes it at once when it meets the target gap, saying which bound did.

The case reported: N = 3, K = 15, efficiency, budget 60 s, ran 366 s and ended at a K-harmonic bound with a gap of
24 000 % while the all-K supremum gives 0.06 % from the start.
"""

from __future__ import annotations

import math

import pytest

from optstroke.app.solve import solve_problem
from optstroke.app.supremum import supremum_of
from optstroke.io.problem import problem_from_dict
from optstroke.optimise.certify import branch_and_bound as bb
from optstroke.optimise.certify import verified_lp
from optstroke.optimise.core.limits import Limits
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.dispatch import optimise
from optstroke.optimise.leading.eigen import velocity_per_power_bound
from optstroke.physics.line.swimmer import Swimmer


class LPClock:
    """A clock on which every LP takes one second (HiGHS's own time is not counted), and the starts of the LPs."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.now = 0.0
        self.starts: list[float] = []
        run = verified_lp.LPSolver.run

        def counted(solver):
            status = run(solver)
            if status[0] != "time_limit":  # it ran: the clock read before it is when it started
                self.starts.append(self.now)
                self.now += 1.0
            return status

        monkeypatch.setattr(verified_lp.LPSolver, "run", counted)

    def __call__(self) -> float:
        return self.now


def certified(swimmer: Swimmer, settings: OptimiseSettings, **kw) -> tuple[float, bb.Certificate]:
    best = optimise(swimmer, settings, workers=1)
    return best.value, bb.certify(swimmer, settings, best.value, best.extra.get("collocation_value"), **kw)


@pytest.mark.parametrize(
    ("swimmer", "objective", "k", "rate", "budget"),
    [
        (Swimmer.equal(3), "efficiency", 15, None, 5.0),  # the reported case: its root alone took 161 s at 5 s
        (Swimmer((1.0, 0.8, 1.2, 1.0), (1.0, 1.1, 0.9)), "velocity", 3, 1.3, 4.0),
        (Swimmer((1.0, 0.8, 1.2, 1.0), (1.0, 1.1, 0.9)), "efficiency", 2, None, 7.0),
    ],
    ids=["N3-efficiency-K15", "N4-velocity-K3", "N4-efficiency-K2"],
)
def test_no_lp_starts_after_the_budget(monkeypatch, swimmer, objective, k, rate, budget):
    """At one (counted) second an LP, the certificate stops within its budget plus the LP under way; the bound it
    reports is still a bound (it encloses the solve's optimum)."""
    clock = LPClock(monkeypatch)
    amplitude = (1.0,) * swimmer.n_arms
    settings = OptimiseSettings(
        objective=objective, harmonics=k, amplitude=amplitude, rate=None if rate is None else (rate,) * swimmer.n_arms,
        certify=True, certify_seconds=budget, certify_gap=1e-9,
    )  # fmt: skip
    value, cert = certified(swimmer, settings, clock=clock)
    assert clock.starts and max(clock.starts) < budget  # every LP began inside the budget
    assert cert.seconds <= budget + 1.0 and cert.stopped_by in ("time", "gap")
    assert cert.upper_bound >= value * (1 - 1e-9) and cert.closed_by == "branch_and_bound"


def test_the_highs_time_limit_is_the_time_left(monkeypatch):
    """HiGHS compares its time_limit with its run time summed over the instance's runs: the limit set is that sum
    plus what is left of the budget, so a long LP stops at the deadline too."""
    solver = verified_lp.LPSolver()
    solver.deadline, solver.clock = 10.0, lambda: 7.5
    set_to = {}
    original = solver.h.setOptionValue
    monkeypatch.setattr(
        solver.h, "setOptionValue", lambda name, value: set_to.update({name: value}) or original(name, value)
    )
    monkeypatch.setattr(solver.h, "getRunTime", lambda: 100.0)
    monkeypatch.setattr(solver.h, "run", lambda: None)
    solver.run()
    assert set_to["time_limit"] == pytest.approx(102.5, rel=1e-12)
    solver.clock = lambda: 10.0
    assert solver.run() == ("time_limit", None, None)  # past the deadline: no LP at all


@pytest.mark.parametrize(
    ("swimmer", "objective", "k", "rate", "target"),
    [
        (Swimmer.equal(3), "efficiency", 15, None, 0.01),  # the reported case: 0.06 %
        (Swimmer((1.2, 1.0, 0.9), (1.1, 1.0)), "efficiency", 10, None, 0.01),
        (Swimmer.equal(3), "efficiency", 12, 1.1, 0.01),
        (Swimmer((1.0, 1.3, 0.8), (1.0, 1.2)), "velocity", 15, 4 / math.pi, 0.02),
    ],
    ids=["N3-efficiency-K15", "unequal-efficiency-K10", "efficiency-K12-rate", "unequal-velocity-K15-rate"],
)
def test_the_three_sphere_supremum_closes_the_certificate_at_once(swimmer, objective, k, rate, target):
    """Held from the start, the all-K supremum (a bound for this K too) ends the certificate before any LP when it
    meets the gap; the certificate says so, and its bound is the supremum, not the branch-and-bound's."""
    settings = OptimiseSettings(
        objective=objective, harmonics=k, amplitude=(1.0, 1.0), rate=None if rate is None else (rate, rate),
        certify=True, certify_gap=target,
    )  # fmt: skip
    limits = Limits.for_swimmer(swimmer, settings.amplitude, settings.rate, None)
    sup = supremum_of(swimmer, objective, limits)
    assert sup is not None and sup.value is not None
    value, cert = certified(swimmer, settings, bounds={"supremum": sup.value})
    gap = (sup.value - value) / value
    assert 0 <= gap <= target, gap  # the case: the supremum meets the gap
    assert cert.closed_by == "supremum" and cert.nodes == 0 and cert.stopped_by == "gap" and cert.target_reached
    assert cert.upper_bound == pytest.approx(sup.value, rel=2e-9) and cert.upper_bound >= sup.value
    assert cert.gap == pytest.approx(gap, abs=2e-9 * sup.value / value)  # the bound carries a 1e-9 margin
    block = cert.to_dict()
    assert block["closed_by"] == "supremum" and "every K" in block["method"] and "at all times" in block["bounds"]


def test_the_eigen_bound_of_a_power_budget_closes_the_certificate_at_once():
    """Under a power budget P alone (amplitude far from binding) the velocity optimum is lambda_max P: the eigen bound
    the certificate holds meets any gap before the search; another swimmer's efficiency is bounded by rho lambda^2 P."""
    swimmer = Swimmer((1.0, 0.7, 1.3, 1.0, 0.9), (1.0, 1.2, 0.8, 1.1))
    lam = velocity_per_power_bound(swimmer).velocity_per_power
    settings = OptimiseSettings(
        objective="velocity", harmonics=2, amplitude=(50.0,) * 4, power=0.3, certify=True, certify_gap=1e-6
    )
    value, cert = certified(swimmer, settings)
    assert value == pytest.approx(lam * 0.3, rel=1e-7)
    assert cert.closed_by == "eigen" and cert.nodes == 0 and cert.target_reached
    assert cert.upper_bound == pytest.approx(lam * 0.3, rel=1e-8) and cert.upper_bound >= value
    other = Swimmer((1.0, 1.2, 0.9), (1.0, 0.9))
    eff = OptimiseSettings(objective="efficiency", harmonics=1, amplitude=(1.0, 1.0), power=0.2, certify=True)
    held = bb.held_eigen_bound(other, eff)
    assert held == pytest.approx(other.rho * velocity_per_power_bound(other).velocity_per_power ** 2 * 0.2, rel=1e-11)


def test_a_held_bound_that_misses_the_gap_leaves_the_search_to_run_and_caps_its_bound():
    swimmer = Swimmer.equal(3)
    settings = OptimiseSettings(objective="velocity", harmonics=1, amplitude=(1.0, 1.0), certify=True)
    value, cert = certified(swimmer, settings, bounds={"supremum": 10.0})  # a valid but loose bound
    assert cert.nodes > 0 and cert.closed_by == "branch_and_bound" and cert.upper_bound < 10.0
    assert cert.upper_bound >= 7 / 36 * (1 - 1e-9) and cert.gap <= 0.01
    with pytest.raises(ValueError, match="unknown held bounds"):
        bb.certify(swimmer, settings, value, bounds={"guess": 1.0})


def test_the_certificate_reports_its_progress():
    swimmer = Swimmer((1.0, 0.8, 1.2, 1.0), (1.0, 1.1, 0.9))
    settings = OptimiseSettings(
        objective="velocity", harmonics=2, amplitude=(1.0,) * 3, rate=(1.3,) * 3, certify=True, certify_seconds=3
    )
    events: list[bb.CertifyProgress] = []
    with bb.observe_certificates(events.append):
        _, cert = certified(swimmer, settings)
    assert events and events[-1].done and not any(e.done for e in events[:-1])
    assert [e.nodes for e in events] == sorted(e.nodes for e in events) and events[-1].nodes == cert.nodes
    assert events[-1].upper_bound == cert.upper_bound
    line = events[0].line()
    assert line.startswith("certify: ") and "nodes, bound" in line and f"of {settings.certify_seconds:g} s" in line


def test_solve_certify_hands_the_supremum_to_the_certificate():
    """Through solve: the supremum block the solve reports is the bound the certificate holds."""
    raw = {
        "swimmer": {"radii": [1.0, 1.0, 1.0], "arms": [1.0, 1.0]},
        "optimise": {"objective": "efficiency", "harmonics": 12, "amplitude": 1.0, "certify": True, "starts": 2},
    }
    data, _ = solve_problem(problem_from_dict(raw), cross_check=False, workers=1)
    cert = data["certificate"]
    assert cert["closed_by"] == "supremum" and cert["nodes"] == 0 and cert["target_reached"]
    assert cert["upper_bound"] == pytest.approx(data["supremum"]["value"], rel=2e-9)
    assert cert["held_bounds"] == {"supremum": pytest.approx(data["supremum"]["value"], rel=2e-9)}
    assert cert["gap"] == pytest.approx(cert["all_k_gap"], abs=2e-9)


def test_the_progress_line_is_redrawn_on_a_terminal_and_sparse_elsewhere():
    import io

    from optstroke.io.progress import CERTIFY_LINE_SECONDS, CertifyLine

    def event(nodes: int, seconds: float, done: bool = False) -> bb.CertifyProgress:
        return bb.CertifyProgress(nodes, 0.25, 0.05, 0.01, seconds, 60.0, done)

    tty = io.StringIO()
    line = CertifyLine(tty, tty=True)
    for e in (event(1, 0.1), event(5, 0.4), event(9, 0.9, done=True)):
        line(e)
    text = tty.getvalue()
    assert "\n" not in text and text.count("\r") == 4 and "certify: 5 nodes" in text and text.endswith("\r")
    plain = io.StringIO()
    line = CertifyLine(plain, tty=False)
    seconds = [0.5, CERTIFY_LINE_SECONDS - 0.1, CERTIFY_LINE_SECONDS + 0.1, 2 * CERTIFY_LINE_SECONDS + 0.2]
    for i, s in enumerate(seconds):
        line(event(i, s))
    line(event(9, 30.0, done=True))
    assert plain.getvalue().splitlines() == [event(2, seconds[2]).line(), event(3, seconds[3]).line()]
