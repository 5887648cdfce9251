"""cvxpy, imported without ``scipy.stats``: cvxpy's quantum-entropy atoms import it (about 1 s) for one
function, ``entropy``, that optstroke never calls; a stand-in forwards to the real one on first use.
"""

from __future__ import annotations

import sys
import types
from typing import Any


def _entropy(*args: Any, **kwargs: Any) -> Any:
    """``scipy.stats.entropy``, imported when first called."""
    from scipy.stats import entropy

    return entropy(*args, **kwargs)


def cvxpy() -> Any:
    """The ``cvxpy`` module; the first import skips ``scipy.stats`` unless it is loaded already.

    While cvxpy loads, ``sys.modules["scipy.stats"]`` is a stand-in holding only ``entropy``; it is
    removed afterwards, so a later ``import scipy.stats`` loads the real module. A cvxpy that needs more
    of ``scipy.stats`` than the stand-in holds is imported again the ordinary way.
    """
    if "cvxpy" in sys.modules or "scipy.stats" in sys.modules:
        import cvxpy

        return cvxpy
    import scipy

    stand_in = types.ModuleType("scipy.stats", "stand-in while cvxpy loads (optstroke.optimise.lazy_cvxpy)")
    stand_in.entropy = _entropy  # type: ignore[attr-defined]
    sys.modules["scipy.stats"] = stand_in
    try:
        import cvxpy
    except ImportError:  # a cvxpy that needs more of scipy.stats: forget the partial import, load it plainly
        for name in [name for name in sys.modules if name == "cvxpy" or name.startswith("cvxpy.")]:
            del sys.modules[name]
        _forget(scipy, stand_in)
        import cvxpy
    finally:
        _forget(scipy, stand_in)
    return cvxpy


def _forget(scipy: Any, stand_in: types.ModuleType) -> None:
    """Remove the stand-in from ``sys.modules`` and from the ``scipy`` package."""
    if sys.modules.get("scipy.stats") is stand_in:
        del sys.modules["scipy.stats"]
    if scipy.__dict__.get("stats") is stand_in:
        del scipy.stats
