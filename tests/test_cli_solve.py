"""``optimise-stroke solve`` through a subprocess: outputs, refusals and failure statuses."""

from __future__ import annotations

import json

import pytest
from clihelp import assert_refused, run_cli, run_here

from optstroke.io.output import is_optstroke_gif, write_marker

BASE = """
[swimmer]
radii = [1.0, 1.5, 0.8, 1.2]
arms = [1.0, 1.2, 0.9]
eps = 0.2
delta = 0.2
[optimise]
objective = "velocity"
harmonics = 3
amplitude = 1.0
rate = 1.3
starts = 2
"""


def _write(tmp_path, text):
    path = tmp_path / "p.toml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("solve")
    path = _write(tmp, BASE)
    out = tmp / "out"
    proc = run_cli("solve", str(path), "--out", str(out), "--json")
    return tmp, out, proc


def test_solve_writes_result_folder(solved):
    _, out, proc = solved
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data == json.loads((out / "result.json").read_text())
    for name in ("result.json", "stroke.csv", "arms.png", "loop.png", "positions.png"):
        assert (out / name).stat().st_size > 1000 or name == "stroke.csv"
    assert data["status"] == "optimal" and data["success"] is True
    assert len(data["stroke"]["cos"]) == 3 and len(data["stroke"]["cos"][0]) == 3
    assert data["solver"]["seconds"] > 0 and len(data["solver"]["starts"]) >= 2
    assert data["constraint_check"]["largest_violation"] <= 1e-12
    assert data["cross_checks"]["block_ascent"]["agrees"] is True
    assert data["cross_checks"]["velocity_per_power"] <= data["cross_checks"]["velocity_per_power_bound"]
    assert data["problem"]["as_given"]["optimise"]["rate"] == 1.3
    assert data["version"]
    header = (out / "stroke.csv").read_text().splitlines()[0]
    assert header == "tau,lt_1,lt_2,lt_3,dlt_1,dlt_2,dlt_3"


def test_evaluate_result_json_gives_the_blocks_that_solve_wrote(solved):
    """Issue 10, item 5: the result.json that solve wrote feeds back into evaluate."""
    from test_fuzz import run_main

    _, out, proc = solved
    data = json.loads(proc.stdout)
    code, stdout, stderr = run_main(["evaluate", str(out / "result.json"), "--json"])
    assert code == 0, stderr
    again = json.loads(stdout)
    assert again["swimmer"] == data["swimmer"] and again["stroke"] == data["stroke"]
    for key, value in data["asymptotic"].items():
        assert again["asymptotic"][key] == pytest.approx(value, rel=1e-12, abs=1e-15), key
    for model in ("friction", "oseen", "rpy"):
        for key in ("velocity", "power", "efficiency"):
            assert again["exact"][model][key] == pytest.approx(data["exact"][model][key], rel=1e-12), (model, key)
    # independently: the optimiser's value is the velocity coefficient of the stroke as stored
    assert again["asymptotic"]["velocity_coefficient"] == pytest.approx(data["value"], rel=1e-9)


def test_reported_coefficients_equal_evaluate_on_returned_stroke(solved):
    tmp, out, _ = solved
    data = json.loads((out / "result.json").read_text())
    text = BASE.split("[optimise]")[0] + "[stroke]\ncos = {}\nsin = {}\n".format(
        json.dumps(data["stroke"]["cos"]), json.dumps(data["stroke"]["sin"])
    )
    path = tmp / "evaluate.toml"
    path.write_text(text)
    proc = run_here("evaluate", str(path), "--json")
    assert proc.returncode == 0, proc.stderr
    ev = json.loads(proc.stdout)
    for key, value in data["asymptotic"].items():
        assert ev["asymptotic"][key] == pytest.approx(value, rel=1e-12), key
    assert data["value"] == pytest.approx(ev["asymptotic"]["velocity_coefficient"], rel=1e-12)
    for model in ("friction", "oseen", "rpy"):
        assert ev["exact"][model]["velocity"] == pytest.approx(data["exact"][model]["velocity"], rel=1e-12)


def test_existing_output_is_refused_and_untouched(solved):
    tmp, out, _ = solved
    before = (out / "result.json").read_bytes()
    proc = run_here("solve", str(tmp / "p.toml"), "--out", str(out))
    assert_refused(proc, "already exists", "--force")
    assert (out / "result.json").read_bytes() == before


