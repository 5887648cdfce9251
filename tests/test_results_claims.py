"""Every results README says only what its result.json supports: its tables are read back against the data,
numbers are exact for the strokes they describe or carry no more digits than their stated accuracy, verdicts
are recomputed with tolerances derived from the data, and each row's numbers belong to one stroke that holds
its limits at every time."""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from clihelp import ROOT

from optstroke.optimise.core.limits import peak_values
from optstroke.optimise.core.settings import AGREE_TOLERANCE
from optstroke.physics.line.leading_order import correlation_matrix, efficiency_coefficient, velocity_coefficient
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke

RESULTS = Path(os.environ.get("OPTSTROKE_RESULTS", ROOT / "results"))  # check a fresh regeneration before it lands
FOLDERS = sorted(p.name for p in RESULTS.iterdir() if p.is_dir())
NUMERIC_CELL = re.compile(r"^(?:\*\*)?x?[-+]?[\d.e+-]+(?: %)?(?:, [-+]?[\d.e+-]+)*(?:\*\*)?$")
NUMBER = re.compile(r"[-+]?\d+\.\d+(?:e[-+]?\d+)?|[-+]?\d+e[-+]?\d+")


def _load(name: str) -> tuple[str, dict[str, Any]]:
    return (RESULTS / name / "README.md").read_text(), json.loads((RESULTS / name / "result.json").read_text())


def _tables(text: str) -> list[tuple[list[str], list[list[str]]]]:
    """Markdown tables of a page: (header, rows of cells)."""
    out = []
    for block in re.findall(r"((?:^\|.*\|\n)+)", text, flags=re.M):
        lines = block.strip("\n").splitlines()
        cells = [[c.strip() for c in line.strip().strip("|").split("|")] for line in lines]
        if len(cells) >= 2 and set("".join(cells[1])) <= set("-: "):
            out.append((cells[0], cells[2:]))
    return out


def _nodes(x: Any) -> Iterator[Any]:
    """Every value in a JSON document, the document itself first, depth first."""
    yield x
    children = x.values() if isinstance(x, dict) else x if isinstance(x, list) else ()
    for v in children:
        yield from _nodes(v)


def _leaves(data: Any) -> np.ndarray:
    """Every finite number in a JSON document."""
    return np.array(
        [float(x) for x in _nodes(data) if isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)]
    )


def _printed_decimals(token: str) -> int:
    return len(token.split(".")[1]) if "." in token else 0


def _matches(token: str, value: float, percent: bool = False) -> bool:
    """The printed token is ``value`` (or 100 x value for a percentage) correctly rounded."""
    x = 100 * value if percent else value
    if "e" in token.lower():
        mantissa, _, exponent = token.lower().partition("e")
        unit = 10.0 ** (int(exponent) - _printed_decimals(mantissa))
        return abs(float(token) - x) <= 0.5 * unit * (1 + 1e-9) + 1e-300
    return abs(float(token) - x) <= 0.5 * 10.0 ** -_printed_decimals(token) * (1 + 1e-9)


def _supported(token: str, uncertainty: float) -> bool:
    """No printed digit is finer than the absolute uncertainty (one unit of the last digit at least)."""
    return 10.0 ** -_printed_decimals(token) >= uncertainty * (1 - 1e-9)


def _accuracy(value: float, collocation_value: float | None) -> float:
    """Relative accuracy of an optimum at K, recomputed from the stored values (as the READMEs state it)."""
    gap = 0.0 if collocation_value is None else max(0.0, (collocation_value - value) / abs(value))
    return max(gap, AGREE_TOLERANCE)


def _stroke(d: dict[str, Any]) -> FourierStroke:
    return FourierStroke(np.asarray(d["cos"], float), np.asarray(d["sin"], float))


# ---------------------------------------------------------------- every folder


@pytest.mark.parametrize("name", FOLDERS)
def test_every_folder_has_a_readme_with_version_and_status(name):
    text, data = _load(name)
    assert data.get("version"), name
    assert "optimise-stroke reproduce" in text and name in text, "says how it was regenerated"
    statuses = [data["status"]] if "status" in data else [r["status"] for r in data.get("rows", []) if "status" in r]
    solved = '"solver"' in json.dumps(data) or "runs" in data
    assert statuses or not solved, (name, "runs a solver but records no status")


