"""Refusals are refusals (issue 26, item 5): each one line on stderr, exit 2, nothing written, the real cause first.

Unreachable directions and axes (with the rank of the curvature map and the components it reaches, relative to the
map's own scale), hubs at leaves, numbers beyond what double precision supports (each key's range, at its edges), and
what takes swimmers on a line only (from one table, whatever the command).
"""

from __future__ import annotations

import copy
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from clihelp import ROOT, run_here
from test_fuzz import to_toml

from optstroke import line_only
from optstroke.errors import ProblemError
from optstroke.io.output import to_json
from optstroke.optimise.twist.objectives import tree_stroke_forms
from optstroke.optimise.twist.reach import (
    reachable_components,
    reachable_twists,
    require_reachable,
    require_reachable_along,
)
from optstroke.physics import ranges
from optstroke.physics.forms import StrokeForms
from optstroke.physics.tree.geometry import TreeSwimmer

TETRA_DIRECTIONS = [[0.9428, 0.0, -0.3333], [-0.4714, -0.8165, -0.3333], [-0.4714, 0.8165, -0.3333], [0.0, 0.0, 1.0]]
TETRA = {
    "swimmer": {
        "radii": [0.0, 1.0, 1.0, 1.0, 1.0],
        "arms": [1.0] * 4,
        "parents": [0, 0, 0, 0],
        "directions": TETRA_DIRECTIONS,
        "delta": 0.05,
        "eps": 0.05,
    },
    "optimise": {"objective": "power", "target_twist": [0, 0, 0, 0, 0, 1e-3], "harmonics": 2, "amplitude": 1.0},
}
V_SHAPE = {  # three spheres in the xy-plane, the vertex sphere at node 0
    "swimmer": {
        "radii": [1.0, 1.0, 1.0],
        "arms": [1.0, 1.0],
        "parents": [0, 0],
        "directions": [[0.5, math.sqrt(3) / 2, 0.0], [0.5, -math.sqrt(3) / 2, 0.0]],
        "delta": 0.1,
        "eps": 0.1,
    },
    "optimise": {"objective": "translation", "direction": [0.0, 1.0, 0.0], "harmonics": 1, "amplitude": 1.0},
}
STAR = {  # a massless hub and three spheres at 0, 120 and 240 degrees in the xy-plane
    "swimmer": {
        "radii": [0.0, 1.2, 1.0, 0.8],
        "arms": [1.0, 1.1, 0.9],
        "parents": [0, 0, 0],
        "directions": [[1.0, 0.0, 0.0], [-0.5, math.sqrt(3) / 2, 0.0], [-0.5, -math.sqrt(3) / 2, 0.0]],
        "delta": 0.1,
        "eps": 0.05,
    },
    "optimise": {"objective": "rotation", "axis": [0.0, 0.0, 1.0], "harmonics": 2, "amplitude": 1.0, "rate": 1.3},
}
LINE = {
    "swimmer": {"radii": [1.0, 1.2, 0.9, 1.1], "arms": [1.0, 0.9, 1.1], "eps": 0.1, "delta": 0.1},
    "optimise": {"objective": "velocity", "harmonics": 2, "amplitude": 1.0, "rate": 1.3, "starts": 1},
}


