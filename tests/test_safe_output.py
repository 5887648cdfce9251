"""Output that never destroys data (issue 10, item 1): what ``--force`` may replace, checked before any work."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from clihelp import assert_refused, run_cli
from test_fuzz import run_main

from optstroke.io import output
from optstroke.io.output import MARKER, ownership, remove_owned, staged_output_dir, write_marker

PROBLEM = """
[swimmer]
radii = [1.0, 1.0, 1.0]
arms = [1.0, 1.0]
[optimise]
objective = "velocity"
harmonics = 1
amplitude = 1.0
starts = 1
[sweep]
resolution = 8
"""


@pytest.fixture
def problem(tmp_path: Path) -> Path:
    path = tmp_path / "p.toml"
    path.write_text(PROBLEM)
    return path


@pytest.fixture
def no_work(monkeypatch):
    """Fail loudly if a command gets as far as computing anything."""

    def refuse(*args, **kwargs):
        raise AssertionError("the computation started before --out was checked")

    import optstroke.app.frontier as frontier
    import optstroke.app.solve as solve
    import optstroke.app.sweep_report as sweep_report
    import optstroke.reproductions.registry as reproduce

    monkeypatch.setattr(solve, "solve_problem", refuse)
    monkeypatch.setattr(sweep_report, "sweep_problem", refuse)
    monkeypatch.setattr(frontier, "frontier_problem", refuse)
    for name in list(reproduce.REPRODUCTIONS):
        monkeypatch.setitem(reproduce.REPRODUCTIONS, name, refuse)


def _owned(folder: Path, files: dict[str, str]) -> Path:
    """A folder as optstroke writes it: the files and the marker that lists them."""
    folder.mkdir(parents=True)
    for name, text in files.items():
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_text(text)
    write_marker(folder, files)
    return folder


def _refused(code: int, stdout: str, stderr: str, *fragments: str) -> None:
    lines = stderr.strip().splitlines()
    assert code == 2, (code, stderr)
    assert len(lines) == 1 and "Traceback" not in stderr and stdout == "", stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])


@pytest.mark.parametrize("command", ["solve", "sweep", "frontier"])
def test_force_refuses_the_problem_file_and_its_folder(problem, command, no_work):
    before = problem.read_bytes()
    _refused(*run_main([command, str(problem), "--out", str(problem), "--force"]), "is the problem file")
    _refused(*run_main([command, str(problem), "--out", str(problem.parent), "--force"]), "holds the problem file")
    assert problem.read_bytes() == before and problem.is_file()


@pytest.mark.parametrize("command", ["solve", "sweep", "frontier"])
def test_force_refuses_a_folder_of_other_files(tmp_path, problem, command, no_work):
    precious = tmp_path / "precious"
    precious.mkdir()
    (precious / "a.txt").write_text("keep me")
    _refused(*run_main([command, str(problem), "--out", str(precious), "--force"]), "precious", "did not write")
    assert (precious / "a.txt").read_text() == "keep me"
    # a folder that optstroke wrote, with one file added by hand, is not optstroke's alone any more
    ours = _owned(tmp_path / "ours", {"result.json": "{}", "arms.png": ""})
    (ours / "notes.txt").write_text("mine")
    _refused(*run_main([command, str(problem), "--out", str(ours), "--force"]), "'notes.txt'")
    assert (ours / "notes.txt").read_text() == "mine"


def test_force_refuses_a_plain_file_and_a_symlink(tmp_path, problem, no_work):
    plain = tmp_path / "data.csv"
    plain.write_text("1,2\n")
    _refused(*run_main(["solve", str(problem), "--out", str(plain), "--force"]), "is a file")
    link = tmp_path / "link"
    link.symlink_to(_owned(tmp_path / "ours", {"result.json": "{}"}))
    _refused(*run_main(["solve", str(problem), "--out", str(link), "--force"]), "symbolic link")
    assert plain.read_text() == "1,2\n" and (tmp_path / "ours" / "result.json").exists()


@pytest.mark.parametrize("target", [".", "..", "cwd", "/", "home", "above-home"])
def test_force_refuses_current_and_home_folders_and_above(tmp_path, problem, monkeypatch, target, no_work):
    home = tmp_path / "home" / "user"
    work = tmp_path / "work" / "here"
    home.mkdir(parents=True)
    work.mkdir(parents=True)
    (work / "keep.txt").write_text("keep")
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.chdir(work)
    out = {"cwd": str(work), "home": "~", "above-home": str(home.parent)}.get(target, target)
    code, stdout, stderr = run_main(["solve", str(problem), "--out", out, "--force"])
    what = "the home folder" if "home" in target else "the current folder"
    _refused(code, stdout, stderr, what, "choose a new folder")
    assert (work / "keep.txt").read_text() == "keep"


@pytest.mark.parametrize("out", ["/proc/x", "/dev/null/x", "/proc/x/y/z"])
@pytest.mark.parametrize("command", ["solve", "sweep", "frontier"])
def test_unwritable_out_is_refused_before_any_work(problem, out, command, no_work):
    code, stdout, stderr = run_main([command, str(problem), "--out", out])
    _refused(code, stdout, stderr, out, "cannot be written")  # no_work: no solver, no figure was started


def test_unwritable_out_is_refused_from_the_shell(problem):
    proc = run_cli("solve", str(problem), "--out", "/proc/x")
    assert_refused(proc, "/proc/x", "cannot be written")


def test_probe_leaves_nothing_behind(tmp_path):
    output.check_output_dir(tmp_path / "a" / "b" / "out", force=False)
    assert list(tmp_path.iterdir()) == []


def test_reproduce_checks_every_target_before_any_work(tmp_path, no_work):
    results = tmp_path / "results"
    (results / "paper-notes").mkdir(parents=True)
    (results / "paper-notes" / "mine.txt").write_text("mine")
    code, stdout, stderr = run_main(["reproduce", "--results", str(results), "--force"])
    _refused(code, stdout, stderr, "--results", "paper-notes", "'mine.txt'")
    _refused(*run_main(["reproduce", "paper-notes", "--results", "/proc/r"]), "cannot be written")
    problems = results / "two-over-pi" / "problems"
    problems.mkdir(parents=True)
    code, stdout, stderr = run_main(
        ["reproduce", "two-over-pi", "--results", str(results), "--problems", str(problems)]
    )
    _refused(code, stdout, stderr, "holds the problems folder")


def test_force_replaces_a_folder_optstroke_wrote_and_removes_its_partial(tmp_path, problem):
    out = _owned(tmp_path / "out", {"result.json": '{"version": "old"}', "figures/a.png": ""})
    partial = _owned(tmp_path / "out.partial", {"result.json": "{}"})
    code, _, stderr = run_main(["solve", str(problem), "--out", str(out), "--force", "--no-cross-check"])
    assert code == 0, stderr
    assert json.loads((out / "result.json").read_text())["status"] == "optimal"
    assert not (out / "figures").exists() and not partial.exists()
    marker = json.loads((out / MARKER).read_text())
    assert marker["written_by"] == "optstroke" and set(marker["files"]) == {
        p.name for p in out.iterdir() if p.name != MARKER
    }
    assert ownership(out) is None  # and the new folder may itself be replaced


@pytest.mark.parametrize(
    "command, module, writer",
    [
        (["solve", "--no-cross-check", "--no-figures"], "solve", "write_solution"),
        (["sweep"], "sweep_report", "write_sweep"),
        (["frontier", "--points", "3"], "frontier", "write_frontier"),
    ],
)
def test_an_interrupt_while_out_is_written_keeps_the_earlier_partial(
    tmp_path, problem, monkeypatch, command, module, writer
):
    """A finished run removes ``OUT.partial`` only once ``OUT`` is written: stopped while writing it (the signal
    lands in the writer), the earlier interrupted run's folder is still there, whole."""
    import importlib

    def stopped(*args, **kwargs):
        raise KeyboardInterrupt  # what the signal handler raises when the signal lands here

    monkeypatch.setattr(importlib.import_module(f"optstroke.app.{module}"), writer, stopped)
    if command[0] == "frontier":
        problem.write_text(problem.read_text().replace('objective = "velocity"', 'objective = "power"'))
    partial = _owned(tmp_path / "out.partial", {"result.json": '{"status": "interrupted"}'})
    code, _, stderr = run_main([command[0], str(problem), "--out", str(tmp_path / "out"), *command[1:]])
    assert code == 130, stderr
    assert (partial / "result.json").read_text() == '{"status": "interrupted"}' and ownership(partial) is None


