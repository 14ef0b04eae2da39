"""Baselines for the follow-the-leader planner, on the same robot and the same tip points
(docs/design.md §6.3, "Baselines").

Every baseline starts from the straight arm on the rail with the base at 0 and moves the arm
step by step so that its tip reaches each given tip point in turn:

- :func:`fabrik_forward_pass`: the single FABRIK pass the paper shows as the naive FTL (its
  Figure 15(a)). The tip lands on the target and every joint is dragged along the line towards
  its previous place; the base joint leaves the rail.
- :func:`fabrik`: full FABRIK with the base held on the rail line, sliding along it.
- :func:`numerical_ftl`: the prior work's numerical FTL, a constrained optimisation per step
  (scipy SLSQP): the joints as close to the path as possible, subject to the tip on target.

The *path* all three are measured against is the polyline the geometric planner would hold
(:func:`baseline_path`): the rail behind the base, the initial straight arm, then the tip
points. At step t the path is its prefix through tip point t, i.e. the path the tip has
travelled so far.

Each function returns a :class:`BaselineResult`; :func:`compare` runs several and returns one
table row (a dict) per method.
"""

from __future__ import annotations

import types
from collections.abc import Callable, Iterable, Mapping

from ..errors import InputError
from ..manipulator import Manipulator
from ._fabrik import FABRIK_LENGTH_TOLERANCE, fabrik, fabrik_forward_pass  # noqa: F401  (a public constant)
from ._slsqp import numerical_ftl
from .result import BaselineResult, baseline_path, distance_to_path

__all__ = [
    "BaselineResult",
    "distance_to_path",
    "baseline_path",
    "fabrik_forward_pass",
    "fabrik",
    "numerical_ftl",
    "compare",
    "METHODS",
]


# -- comparison -----------------------------------------------------------------------------------

#: The baselines by name, as :func:`compare` accepts them.
METHODS: Mapping[str, Callable[..., BaselineResult]] = types.MappingProxyType(
    {"fabrik_forward_pass": fabrik_forward_pass, "fabrik": fabrik, "numerical_ftl": numerical_ftl}
)


def compare(
    m: Manipulator,
    tip_points,
    methods: Iterable[str | Callable[..., BaselineResult]] | None = None,
    *,
    options: Mapping[str, Mapping[str, object]] | None = None,
) -> list[dict[str, object]]:
    """Run several baselines on the same robot and tip points; one table row per method.

    Parameters
    ----------
    m : Manipulator
    tip_points : array_like, shape (T, 3)
    methods : iterable of str or callable, optional
        Names from :data:`METHODS` (default: all of them), or callables
        ``f(m, tip_points) -> BaselineResult`` (e.g. a wrapper around another planner, to put it
        in the same table).
    options : mapping, optional
        Keyword arguments per method name, e.g. ``{"fabrik": {"tol": 1e-6}}``.

    Returns
    -------
    list of dict
        :meth:`BaselineResult.summary` of every method, in order: ``method`` (the name given,
        or a callable's ``__name__``), ``steps``, ``tip_error_max`` (mm), ``max_deviation``
        (mm), ``base_off_rail_max`` (mm), ``mean_seconds_per_step`` (s), ``limit_violations``,
        ``converged_steps``.
    """
    options = dict(options or {})
    used: set[str] = set()
    rows = []
    for method in METHODS if methods is None else methods:
        if callable(method):
            fn, name = method, getattr(method, "__name__", repr(method))
        elif method in METHODS:
            fn, name = METHODS[method], method
        else:
            raise InputError(f"methods: expected one of {sorted(METHODS)} or a callable, got {method!r}")
        used.add(name)
        result = fn(m, tip_points, **dict(options.get(name, {})))
        if not isinstance(result, BaselineResult):
            raise InputError(f"methods: {name} returned {type(result).__name__}, expected BaselineResult")
        rows.append(result.summary() | {"method": name})
    unused = sorted(set(options) - used)
    if unused:
        raise InputError(f"options: no method named {unused} was run")
    return rows
