"""The conformance check every hydrodynamic model must pass, in the spirit of scikit-learn's ``check_estimator``.

``check_model(model)`` runs every check below on random non-overlapping configurations (fixed seed) and
raises :class:`ConformanceError` naming each one that fails; ``tests/test_model_conformance.py`` runs it over
the registry, and a contributor runs it on a new model before registering it (docs/contributing.md).

* the declaration: a name (lower case, not ``leading``), a label, a summary, a kind, a validity threshold in [0, 1);
* the far field: the normalised grand matrix tends to the identity at infinite separation;
* symmetry of the grand matrix (the pair term is symmetric in the two spheres);
* positive definiteness at non-overlapping configurations, close contact included, for a model that claims it;
* the line reduction: the line's scalar matrix (numpy, and entry by entry as for CasADi) is ``e . B . e`` of the
  3D blocks;
* one formula for every path: numpy batched over samples, number by number, complex (the complex step), CasADi
  SX and MX agree to rounding;
* the complex-step derivative of the 3D grand matrix matches a central difference.

``check_environment(environment)`` checks an environment (docs/contributing.md, "Add an environment"): its name,
``keeps_lines`` and one-line refusals, its blocks (shape, real for real positions, the same batched as one at a
time), and every check above for each registered model it accepts, at configurations in its fluid that its
caller may place close to its boundaries (``sample``).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.random import Generator

from optstroke.physics.hydro.environment import FREE_SPACE, Environment
from optstroke.physics.hydro.matrices import line_normalised, line_normalised_entries, normalised_grand
from optstroke.physics.hydro.model import KINDS, HydroModel, arm_unit_radii

#: Size parameter of the random configurations (radii ``a = 2 delta R / 3`` of 0.1 to 0.3 arms).
DELTA = 0.3
#: Agreement "to rounding" of two paths of one formula, relative to the largest value.
ROUNDING = 1e-12


class ConformanceError(AssertionError):
    """A model that does not conform; the message names every check it fails and why."""


def _radii(rng: Generator, s: int) -> np.ndarray:
    return rng.uniform(0.5, 1.5, s)


def _apart(x: np.ndarray, a: np.ndarray) -> bool:
    """True when no two spheres at ``x`` (s, 3) of radii ``a`` overlap."""
    d = np.linalg.norm(x[:, None] - x[None, :], axis=-1)
    np.fill_diagonal(d, np.inf)
    return bool(np.all(d > a[:, None] + a[None, :]))


def configurations(rng: Generator, count: int, s: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Radii ``R`` (s,) and ``count`` non-overlapping configurations (count, s, 3); half of them in close contact."""
    radii = _radii(rng, s)
    a = arm_unit_radii(radii, DELTA)
    out: list[np.ndarray] = []
    while len(out) < count:
        if len(out) % 2:  # a chain of spheres each nearly touching the one before
            x = np.zeros((s, 3))
            for k in range(1, s):
                e = rng.normal(size=3)
                x[k] = x[k - 1] + (a[k - 1] + a[k]) * (1 + 1e-6) * e / np.linalg.norm(e)
        else:
            x = rng.uniform(-1.0, 1.0, (s, 3))
        if _apart(x, a):
            out.append(x)
    return radii, np.array(out)


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    scale = max(float(np.max(np.abs(a))), float(np.max(np.abs(b))), float(np.finfo(float).tiny))
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)))) / scale


#: ``(rng, count) -> (radii R (s,), positions (count, s, 3))``: the non-overlapping configurations a check runs on.
Sampler = Callable[[Generator, int], tuple[np.ndarray, np.ndarray]]


def check_declaration(
    model: HydroModel, rng: Generator, environment: Environment, sample: Sampler = configurations
) -> str | None:
    """Name, label, summary, kind and validity threshold."""
    if not isinstance(model.name, str) or not re.match(r"^[a-z][a-z0-9_]*$", model.name) or model.name == "leading":
        return f"name {model.name!r} must be lower-case letters, digits and _, and not 'leading'"
    if not isinstance(model.label, str) or not model.label.strip():
        return "label is empty: outputs need words for the model (e.g. 'RPY model')"
    if not isinstance(model.summary, str) or not model.summary.strip():
        return "summary is empty: docs and refusals need one line on what the model is"
    if model.kind not in KINDS:
        return f"kind {model.kind!r} must be one of {', '.join(KINDS)}"
    t = model.validity_threshold
    if not isinstance(t, (int, float)) or not math.isfinite(t) or not 0.0 <= t < 1.0:
        return f"validity threshold {t!r} must be in [0, 1) (the normalised matrix is I far apart)"
    if not callable(model.pair):
        return "pair term is not callable"
    return None