@pytest.mark.parametrize("name", FOLDERS)
def test_every_number_in_a_table_is_in_the_data(name):
    """Each decimal number of each table is some value of result.json, correctly rounded (no typed-in numbers)."""
    text, data = _load(name)
    leaves = _leaves(data)
    assert leaves.size
    for header, rows in _tables(text):
        for row in rows:
            for cell in row:
                if not NUMERIC_CELL.match(cell):
                    continue  # words around numbers: checked by the folder's own test
                for token in NUMBER.findall(cell.replace("x", " ")):
                    percent = "%" in cell
                    ok = any(_matches(token, v, percent) for v in leaves) or (
                        percent and any(_matches(token, v) for v in leaves)
                    )
                    assert ok, (name, header, row, token)


#: The values of ``solver.method`` (docs/outputs.md): IPOPT, the sequential LP (alone or polished by IPOPT), and the
#: interior-point method of the efficiency and the least power (alone or beaten by IPOPT's check).
SOLVER_METHODS = ("ipopt", "slp", "slp+ipopt", "ipm", "ipm+ipopt")


@pytest.mark.parametrize("name", FOLDERS)
def test_readme_names_the_methods_the_data_records(name):
    """A README that says which solver ran names every ``solver.method`` of its runs, and no other."""
    text, data = _load(name)
    methods = {
        x["method"]
        for x in _nodes(data)
        if isinstance(x, dict) and x.get("method") in SOLVER_METHODS and "seconds" in x
    }
    for row in data.get("rows", []) if isinstance(data.get("rows"), list) else []:
        if isinstance(row, dict) and row.get("method") in SOLVER_METHODS:
            methods.add(row["method"])
    says_ipopt = re.search(r"\bIPOPT\b|`ipopt`", text) is not None
    says_slp = re.search(r"sequential LP|`slp", text) is not None
    says_ipm = re.search(r"interior-point|`ipm`", text) is not None
    if says_ipopt or says_slp or says_ipm:  # a README that names a solver names every one its runs used, and no other
        for m in methods:
            assert f"`{m}`" in text, (name, "solver method not named", m)
    if methods and not any("ipopt" in m for m in methods):
        assert "IPOPT" not in text, (name, "says IPOPT where the data says", methods)
    if methods and not any("slp" in m for m in methods):
        assert "sequential LP" not in text, (name, "says sequential LP where the data says", methods)
    if methods and not any("ipm" in m for m in methods):
        assert "interior-point" not in text, (name, "says interior-point where the data says", methods)


# ---------------------------------------------------------------- two-over-pi


def test_two_over_pi_rows_are_one_stroke_each_within_the_limits():
    text, data = _load("two-over-pi")
    swimmer = Swimmer.equal(3)
    amplitude, rate = 1.0, 4 / math.pi
    (_header, table), *_ = _tables(text)
    assert len(table) == len(data["rows"])
    for cells, row in zip(table, data["rows"], strict=True):
        stroke = _stroke(row["stroke"])
        v = float(velocity_coefficient(swimmer, stroke))
        corr = float(correlation_matrix(stroke)[0, 1])
        assert v == pytest.approx(row["velocity_coefficient"], rel=1e-12)
        assert corr == pytest.approx(row["correlation"], rel=1e-12)
        assert corr == pytest.approx(18 * v / 7, rel=1e-12)  # correlation and v of the same stroke
        lt, dlt = peak_values(stroke)
        assert lt.max() <= amplitude * (1 + 1e-12) and dlt.max() <= rate * (1 + 1e-12)  # at every time
        acc = _accuracy(v, row["collocation_value"])
        assert int(cells[0]) == row["harmonics"]
        for token, value in ((cells[1], corr), (cells[2], corr / (2 / math.pi)), (cells[3], v)):
            assert _matches(token, value), (cells, value)  # each the exact value of the row's stroke
        if row["collocation_value"] is not None:  # the bracket: the bound, and its distance as stated
            assert _matches(cells[4], row["collocation_value"]) and row["collocation_value"] >= v * (1 - 1e-12)
            assert _matches(cells[5], acc), (cells, acc)
        assert cells[-1] == row["status"]


