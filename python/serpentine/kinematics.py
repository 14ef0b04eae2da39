"""Kinematics (docs/design.md §3): forward kinematics, the analytic inverse, the tip Jacobian, bends
and limits. Every function is batched over leading dimensions of its array argument."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _core
from ._arrays import as_array, batch
from .errors import InputError
from .manipulator import Manipulator

__all__ = [
    "forward_kinematics",
    "forward_frames",
    "joints_to_angles",
    "tip_jacobian",
    "bend_angles",
    "check_limits",
    "LimitViolation",
]

#: Largest link-length mismatch (mm) that joints_to_angles accepts by default.
LENGTH_TOLERANCE = 1e-6


def _angles(m: Manipulator, angles, name: str = "angles") -> np.ndarray:
    return as_array(name, angles, (m.sections, 2))


def _bases(base, lead: tuple[int, ...]) -> np.ndarray:
    base = as_array("base", base, (), batched=True)
    try:
        return np.ascontiguousarray(np.broadcast_to(base, lead).reshape(-1))
    except ValueError:
        raise InputError(f"base: expected a scalar or shape {lead}, got {base.shape}") from None


def forward_kinematics(m: Manipulator, angles, base=0.0) -> np.ndarray:
    """Joint points a_0..a_N of one configuration or a batch.

    Parameters
    ----------
    m : Manipulator
    angles : array_like, shape (..., N, 2)
        Rows (alpha_j, theta_j): yaw then pitch of every joint, rad.
    base : float or array_like, shape (...)
        Base displacement along the rail, mm; a_0 = (0, base, base_height).

    Returns
    -------
    numpy.ndarray, shape (..., N+1, 3)
        Joint points in the base frame, mm; row N is the tip.
    """
    a = _angles(m, angles)
    flat, lead = batch(a, 2)
    joints = _core.forward_kinematics(m.model, flat, _bases(base, lead))
    return joints.reshape(lead + (m.sections + 1, 3))


def forward_frames(m: Manipulator, angles) -> np.ndarray:
    """Rotation R_j of every section frame j = 0..N in the base frame, shape (..., N+1, 3, 3).

    R_0 is the identity; the tip frame is R_N. Section j points along the second column of R_j.
    """
    a = _angles(m, angles)
    flat, lead = batch(a, 2)
    return _core.forward_frames(m.model, flat).reshape(lead + (m.sections + 1, 3, 3))


def joints_to_angles(m: Manipulator, joints, *, tolerance: float = LENGTH_TOLERANCE) -> np.ndarray:
    """The paper's analytic inverse: joint points -> angles.

    Parameters
    ----------
    m : Manipulator
    joints : array_like, shape (..., N+1, 3)
        Joint points a_0..a_N, mm.
    tolerance : float
        Largest allowed abs(|a_j - a_{j-1}| - L_j), mm.

    Returns
    -------
    numpy.ndarray, shape (..., N, 2)

    Raises
    ------
    InputError
        When the points are not an arm of this manipulator: a link length off by more than
        ``tolerance`` (the message names the section), or a bad shape / NaN.
    """
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float, np.integer, np.floating)):
        raise InputError(f"tolerance: expected a number > 0 (mm), got {tolerance!r}")
    if not tolerance > 0:
        raise InputError(f"tolerance: expected a number > 0 (mm), got {tolerance!r}")
    p = as_array("joints", joints, (m.sections + 1, 3))
    flat, lead = batch(p, 2)
    angles, error, worst = _core.joints_to_angles(m.model, flat)
    bad = np.flatnonzero(error > tolerance)
    if bad.size:
        t = int(bad[0])
        where = f" (configuration {tuple(int(i) for i in np.unravel_index(t, lead))})" if lead else ""
        j = int(worst[t])
        raise InputError(
            f"joints: section {j}{where} is {np.linalg.norm(flat[t, j] - flat[t, j - 1]):.9g} mm long, "
            f"expected L_{j} = {m.length[j - 1]:g} mm (tolerance {tolerance:g} mm)"
        )
    return angles.reshape(lead + (m.sections, 2))


def tip_jacobian(m: Manipulator, angles) -> np.ndarray:
    """Tip Jacobian w.r.t. the 2N angles, shape (6, 2N) (or (..., 6, 2N) for a batch).

    Rows 0-2 are d(tip position)/d(angles), mm/rad; rows 3-5 the angular velocity of the distal
    frame per unit joint rate, both in the base frame. Columns: alpha_1, theta_1, alpha_2, ...
    """
    a = _angles(m, angles)
    flat, lead = batch(a, 2)
    out = np.empty((len(flat), 6, 2 * m.sections))
    for t, q in enumerate(flat):
        out[t] = _core.tip_jacobian(m.model, q)
    return out.reshape(lead + (6, 2 * m.sections))


def bend_angles(m: Manipulator, angles) -> np.ndarray:
    """Total bend of every joint, arccos(cos alpha cos theta), rad, shape (..., N)."""
    a = _angles(m, angles)
    flat, lead = batch(a, 2)
    return _core.bend_angles(flat).reshape(lead + (m.sections,))


@dataclass(frozen=True)
class LimitViolation:
    """The first limit a configuration breaks."""

    joint: int
    """1-based joint."""
    axis: str
    """"yaw", "pitch" or "bend" (the total bend)."""
    value: float
    """rad"""
    limit: float
    """rad"""

    def __str__(self) -> str:
        return (
            f"joint {self.joint} {self.axis} = {np.degrees(self.value):.4f} deg "
            f"exceeds its limit {np.degrees(self.limit):.4f} deg"
        )


def check_limits(m: Manipulator, angles) -> LimitViolation | None:
    """None when ``angles`` (N, 2) keeps every joint limit, else the first violation."""
    a = as_array("angles", angles, (m.sections, 2), batched=False)
    v = _core.check_limits(m.model, a)
    return None if v is None else LimitViolation(*v)