def run_problem(problem: dict, command: str = "solve", *extra: str):
    """``command`` on ``problem`` written to a fresh folder; returns the process and the folder's files after."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "p.toml"
        path.write_text(to_toml(problem))
        out = ["--json"] if command == "evaluate" else ["--out", str(Path(tmp) / "out")]
        proc = run_here(command, str(path), *out, *extra)
        written = sorted(p.name for p in Path(tmp).iterdir() if p.name != "p.toml")
        result = (Path(tmp) / "out" / "result.json").read_text() if (Path(tmp) / "out" / "result.json").exists() else ""
    return proc, written, result


def assert_one_line_refusal(proc, written, key: str, *fragments: str) -> str:
    """Exit 2, one line naming ``key`` first, nothing written, no traceback."""
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert lines[0].startswith(f"error: {key}: "), lines[0]
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    assert written == [] and proc.stdout == ""
    return lines[0]


def with_changes(base: dict, **tables: dict) -> dict:
    problem = copy.deepcopy(base)
    for table, changes in tables.items():
        problem.setdefault(table, {}).update(changes)
        for key in [k for k, v in changes.items() if v is None]:
            del problem[table][key]
    return problem


# ----------------------------------------------------------------------------- unreachable directions and axes


@pytest.mark.parametrize(
    ("base", "changes", "key", "rank", "reachable"),
    [
        (V_SHAPE, {"direction": [0.0, 0.0, 1.0]}, "optimise.direction", 1, "Uy, Wz"),
        (V_SHAPE, {"objective": "efficiency", "direction": [1.0, 0.0, 0.0]}, "optimise.direction", 1, "Uy, Wz"),
        (STAR, {"axis": [1.0, 0.0, 0.0]}, "optimise.axis", 3, "Ux, Uy, Wz"),
        (
            STAR,
            {"objective": "translation", "axis": None, "direction": [0, 0, 1]},
            "optimise.direction",
            3,
            "Ux, Uy, Wz",
        ),
    ],
    ids=["v-shape-z", "v-shape-efficiency-x", "star-axis-x", "star-translation-z"],
)
def test_an_objective_no_reachable_twist_has_a_part_along_is_refused(base, changes, key, rank, reachable):
    """Today: "optimum 0, optimal" and an arbitrary stroke written. The refusal names the rank and what is reached."""
    proc, written, _ = run_problem(with_changes(base, optimise=changes), "solve", "--no-figures")
    assert_one_line_refusal(
        proc, written, key, "out of reach", f"rank {rank} of 6", f"the reachable components are {reachable}"
    )


def test_a_direction_with_a_small_part_in_the_span_is_solved():
    """A direction with a part of 1e-3 in the span is no refusal: the optimum is that part of the in-plane one."""
    proc, _, result = run_problem(with_changes(V_SHAPE, optimise={"direction": [0.0, 1e-3, 1.0]}), "solve")
    assert proc.returncode == 0, proc.stderr
    import json

    tilted = json.loads(result)["value"]
    proc, _, result = run_problem(V_SHAPE, "solve", "--no-figures")
    flat = json.loads(result)["value"]
    assert tilted == pytest.approx(flat * 1e-3 / math.hypot(1e-3, 1.0), rel=1e-6)


def scaled_forms(forms: StrokeForms, translation: float, rotation: float) -> StrokeForms:
    f = np.asarray(forms.twist_couplings, float).copy()
    f[:3] *= translation
    f[3:] *= rotation
    return StrokeForms(forms.coupling_matrix, forms.gram_matrix, forms.rho, twist_couplings=f)


@pytest.mark.parametrize("scale", [1e-10, 1.0, 1e10])
@pytest.mark.parametrize("geometry", [V_SHAPE, STAR], ids=["v-shape", "star"])
def test_the_reach_is_relative_to_the_maps_own_scale(geometry, scale):
    """The same rank, components and refusals with the whole map, or either half, at 1e-10 and 1e10 of its size."""
    tree = TreeSwimmer(**{k: geometry["swimmer"][k] for k in ("radii", "arms", "parents", "directions", "delta")})
    forms = tree_stroke_forms(tree)
    reference = reachable_twists(forms)
    for t_scale, w_scale in ((scale, scale), (scale, 1.0), (1.0, scale)):
        reach = reachable_twists(scaled_forms(forms, t_scale, w_scale))
        assert reach.rank == reference.rank
        assert reachable_components(reach) == reachable_components(reference)
        with pytest.raises(ProblemError, match=r"rank \d of 6"):
            require_reachable_along(scaled_forms(forms, t_scale, w_scale), np.eye(6)[2], "direction")  # Uz
        require_reachable_along(scaled_forms(forms, t_scale, w_scale), np.eye(6)[5], "axis")  # Wz: reached


def test_a_hub_swimmers_translation_is_reachable_however_small_delta_is():
    """Translation of a hub swimmer is O(delta), rotation O(1): at delta = 1e-10 a relative tolerance over the whole
    map called translation unreachable (rank 3, a target Ux refused); in each half's own units it is rank 6."""
    for delta in (0.05, 1e-6, 1e-10):
        tree = TreeSwimmer((0, 1, 1, 1, 1), (1, 1, 1, 1), (0, 0, 0, 0), TETRA_DIRECTIONS, 0.05, delta)
        forms = tree_stroke_forms(tree)
        assert reachable_twists(forms).rank == 6
        require_reachable(forms, np.array([1e-12, 0, 0, 0, 0, 0]))
    planar = TreeSwimmer(**{k: STAR["swimmer"][k] for k in ("radii", "arms", "parents", "directions")}, delta=1e-10)
    with pytest.raises(ProblemError, match=r"rank 3 of 6.*in Uz"):
        require_reachable(tree_stroke_forms(planar), np.array([1e-12, 0, 1e-12, 0, 0, 0]))


# ----------------------------------------------------------------------------- hubs at leaves


