"""Fuzzed problem files: every one is refused with exit 2, a short message naming the key, no traceback,
and nothing written. Over 1000 files per run (in-process through ``cli.main``; a sample through a subprocess).
"""

from __future__ import annotations

import contextlib
import copy
import functools
import io
import json
import math
import tempfile
from pathlib import Path
from unittest import mock

from clihelp import run_cli, run_here
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from optstroke import cli
from optstroke.io.problem import OPTIMISE_KEYS, STROKE_KEYS, SWEEP_KEYS, SWIMMER_KEYS, TOP_KEYS

BASE = {
    "title": "fuzz base",
    "swimmer": {"radii": [1.0, 1.2, 0.9, 1.1], "arms": [1.0, 0.9, 1.1], "eps": 0.1, "delta": 0.1},
    "stroke": {"phases": [1.0, 0.5, 0.0], "amplitudes": [1.0, 1.0, 1.0]},
    "optimise": {"objective": "velocity", "harmonics": 3, "amplitude": 1.0, "rate": 1.3, "starts": 1, "seed": 0},
    "sweep": {"resolution": 16, "amplitudes": 1.0},
}
ALLOWED = {"swimmer": SWIMMER_KEYS, "stroke": STROKE_KEYS, "optimise": OPTIMISE_KEYS, "sweep": SWEEP_KEYS}


def toml_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k, ensure_ascii=False)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(type(value))


