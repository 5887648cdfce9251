"""An interrupt keeps what was computed (issue 26, item 6): from the moment a command has a result (an optimum, the
last frontier point), SIGINT or SIGTERM leaves it in ``OUT.partial`` with its status, whatever the phase.

Each run is signalled at its phase by an event (``tests/cli_ready.py`` creates a file there and waits for the signal),
never after a guessed time. OUT held an earlier result, replaceable with ``--force``: it is untouched.
"""

from __future__ import annotations

import csv
import functools
import json
import signal
from pathlib import Path

import pytest
from clihelp import ROOT, run_here, signal_when_ready

from optstroke.io.output import ownership, write_marker

TEN_SPHERES = ROOT / "problems" / "ten-sphere-velocity-K8.toml"  # the reported case: 2.7 s with figures
UNEQUAL = """
[swimmer]
radii = [1.0, 0.7, 1.3, 1.0]
arms = [1.0, 1.2, 0.8]
[optimise]
objective = "efficiency"
harmonics = 3
amplitude = 1.0
rate = 1.5
seed = 3
"""
TREE = """
[swimmer]
radii = [0.0, 1.0, 1.2, 0.8, 1.0]
arms = [1.0, 1.1, 0.9, 1.0]
parents = [0, 0, 0, 0]
directions = [[0.9428, 0.0, -0.3333], [-0.4714, -0.8165, -0.3333], [-0.4714, 0.8165, -0.3333], [0.0, 0.0, 1.0]]
delta = 0.05
eps = 0.05
[optimise]
objective = "rotation"
axis = [0.0, 0.0, 1.0]
harmonics = 2
amplitude = 1.0
rate = 1.3
starts = 3
"""
FRONTIER = """
[swimmer]
radii = [1.0, 1.3, 0.9, 1.1]
arms = [1.0, 0.8, 1.2]
[optimise]
objective = "velocity"
harmonics = 3
amplitude = 1.0
rate = 1.2
starts = 2
"""
PHASES = {
    "optimum": "the checks of the optimum",
    "figures": "the cross-checks and the figures",
    "figures-alone": "the figures",
    "write": "writing the result",
    "frontier-write": "drawing and writing the frontier",
    "frontier-draw": "drawing and writing the frontier",
}


def problem_file(tmp: Path, text: str | None) -> Path:
    if text is None:
        return TEN_SPHERES
    path = tmp / "problem.toml"
    path.write_text(text)
    return path


