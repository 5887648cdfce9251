"""A fuzz of ill-posed tree and line problem files through ``cli.main`` in-process: each is refused in one line
(exit 2, nothing written, the key named first), none ends in exit 4; and random problems, posed or not, evaluated
or refused, never end in exit 4 nor print a warning or traceback."""

from __future__ import annotations

import copy
import math
import tempfile
from pathlib import Path

from clihelp import run_here
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_fuzz import to_toml
from test_refusals import STAR, TETRA, V_SHAPE

from optstroke import line_only
from optstroke.physics import ranges

LINE = {
    "swimmer": {"radii": [1.0, 1.2, 0.9, 1.1], "arms": [1.0, 0.9, 1.1], "eps": 0.1, "delta": 0.1},
    "optimise": {"objective": "velocity", "harmonics": 2, "amplitude": 1.0, "rate": 1.3, "starts": 1},
    "stroke": {"phases": [1.0, 0.5, 0.0]},
}
TREES = {"tetra": TETRA, "v-shape": V_SHAPE, "star": STAR}


def beyond(key: str) -> st.SearchStrategy:
    """Magnitudes outside the range of ``key``: below its low end or above its high end, by up to 250 decades."""
    r = ranges.RANGES[key]
    below = st.floats(1.0, 250.0).map(lambda d: r.low * 10.0**-d) if r.low > 0 else st.nothing()
    above = st.floats(1.0, 250.0).map(lambda d: min(r.high * 10.0**d, 1e308))
    return st.one_of(below, above)


@st.composite
def ill_posed(draw: st.DrawFn) -> tuple[dict, str, str]:
    """(problem, command, the key the refusal must name first)."""
    kind = draw(st.sampled_from(["number", "hub", "unreachable", "line-only", "line-number", "tiny-sphere"]))
    if kind == "hub":  # a hub at a leaf of a tree of random shape
        m = draw(st.integers(3, 5))
        parents = [draw(st.integers(0, k)) for k in range(m)]
        degree = [parents.count(n) + (n > 0) for n in range(m + 1)]
        node = draw(st.sampled_from([n for n in range(m + 1) if degree[n] == 1]))
        radii = [0.0 if n == node else 1.0 for n in range(m + 1)]
        directions = [[math.cos(1.3 * k), math.sin(1.3 * k), 0.3 * k - 0.5] for k in range(m)]
        problem = {
            "swimmer": {"radii": radii, "arms": [1.0] * m, "parents": parents, "directions": directions},
            "optimise": {"objective": "rotation", "axis": [0, 0, 1.0], "harmonics": 1, "amplitude": 1.0},
        }
        return problem, draw(st.sampled_from(["solve", "evaluate"])), f"swimmer.radii[{node}]"
    if kind == "unreachable":  # a planar swimmer asked to leave its plane
        base = copy.deepcopy(draw(st.sampled_from([V_SHAPE, STAR])))
        z = draw(st.floats(0.5, 2.0))
        if draw(st.booleans()):
            base["optimise"] = {"objective": "translation", "direction": [0.0, 0.0, z], "harmonics": 1, "amplitude": 1}
            return base, "solve", "optimise.direction"
        axis = [z, 0.0, 0.0] if draw(st.booleans()) else [0.0, z, 0.0]
        base["optimise"] = {"objective": "rotation", "axis": axis, "harmonics": 1, "amplitude": 1.0}
        return base, "solve", "optimise.axis"
    if kind == "line-only":
        name = draw(st.sampled_from(sorted(line_only.LINE_ONLY)))
        from test_refusals import line_only_case

        problem, argv = line_only_case(name)
        return problem, " ".join(argv), name.strip("[]")
    if kind == "tiny-sphere":  # a line swimmer whose power form is singular to double precision
        problem = copy.deepcopy(LINE)
        i = draw(st.integers(0, 3))
        problem["swimmer"]["radii"][i] = 10.0 ** -draw(st.floats(16.0, 45.0))
        problem["swimmer"].pop("delta")
        problem["swimmer"].pop("eps")
        return problem, draw(st.sampled_from(["solve", "evaluate"])), f"swimmer.radii[{i}]"
    tree = kind == "number"
    problem = copy.deepcopy(draw(st.sampled_from(list(TREES.values()))) if tree else LINE)
    keys = ["swimmer.eps", "swimmer.delta", "optimise.amplitude", "optimise.rate", "optimise.power"]
    keys += ["optimise.target_twist"] if tree else ["optimise.target_velocity", "stroke"]
    key = draw(st.sampled_from(keys))
    value = draw(beyond(key))
    table, name = key.split(".") if "." in key else ("stroke", "amplitudes")
    if key == "optimise.target_twist":
        problem["optimise"] = {"objective": "power", "target_twist": [0, 0, 0, 0, 0, value], "harmonics": 1}
    elif key == "optimise.target_velocity":
        problem["optimise"] = {"objective": "power", "target_velocity": value, "harmonics": 1, "amplitude": 1.0}
    elif key == "optimise.power":
        problem["optimise"]["power"] = value
        problem["optimise"].pop("objective", None)
        problem["optimise"]["objective"] = "efficiency" if not tree else "rotation"
        if tree:
            problem["optimise"]["axis"] = [0, 0, 1.0]
            for k in ("direction", "target_twist"):
                problem["optimise"].pop(k, None)
    else:
        problem[table][name] = [value] * 3 if name == "amplitudes" else value
    named = "stroke" if key == "stroke" else f"{table}.{name}"
    command = "evaluate" if key in ("stroke", "swimmer.delta") and not tree else "solve"
    return problem, command, named


