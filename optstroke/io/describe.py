"""Words for what an output shows: swimmer, model, objective, K, limits, and the value with its meaning.

Figures, reports and the console summary take their titles and captions from here, so that a
test can check the labels (issue 10, item 4). Conventions and symbols: physics notes, "Model
and conventions" and "Leading-order (asymptotic) results"; units as in the README.
"""

from __future__ import annotations

import html
import re
from collections.abc import Mapping, Sequence
from typing import Any

from optstroke.optimise.core import objectives
from optstroke.physics.hydro import registry

ACTIVE = 1.0 - 1e-3
"""A limit whose largest ratio on the fine grid reaches this is called active."""


def model_label(model: str) -> str:
    """``leading order``, or the registered model's label (``RPY model``); an unknown name as it is."""
    if model == registry.LEADING:
        return "leading order"
    return next((m.label for m in registry.models() if m.name == model), model)


def __getattr__(name: str) -> Any:
    """``MODEL_NAMES``: ``{name: label}`` of ``leading`` and every registered model, read when asked."""
    if name == "MODEL_NAMES":
        return {m: model_label(m) for m in (registry.LEADING, *registry.names())}
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


DIFFERENCE_NAMES = ("phi", "psi", "chi")


def numbers(values: Sequence[float], digits: int = 3, most: int = 8) -> str:
    """``1, 0.8, 1.2``; a long list as its range and length."""
    vals = [float(x) for x in values]
    if len(vals) <= most:
        return ", ".join(f"{x:.{digits}g}" for x in vals)
    return f"{min(vals):.{digits}g} to {max(vals):.{digits}g} ({len(vals)} values)"


def all_equal(values: Sequence[float]) -> bool:
    """True when every entry equals the first (to 1e-12)."""
    return all(abs(float(x) - float(values[0])) <= 1e-12 for x in values)


def swimmer_text(swimmer: Mapping[str, Any]) -> str:
    """``N = 4 spheres, radii 1.4, 0.8, 1, 0.8, arms 1, 0.8, 1.2, eps = 0.3, delta = 0.3``.

    ``swimmer`` is the plain-data form of result.json (``radii``, ``arms``, optional ``eps``, ``delta``).
    """
    radii, arms = list(swimmer["radii"]), list(swimmer["arms"])
    parts = [f"N = {len(radii)} " + ("equal spheres" if all_equal(radii) else "spheres")]
    if not all_equal(radii):
        parts.append(f"radii {numbers(radii)}")
    parts.append("equal arms" if all_equal(arms) else f"arms {numbers(arms)}")
    if swimmer.get("eps") is not None and swimmer.get("delta") is not None:
        parts.append(f"eps = {float(swimmer['eps']):g}, delta = {float(swimmer['delta']):g}")
    return ", ".join(parts)


def per_arm(values: Sequence[float]) -> str:
    """One number when all arms share it, else the list."""
    return f"{float(values[0]):.4g}" if all_equal(values) else f"({numbers(values, 4)})"


def limits_text(limits: Mapping[str, Any], check: Mapping[str, Any] | None = None, contact_active: bool = False) -> str:
    """``|lt| <= 1 (active), |dlt/dtau| <= 1.273 (active), no contact``: the limits, active ones marked.

    ``limits`` and ``check`` are result.json's ``limits`` and ``constraint_check`` blocks; a limit
    is active when its largest ratio on the fine grid is at least :data:`ACTIVE`.
    """
    check = check or {}

    def mark(key: str) -> str:
        ratio = check.get(key)
        return " (active)" if ratio is not None and ratio >= ACTIVE else ""

    parts = [f"|lt| <= {per_arm(limits['amplitude'])}{mark('amplitude_ratio')}"]
    if limits.get("rate") is not None:
        parts.append(f"|dlt/dtau| <= {per_arm(limits['rate'])}{mark('rate_ratio')}")
    if limits.get("power") is not None:
        parts.append(f"p <= {float(limits['power']):.4g}{mark('power_ratio')}")
    if limits.get("no_contact_lowest_lt") is not None:
        parts.append("no contact" + (" (active)" if contact_active else ""))
    return ", ".join(parts)