def test_a_foreign_partial_folder_is_refused_and_kept(tmp_path, problem, no_work):
    partial = tmp_path / "out.partial"
    partial.mkdir()
    (partial / "thesis.tex").write_text("keep")
    for command in ("solve", "sweep"):
        _refused(*run_main([command, str(problem), "--out", str(tmp_path / "out")]), "out.partial", "'thesis.tex'")
    assert (partial / "thesis.tex").read_text() == "keep"


def test_sweep_removes_only_its_own_partial(tmp_path, problem):
    out = tmp_path / "out"
    partial = _owned(tmp_path / "out.partial", {"checkpoint.npz": "", "partial.json": '{"partial": true}'})
    code, _, stderr = run_main(["sweep", str(problem), "--out", str(out), "--json"])
    assert code == 0, stderr
    assert (out / MARKER).exists() and not partial.exists()


def test_ownership_rules(tmp_path):
    ours = _owned(tmp_path / "ours", {"result.json": "{}", "sub/x.png": ""})
    assert ownership(ours) is None
    (ours / "sub" / "y.txt").write_text("")
    assert "sub/y.txt" in (ownership(ours) or "")
    (tmp_path / "empty").mkdir()
    assert ownership(tmp_path / "empty") is None  # nothing to lose
    legacy = tmp_path / "legacy"  # written before the marker: optstroke's result.json and its file names
    legacy.mkdir()
    (legacy / "result.json").write_text('{"version": "0.1.0"}')
    (legacy / "arms.png").write_text("")
    assert ownership(legacy) is None
    (legacy / "arms-edited.png").write_text("")
    assert "arms-edited.png" in (ownership(legacy) or "")
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "result.json").write_text('{"mine": 1}')
    assert "no .optstroke-output.json" in (ownership(foreign) or "")
    assert not remove_owned(foreign) and foreign.exists()


