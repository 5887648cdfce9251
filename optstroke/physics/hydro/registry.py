"""The registry of hydrodynamic models: register, look up by name, iterate in a fixed order.

Every list of model names in the package (problem files, ``--model``, result.json, the evaluation loops) is
read from here. A new model is a new module beside these and one line in :data:`BUILT_IN`
(docs/contributing.md, "Add a hydrodynamic model").
"""

from __future__ import annotations

import difflib
import re

from optstroke.errors import ProblemError
from optstroke.physics.hydro import friction, oseen, rpy
from optstroke.physics.hydro.model import HydroModel

#: The models shipped with the package, in the order every output lists them.
BUILT_IN: tuple[HydroModel, ...] = (friction.MODEL, oseen.MODEL, rpy.MODEL)

#: The model of a tree's leading-order forms and figures unless a problem names another (the most accurate here).
DEFAULT_MODEL = rpy.MODEL.name
#: The paper's model: the default of the line's finite-amplitude functions.
PAPER_MODEL = friction.MODEL.name

#: The asymptotic theory's name in ``optimise.model``: not a hydrodynamic model (it has no pair term).
LEADING = "leading"

_NAME = re.compile(r"^[a-z][a-z0-9_]*$")
_REGISTRY: dict[str, HydroModel] = {}


def register(model: HydroModel) -> HydroModel:
    """Add a model after those already registered (run :func:`~optstroke.physics.hydro.conformance.check_model`
    on it in a test).

    Raises
    ------
    ValueError
        For a name that is not lower-case letters, digits and underscores, is ``leading``, or is taken.
    """
    if not _NAME.match(model.name) or model.name == LEADING:
        raise ValueError(f"model name {model.name!r} must be lower-case letters, digits and _, and not {LEADING!r}")
    if model.name in _REGISTRY:
        raise ValueError(f"a model named {model.name!r} is registered already")
    _REGISTRY[model.name] = model
    return model


def unregister(name: str) -> None:
    """Remove a model that was registered (tests that register a toy model clean up with this)."""
    if name in {m.name for m in BUILT_IN}:
        raise ValueError(f"{name!r} is a built-in model")
    _REGISTRY.pop(name, None)


def models() -> tuple[HydroModel, ...]:
    """Every registered model, in the order of registration (the built-in ones first)."""
    return tuple(_REGISTRY.values())


def names() -> tuple[str, ...]:
    """The names of :func:`models`."""
    return tuple(_REGISTRY)


def lookup(name: str, key: str = "optimise.model") -> HydroModel:
    """The model of this name.

    Raises
    ------
    ProblemError
        Naming ``key``, the registered names and the closest one.
    """
    found = _REGISTRY.get(name) if isinstance(name, str) else None
    if found is not None:
        return found
    close = difflib.get_close_matches(str(name), names(), n=1, cutoff=0.6) if isinstance(name, str) else []
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise ProblemError(key, f"unknown model {name!r}; use one of {', '.join(names())}{hint}")


def hydro_model_of(model: str) -> str:
    """The hydrodynamic model behind ``optimise.model``: the one named, or :data:`DEFAULT_MODEL` for ``leading``
    (a tree's leading-order forms and the figures of a leading-order solve are computed on it)."""
    return DEFAULT_MODEL if model == LEADING else model


def validity_thresholds() -> dict[str, float]:
    """``{name: validity threshold}`` of every registered model."""
    return {m.name: m.validity_threshold for m in models()}


for _model in BUILT_IN:
    register(_model)