def model_text(model: str, swimmer: Mapping[str, Any] | None = None) -> str:
    """``leading order`` or ``RPY model at eps = 0.2, delta = 0.2``."""
    name = model_label(model)
    if model != "leading" and swimmer is not None and swimmer.get("eps") is not None:
        name += f" at eps = {float(swimmer['eps']):g}, delta = {float(swimmer['delta']):g}"
    return name


def task_text(settings: Mapping[str, Any]) -> str:
    """``maximise velocity over strokes of K = 15 harmonics`` (or phase-only, or least power)."""
    objective = objectives.named(settings["objective"])
    if settings.get("phase_only"):
        space = "harmonic strokes of the given amplitudes (phases free)"
    else:
        space = f"strokes of K = {settings['harmonics']} harmonics"
    return f"{objective.task(settings)} over {space}"


def value_text(objective: str, model: str, value: float, swimmer: Mapping[str, Any] | None = None) -> str:
    """The value with its meaning, e.g. ``v = 0.2444: velocity coefficient, V0 = eps^2 delta v (units of omega L)``."""
    scales = swimmer is not None and swimmer.get("eps") is not None and swimmer.get("delta") is not None
    eps = float(swimmer["eps"]) if scales and swimmer is not None else None
    delta = float(swimmer["delta"]) if scales and swimmer is not None else None
    name = None if model == "leading" else model_label(model)
    return objectives.named(objective).value_text(value, name, eps, delta)


def solve_caption(data: Mapping[str, Any], contact_active: bool = False) -> list[str]:
    """Three lines naming the swimmer, the problem (model, objective, K, limits) and the value.

    ``data`` is a result.json of ``solve``.
    """
    settings = data["settings"]
    swimmer = data["swimmer"]
    problem = f"{model_text(data.get('model', 'leading'), swimmer)}: {task_text(settings)}"
    limits = "limits " + limits_text(data["limits"], data.get("constraint_check"), contact_active)
    value = value_text(data["objective"], data.get("model", "leading"), float(data["value"]), swimmer)
    return [swimmer_text(swimmer), f"{problem}; {limits}", f"{value}; status {data['status']}"]


def difference_name(j: int) -> str:
    """``phi``, ``psi``, ``chi``, then ``d4``, ``d5``, ... for the j-th phase difference (0-based)."""
    return DIFFERENCE_NAMES[j] if j < len(DIFFERENCE_NAMES) else f"d{j + 1}"


def difference_label(j: int) -> str:
    """Axis label of the j-th phase difference: ``phi = phi_1 - phi_2 (rad)``."""
    return f"{difference_name(j)} = phi_{j + 1} - phi_{j + 2} (rad)"


def harmonic_text(amplitudes: Sequence[float]) -> str:
    """``harmonic strokes lt_a = A_a cos(tau + phi_a), A = 1``."""
    return f"harmonic strokes lt_a = A_a cos(tau + phi_a), A = {per_arm(amplitudes)}"


def sweep_scales_text(swimmer: Mapping[str, Any]) -> str:
    """What eps and delta change in a leading-order sweep (formulas between backticks)."""
    if swimmer.get("eps") is not None and swimmer.get("delta") is not None:
        eps, delta = float(swimmer["eps"]), float(swimmer["delta"])
        return (
            f"The sweep is leading order: eps = {eps:g} and delta = {delta:g} only scale the values,"
            f" `V0 = eps^2 delta v = {eps**2 * delta:.4g} v` and `E = eps^2 delta^2 e = {eps**2 * delta**2:.4g} e`"
            " (the physical columns of the table); the maximisers do not depend on them."
        )
    return (
        "The sweep is leading order and uses no eps or delta (the problem gives none): v and e are"
        " coefficients, `V0 = eps^2 delta v` and `E = eps^2 delta^2 e` for any small eps and delta."
    )