@pytest.mark.parametrize(
    ("radii", "parents", "node", "arm"),
    [
        ([1.0, 1.0, 1.0, 0.0], [0, 0, 0], 3, 2),  # the tip of arm 2
        ([0.0, 1.0, 1.2, 0.8], [0, 1, 1], 0, 0),  # node 0, with one arm
        ([1.0, 0.9, 0.0, 1.1, 1.0], [0, 1, 0, 0], 2, 1),  # a tip in the middle of the list
    ],
    ids=["tip", "root", "inner-numbering"],
)
@pytest.mark.parametrize("command", ["solve", "evaluate"])
def test_a_hub_at_a_leaf_is_refused_at_load_naming_the_node_and_the_fix(radii, parents, node, arm, command):
    """Today: exit 4 (LinAlgError from the singular power form). Refused at load, before any work."""
    m = len(parents)
    directions = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0.6, 0.8, 0]][:m]
    problem = {
        "swimmer": {"radii": radii, "arms": [1.0] * m, "parents": parents, "directions": directions, "delta": 0.1},
        "optimise": {"objective": "translation", "direction": [1.0, 0, 0], "harmonics": 1, "amplitude": 1.0},
        "stroke": {"phases": [0.0, 1.0, 2.0, 3.0][:m]},
    }
    proc, written, _ = run_problem(problem, command)
    assert_one_line_refusal(
        proc, written, f"swimmer.radii[{node}]", f"node {node} is a massless hub", f"arm {arm}", "give node"
    )
    with pytest.raises(ProblemError, match=f"node {node} is a massless hub"):  # the Python API refuses it alike
        TreeSwimmer(radii, [1.0] * m, parents, directions)


# ----------------------------------------------------------------------------- numbers double precision supports


def test_the_ranges_keep_every_power_the_formulas_take_inside_double_precision():
    """The sizes' fourth powers (e's v^2) stay MARGIN inside the normal doubles; degree 2 is the sizes' square."""
    assert ranges.MIN_SIZE**4 >= ranges.TINY * ranges.MARGIN and ranges.MAX_SIZE**4 <= ranges.HUGE / ranges.MARGIN
    for r in ranges.RANGES.values():
        assert r.high**2 <= ranges.HUGE / ranges.MARGIN and (r.low == 0 or r.low**2 >= ranges.TINY * ranges.MARGIN)
    assert (ranges.MAX_TWIST / ranges.TWIST_PER_STROKE) ** 0.5 == pytest.approx(ranges.MAX_SIZE, rel=1e-12)
    assert ranges.norm([1e200, 1e200]) == pytest.approx(math.sqrt(2) * 1e200, rel=1e-15)  # no overflow in squares


def test_the_ranges_are_documented_where_the_keys_are():
    assert ranges.markdown_table() in (ROOT / "docs" / "problem-files.md").read_text()


def twist(value: float) -> dict:
    return {"target_twist": [0, 0, 0, 0, 0, value]}


def amplitude_for(x: float) -> float:
    """An amplitude limit of the scale of a degree-2 quantity ``x``, within the amplitude's own range."""
    return min(ranges.MAX_SIZE, max(1.0, math.sqrt(x)))


#: (base, table, changes for a value x, command): each key at its edges.
EDGES = {
    "optimise.target_twist": (TETRA, "optimise", twist, "solve"),
    "optimise.target_velocity": (
        LINE,
        "optimise",
        lambda x: {"objective": "power", "target_velocity": x, "amplitude": amplitude_for(x), "rate": None},
        "solve",
    ),
    "optimise.power": (
        LINE,
        "optimise",
        lambda x: {"objective": "efficiency", "power": x, "amplitude": amplitude_for(x), "rate": None},
        "solve",
    ),
    "swimmer.delta": (
        {**LINE, "stroke": {"phases": [1.0, 0.5, 0.0]}},
        "swimmer",
        lambda x: {"delta": x},
        "evaluate",
    ),
    "swimmer.eps": (LINE, "swimmer", lambda x: {"eps": x}, "solve"),
}


def edge_cases():
    for key, (_, _, _, _) in EDGES.items():
        r = ranges.RANGES[key]
        yield pytest.param(key, r.low, True, id=f"{key}-low")
        yield pytest.param(key, r.low * (1 - 1e-9), False, id=f"{key}-below")
        if key != "swimmer.delta":  # delta's top is the spheres' overlap, long before 1e50
            yield pytest.param(key, r.high, True, id=f"{key}-high")
            yield pytest.param(key, r.high * (1 + 1e-9), False, id=f"{key}-above")