def run(problem: dict, command: str):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "p.toml"
        path.write_text(to_toml(problem))
        name, *flags = command.split()
        out = ["--json"] if name == "evaluate" else ["--out", str(Path(tmp) / "out"), "--no-figures"]
        if name in ("frontier", "sweep"):
            out = out[:2]
        proc = run_here(name, str(path), *out, *flags)
        written = sorted(p.name for p in Path(tmp).iterdir() if p.name != "p.toml")
    return proc, written


@settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
@given(case=ill_posed())
def test_ill_posed_problems_are_refused_in_one_line(case):
    problem, command, key = case
    proc, written = run(problem, command)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert lines[0].startswith(f"error: {key}"), (key, lines[0])
    assert written == [] and proc.stdout == ""


def magnitude() -> st.SearchStrategy:
    return st.one_of(st.floats(0.3, 2.0), st.floats(-300.0, 300.0).map(lambda e: 10.0**e), st.just(0.0))


@st.composite
def random_tree(draw: st.DrawFn) -> dict:
    """A tree of random shape and scales, with or without a stroke (posed or not: anything may come out)."""
    m = draw(st.integers(2, 4))
    parents = [draw(st.integers(0, k)) for k in range(m)]
    radii = [draw(st.sampled_from([0.0, 1.0, 0.7, 1.4])) for _ in range(m + 1)]
    planar = draw(st.booleans())
    directions = [
        [draw(st.floats(-1, 1)), draw(st.floats(-1, 1)), 0.0 if planar else draw(st.floats(-1, 1))] for _ in range(m)
    ]
    swimmer = {"radii": radii, "arms": [draw(st.floats(0.5, 1.5)) for _ in range(m)], "parents": parents}
    swimmer["directions"] = directions
    if draw(st.booleans()):
        swimmer["delta"], swimmer["eps"] = draw(magnitude()), draw(magnitude())
    return {"swimmer": swimmer, "stroke": {"phases": [draw(st.floats(0, 6.3)) for _ in range(m)]}}


@settings(max_examples=120, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
@given(problem=random_tree())
def test_random_trees_are_evaluated_or_refused_never_exit_4(problem):
    proc, _written = run(problem, "evaluate")
    assert proc.returncode in (0, 2), proc.stderr
    assert "Traceback" not in proc.stderr and "Warning" not in proc.stderr, proc.stderr
    if proc.returncode == 2:
        assert len(proc.stderr.strip().splitlines()) == 1 and proc.stdout == "", proc.stderr