def test_force_replaces_output(tmp_path):
    path = _write(tmp_path, BASE.replace("harmonics = 3", "harmonics = 1"))
    out = tmp_path / "out"
    out.mkdir()
    (out / "old.png").write_text("old")
    write_marker(out, ["old.png"])  # an earlier result folder that optstroke wrote
    proc = run_here("solve", str(path), "--out", str(out), "--force", "--no-cross-check", "--no-figures")
    assert proc.returncode == 0, proc.stderr
    assert not (out / "old.png").exists() and (out / "result.json").exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no staging debris


def test_ill_posed_velocity_is_refused(tmp_path):
    path = _write(tmp_path, BASE.replace("rate = 1.3\n", ""))
    proc = run_here("solve", str(path), "--out", str(tmp_path / "out"))
    assert_refused(proc, "optimise.rate", "optimise.power", "without limit")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("change", "fragments"),
    [
        (('objective = "velocity"', 'objective = "speed"'), ("optimise.objective",)),
        (("harmonics = 3", "harmonics = 0"), ("optimise.harmonics",)),
        (("harmonics = 3", "harmonics = 3.5"), ("optimise.harmonics", "integer")),
        (("rate = 1.3", "rate = -1"), ("optimise.rate", "positive")),
        (("rate = 1.3", "rate = [1.0, 1.0]"), ("optimise.rate", "one value per arm")),
        (("starts = 2", "stars = 2"), ("optimise.stars", "did you mean 'starts'")),
        (("amplitude = 1.0", "amplitude = nan"), ("optimise.amplitude", "finite")),
        (("delta = 0.2", "delta = 1.2"), ("swimmer.delta", "overlap at rest")),
    ],
)
def test_bad_optimise_input_is_refused(tmp_path, change, fragments):
    path = _write(tmp_path, BASE.replace(*change))
    proc = run_here("solve", str(path), "--out", str(tmp_path / "out"))
    assert_refused(proc, *fragments)
    assert not (tmp_path / "out").exists()


def test_missing_optimise_table_is_refused(tmp_path):
    path = _write(tmp_path, BASE.split("[optimise]")[0])
    assert_refused(run_here("solve", str(path), "--out", str(tmp_path / "o")), "optimise", "missing")


def test_not_converged_exits_3_with_honest_result(tmp_path):
    path = _write(tmp_path, BASE + "max_iter = 2\ncontinuation = false\n")
    out = tmp_path / "out"
    proc = run_here("solve", str(path), "--out", str(out), "--no-cross-check", "--no-figures")
    assert proc.returncode == 3
    data = json.loads((out / "result.json").read_text())
    assert data["status"] == "not_converged" and data["success"] is False
    assert "max_iter" in proc.stderr and "Traceback" not in proc.stderr
    assert data["constraint_check"]["largest_violation"] <= 1e-12  # best feasible point kept


def test_infeasible_exits_3(tmp_path):
    text = BASE.replace("harmonics = 3", "phase_only = true").replace("rate = 1.3", "power = 0.001")
    out = tmp_path / "out"
    proc = run_cli("solve", str(_write(tmp_path, text)), "--out", str(out))
    assert proc.returncode == 3
    assert json.loads((out / "result.json").read_text())["status"] == "infeasible"
    assert "limits conflict" in proc.stderr


def test_solve_help_has_example():
    proc = run_here("solve", "--help")
    assert proc.returncode == 0 and "example" in proc.stdout


def test_animate_writes_gif(solved):
    tmp, out, _ = solved
    gif = tmp / "swim.gif"
    proc = run_cli("animate", str(out / "result.json"), "--out", str(gif), "--periods", "1")
    assert proc.returncode == 0, proc.stderr
    from PIL import Image

    with Image.open(gif) as im:
        assert im.n_frames >= 10
    assert is_optstroke_gif(gif)  # marked, so that --force may replace it (and only it)
    assert_refused(run_here("animate", str(out / "result.json"), "--out", str(gif)), "already exists")


def test_animate_refuses_bad_result(tmp_path):
    bad = tmp_path / "r.json"
    bad.write_text("{not json")
    assert_refused(run_cli("animate", str(bad), "--out", str(tmp_path / "a.gif")), "JSON")
    bad.write_text(
        '{"version": "0.1", "swimmer": {"radii": [1, 1], "arms": [1]}, "stroke": {"cos": [[1]], "sin": [[0]]}}'
    )
    assert_refused(run_here("animate", str(bad), "--out", str(tmp_path / "a.gif")), "swimmer.radii")
    assert not (tmp_path / "a.gif").exists()
