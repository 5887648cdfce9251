"""The README stays true: its Python example runs, and its two fresh-machine commands are the ones CI runs."""

from __future__ import annotations

import os

from clihelp import ROOT


def test_readme_python_example_runs():
    text = (ROOT / "README.md").read_text()
    block = text.split("Everything the CLI does is a plain function call:")[1].split("```python")[1].split("```")[0]
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        exec(compile(block, "README.md", "exec"), {})
    finally:
        os.chdir(cwd)


def test_readme_has_both_marked_commands_on_first_screen():
    text = (ROOT / "README.md").read_text()
    head = "\n".join(text.splitlines()[:40])
    for marker in ("<!-- main-command -->", "<!-- test-command -->"):
        assert marker in head
    assert "optimise-stroke solve problems/" in head and "python -m pytest" in head
    ci = (ROOT / ".ci" / "run").read_text()
    assert "main-command" in ci and "test-command" in ci
