"""Analysis of follow-the-leader runs (docs/design.md §6): chord deviation, envelopes, the closed
forms and their table.

Closed forms, for a section of length L and a joint bend limit theta:

- the largest chord deviation, at a path corner that turns by theta with the section straddling
  it symmetrically: ``delta = (L / 2) tan(theta / 2)`` (24.8 mm for L = 185 mm, theta = pi/6);
- the smallest turning radius the arm can follow, the circle on which consecutive chords of
  length L meet at theta: ``R = L / (2 sin(theta / 2))`` (357 mm for L = 185 mm, theta = pi/6).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .planner import Arrangement

__all__ = [
    "max_deviation_bound",
    "min_turning_radius",
    "deviation_table",
    "check_section_length",
    "check_bend_limit_deg",
    "RunSummary",
    "summarize",
    "deviation_history",
    "chord_deviation",
]


def max_deviation_bound(length, theta):
    """Closed-form largest chord deviation (L/2) tan(theta/2), mm; broadcasts over arrays."""
    return np.asarray(length) / 2 * np.tan(np.asarray(theta) / 2)


def min_turning_radius(length, theta):
    """Closed-form smallest turning radius L / (2 sin(theta/2)), mm; broadcasts over arrays."""
    return np.asarray(length) / (2 * np.sin(np.asarray(theta) / 2))


def check_section_length(value, name: str = "length") -> float:
    """``value`` as a section length, mm: a finite number > 0, else :class:`InputError`."""
    length = _number(name, value)
    if not (math.isfinite(length) and length > 0):
        raise InputError(f"{name} = {value!r}: expected a section length > 0 mm")
    return length


def check_bend_limit_deg(value, name: str = "limit") -> float:
    """``value`` as a bend limit, deg: strictly between 0 and 90 (as every joint limit of a
    manipulator description, and where the closed forms hold), else :class:`InputError`."""
    limit = _number(name, value)
    if not 0.0 < limit < 90.0:
        raise InputError(f"{name} = {value!r}: expected a bend limit in (0, 90) deg")
    return limit


def _number(name: str, value) -> float:
    if isinstance(value, bool):
        raise InputError(f"{name} = {value!r}: expected a number")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} = {value!r}: expected a number") from None


def deviation_table(
    lengths: Sequence[float] = (90.0, 120.0, 150.0, 185.0, 220.0),
    limits_deg: Sequence[float] = (10.0, 15.0, 20.0, 30.0, 45.0),
) -> list[dict]:
    """Both closed forms over section lengths (mm, > 0) and bend limits (deg, in (0, 90)), one
    row per pair; :class:`InputError` names a value outside those."""
    lengths = [check_section_length(v, f"lengths[{i}]") for i, v in enumerate(lengths)]
    limits_deg = [check_bend_limit_deg(v, f"limits_deg[{i}]") for i, v in enumerate(limits_deg)]
    rows = []
    for length in lengths:
        for limit in limits_deg:
            theta = math.radians(limit)
            rows.append(
                {
                    "length_mm": float(length),
                    "limit_deg": float(limit),
                    "max_deviation_mm": float(max_deviation_bound(length, theta)),
                    "min_turning_radius_mm": float(min_turning_radius(length, theta)),
                }
            )
    return rows


def deviation_history(arrangements: Sequence[Arrangement]) -> np.ndarray:
    """Chord deviation of every section at every step, (T, N) mm (NaN where not tracked)."""
    return np.array([a.deviation for a in arrangements])


@dataclass(frozen=True)
class RunSummary:
    """What a run did.

    Attributes
    ----------
    steps : int
    max_deviation : float
        Largest chord deviation of any section at any step, mm.
    max_deviation_step, max_deviation_section : int
        Where it happened (step index in the run, 1-based section).
    section_max_deviation : numpy.ndarray, shape (N,)
        The envelope: each section's largest deviation over the run, mm.
    max_angle : float
        Largest abs(alpha) or abs(theta) used, rad.
    max_angle_joint : int
        1-based joint of it.
    base_travel : float
        Base displacement from the first arrangement to the last, mm.
    tip_travel : float
        Length of the tip's path over the run, mm.
    bounds : numpy.ndarray, shape (2, 3)
        Lower and upper corner of the box holding every joint of every arrangement, mm.
    """

    steps: int
    max_deviation: float
    max_deviation_step: int
    max_deviation_section: int
    section_max_deviation: np.ndarray
    max_angle: float
    max_angle_joint: int
    base_travel: float
    tip_travel: float
    bounds: np.ndarray

    def lines(self) -> list[str]:
        """The summary as aligned lines for a terminal."""
        rows = [
            ("steps", f"{self.steps}"),
            (
                "max deviation",
                f"{self.max_deviation:.3f} mm (section {self.max_deviation_section}, "
                f"step {self.max_deviation_step})",
            ),
            ("per section", " ".join(f"{d:.2f}" for d in self.section_max_deviation) + " mm"),
            ("max angle used", f"{math.degrees(self.max_angle):.2f} deg (joint {self.max_angle_joint})"),
            ("base travel", f"{self.base_travel:.1f} mm"),
            ("tip travel", f"{self.tip_travel:.1f} mm"),
        ]
        width = max(len(k) for k, _ in rows)
        return [f"{k:<{width}}  {v}" for k, v in rows]


def summarize(arrangements: Sequence[Arrangement], start: Arrangement | None = None) -> RunSummary:
    """Summarise a run: deviation (and its envelope), angles used, travel.

    Parameters
    ----------
    arrangements : sequence of Arrangement
        The steps of the run (with deviation tracked, else the deviation figures are NaN).
    start : Arrangement, optional
        The arrangement before the run, for base and tip travel (default: the first step).
    """
    if len(arrangements) == 0:
        raise ValueError("arrangements: expected at least one arrangement, got none")
    dev = deviation_history(arrangements)
    angles = np.abs(np.array([a.angles for a in arrangements]))
    tips = np.array([a.tip for a in ([start] if start is not None else []) + list(arrangements)])
    joints = np.concatenate([a.joints for a in arrangements])
    if np.all(np.isnan(dev)):
        worst, worst_step, worst_section = math.nan, 0, 0
        envelope = np.full(dev.shape[1], math.nan)
    else:
        flat = int(np.nanargmax(dev))
        worst_step, worst_section = divmod(flat, dev.shape[1])
        worst, worst_section = float(dev.flat[flat]), worst_section + 1
        envelope = np.nanmax(dev, axis=0)
    a_flat = int(np.argmax(angles))
    first = start if start is not None else arrangements[0]
    return RunSummary(
        steps=len(arrangements),
        max_deviation=worst,
        max_deviation_step=worst_step,
        max_deviation_section=worst_section,
        section_max_deviation=envelope,
        max_angle=float(angles.flat[a_flat]),
        max_angle_joint=np.unravel_index(a_flat, angles.shape)[1] + 1,
        base_travel=float(arrangements[-1].base - first.base),
        tip_travel=float(np.linalg.norm(np.diff(tips, axis=0), axis=1).sum()),
        bounds=np.array([joints.min(axis=0), joints.max(axis=0)]),
    )


def chord_deviation(joints, path) -> np.ndarray:
    """Chord deviation of every section of an arm whose joints lie on ``path``, (N,) mm.

    For arms recorded without the planner (a plan file, a history): section j's deviation is the
    largest distance from its chord a_{j-1} a_j of the path between the two joints. The path is
    a polyline, so that largest distance is at one of its vertices; the joints are placed on it
    by their nearest points. Equals the planner's tracked deviation when ``path`` is the path
    its tip travelled.

    Parameters
    ----------
    joints : array_like, shape (N+1, 3)
        Joint points a_0..a_N, mm.
    path : array_like, shape (P, 3)
        The path polyline from behind a_0 to (at least) the tip, P >= 2.
    """
    a = np.asarray(joints, dtype=float)
    p = np.asarray(path, dtype=float)
    if a.ndim != 2 or a.shape[1] != 3 or a.shape[0] < 2:
        raise ValueError(f"joints: expected shape (N+1, 3) with N >= 1, got {a.shape}")
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 2:
        raise ValueError(f"path: expected shape (P, 3) with P >= 2, got {p.shape}")
    along = p[1:] - p[:-1]
    lengths = np.linalg.norm(along, axis=1)
    arc = np.concatenate([[0.0], np.cumsum(lengths)])
    squared = np.maximum(lengths**2, 1e-300)
    # Arc length of every joint's nearest point on the path.
    t = np.clip(np.einsum("jsk,sk->js", a[:, None, :] - p[None, :-1], along) / squared, 0.0, 1.0)
    foot = p[None, :-1] + t[..., None] * along[None]
    nearest = np.argmin(np.einsum("jsk,jsk->js", a[:, None] - foot, a[:, None] - foot), axis=1)
    s = arc[nearest] + t[np.arange(len(a)), nearest] * lengths[nearest]
    out = np.zeros(len(a) - 1)
    for j in range(1, len(a)):
        inside = (arc > s[j - 1]) & (arc < s[j])
        if not inside.any():
            continue
        chord = a[j] - a[j - 1]
        offset = p[inside] - a[j - 1]
        u = np.clip(offset @ chord / max(chord @ chord, 1e-300), 0.0, 1.0)
        out[j - 1] = np.linalg.norm(offset - u[:, None] * chord, axis=1).max()
    return out