@pytest.mark.parametrize(("key", "value", "inside"), list(edge_cases()))
def test_numbers_at_the_edge_of_their_range(key, value, inside):
    """Just inside: accepted, and every number written is finite (no exit 4, no solver's NaN lines). Just outside:
    one line naming the key and the range."""
    base, table, changes, command = EDGES[key]
    problem = with_changes(base, **{table: changes(value)})
    proc, written, result = run_problem(problem, command, *(["--no-figures"] if command == "solve" else []))
    if not inside:
        assert_one_line_refusal(proc, written, key, "double precision", f"[{ranges.RANGES[key].low:g},")
        return
    assert proc.returncode in (0, 3), proc.stderr
    assert "Traceback" not in proc.stderr and "NaN" not in proc.stderr and "CasADi" not in proc.stderr
    assert len([line for line in proc.stderr.splitlines() if line.startswith("error")]) <= 1, proc.stderr
    text = result or proc.stdout
    assert text and "Infinity" not in text and "NaN" not in text
    import json

    data = json.loads(text)
    assert to_json(data)  # strict JSON: nothing non-finite
    if command == "solve" and data["stroke"] is not None:  # to_json writes a non-finite number as null
        assert data["value"] is not None and math.isfinite(data["value"]) and data["value"] > 0
    if command == "evaluate":
        assert all(v is not None for v in data["asymptotic"].values()), data["asymptotic"]


@pytest.mark.parametrize(
    ("base", "table", "changes", "key"),
    [
        (TETRA, "optimise", twist(1e-300), "optimise.target_twist"),  # today: exit 4
        (TETRA, "optimise", twist(1e300), "optimise.target_twist"),  # today: CasADi's NaN lines, and a result written
        ({**LINE, "stroke": {"phases": [1.0, 0.5, 0.0]}}, "swimmer", {"delta": 1e-300}, "swimmer.delta"),  # accepted
        (TETRA, "swimmer", {"eps": 1e-300}, "swimmer.eps"),  # today: exit 4 on a tree
        (LINE, "swimmer", {"eps": 1e300, "delta": None}, "swimmer.eps"),  # today: exit 4 (OverflowError)
    ],
    ids=["twist-1e-300", "twist-1e300", "delta-1e-300", "tree-eps-1e-300", "line-eps-1e300"],
)
def test_the_reported_numbers_are_refused(base, table, changes, key):
    command = "evaluate" if "stroke" in base else "solve"
    proc, written, _ = run_problem(with_changes(base, **{table: changes}), command)
    assert_one_line_refusal(proc, written, key, "double precision")


# ----------------------------------------------------------------------------- line only


TREE_ROTATION = with_changes(STAR, swimmer={"radii": [0.0, 1.0, 1.0, 1.0]})


def line_only_case(name: str) -> tuple[dict, list[str]]:
    """A tree problem and the command line that meets the line-only ``name``."""
    entry = line_only.LINE_ONLY[name]
    if entry.kind == "command":
        return TETRA, [name]  # the reported case: frontier on a tree with objective = "power" and target_twist
    if entry.kind == "flag":
        return TETRA, ["solve", name]
    if entry.kind == "table":
        table = name.strip("[]")
        return {**TREE_ROTATION, table: {"resolution": 16} if table == "sweep" else {"radii": [0.5, 2.0]}}, ["solve"]
    key = name.split(".", 1)[1]
    return with_changes(TREE_ROTATION, optimise={key: True if key in ("certify", "phase_only") else 1}), ["solve"]


@pytest.mark.parametrize("name", list(line_only.LINE_ONLY))
def test_a_line_only_command_flag_table_or_key_on_a_tree_says_so_first(name):
    """Today: `frontier` on a tree said "target_twist only applies to objective = 'power'", `sweep` "missing table",
    `--certify` "covers objective = 'velocity' or 'efficiency'". Every entry of the one table, by its own key."""
    problem, argv = line_only_case(name)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "p.toml"
        path.write_text(to_toml(problem))
        proc = run_here(argv[0], str(path), "--out", str(Path(tmp) / "out"), *argv[1:])
        written = sorted(p.name for p in Path(tmp).iterdir() if p.name != "p.toml")
    entry = line_only.LINE_ONLY[name]
    assert_one_line_refusal(proc, written, name.strip("[]"), f"this {entry.kind} takes swimmers on a line only")


def test_line_only_is_said_in_one_place():
    """No other module words a line-only refusal; the docs carry the table."""
    for path in (ROOT / "optstroke").rglob("*.py"):
        if path.name != "line_only.py":
            text = path.read_text()
            assert "on a line only" not in text and "is for swimmers on a line" not in text, path
    assert line_only.markdown_table() in (ROOT / "docs" / "tree-optimisation.md").read_text()