def to_toml(problem: dict) -> str:
    lines = [
        f"{json.dumps(k, ensure_ascii=False)} = {toml_value(v)}" for k, v in problem.items() if not isinstance(v, dict)
    ]
    for name, table in problem.items():
        if isinstance(table, dict):
            lines.append(f"[{json.dumps(name, ensure_ascii=False)}]")
            lines += [f"{json.dumps(k, ensure_ascii=False)} = {toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


text = st.text(st.characters(blacklist_categories=("Cs", "Cc")), max_size=12)
not_number = st.one_of(text, st.booleans(), st.just({"x": 1}), st.just([1.0]))
non_finite = st.sampled_from([math.nan, math.inf, -math.inf])
not_positive = st.one_of(st.floats(max_value=0.0, allow_nan=False), st.integers(max_value=0))


def number_list(n: int) -> st.SearchStrategy:
    return st.lists(st.floats(0.5, 2.0), min_size=n, max_size=n)


# (table, key) -> strategy of values that are invalid there, by construction
INVALID = {
    ("swimmer", "radii"): st.one_of(
        not_number.filter(lambda v: not isinstance(v, list)),
        st.just([]),
        st.lists(st.floats(0.5, 2), max_size=2),  # N < 3
        st.integers(65, 3000).map(lambda n: [1.0] * n),  # huge N
        st.tuples(number_list(4), st.integers(0, 3), st.one_of(non_finite, not_positive, text)).map(
            lambda t: t[0][: t[1]] + [t[2]] + t[0][t[1] + 1 :]
        ),
        st.just([[1.0, 1.0], [1.0]]),  # ragged / nested
    ),
    ("swimmer", "arms"): st.one_of(
        st.just([]),
        number_list(2),
        number_list(5),
        st.tuples(number_list(3), st.integers(0, 2), st.one_of(non_finite, not_positive, text)).map(
            lambda t: t[0][: t[1]] + [t[2]] + t[0][t[1] + 1 :]
        ),
    ),
    ("swimmer", "parents"): st.one_of(  # BASE has 3 arms: nodes 0..3
        text,
        st.just([0, 0]),
        st.just([0, 1, 3]),  # arm 2 from node 3 to itself
        st.just([2, 1, 0]),  # nodes 1 and 2 form a cycle
        st.just([0, -1, 1]),
        st.just([0, 0.5, 1]),
        st.just([0, 1, 9]),
    ),
    ("swimmer", "directions"): st.one_of(
        text,
        st.just([[1.0, 0.0, 0.0]] * 2),
        st.just([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]),
        st.just([[1.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]),
        st.lists(non_finite, min_size=3, max_size=3).map(lambda v: [v, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
        st.just([1.0, 0.0, 0.0]),
    ),
    ("swimmer", "eps"): st.one_of(not_number, non_finite, not_positive),
    ("swimmer", "delta"): st.one_of(not_number, non_finite, not_positive, st.floats(1.2, 1e9)),
    ("stroke", "phases"): st.one_of(
        st.just([]), number_list(2), number_list(7), st.lists(non_finite, min_size=3, max_size=3), text
    ),
    ("stroke", "amplitudes"): st.one_of(
        number_list(2), st.lists(st.floats(-5, -0.01), min_size=3, max_size=3), non_finite, text
    ),
    ("optimise", "objective"): st.one_of(
        st.integers(), text.filter(lambda s: s not in ("velocity", "efficiency", "power"))
    ),
    ("optimise", "harmonics"): st.one_of(
        st.integers(max_value=0), st.integers(65, 10**12), st.floats(1.5, 9.5), text, st.booleans()
    ),
    ("optimise", "amplitude"): st.one_of(non_finite, not_positive, number_list(2), st.just([]), text),
    ("optimise", "rate"): st.one_of(non_finite, not_positive, number_list(4), text),
    ("optimise", "power"): st.one_of(non_finite, not_positive, text),
    ("optimise", "starts"): st.one_of(st.integers(max_value=0), st.integers(1001, 10**9), st.floats(1.5, 3.5), text),
    ("optimise", "seed"): st.one_of(st.integers(max_value=-1), st.integers(2**32, 2**60), text, st.floats(0.5, 1.5)),
    ("optimise", "phase_only"): st.one_of(st.integers(), text),
    ("optimise", "model"): st.one_of(
        st.integers(), text.filter(lambda s: s not in ("leading", "friction", "oseen", "rpy"))
    ),
    ("optimise", "ladder"): st.one_of(st.just([]), st.just([3, 1]), st.just([1, 2]), text, st.just([1, 1, 3])),
    ("sweep", "resolution"): st.one_of(
        st.integers(max_value=1), st.integers(4097, 10**9), st.just([4, 4, 4]), text, st.floats(2.5, 9.5)
    ),
    ("sweep", "ranges"): st.one_of(
        st.just([[0.0, 1.0]]),
        st.just([[1.0, 0.0], [0.0, 1.0]]),
        st.just([[0.0, math.nan], [0.0, 1.0]]),
        st.just([[0.0], [0.0, 1.0]]),
        text,
    ),
    ("sweep", "amplitudes"): st.one_of(non_finite, not_positive, number_list(2), text),
}


def misspelt(key: str) -> st.SearchStrategy:
    edits = st.tuples(st.integers(0, len(key)), st.characters(blacklist_categories=("Cs", "Cc")), st.integers(0, 2))

    def apply(e: tuple[int, str, int]) -> str:
        i, c, kind = e
        if kind == 0:
            return key[:i] + c + key[i:]
        if kind == 1:
            return key[:i] + key[i + 1 :]
        return key[:i] + c + key[i + 1 :]

    return edits.map(apply)


@st.composite
def bad_problem(draw: st.DrawFn) -> tuple[dict, str]:
    """A mutated copy of BASE and the key the message must name."""
    problem = copy.deepcopy(BASE)
    kind = draw(st.sampled_from(["value", "value", "value", "typo", "unicode", "table", "wrongtable", "huge-k"]))
    if kind == "value":
        table, key = draw(st.sampled_from(sorted(INVALID)))
        problem[table][key] = draw(INVALID[(table, key)])
        return problem, key
    if kind == "typo":
        table = draw(st.sampled_from(sorted(ALLOWED)))
        key = draw(st.sampled_from(sorted(problem[table])))
        new = draw(misspelt(key).filter(lambda k: k not in ALLOWED[table] and k.strip() == k and k != ""))
        problem[table][new] = problem[table].pop(key)
        return problem, f"{table}."
    if kind == "unicode":
        table = draw(st.sampled_from(sorted(ALLOWED)))
        new = draw(
            st.text(st.characters(min_codepoint=0x80, blacklist_categories=("Cs", "Cc")), min_size=1, max_size=8)
        )
        problem[table][new] = 1.0
        return problem, f"{table}."
    if kind == "table":
        new = draw(misspelt("swimmer").filter(lambda k: k not in TOP_KEYS and k.strip() == k and k != ""))
        problem[new] = problem.pop("swimmer")
        return problem, ""
    if kind == "wrongtable":
        table = draw(st.sampled_from(sorted(ALLOWED)))
        problem[table] = draw(st.one_of(st.integers(), text, st.lists(st.integers(), max_size=3)))
        return problem, table
    width = draw(st.integers(65, 400))  # huge K
    problem["stroke"] = {"cos": [[0.1] * width] * 3, "sin": [[0.0] * width] * 3}
    return problem, "stroke.cos"


def run_main(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main(argv)
        except SystemExit as exc:  # argparse
            code = int(exc.code or 0)
    return code, out.getvalue(), err.getvalue()


# The parser is the same object every time: built once for the thousand in-process runs below, it costs them
# nothing (building it is most of an in-process refusal); the subprocess sample builds it as a user's run does.
one_parser = functools.cache(cli.build_parser)


def check_refused(code: int, stdout: str, stderr: str, must_name: str) -> None:
    lines = stderr.strip().splitlines()
    assert code == 2, (code, stderr)
    assert 1 <= len(lines) <= 3, stderr
    assert "Traceback" not in stderr and stdout == ""
    assert must_name in lines[0], (must_name, lines[0])


@settings(max_examples=1100, deadline=None, suppress_health_check=list(HealthCheck))
@given(case=bad_problem(), command=st.sampled_from(["evaluate", "solve", "sweep"]))
def test_fuzzed_problem_files_are_refused(case, command):
    problem, must_name = case
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "p.toml"
        path.write_text(to_toml(problem), encoding="utf-8")
        argv = [command, str(path)] + ([] if command == "evaluate" else ["--out", str(Path(tmp) / "out")])
        with mock.patch.object(cli, "build_parser", one_parser):
            code, stdout, stderr = run_main(argv)
        check_refused(code, stdout, stderr, must_name)
        assert sorted(p.name for p in Path(tmp).iterdir()) == ["p.toml"]  # nothing written


@settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))
@given(junk=st.binary(min_size=0, max_size=300))
def test_binary_junk_is_refused(junk):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "junk.toml"
        path.write_bytes(junk)
        with mock.patch.object(cli, "build_parser", one_parser):
            code, stdout, stderr = run_main(["evaluate", str(path)])
        assert code == 2 and "Traceback" not in stderr and stdout == ""
        assert len(stderr.strip().splitlines()) <= 3


def test_fuzz_sample_through_subprocess(tmp_path):
    # fixed examples of each class: every one in this process, and one of each table through the real entry point
    # (an interpreter start each; what differs between the classes is the parser's, not the entry point's)
    for i, (problem, must_name) in enumerate(_fixed_examples()):
        path = tmp_path / f"p{i}.toml"
        path.write_text(to_toml(problem), encoding="utf-8")
        argv = ["solve", str(path), "--out", str(tmp_path / f"out{i}")]
        for proc in [run_here(*argv)] + ([run_cli(*argv)] if i in (1, 5, 9, 11) else []):
            check_refused(proc.returncode, proc.stdout, proc.stderr, must_name)
        assert not (tmp_path / f"out{i}").exists()


def _fixed_examples() -> list[tuple[dict, str]]:
    out = []
    for (table, key), value in [
        (("swimmer", "radii"), [1.0] * 100),
        (("swimmer", "radii"), [1.0, math.nan, 1.0, 1.0]),
        (("swimmer", "arms"), []),
        (("swimmer", "delta"), "0.1"),
        (("stroke", "phases"), [math.inf, 0.0, 0.0]),
        (("optimise", "harmonics"), 10**9),
        (("optimise", "objective"), "fastest"),
        (("optimise", "rate"), -1.0),
        (("optimise", "ladder"), [3, 1]),
        (("sweep", "resolution"), 10**6),
        (("sweep", "ranges"), [[1.0, 0.0], [0.0, 1.0]]),
        (("swimmer", "ràdii"), [1.0, 1.0, 1.0, 1.0]),
    ]:
        problem = copy.deepcopy(BASE)
        problem[table][key] = value
        out.append((problem, key if key in ALLOWED[table] else f"{table}."))
    return out
