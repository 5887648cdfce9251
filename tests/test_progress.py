"""Progress of a long solve (issue 10, item 6): a bar on a terminal, silence otherwise."""

from __future__ import annotations

import contextlib
import io
import json
import re

import pytest

from optstroke import cli

PROBLEM = """
[swimmer]
radii = [1.0, 1.0, 1.0]
arms = [1.0, 1.0]
[optimise]
objective = "velocity"
harmonics = 3
amplitude = 1.0
rate = 1.2732
starts = 2
"""


class Terminal(io.StringIO):
    """Captured stderr that says it is a terminal."""

    def isatty(self) -> bool:
        return True


def _solve(tmp_path, stderr: io.StringIO, *extra: str) -> tuple[int, str, str]:
    path = tmp_path / "p.toml"
    path.write_text(PROBLEM)
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(stderr):
        code = cli.main(["solve", str(path), "--out", str(tmp_path / "o"), "--no-cross-check", *extra])
    return code, out.getvalue(), stderr.getvalue()


def test_solve_shows_rung_start_best_and_elapsed_on_a_terminal(tmp_path):
    code, stdout, stderr = _solve(tmp_path, Terminal())
    assert code == 0, stderr
    frames = [f for f in re.split(r"[\r\n]", stderr) if f.strip()]
    # ladder 1, 3 (default for K = 3), two starts each: four updates, the last of them at K = 3
    assert any("solve rung 1 of 2, K = 1: 2/2 starts [00:0" in f and "start 2/2, best 0.19444444" in f for f in frames)
    last = [f for f in frames if "rung 2 of 2, K = 3: 4/4 starts" in f]
    assert last and "start 2/2" in last[-1], frames
    value = json.loads((tmp_path / "o" / "result.json").read_text())["value"]
    assert f"best {value:.8g}" in last[-1]  # the best value shown is the optimum that was written
    assert re.search(r"\[\d\d:\d\d\]", last[-1])  # elapsed time
    assert "velocity optimum" in stdout and "solve rung" not in stdout


@pytest.mark.parametrize("case", ["pipe", "json"])
def test_solve_is_silent_off_a_terminal_and_with_json(tmp_path, case, monkeypatch):
    import optstroke.app.solve as solve

    monkeypatch.setattr(solve, "write_solution", lambda *args, **kwargs: None)  # no figures needed here
    stream = io.StringIO() if case == "pipe" else Terminal()
    code, stdout, stderr = _solve(tmp_path, stream, *(["--json"] if case == "json" else []))
    assert code == 0, stderr
    assert stderr == ""
    if case == "json":
        json.loads(stdout)  # stdout is one JSON object, untouched by the bar