# ---------------------------------------------------------------- nonharmonic-efficiency


def test_nonharmonic_efficiency_rows_and_reading():
    text, data = _load("nonharmonic-efficiency")
    rows = data["rows"]
    (_header, table), *_ = _tables(text)
    assert len(table) == len(rows)
    phi = math.acos(math.sqrt(3) - 2)
    e_star = (7 / 12) ** 2 * math.sin(phi) ** 2 / (2 + math.cos(phi))  # N = 3 harmonic optimum, amplitude 1
    for cells, row in zip(table, rows, strict=True):
        swimmer = Swimmer.equal(row["N"])
        stroke = _stroke(row["stroke"])
        e = float(efficiency_coefficient(swimmer, stroke))
        assert e == pytest.approx(row["efficiency"], rel=1e-12)
        lt, _ = peak_values(stroke)
        assert lt.max() <= 1 + 1e-12
        if row["N"] == 3 and row["harmonics"] <= 2:
            assert e <= e_star * (1 + 1e-12)  # no K = 1 (or 2) stroke within |lt| <= 1 beats the exact optimum
        acc = _accuracy(e, row["collocation_value"])
        assert _matches(cells[2], e) and _matches(cells[5], acc), cells
        assert row["gain_accuracy"] == pytest.approx(e / row["best_harmonic"] * (acc + row["best_harmonic_accuracy"]))
        assert _matches(cells[4].split()[0], row["gain"], percent=True), cells
    by = {(r["N"], r["harmonics"]): r for r in rows}
    pairs = [(n, k) for (n, k) in by if k % 2 == 0 and (n, k - 1) in by]
    same = all(
        abs(by[n, k]["efficiency"] - by[n, k - 1]["efficiency"])
        <= (_accuracy(by[n, k]["efficiency"], by[n, k]["collocation_value"]) + by[n, k - 1]["relative_accuracy"])
        * by[n, k]["efficiency"]
        for n, k in pairs
    )
    assert ("Even harmonics add nothing" in text) == same
    assert ("Even harmonics do add something" in text) == (not same)


# ---------------------------------------------------------------- gain-vs-N


def test_gain_vs_n_tolerances_are_derived_and_verdicts_recomputed():
    text, data = _load("gain-vs-N")
    rows = data["rows"]
    ks = [str(k) for k in data["harmonics"]]
    for r in rows:  # the tolerance of every gain is recomputed from the stored values, not a chosen constant
        acc = {k: _accuracy(r["values"][k], r["collocation_values"][k]) for k in ks}
        assert acc == pytest.approx(r["relative_accuracy"], rel=1e-12)
        for k in ks:
            expected = r["values"][k] / r["values"]["1"] * (acc[k] + acc["1"])
            assert r["gain_accuracy"][k] == pytest.approx(expected, rel=1e-12)
            assert r["gain"][k] == pytest.approx(r["values"][k] / r["values"]["1"] - 1, rel=1e-12, abs=1e-15)
        assert r["peak_amplitude_ratio"] <= 1 + 1e-12
    (_header, table), *_ = _tables(text)
    for cells, r in zip(table, rows, strict=True):
        for token, k in zip(cells[3:-1], ks[1:], strict=True):
            token = token.split()[0]
            assert _matches(token, r["gain"][k], percent=True), (cells, k)
    assert "stops" not in text and "levels off" not in text  # a verdict the accuracy cannot support
    for objective in ("velocity", "efficiency"):
        sel = sorted((r for r in rows if r["objective"] == objective), key=lambda r: r["N"])
        holds, any_fall = True, False
        for k in ks[1:]:
            g = np.array([100 * r["gain"][k] for r in sel])
            a = np.array([100 * r["gain_accuracy"][k] for r in sel])
            falls = int(np.sum(np.diff(g) < -(a[1:] + a[:-1])))
            holds &= bool(g[-1] - g[0] > a[-1] + a[0] and falls == 0)
            any_fall |= falls > 0
            line = next(x for x in text.splitlines() if x.startswith(f"- {objective}, K = {k}:"))
            if falls:
                assert f"falls beyond the accuracy at {falls} of" in line, line
            else:
                assert "falls" not in line, line
            tail, tol = g[-1] - g[-5], a[-1] + a[-5]
            assert f"add {tail:+.2f} points (accuracy {tol:.2f}" in line, line
        summary = next(x for x in text.splitlines() if x.startswith(f"- **{objective}"))
        assert ("does not hold" in summary) == (not holds and any_fall), summary
        assert ("cannot be told from these optima" in summary) == (not holds and not any_fall), summary
        assert ("the claim holds" in summary) == holds, summary