def check_far_field(
    model: HydroModel, rng: Generator, environment: Environment, sample: Sampler = configurations
) -> str | None:
    """The normalised grand matrix is the identity at infinite separation (1e8 arms: within 1e-6); free space only."""
    if environment is not FREE_SPACE:
        return None
    radii, xs = configurations(rng, 4)
    b = normalised_grand(model, 1e8 * xs, radii, DELTA)
    gap = float(np.max(np.abs(b - np.eye(b.shape[-1]))))
    if not gap <= 1e-6:
        return f"far field: the normalised grand matrix differs from I by {gap:.3g} at a separation of 1e8 arms"
    return None


def check_symmetry(
    model: HydroModel, rng: Generator, environment: Environment, sample: Sampler = configurations
) -> str | None:
    """The grand matrix is symmetric (the pair term is symmetric in the two spheres)."""
    radii, xs = sample(rng, 16)
    b = normalised_grand(model, xs, radii, DELTA, environment)
    gap = _relative(b, np.swapaxes(b, -1, -2))
    if not gap <= ROUNDING:
        return (
            f"symmetry: the grand matrix is not symmetric (relative difference {gap:.3g}); the pair term must not"
            " change when the two spheres are exchanged (a_i <-> a_j)"
        )
    return None


def check_positive_definite(
    model: HydroModel, rng: Generator, environment: Environment, sample: Sampler = configurations
) -> str | None:
    """A model that claims it is positive definite at every non-overlapping configuration, close contact included."""
    if not model.positive_definite:
        return None
    radii, xs = sample(rng, 400)
    lam = np.linalg.eigvalsh(normalised_grand(model, xs, radii, DELTA, environment))[:, 0]
    if not np.min(lam) > 0.0:
        return (
            f"positive definiteness: the model claims it, but the smallest eigenvalue is {np.min(lam):.3g} at a"
            " non-overlapping configuration"
        )
    return None


def check_line_reduction(
    model: HydroModel, rng: Generator, environment: Environment, sample: Sampler = configurations
) -> str | None:
    """On a line along ``e`` the line's matrices equal ``e . B_ij . e`` of the 3D blocks (where lines stay lines)."""
    import casadi as ca

    if not environment.keeps_lines:
        return None

    radii = _radii(rng, 4)
    a = arm_unit_radii(radii, DELTA)
    e = rng.normal(size=3)
    e /= np.linalg.norm(e)
    gaps = (a[:-1] + a[1:]) * (1.0 + rng.uniform(1e-3, 3.0, (6, 3)))
    t = np.concatenate([np.zeros((6, 1)), np.cumsum(gaps, axis=1)], axis=1)  # (6, 4) positions along e
    b3 = normalised_grand(model, t[..., None] * e, radii, DELTA, environment)
    projected = np.einsum("i,mxiyj,j->mxy", e, b3.reshape(6, 4, 3, 4, 3), e)
    line = line_normalised(model, radii, t, DELTA)
    if not _relative(line, projected) <= ROUNDING:
        return (
            f"line reduction: the line's matrix differs from e.B.e of the 3D blocks by {_relative(line, projected):.3g}"
        )
    entries = np.array([line_normalised_entries(model, list(radii), list(row), DELTA) for row in t], dtype=float)
    if not _relative(entries, line) <= ROUNDING:
        gap = _relative(entries, line)
        return f"line reduction: the entry-by-entry matrix (CasADi's assembly) differs from numpy's by {gap:.3g}"
    sym = ca.SX.sym("x", 4)
    built = line_normalised_entries(model, list(radii), [sym[k] for k in range(4)], DELTA)
    f = ca.Function("line", [sym], [ca.vertcat(*[ca.horzcat(*row) for row in built])])
    on_casadi = np.array([np.array(f(row)) for row in t])
    if not _relative(on_casadi, line) <= ROUNDING:
        return f"line reduction: CasADi's line matrix differs from numpy's by {_relative(on_casadi, line):.3g}"
    return None


