"""What a sweep writes at the size asked (issue 17, item 7) and its figures over amplitude ratios (issue 16,
item 10): CSV up to a size, float32 above one, uncompressed npz, every ratio drawn.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from matplotlib.figure import Figure

from optstroke.app import sweep_report
from optstroke.app.sweep_report import sweep_problem, write_sweep
from optstroke.io.problem import problem_from_dict


def sweep(n: int, resolution: int, **extra):
    spec = {"swimmer": {"radii": [1.0] * n, "arms": [1.0] * (n - 1)}, "sweep": {"resolution": resolution, **extra}}
    problem = problem_from_dict(spec)
    data, result = sweep_problem(problem)
    return problem, data, result


def test_small_sweeps_write_csv_and_float64(tmp_path):
    problem, data, result = sweep(4, 12)
    write_sweep(problem, data, result, tmp_path / "o", force=False)
    saved = np.load(tmp_path / "o" / "sweep.npz")
    assert saved["velocity"].dtype == np.float64 and np.array_equal(saved["velocity"], result.velocity)
    assert len((tmp_path / "o" / "sweep.csv").read_text().splitlines()) == 1 + 144
    written = json.loads((tmp_path / "o" / "result.json").read_text())
    assert written["output"] == {"csv": True, "dtype": "float64"}


def test_large_sweeps_leave_out_the_csv_store_float32_and_say_how_to_get_both(tmp_path, monkeypatch):
    monkeypatch.setattr(sweep_report, "CSV_MAX_POINTS", 100)
    monkeypatch.setattr(sweep_report, "FLOAT32_ABOVE", 100)
    problem, data, result = sweep(4, 12)  # 144 points: above both sizes
    write_sweep(problem, data, result, tmp_path / "o", force=False)
    out = tmp_path / "o"
    assert not (out / "sweep.csv").exists()
    saved = np.load(out / "sweep.npz")
    for name in ("velocity", "power", "efficiency"):
        assert saved[name].dtype == np.float32
        np.testing.assert_array_equal(saved[name], getattr(result, name).astype(np.float32))
        # seven significant digits: more than the figures and the six-digit tables show
        np.testing.assert_allclose(
            saved[name], getattr(result, name), rtol=1e-7, atol=1e-7 * np.abs(result.velocity).max()
        )
    plan = json.loads((out / "result.json").read_text())["output"]
    assert plan["csv"] is False and plan["dtype"] == "float32"
    assert "--csv" in plan["csv_note"] and "144 rows" in plan["csv_note"] and "--float64" in plan["dtype_note"]
    write_sweep(problem, data, result, tmp_path / "asked", force=False, csv_file=True, float64=True)
    assert (tmp_path / "asked" / "sweep.csv").exists()
    assert np.load(tmp_path / "asked" / "sweep.npz")["velocity"].dtype == np.float64
    assert json.loads((tmp_path / "asked" / "result.json").read_text())["output"] == {"csv": True, "dtype": "float64"}


def test_npz_is_uncompressed(tmp_path):
    import zipfile

    problem, data, result = sweep(4, 12)
    write_sweep(problem, data, result, tmp_path / "o", force=False)
    with zipfile.ZipFile(tmp_path / "o" / "sweep.npz") as z:
        assert {i.compress_type for i in z.infolist()} == {zipfile.ZIP_STORED}


@pytest.fixture
def drawn(monkeypatch):
    out: dict[str, Figure] = {}
    original = Figure.savefig

    def capture(self, path, *args, **kwargs):
        out[str(path).rsplit("/", 1)[-1]] = self
        return original(self, path, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", capture)
    return out


def test_a_ratio_sweep_draws_every_ratio(tmp_path, drawn, monkeypatch):
    from optstroke.app.parallel import forked

    monkeypatch.setattr(forked, "fork_is_safe", lambda: False)  # drawn here, where `drawn` sees the figures
    ratios = [0.5, 1.0, 1.5, 2.0]
    problem, data, result = sweep(3, 32, ratio_arm=2, ratios=ratios)
    write_sweep(problem, data, result, tmp_path / "n3", force=False)
    curves = [line for line in drawn["velocity.png"].axes[0].get_lines() if len(line.get_xdata()) == 32]
    assert len(curves) == len(ratios)
    for k, line in enumerate(curves):  # each curve is its ratio's column
        np.testing.assert_array_equal(line.get_ydata(), result.velocity[:, k])
    problem, data, result = sweep(4, 10, ratio_arm=2, ratios=ratios)
    write_sweep(problem, data, result, tmp_path / "n4", force=False)
    assert (tmp_path / "n4" / "ratios.png").exists()
    report = (tmp_path / "n4" / "report.md").read_text()
    assert "ratios.png" in report and "at each amplitude ratio of arm 2" in report
    for ax, name in zip(drawn["ratios.png"].axes, ("velocity", "efficiency"), strict=True):
        line = ax.get_lines()[0]
        np.testing.assert_array_equal(line.get_xdata(), ratios)
        np.testing.assert_allclose(line.get_ydata(), getattr(result, name).max(axis=(0, 1)), rtol=0, atol=0)


def _draw_with_prepared_children(folder: str) -> list[bool]:
    """In a single-threaded process: a 3-D sweep drawn by children prepared before it, and a 2-D one beside."""
    from pathlib import Path

    from optstroke.app.parallel.forked import Prepared
    from optstroke.app.solve_output import prepare_figures
    from optstroke.app.sweep_figures import objective_figure

    out = []
    for n in (5, 4):  # three phase differences, then two
        problem, data, result = sweep(n, 6)
        artists = [Prepared(prepare_figures) for _ in range(2)]
        assert all(a.pid is not None for a in artists)
        write_sweep(problem, data, result, Path(folder) / f"n{n}", force=False, artists=artists)
        out.append(all(a.pid is None for a in artists))  # used (or stopped) and reaped either way
        here = Path(folder) / f"here{n}"
        here.mkdir()
        for objective in ("velocity", "efficiency"):  # the same figure drawn in this process
            objective_figure(result, here, data, objective)
            out.append(
                (here / f"{objective}.png").read_bytes() == (Path(folder) / f"n{n}" / f"{objective}.png").read_bytes()
            )
    return out


def test_children_prepared_before_the_sweep_draw_its_figures(tmp_path):
    """optimise-stroke sweep forks two children that import matplotlib during the sweep (issue 17, item 7)."""
    from forkhelp import single_threaded

    assert single_threaded(_draw_with_prepared_children, str(tmp_path)) == [True] * 6
