"""Phase sweeps: values against evaluate, maxima against solve, reports, local/parallel/Dask identity."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
from clihelp import ROOT, assert_refused, run_cli, run_here

from optstroke import harmonic_stroke
from optstroke.app.sweep import grid_axes, run_grid, run_sweep
from optstroke.app.sweep_report import sweep_problem, write_sweep
from optstroke.io.problem import problem_from_dict
from optstroke.optimise import optimise
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.physics.line.leading_order import leading_order
from optstroke.physics.stroke import phases_from_differences


def _problem(radii, arms, **sweep):
    return problem_from_dict({"swimmer": {"radii": radii, "arms": arms}, "sweep": sweep})


def test_sweep_values_equal_evaluate_at_sampled_points():
    problem = _problem([1.0, 1.7, 0.6, 1.2], [1.0, 0.8, 1.3], resolution=[17, 13], amplitudes=[1.0, 0.5, 0.8])
    settings = problem.sweep
    result = run_sweep(problem.swimmer, settings)
    axes = grid_axes(settings)
    rng = np.random.default_rng(0)
    for _ in range(25):
        i, j = rng.integers(17), rng.integers(13)
        stroke = harmonic_stroke(phases_from_differences([axes[0][i], axes[1][j]]), settings.amplitudes)
        lo = leading_order(problem.swimmer, stroke)
        assert result.velocity[i, j] == pytest.approx(lo.velocity_coefficient, abs=1e-13)
        assert result.power[i, j] == pytest.approx(lo.power_coefficient, rel=1e-13)
        assert result.efficiency[i, j] == pytest.approx(lo.efficiency_coefficient, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("objective", ["velocity", "efficiency"])
def test_refined_maxima_equal_phase_only_solve(objective):
    problem = _problem([1.0, 1.3, 0.9, 1.1], [1.0, 1.2, 0.9], resolution=40)
    result = run_sweep(problem.swimmer, problem.sweep)
    solved = optimise(
        problem.swimmer, OptimiseSettings(objective=objective, phase_only=True, amplitude=(1.0,) * 3, starts=8)
    )
    m = result.maxima[objective]
    assert m["value"] == pytest.approx(solved.value, rel=1e-9)
    np.testing.assert_allclose(m["phase_differences"], solved.phase_differences, atol=1e-5)
    assert m["grid_value"] <= m["value"] + 1e-15


def test_chunking_does_not_change_results():
    problem = _problem([1.0] * 5, [1.0] * 4, resolution=12)
    v1, p1 = run_grid(problem.swimmer, problem.sweep)
    small = problem_from_dict(
        {"swimmer": {"radii": [1.0] * 5, "arms": [1.0] * 4}, "sweep": {"resolution": 12, "chunk": 97}}
    ).sweep
    v2, p2 = run_grid(problem.swimmer, small)
    np.testing.assert_array_equal(v1, v2)
    np.testing.assert_array_equal(p1, p2)


def test_local_workers_and_dask_give_identical_arrays():
    distributed = pytest.importorskip("distributed")
    problem = problem_from_dict(
        {"swimmer": {"radii": [1.0, 1.2, 1.0, 0.8, 1.0], "arms": [1.0] * 4}, "sweep": {"resolution": 16, "chunk": 1000}}
    )
    v1, p1 = run_grid(problem.swimmer, problem.sweep)
    v2, p2 = run_grid(problem.swimmer, problem.sweep, workers=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        v3, p3 = run_grid(problem.swimmer, problem.sweep, dask_address=c.scheduler_address)
    for v, p in ((v2, p2), (v3, p3)):
        np.testing.assert_array_equal(v1, v)
        np.testing.assert_array_equal(p1, p)


@pytest.mark.parametrize(
    ("n", "extra"),
    [(3, {}), (4, {}), (5, {}), (4, {"ratio_arm": 2, "ratios": [0.5, 1.0, 1.5]})],
    ids=["N3", "N4", "N5", "N4-ratio"],
)
def test_reports_and_figures_are_written(tmp_path, n, extra):
    problem = _problem([1.0] * n, [1.0] * (n - 1), resolution=24 if n < 5 else 10, **extra)
    data, result = sweep_problem(problem)
    write_sweep(problem, data, result, tmp_path / "out", force=False)
    out = tmp_path / "out"
    for name in ("velocity.png", "efficiency.png", "report.md", "report.html", "result.json", "sweep.npz"):
        assert (out / name).stat().st_size > 500, name
    assert (out / "sweep.csv").exists() == (n <= 4)
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") == (3 if extra else 2)  # ratios.png for a ratio axis
    assert "Grid evaluation" in html and "<table" in html
    saved = np.load(out / "sweep.npz")
    np.testing.assert_array_equal(saved["velocity"], result.velocity)
    if not extra:
        assert "paper" in data and "comparison" in (out / "report.md").read_text()


def test_sweep_cli_json(tmp_path):
    out = tmp_path / "s"
    t0 = time.perf_counter()
    proc = run_cli("sweep", "problems/paper-sweep-N4.toml", "--out", str(out), "--json")
    elapsed = time.perf_counter() - t0
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert set(data["maxima"]) == {"velocity", "efficiency"}
    assert {"value", "phase_differences"} <= set(data["maxima"]["velocity"])
    # the grid's and the refinement's seconds (timed apart) lie within the sweep's, which lies within this call's
    assert 0 < data["seconds"] and 0 < data["refine_seconds"]
    assert data["seconds"] + data["refine_seconds"] <= data["seconds_total"] <= elapsed
    assert data == json.loads((out / "result.json").read_text())


BAD_SWEEPS = [
    ("resolution = 96", "resolution = 1", ("sweep.resolution",)),
    ("resolution = 96", "resolution = [10, 10, 10]", ("sweep.resolution", "one value per phase difference")),
    ("resolution = 96", "resolution = 96\nranges = [[1.0, 0.5], [0.0, 1.0]]", ("sweep.ranges[0]", "low < high")),
    ("resolution = 96", "resolution = 96\nratio_arm = 2", ("sweep.ratios", "together")),
    ("resolution = 96", "resolution = 96\nratio_arm = 7\nratios = [1.0]", ("sweep.ratio_arm",)),
    ("resolution = 96", "resolution = 5000", ("sweep.resolution", "from 2 to 4096")),
    ("resolution = 96", "resolutoin = 96", ("sweep.resolutoin", "did you mean 'resolution'")),
    ("amplitudes = 1.0", "amplitudes = [1.0, -1.0, 1.0]", ("sweep.amplitudes[1]",)),
]


@pytest.mark.parametrize(("old", "new", "fragments"), BAD_SWEEPS, ids=[b[1].split("\n")[-1] for b in BAD_SWEEPS])
def test_bad_sweep_input_is_refused(tmp_path, old, new, fragments):
    text = (
        "[swimmer]\nradii = [1.0, 1.0, 1.0, 1.0]\narms = [1.0, 1.0, 1.0]\n[sweep]\nresolution = 96\namplitudes = 1.0\n"
    )
    path = tmp_path / "p.toml"
    path.write_text(text.replace(old, new))
    proc = run_here("sweep", str(path), "--out", str(tmp_path / "out"))
    assert_refused(proc, *fragments)
    assert not (tmp_path / "out").exists()


def test_sweep_refuses_bad_workers(tmp_path):
    proc = run_here("sweep", str(ROOT / "problems/paper-sweep-N3.toml"), "--out", str(tmp_path / "o"), "--workers", "0")
    assert_refused(proc, "--workers")
    assert not (tmp_path / "o").exists()


def test_sweep_beyond_grid_limit_is_refused(tmp_path):
    text = (
        "[swimmer]\nradii = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\narms = [1.0, 1.0, 1.0, 1.0, 1.0]\n"
        "[sweep]\nresolution = 100\n"
    )
    path = tmp_path / "p.toml"
    path.write_text(text)
    assert_refused(run_cli("sweep", str(path), "--out", str(tmp_path / "o")), "sweep.resolution", "exceeds the limit")