def _points(rng: Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``r^2, a_i, a_j`` (count,) of sphere pairs that do not overlap."""
    radii = _radii(rng, 24)
    a = arm_unit_radii(radii, DELTA)
    a_i, a_j = a[:12], a[12:]
    r = (a_i + a_j) * (1.0 + rng.uniform(1e-6, 20.0, 12))
    return r * r, a_i, a_j


def _coefficients(model: HydroModel, r2: Any, a_i: Any, a_j: Any, shape: tuple[int, ...]) -> np.ndarray:
    """``(c_I, c_rr)`` as an array (2, ...) of the given shape (a constant coefficient broadcast)."""
    return np.array([np.broadcast_to(c, shape) for c in model.pair(r2, a_i, a_j)])


def _one_by_one(model: HydroModel, r2: np.ndarray, a_i: np.ndarray, a_j: np.ndarray) -> np.ndarray:
    rows = [model.pair(float(x), float(y), float(z)) for x, y, z in zip(r2, a_i, a_j, strict=True)]
    return np.array([[float(c) for c in row] for row in rows]).T


def _on_complex(model: HydroModel, r2: np.ndarray, a_i: np.ndarray, a_j: np.ndarray) -> np.ndarray:
    out = _coefficients(model, r2 + 0j, a_i + 0j, a_j + 0j, r2.shape)
    if np.max(np.abs(out.imag)) > 0.0:
        raise ValueError("a real input gave an imaginary part")
    return out.real


def _on_casadi(kind: Any, model: HydroModel, r2: np.ndarray, a_i: np.ndarray, a_j: np.ndarray) -> np.ndarray:
    import casadi as ca

    x, y, z = kind.sym("r2"), kind.sym("a_i"), kind.sym("a_j")
    c_i, c_rr = model.pair(x, y, z)
    f = ca.Function("pair", [x, y, z], [c_i + 0 * x, c_rr + 0 * x])  # + 0 x: a constant is an expression too
    return np.array([[float(v) for v in f(p, q, w)] for p, q, w in zip(r2, a_i, a_j, strict=True)]).T


def check_one_formula(
    model: HydroModel, rng: Generator, environment: Environment, sample: Sampler = configurations
) -> str | None:
    """numpy (batched), numbers, complex, CasADi SX and MX give the same pair coefficients to rounding."""
    import casadi as ca

    r2, a_i, a_j = _points(rng)
    batched = _coefficients(model, r2, a_i, a_j, r2.shape).astype(float)
    paths: dict[str, Callable[[], np.ndarray]] = {
        "numbers one by one": lambda: _one_by_one(model, r2, a_i, a_j),
        "complex numbers": lambda: _on_complex(model, r2, a_i, a_j),
        "CasADi SX": lambda: _on_casadi(ca.SX, model, r2, a_i, a_j),
        "CasADi MX": lambda: _on_casadi(ca.MX, model, r2, a_i, a_j),
    }
    for name, path in paths.items():
        try:
            values = path()
        except Exception as exc:
            return f"one formula: the pair term fails on {name} ({type(exc).__name__}: {exc}); use + - * / and ** only"
        gap = _relative(values, batched)
        if not gap <= ROUNDING:
            return f"one formula: the pair term on {name} differs from numpy's (batched) by {gap:.3g} (relative)"
    return None


def check_complex_step(
    model: HydroModel, rng: Generator, environment: Environment, sample: Sampler = configurations
) -> str | None:
    """The complex-step derivative of the 3D grand matrix along a random motion matches a central difference."""
    radii, xs = sample(rng, 6)
    v = rng.normal(size=xs.shape)
    h = 1e-30
    step = normalised_grand(model, xs + 1j * h * v, radii, DELTA, environment).imag / h
    c = 1e-6
    central = (
        normalised_grand(model, xs + c * v, radii, DELTA, environment)
        - normalised_grand(model, xs - c * v, radii, DELTA, environment)
    ) / (2 * c)
    gap = _relative(step, central)
    if not gap <= 1e-6:
        return (
            f"complex step: its derivative differs from a central difference by {gap:.3g} (relative); the pair term"
            " must be complex-safe (no abs, no conjugate, no real-only functions)"
        )
    return None


#: Every check, in the order they run.
CHECKS: tuple[Callable[[HydroModel, Generator, Environment, Sampler], str | None], ...] = (
    check_declaration,
    check_far_field,
    check_symmetry,
    check_positive_definite,
    check_line_reduction,
    check_one_formula,
    check_complex_step,
)


def failures(
    model: HydroModel, seed: int = 0, environment: Environment = FREE_SPACE, sample: Sampler | None = None
) -> list[str]:
    """The message of every check the model fails in the environment (empty when it conforms).

    ``sample`` gives the configurations of the symmetry, positive-definiteness and complex-step checks (default
    :func:`configurations`); an environment with boundaries passes configurations in its fluid, close to them.
    """
    found = []
    for check in CHECKS:
        try:
            message = check(model, np.random.default_rng(seed), environment, sample or configurations)
        except Exception as exc:
            message = f"{check.__name__.removeprefix('check_')}: raised {type(exc).__name__}: {exc}"
        if message:
            found.append(message)
        if check is check_declaration and message:
            break  # the rest would only repeat that the declaration is broken
    return found


def check_model(
    model: HydroModel, seed: int = 0, environment: Environment = FREE_SPACE, sample: Sampler | None = None
) -> None:
    """Run every check on ``model``, in free space or in another environment.

    In an environment other than free space the far-field check is skipped (the self blocks need not tend to
    ``I``), and so is the line reduction where lines do not stay lines; symmetry, positive definiteness (where
    the model claims it) and the complex step are checked on the environment's blocks, at the configurations
    of ``sample`` (:func:`failures`).

    Raises
    ------
    ConformanceError
        Naming the model (and the environment) and every check it fails.
    """
    found = failures(model, seed, environment, sample)
    if found:
        where = "" if environment is FREE_SPACE else f" in {environment.name}"
        raise ConformanceError(f"model {getattr(model, 'name', model)!r}{where} does not conform: " + "; ".join(found))


def check_blocks(model: HydroModel, rng: Generator, environment: Environment, sample: Sampler) -> str | None:
    """The environment's blocks have the shape (..., s, s, 3, 3), are real for real positions, and the same
    batched as one configuration at a time."""
    radii, xs = sample(rng, 6)
    a = arm_unit_radii(radii, DELTA)
    s = xs.shape[-2]
    batched = np.asarray(environment.blocks(model, xs, a))
    if batched.shape != (*xs.shape[:-2], s, s, 3, 3):
        return f"blocks: shape {batched.shape} for positions {xs.shape}; must be (..., s, s, 3, 3)"
    if np.iscomplexobj(batched) and np.max(np.abs(batched.imag)) > 0.0:
        return "blocks: real positions gave an imaginary part"
    single = np.array([environment.blocks(model, x, a) for x in xs])
    gap = _relative(batched.real, single.real)
    if not gap <= ROUNDING:
        return f"blocks: batched over configurations they differ from one at a time by {gap:.3g} (relative)"
    return None


def environment_failures(environment: Environment, seed: int = 0, sample: Sampler | None = None) -> list[str]:
    """The message of every check the environment fails (empty when it conforms): its declaration, one-line
    refusals, and for each registered model it accepts, :func:`check_blocks` and every check of :func:`failures`."""
    from optstroke.physics.hydro import registry

    found = []
    name = getattr(environment, "name", None)
    if not isinstance(name, str) or not name.strip():
        found.append("name is empty: outputs need words for the environment")
    if not isinstance(getattr(environment, "keeps_lines", None), bool):
        found.append("keeps_lines must be True or False (whether spheres on a line stay on it)")
    accepted = []
    for model in registry.models():
        reason = environment.refusal(model)
        if reason is None:
            accepted.append(model)
        elif not isinstance(reason, str) or not reason.strip() or "\n" in reason:
            found.append(f"refusal of {model.name}: must be None or one line saying why and what to use instead")
    if not accepted:
        found.append("it accepts no registered model")
    for model in accepted:
        try:
            message = check_blocks(model, np.random.default_rng(seed), environment, sample or configurations)
        except Exception as exc:
            message = f"blocks: raised {type(exc).__name__}: {exc}"
        found += [
            f"{model.name}: {m}" for m in ([message] if message else []) + failures(model, seed, environment, sample)
        ]
    return found


def check_environment(environment: Environment, seed: int = 0, sample: Sampler | None = None) -> None:
    """Run every environment check (:func:`environment_failures`).

    Parameters
    ----------
    environment
        The environment (docs/contributing.md, "Add an environment").
    seed
        Seed of the random configurations.
    sample
        Configurations in the environment's fluid; one with boundaries passes configurations close to them (a
        wall: spheres nearly touching it and each other), so that positive definiteness is tested where it is
        hardest. Default :func:`configurations`.

    Raises
    ------
    ConformanceError
        Naming the environment and every check it fails.
    """
    found = environment_failures(environment, seed, sample)
    if found:
        raise ConformanceError(
            f"environment {getattr(environment, 'name', environment)!r} does not conform: " + "; ".join(found)
        )