@functools.cache
def reference(text: str | None, command: str = "solve") -> dict:
    """The uninterrupted run's result.json (the same problem and seed: the same optimum)."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = problem_file(Path(tmp), text)
        extra = ["--points", "5"] if command == "frontier" else ["--no-figures", "--no-cross-check"]
        proc = run_here(command, str(path), "--out", str(Path(tmp) / "ref"), *extra)
        assert proc.returncode == 0, proc.stderr
        data = json.loads((Path(tmp) / "ref" / "result.json").read_text())
        if command == "frontier":
            data["csv"] = (Path(tmp) / "ref" / "frontier.csv").read_text()
        return data


def earlier_result(out: Path) -> None:
    out.mkdir(parents=True)
    (out / "stroke.csv").write_text("earlier result")
    write_marker(out, ["stroke.csv"])  # an earlier result that --force may replace


def assert_kept(tmp: Path, code: int, err: str, when: str) -> Path:
    """Exit 130, the one promised line naming the phase, OUT untouched, OUT.partial marked; returns OUT.partial."""
    out, partial = tmp / "out", tmp / "out.partial"
    assert code == 130, err
    lines = [line for line in err.strip().splitlines() if not line.startswith("note: ")]  # the units' note may come
    assert len(lines) == 1 and "Traceback" not in err, err
    assert f"interrupted during {PHASES[when]}" in lines[0] and str(partial) in lines[0], lines[0]
    assert "nothing was written" not in lines[0]
    assert (out / "stroke.csv").read_text() == "earlier result" and not (out / "result.json").exists()
    assert sorted(p.name for p in out.iterdir()) == [".optstroke-output.json", "stroke.csv"]
    assert ownership(partial) is None  # marked: a later finished run removes it
    return partial


CASES = [
    pytest.param(None, "optimum", signal.SIGINT, id="ten-spheres-optimum"),
    pytest.param(None, "figures", signal.SIGTERM, id="ten-spheres-figures"),
    pytest.param(None, "figures-alone", signal.SIGINT, id="ten-spheres-figures-no-cross-check"),
    pytest.param(UNEQUAL, "optimum", signal.SIGTERM, id="unequal-efficiency-optimum"),
    pytest.param(UNEQUAL, "figures", signal.SIGINT, id="unequal-efficiency-figures"),
    pytest.param(UNEQUAL, "figures-alone", signal.SIGTERM, id="unequal-efficiency-figures-no-cross-check"),
    pytest.param(UNEQUAL, "write", signal.SIGINT, id="unequal-efficiency-write"),
    pytest.param(TREE, "optimum", signal.SIGINT, id="tree-rotation-optimum"),
    pytest.param(TREE, "write", signal.SIGTERM, id="tree-rotation-write"),
]


@pytest.mark.parametrize(("text", "when", "sig"), CASES)
def test_a_signal_after_the_optimum_keeps_it_in_the_partial_folder(tmp_path, text, when, sig):
    """Today: exit 130, "interrupted; nothing was written" (ten spheres at 1.5 s or 2.5 s)."""
    path = problem_file(tmp_path, text)
    earlier_result(tmp_path / "out")
    args = ["solve", str(path), "--out", str(tmp_path / "out"), "--force"]
    if when == "figures-alone":  # the figures drawn by the command itself, once the solve returned
        args.append("--no-cross-check")
    code, err, _ = signal_when_ready(args, when.removesuffix("-alone"), sig, tmp_path)
    partial = assert_kept(tmp_path, code, err, when)
    data = json.loads((partial / "result.json").read_text())
    ref = reference(text)
    assert data["status"] == "interrupted" and data["success"] is False and data["partial"] is True
    assert data["interrupted_during"] == PHASES[when]
    assert data["status_before_interrupt"] in ("optimal", "optimal_inaccurate"), data["status_before_interrupt"]
    assert data["value"] == ref["value"] and data["stroke"] == ref["stroke"]  # the optimum itself, not a start
    assert (partial / "stroke.csv").exists() and not list(partial.glob("*.png"))  # no figures: stop within seconds
    assert data["swimmer"] == ref["swimmer"] and data["settings"] == ref["settings"]  # a resume can read it
    assert f'from = "{(partial / "result.json").resolve().as_posix()}"' in err


@pytest.mark.parametrize(
    ("when", "sig"), [("frontier-write", signal.SIGINT), ("frontier-draw", signal.SIGTERM)], ids=["write", "draw"]
)
def test_a_signal_after_the_last_frontier_point_keeps_the_whole_curve(tmp_path, when, sig):
    """Today: "interrupted; nothing was written" once the last point is solved (39 points, while writing and
    drawing). Every point is kept, with the status it was solved with."""
    path = problem_file(tmp_path, FRONTIER)
    earlier_result(tmp_path / "out")
    args = ["frontier", str(path), "--out", str(tmp_path / "out"), "--force", "--points", "5"]
    code, err, _ = signal_when_ready(args, when, sig, tmp_path)
    partial = assert_kept(tmp_path, code, err, when)
    assert "after 3 of 3 least-power points" in err
    data = json.loads((partial / "result.json").read_text())
    ref = reference(FRONTIER, "frontier")
    assert data["status"] == "interrupted" and data["partial"] is True and data["frontier"]["interrupted"] is True
    assert data["frontier"]["status"] == ref["frontier"]["status"]  # each point's own status
    assert data["frontier"]["velocity"] == ref["frontier"]["velocity"]
    assert data["frontier"]["power"] == ref["frontier"]["power"]
    rows = list(csv.DictReader((partial / "frontier.csv").read_text().splitlines()))
    assert [r["p"] for r in rows] == [r["p"] for r in csv.DictReader(ref["csv"].splitlines())]
    assert not (partial / "frontier.png").exists()


def test_a_signal_in_a_deferred_block_waits_for_its_end_and_phases_stop_after_the_hand_over():
    from contextlib import ExitStack

    from optstroke import interrupt

    held = []
    with interrupt.watch():
        with interrupt.deferred():
            signal.raise_signal(signal.SIGINT)  # recorded, not raised
            held.append("reached")
        assert interrupt.requested() and held == ["reached"]
        shield = ExitStack()
        shield.enter_context(interrupt.deferred())
        phase = interrupt.phases(lambda *kept: held.append(kept), ("data", "result"), shield)
        with pytest.raises(KeyboardInterrupt):  # handed over first, then stopped
            phase("the checks")
        assert held[-1] == ("data", "result", "the checks")
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handlers restored


def test_a_signal_during_the_final_renames_leaves_out_whole(tmp_path, monkeypatch):
    """The renames that replace OUT finish once begun: OUT is the old folder or the new, never neither."""
    import os

    from optstroke import interrupt
    from optstroke.io import output

    out = tmp_path / "out"
    earlier_result(out)
    replace = os.replace

    def signalled(src, dst):
        replace(src, dst)
        if Path(dst).name == "previous":
            signal.raise_signal(signal.SIGTERM)  # between the two renames of OUT

    monkeypatch.setattr(output.os, "replace", signalled)
    with interrupt.watch():
        with output.staged_output_dir(out, force=True) as stage:
            (stage / "result.json").write_text("{}")
        assert interrupt.requested()
    assert sorted(p.name for p in out.iterdir()) == [".optstroke-output.json", "result.json"]
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no staging or old folder left behind