GREEK = {
    "eps": "ε",
    "delta": "δ",
    "omega": "ω",
    "tau": "τ",
    "phi": "φ",
    "psi": "ψ",
    "chi": "χ",
    "rho": "ρ",
    "pi": "π",
    "mu": "μ",
    "lt": "l̃",
    "dlt": "dl̃",
    "dtau": "dτ",
}
_TOKEN = re.compile(r"([A-Za-z][A-Za-z0-9]*)(_\{?[0-9A-Za-z]+\}?)?(\^\{?-?[0-9A-Za-z]+\}?)?|<=|>=|!=|[^A-Za-z]")


def formula_html(text: str) -> str:
    """HTML for an ASCII formula: Greek names as letters, ``x^2`` and ``x_1`` as super- and subscripts.

    ``V0 = eps^2 delta v`` gives ``<i>V</i><sub>0</sub> = ε<sup>2</sup> δ <i>v</i>`` (``V0`` is read as ``V_0``).
    """
    out = []
    for m in _TOKEN.finditer(text):
        word, sub, sup = m.group(1), m.group(2), m.group(3)
        if word is None:
            token = m.group(0)
            out.append({"<=": "≤", ">=": "≥", "!=": "≠", "-": "−", "*": "·"}.get(token, html.escape(token)))
            continue
        digits = re.fullmatch(r"([A-Za-z])([0-9]+)", word)
        if digits is not None and sub is None:  # V0, x1: a letter with a numeric subscript
            word, sub = digits.group(1), "_" + digits.group(2)
        name = GREEK.get(word, html.escape(word))
        piece = f"<i>{name}</i>" if len(word) == 1 and word.isalpha() else name
        if sub is not None:
            piece += f"<sub>{html.escape(sub[1:].strip('{}'))}</sub>"
        if sup is not None:
            piece += f"<sup>{html.escape(sup[1:].strip('{}')).replace('-', '−')}</sup>"
        out.append(piece)
    return "".join(out)


def inline_html(text: str) -> str:
    """HTML of a sentence whose formulas are written between backticks (as in report.md)."""
    parts = text.split("`")
    return "".join(
        f"<span class='math'>{formula_html(part)}</span>" if k % 2 else html.escape(part)
        for k, part in enumerate(parts)
    )


def sweep_caption(data: Mapping[str, Any], objective: str) -> list[str]:
    """Lines naming the swimmer, the strokes swept, and the maximum of ``objective`` with its meaning.

    ``data`` is a result.json of ``sweep`` (``swimmer``, ``sweep``, ``axes``, ``maxima``).
    """
    sweep = data["sweep"]
    best = data["maxima"][objective]
    names = [difference_name(j) for j in range(len(best["phase_differences"]))]
    where = ", ".join(f"{n} = {x:.4f}" for n, x in zip(names, best["phase_differences"], strict=True))
    strokes = f"leading order, {harmonic_text(sweep['amplitudes'])}, over {data['grid_points']} grid points"
    if sweep.get("ratios") is not None:
        shown = (
            f"one curve each, the maximum's ratio {float(best['ratio']):g} thicker"
            if len(best["phase_differences"]) == 1
            else f"shown at the maximum's ratio {float(best['ratio']):g} (ratios.png: every ratio)"
        )
        strokes += f"; arm {sweep['ratio_arm']}'s amplitude scaled by {numbers(sweep['ratios'])}, {shown}"
    swept = objectives.named(objective)
    label = f"{swept.noun} {swept.symbol}"
    value = f"red star: maximum {swept.symbol} = {float(best['value']):.6g} ({label}, {swept.physical}) at {where}"
    if not swept.signed:  # even under time reversal: of the two mirror maxima, the one that swims forward
        value += " (the forward-swimming twin)"
    return [swimmer_text(data["swimmer"]), strokes, value]