# ---------------------------------------------------------------- co-design


def test_co_design_reading_matches_the_rows():
    text, data = _load("co-design")
    rows = data["rows"]
    agree = sum(bool(r["fixed_geometry_agrees"]) for r in rows)
    assert f"(`fixed_geometry_check.agrees`) in {agree} of {len(rows)} cases" in text
    assert "No case differs" not in text or agree == len(rows)
    for objective in ("velocity", "efficiency"):
        gains = [r["gain"] for r in rows if r["objective"] == objective]
        assert f"gains x{min(gains):.2f} to x{max(gains):.2f}" in text
    (_header, table), *_ = _tables(text)
    for cells, r in zip(table, rows, strict=True):
        acc = max(AGREE_TOLERANCE, abs(r["fixed_geometry_relative_difference"] or 0.0))  # two routes, one optimum
        assert _matches(cells[4], r["value"]) and _supported(cells[4], acc * r["value"]), cells
        assert _matches(cells[6][1:], r["gain"]) and _supported(cells[6][1:], (acc + AGREE_TOLERANCE) * r["gain"])


# ---------------------------------------------------------------- certificates


def test_certificates_status_says_whether_every_target_was_reached():
    text, data = _load("certificates")
    rows = data["rows"]
    reached = sum(bool(r["target_reached"]) for r in rows)
    assert (data["status"] == "optimal") == (reached == len(rows) and all(r["status"] == "optimal" for r in rows))
    assert f"{reached} of {len(rows)} targets reached" in text
    missed = [r["target"] for r in rows if not r["target_reached"]]
    assert ("none" if not missed else ", ".join(missed)) in text
    (_header, table), *_ = _tables(text)
    for cells, r in zip(table, rows, strict=True):
        assert cells[0] == r["target"]
        assert _matches(cells[1], r["lower_bound"]) and _matches(cells[2], r["upper_bound"])
        assert r["upper_bound"] >= r["lower_bound"] * (1 - 1e-12)  # a bound below the incumbent would be false
        assert (cells[4] == "yes") == r["target_reached"]
        assert r["target_reached"] == (r["gap"] <= data["target_gap"])


# ---------------------------------------------------------------- frontier-N4


def test_frontier_reading_matches_the_points():
    text, data = _load("frontier-N4")
    f = data["frontier"]
    v, p = np.array(f["velocity"]), np.array(f["power"])
    h = np.array([np.nan if x is None else x for x in f["harmonic_phase_only_power"]], float)
    reach = np.isfinite(h) & (v > 0)
    saving = 100 * np.max(1 - p[reach] / h[reach])
    assert f"save up to {saving:.1f} % of the power" in text
    (_header, table), *_ = _tables(text)
    for cells, vi, pi in zip(table, v, p, strict=True):
        assert _matches(cells[0], vi) and _matches(cells[1], pi)


# ---------------------------------------------------------------- paper sweeps


@pytest.mark.parametrize("name", [f for f in FOLDERS if f.startswith("paper-sweep")])
def test_sweep_readme_states_the_maxima_of_its_data(name):
    text, data = _load(name)
    for objective in ("velocity", "efficiency"):
        value = data["maxima"][objective]["value"]
        assert f"{value:.6f}" in text, (name, objective, value)
