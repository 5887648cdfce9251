"""The conformance kit of objectives: what every registered objective must pass (docs/contributing.md).

In the spirit of scikit-learn's ``check_estimator``: :func:`check_objective` raises :class:`ConformanceError`, naming
what broke, unless the objective's gradient agrees with central differences at random points, its value scales
with its declared degree, its CasADi expression and its sequential-LP form give its numpy value, its words are not
empty, and a solve's result.json round trip holds (the name written and read back, and ``evaluate RESULT.json``
giving the solve's value). Each check runs on every kind of swimmer the objective applies to.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.optimise.core.objectives import REGISTRY, Objective, has_twist, kind_of, registered
from optstroke.physics.line.leading_order import power_form, to_vector, velocity_form
from optstroke.physics.stroke import FourierStroke

#: Relative agreement of the gradient with central differences (step 1e-6 of the point's size: error ~1e-10).
GRADIENT_TOLERANCE = 1e-6
#: Relative agreement of values computed two ways in double precision (CasADi, the scaling by the degree).
VALUE_TOLERANCE = 1e-10
#: Relative agreement of the round trip (the value written, re-evaluated from the stroke written beside it).
ROUND_TRIP_TOLERANCE = 1e-9

#: A line swimmer of unequal spheres and arms, and a tree: a hub with four spheres in tetrahedral directions.
LINE = {"radii": [1.0, 0.8, 1.3, 0.9], "arms": [1.0, 1.2, 0.8]}
TETRA = [
    [0.9428090415820634, 0.0, -0.3333333333333333],
    [-0.4714045207910317, -0.816496580927726, -0.3333333333333333],
    [-0.4714045207910317, 0.816496580927726, -0.3333333333333333],
    [0.0, 0.0, 1.0],
]
TREE = {
    "radii": [0.0, 1.0, 1.0, 1.0, 1.0],
    "arms": [1.0, 1.0, 1.0, 1.0],
    "parents": [0, 0, 0, 0],
    "directions": TETRA,
    "delta": 0.05,
    "eps": 0.05,
}
#: The values of the keys an objective may need, for its test problems (a target is derived from the swimmer).
KEY_VALUES: dict[str, Any] = {"direction": [1.0, 0.5, 0.0], "axis": [0.0, 0.3, 1.0]}


class ConformanceError(AssertionError):
    """An objective fails a conformance check; the message names the objective, the swimmer and what broke."""


def check_objective(objective: Objective, seed: int = 0, round_trip: bool = True) -> list[str]:
    """Run every conformance check on ``objective`` (registered or not); returns the checks passed.

    Raises
    ------
    ConformanceError
        At the first check that fails, naming it.
    """
    if objective.name not in REGISTRY:  # the problem files of the round trip name it: registered while checked
        with registered(objective):
            return check_objective(objective, seed, round_trip)
    if REGISTRY[objective.name] is not objective:
        raise ConformanceError(f"another objective is registered under the name {objective.name!r}")
    passed: list[str] = []
    rng = np.random.default_rng(seed)
    check_words(objective)
    passed.append("words")
    kinds = [twist for twist in (False, True) if objective.applies(twist)]
    if not kinds:
        raise ConformanceError(f"objective {objective.name!r} applies to no swimmer (on_line and on_tree are false)")
    for twist in kinds:
        kind = kind_of(twist)
        problem = example_problem(objective, twist)
        forms = objective.forms_for(problem_forms(problem), problem.require_optimise())
        for harmonics in (1, 3):
            points = [random_point(rng, forms.n_arms, harmonics) for _ in range(3)]
            check_gradient(objective, forms, points, kind)
            check_degree(objective, forms, points, kind)
            check_casadi(objective, forms, points, kind)
            check_vector_form(objective, forms, points, kind)
        passed += [f"{check} ({kind})" for check in ("gradient", "degree", "casadi", "vector form")]
        if round_trip:
            check_round_trip(objective, problem, kind)
            passed.append(f"round trip ({kind})")
    return passed


def fail(objective: Objective, kind: str, what: str) -> ConformanceError:
    """The error of a failed check."""
    return ConformanceError(f"objective {objective.name!r} on a {kind} swimmer: {what}")


def check_words(objective: Objective) -> None:
    """Name, summary and the words of its outputs are not empty, on every swimmer it applies to."""
    words = {"name": objective.name, "summary": objective.summary}
    if objective.on_line:
        words.update(symbol=objective.symbol, noun=objective.noun, physical=objective.physical)
        words["meaning (line)"] = objective.meaning(False)
        words["value_text"] = objective.value_text(1.0)
    if objective.on_tree:
        words.update(tree_symbol=objective.tree_symbol, tree_meaning=objective.tree_meaning)
    missing = [name for name, text in words.items() if not isinstance(text, str) or not text.strip()]
    if missing:
        raise ConformanceError(f"objective {objective.name!r}: empty words: {', '.join(missing)}")
    if objective.sense not in (1.0, -1.0):
        raise ConformanceError(f"objective {objective.name!r}: sense must be MAXIMISE (1) or MINIMISE (-1)")


def random_point(rng: np.random.Generator, n_arms: int, harmonics: int) -> np.ndarray:
    """A random coefficient vector (normal coefficients) of a stroke of ``harmonics`` harmonics."""
    return to_vector(FourierStroke(rng.normal(size=(n_arms, harmonics)), rng.normal(size=(n_arms, harmonics))))


def check_gradient(objective: Objective, forms: Any, points: list[np.ndarray], kind: str) -> None:
    """The gradient against central differences of the value (relative to the gradient's size)."""
    for x in points:
        g = np.asarray(objective.gradient(forms, x), float)
        h = 1e-6 * float(np.linalg.norm(x))
        fd = np.array(
            [(objective.value(forms, x + h * e) - objective.value(forms, x - h * e)) / (2 * h) for e in np.eye(x.size)]
        )
        error = float(np.linalg.norm(g - fd)) / max(float(np.linalg.norm(fd)), 1e-300)
        if not error <= GRADIENT_TOLERANCE:
            raise fail(objective, kind, f"gradient differs from central differences by {error:.3g} (relative)")


def check_degree(objective: Objective, forms: Any, points: list[np.ndarray], kind: str) -> None:
    """``f(s x) = s^degree f(x)`` for s = 0.5 and 3."""
    for x in points:
        f = objective.value(forms, x)
        for s in (0.5, 3.0):
            scaled = objective.value(forms, s * x)
            expected = s**objective.degree * f
            if not abs(scaled - expected) <= VALUE_TOLERANCE * max(abs(expected), abs(scaled), 1e-300):
                raise fail(
                    objective,
                    kind,
                    f"degree {objective.degree} is wrong: f({s:g} x) = {scaled:.12g}, but {s:g}^{objective.degree}"
                    f" f(x) = {expected:.12g}",
                )


def check_casadi(objective: Objective, forms: Any, points: list[np.ndarray], kind: str) -> None:
    """The CasADi expression (what IPOPT minimises, ``-f`` for a maximum) equals the numpy value."""
    import casadi as ca

    n = points[0].size
    harmonics = n // (2 * forms.n_arms)
    x = ca.MX.sym("x", n)
    v = ca.bilin(ca.DM(velocity_form(forms, harmonics)), x, x)
    p = ca.bilin(ca.DM(power_form(forms, harmonics)), x, x)
    f = ca.Function("f", [x], [objective.minimised(v, p, forms.rho)])
    for point in points:
        numpy = objective.value(forms, point)
        minimised = float(f(point))
        casadi = -minimised if objective.sense > 0 else minimised
        if not abs(casadi - numpy) <= VALUE_TOLERANCE * max(abs(numpy), 1e-300):
            raise fail(objective, kind, f"CasADi expression gives {casadi:.12g}, numpy value {numpy:.12g}")


def check_vector_form(objective: Objective, forms: Any, points: list[np.ndarray], kind: str) -> None:
    """The sequential LP's form (:meth:`Objective.on_forms`, sparse forms) gives the same value and gradient."""
    from optstroke.optimise.leading.slp import csr_forms

    harmonics = points[0].size // (2 * forms.n_arms)
    q, qp = csr_forms(forms, harmonics)
    vector = objective.on_forms(q, qp, forms.rho)
    for x in points:
        value, expected = vector.value(x), objective.value(forms, x)
        if not abs(value - expected) <= VALUE_TOLERANCE * max(abs(expected), 1e-300):
            raise fail(objective, kind, f"on_forms value {value:.12g} differs from its value {expected:.12g}")
        g, expected_g = np.asarray(vector.gradient(x), float), objective.gradient(forms, x)
        error = float(np.linalg.norm(g - expected_g)) / max(float(np.linalg.norm(expected_g)), 1e-300)
        if not error <= VALUE_TOLERANCE:
            raise fail(objective, kind, f"on_forms gradient differs from its gradient by {error:.3g} (relative)")


def example_problem(objective: Objective, twist: bool) -> Any:
    """A small problem of this objective on a line or a tree (K = 1, amplitude 1), with the keys it needs."""
    from optstroke.io.problem import problem_from_dict

    swimmer = dict(TREE if twist else LINE)
    table: dict[str, Any] = {"objective": objective.name, "harmonics": 1, "amplitude": 1.0, "starts": 2}
    for key in objective.keys(twist):
        table[key] = KEY_VALUES.get(key)
    if objective.target_key(twist) is not None:  # a target reached by a stroke at half the amplitude
        probe = problem_from_dict({"swimmer": swimmer})
        half = FourierStroke(0.5 * np.eye(probe.geometry.n_arms, 1), 0.5 * np.roll(np.eye(probe.geometry.n_arms, 1), 1))
        if twist:
            from optstroke.optimise.twist.reach import twist_coefficient

            table["target_twist"] = [float(t) for t in twist_coefficient(problem_forms(probe), half)]
        else:
            from optstroke.physics.line.leading_order import velocity_coefficient

            table["target_velocity"] = abs(float(velocity_coefficient(probe.swimmer, half)))
    return problem_from_dict({"title": f"conformance of {objective.name}", "swimmer": swimmer, "optimise": table})


def problem_forms(problem: Any) -> Any:
    """The leading-order forms of a problem's swimmer: a line is its own, a tree's are built (RPY)."""
    if not problem.is_tree:
        return problem.swimmer
    from optstroke.optimise.twist.objectives import tree_stroke_forms

    return tree_stroke_forms(problem.geometry)


def check_round_trip(objective: Objective, problem: Any, kind: str) -> None:
    """Solve, write result.json, read it back: the name is the objective's, and ``evaluate`` gives the value."""
    from optstroke.app.evaluation import evaluate_problem
    from optstroke.app.solve import solve_problem, write_solution
    from optstroke.io.problem import load_problem

    data, result = solve_problem(problem, cross_check=False, workers=1)
    if data["stroke"] is None:
        raise fail(objective, kind, f"the round trip's solve found no stroke (status {data['status']})")
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "run"
        write_solution(problem, data, result, out, force=False, figures=False)
        written = json.loads((out / "result.json").read_text())
        if written.get("objective") != objective.name:
            raise fail(objective, kind, f"result.json names objective {written.get('objective')!r}")
        again = load_problem(out / "result.json")
        if again.optimise is None or again.optimise.objective != objective.name:
            raise fail(objective, kind, "result.json read back has not the objective's settings")
        if has_twist(problem_forms(again)) != (kind == "tree"):
            raise fail(objective, kind, "result.json read back is another kind of swimmer")
        block = evaluate_problem(again).get("objective")
    value = float(written["value"])
    if block is None or not abs(block["value"] - value) <= ROUND_TRIP_TOLERANCE * max(abs(value), 1e-300):
        got = None if block is None else block["value"]
        raise fail(objective, kind, f"evaluate RESULT.json gives {got}, the solve wrote {value:.12g}")
