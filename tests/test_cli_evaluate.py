"""``optimise-stroke evaluate`` through a subprocess, and every bad-input class (in this process through
``cli.main``, the same code without twenty interpreter starts; two of them through a subprocess too)."""

from __future__ import annotations

import json
import math

import pytest
from clihelp import ROOT, assert_refused, run_cli, run_here

GOOD = """
[swimmer]
radii = [1.0, 1.0, 1.0]
arms = [1.0, 1.0]
eps = 0.1
delta = 0.1
[stroke]
phases = [1.5708, 0.0]
amplitudes = [1.0, 1.0]
"""


def _write(tmp_path, text, name="p.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_evaluate_json_has_required_blocks(tmp_path):
    proc = run_here("evaluate", str(_write(tmp_path, GOOD)), "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)  # exactly one JSON object
    a = data["asymptotic"]
    assert a["velocity_coefficient"] == pytest.approx(7 / 36 * math.sin(1.5708), rel=1e-12)
    assert a["velocity"] == pytest.approx(0.1**3 * a["velocity_coefficient"], rel=1e-12)
    assert a["efficiency"] == pytest.approx(0.1**4 * a["efficiency_coefficient"], rel=1e-12)
    assert data["swimmer"]["radii"] == [1.0, 1.0, 1.0]
    assert set(data["exact"]) >= {"friction", "oseen", "rpy"}
    assert list(tmp_path.iterdir()) == [tmp_path / "p.toml"]  # nothing written


def test_evaluate_without_scales_omits_physical_values(tmp_path):
    text = GOOD.replace("eps = 0.1\n", "").replace("delta = 0.1\n", "")
    proc = run_here("evaluate", str(_write(tmp_path, text)), "--json")
    a = json.loads(proc.stdout)["asymptotic"]
    assert "velocity" not in a and "efficiency" not in a
    assert "exact" not in json.loads(proc.stdout)


def test_evaluate_fourier_stroke_text(tmp_path):
    text = """
[swimmer]
radii = [1.0, 2.0, 1.0, 0.5]
arms = [1.0, 1.5, 0.7]
[stroke]
cos = [[1.0, 0.0], [0.0, 0.5], [0.2, 0.1]]
sin = [[0.0, 0.3], [1.0, 0.0], [0.0, 0.0]]
"""
    proc = run_here("evaluate", str(_write(tmp_path, text)))
    assert proc.returncode == 0, proc.stderr
    assert "velocity coefficient" in proc.stdout


def test_shipped_problem_evaluates():
    proc = run_cli("evaluate", "problems/three-sphere-harmonic.toml", "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["asymptotic"]["velocity_coefficient"] == pytest.approx(7 / 36, rel=1e-12)


BAD = [
    ("broken toml", "[swimmer\nradii = [1,1,1]", ("broken TOML",)),
    ("missing swimmer", "[stroke]\nphases=[0,0]", ("swimmer", "missing")),
    ("missing key", "[swimmer]\nradii=[1,1,1]\n", ("swimmer.arms", "missing")),
    ("typo key", "[swimmer]\nradi=[1,1,1]\narms=[1,1]\n", ("swimmer.radi", "did you mean 'radii'")),
    ("typo table", "[swimer]\nradii=[1,1,1]\n", ("swimer", "did you mean 'swimmer'")),
    ("typo stroke key", GOOD.replace("amplitudes", "amplitude"), ("stroke.amplitude", "amplitudes")),
    ("wrong arm count", "[swimmer]\nradii=[1,1,1]\narms=[1]\n[stroke]\nphases=[0,1]", ("swimmer.arms", "2")),
    ("two spheres", "[swimmer]\nradii=[1,1]\narms=[1]\n[stroke]\nphases=[0]", ("swimmer.radii", "at least 3")),
    ("negative radius", "[swimmer]\nradii=[1,-1,1]\narms=[1,1]\n[stroke]\nphases=[0,1]", ("swimmer.radii[1]",)),
    ("zero arm", "[swimmer]\nradii=[1,1,1]\narms=[1,0]\n[stroke]\nphases=[0,1]", ("swimmer.arms[1]", "positive")),
    ("nan arm", "[swimmer]\nradii=[1,1,1]\narms=[nan,1]\n[stroke]\nphases=[0,1]", ("swimmer.arms[0]", "finite")),
    ("inf radius", "[swimmer]\nradii=[1,inf,1]\narms=[1,1]\n[stroke]\nphases=[0,1]", ("swimmer.radii[1]",)),
    ("string radius", "[swimmer]\nradii=[1,'a',1]\narms=[1,1]\n[stroke]\nphases=[0,1]", ("swimmer.radii[1]",)),
    ("phase count", "[swimmer]\nradii=[1,1,1]\narms=[1,1]\n[stroke]\nphases=[0,1,2]", ("stroke.phases", "2")),
    (
        "ragged fourier",
        "[swimmer]\nradii=[1,1,1]\narms=[1,1]\n[stroke]\ncos=[[1,0],[1]]\nsin=[[0,0],[0,0]]",
        ("stroke.cos[1]",),
    ),
    (
        "fourier shapes",
        "[swimmer]\nradii=[1,1,1]\narms=[1,1]\n[stroke]\ncos=[[1,0],[1,0]]\nsin=[[0],[0]]",
        ("stroke.sin",),
    ),
    ("no stroke", "[swimmer]\nradii=[1,1,1]\narms=[1,1]\n", ("stroke", "missing")),
    ("negative eps", GOOD.replace("eps = 0.1", "eps = -0.1"), ("swimmer.eps",)),
    (
        "contact",
        GOOD.replace("eps = 0.1", "eps = 0.95").replace("delta = 0.1", "delta = 0.3"),
        ("on arm 2", "touch", "tau ="),
    ),
]


@pytest.mark.parametrize(("name", "text", "fragments"), BAD, ids=[b[0] for b in BAD])
def test_bad_input_is_refused_in_one_line(tmp_path, name, text, fragments):
    path = _write(tmp_path, text)
    assert_refused(run_here("evaluate", str(path), "--json"), *fragments)
    assert list(tmp_path.iterdir()) == [path]


@pytest.mark.parametrize("name", ["broken toml", "contact"])
def test_bad_input_is_refused_in_one_line_by_the_real_entry_point(tmp_path, name):
    _, text, fragments = next(b for b in BAD if b[0] == name)
    path = _write(tmp_path, text)
    assert_refused(run_cli("evaluate", str(path), "--json"), *fragments)
    assert list(tmp_path.iterdir()) == [path]


def test_missing_file_is_refused(tmp_path):
    assert_refused(run_here("evaluate", str(tmp_path / "nope.toml")), "no such file")


def test_binary_file_is_refused(tmp_path):
    path = tmp_path / "junk.toml"
    path.write_bytes(b"\xff\xfe\x00garbage\x80")
    assert_refused(run_here("evaluate", str(path)), "UTF-8")


def test_help_shows_example():
    proc = run_here("evaluate", "--help")
    assert proc.returncode == 0 and "example" in proc.stdout
    top = run_here("--help")
    assert "examples" in top.stdout and "exit status" in top.stdout


def test_problems_lists_shipped_files():
    proc = run_cli("problems", cwd=ROOT)
    assert proc.returncode == 0
    assert "three-sphere-harmonic.toml" in proc.stdout


def test_text_output_of_a_resting_stroke_shows_every_model(tmp_path):
    text = GOOD.replace("amplitudes = [1.0, 1.0]", "amplitudes = [0.0, 0.0]")
    proc = run_here("evaluate", str(_write(tmp_path, text)))
    assert proc.returncode == 0, proc.stderr
    for model in ("friction", "oseen", "rpy"):
        assert any(line.strip().startswith(model) for line in proc.stdout.splitlines())