def test_staged_output_rechecks_before_replacing(tmp_path):
    out = _owned(tmp_path / "out", {"result.json": "{}"})
    with pytest.raises(output.OutputError, match=r"late\.txt"):
        with staged_output_dir(out, force=True) as stage:
            (stage / "result.json").write_text("{}")
            (out / "late.txt").write_text("arrived while computing")
    assert (out / "late.txt").exists() and [p.name for p in tmp_path.iterdir()] == ["out"]


def test_animate_replaces_only_its_own_gif(tmp_path):
    from PIL import Image

    from optstroke.io.output import check_output_file, is_optstroke_gif, mark_gif
    from optstroke.physics.stroke import harmonic_stroke
    from optstroke.version import __version__

    result = tmp_path / "result.json"
    swimmer = {"radii": [1.0, 1.0, 1.0], "arms": [1.0, 1.0]}
    stroke = harmonic_stroke([1.5708, 0.0]).to_dict()
    result.write_text(json.dumps({"version": __version__, "swimmer": swimmer, "stroke": stroke}))
    gif = tmp_path / "swim.gif"
    frames = [Image.new("RGB", (8, 8), c) for c in ("red", "blue", "green")]
    frames[0].save(gif, save_all=True, append_images=frames[1:], duration=50, loop=0)
    before = gif.read_bytes()
    assert not is_optstroke_gif(gif)  # someone else's GIF: refused before any drawing, even with --force
    _refused(*run_main(["animate", str(result), "--out", str(gif), "--force"]), "did not write")
    assert gif.read_bytes() == before
    mark_gif(gif)
    assert is_optstroke_gif(gif)
    with Image.open(gif) as im:
        assert im.n_frames == 3  # the comment leaves the animation intact
    check_output_file(gif, force=True)  # now --force may replace it
    with pytest.raises(output.OutputExistsError):
        check_output_file(gif, force=False)
    _refused(*run_main(["animate", str(result), "--out", str(result / "x.gif")]), "cannot be written")
    _refused(*run_main(["animate", str(result), "--out", "/proc/a.gif"]), "cannot be written")
