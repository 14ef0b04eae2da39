"""FABRIK as the follow-the-leader baseline: the single forward pass the paper shows as the naive
FTL, and full FABRIK with the base held on the rail."""

from __future__ import annotations

import math
import time

import numpy as np

from ..errors import InputError
from ..kinematics import joints_to_angles
from ..manipulator import Manipulator
from .result import (
    BaselineResult,
    _result,
    _straight,
    _tip_points,
)

__all__ = ["FABRIK_LENGTH_TOLERANCE", "fabrik_forward_pass", "fabrik"]

#: Link-length tolerance (mm) used to turn FABRIK joint points into angles. FABRIK places every
#: joint at exactly L_j from its neighbour, so only rounding (~1e-13 mm) is left.
FABRIK_LENGTH_TOLERANCE = 1e-9


# -- FABRIK ---------------------------------------------------------------------------------------
#
# The passes work on lists of Python floats: for 3-vectors that is several times faster than
# numpy's per-call overhead, and FABRIK is inherently one joint after another.


def _reach_tip_to_base(p: list[list[float]], target, lengths: list[float]) -> None:
    """Tip on ``target``; joint j on the line from the new joint j+1 towards the old joint j."""
    nx, ny, nz = (float(v) for v in target)
    p[-1] = [nx, ny, nz]
    for j in range(len(p) - 2, -1, -1):
        ox, oy, oz = p[j]
        dx, dy, dz = ox - nx, oy - ny, oz - nz
        norm = math.sqrt(dx * dx + dy * dy + dz * dz)
        if norm == 0.0:  # the old joint sits on the new one: any direction keeps the length
            dx, dy, dz, norm = 0.0, -1.0, 0.0, 1.0
        s = lengths[j] / norm
        nx, ny, nz = nx + s * dx, ny + s * dy, nz + s * dz
        p[j] = [nx, ny, nz]


def _reach_base_to_tip(p: list[list[float]], base, lengths: list[float]) -> None:
    """Base on ``base``; joint j+1 on the line from the new joint j towards the old joint j+1."""
    nx, ny, nz = (float(v) for v in base)
    p[0] = [nx, ny, nz]
    for j in range(1, len(p)):
        ox, oy, oz = p[j]
        dx, dy, dz = ox - nx, oy - ny, oz - nz
        norm = math.sqrt(dx * dx + dy * dy + dz * dz)
        if norm == 0.0:
            dx, dy, dz, norm = 0.0, 1.0, 0.0, 1.0
        s = lengths[j - 1] / norm
        nx, ny, nz = nx + s * dx, ny + s * dy, nz + s * dz
        p[j] = [nx, ny, nz]


def fabrik_forward_pass(m: Manipulator, tip_points) -> BaselineResult:
    """The naive FTL by one FABRIK pass per step, as the paper shows it (its Figure 15(a)).

    Per step the tip is put on the target, then for j = N-1..0 joint j goes on the line from the
    new joint j+1 towards joint j's previous position, at distance L_{j+1}. (Aristidou and
    Lasenby call this the "forward reaching" stage.) Nothing holds the base: it is dragged off
    the rail, which a base on a linear rail cannot do; ``base_off_rail`` reports by how much.

    Parameters
    ----------
    m : Manipulator
    tip_points : array_like, shape (T, 3)
        Tip points visited in turn, mm, starting from the straight arm with the base at 0.

    Returns
    -------
    BaselineResult
        Tip errors are zero (rounding aside); link lengths are exact; ``base`` is the y of a_0
        wherever it went.
    """
    targets = _tip_points(tip_points)
    lengths = [float(v) for v in m.length]
    p = _straight(m).tolist()
    count = len(targets)
    joints = np.empty((count, m.sections + 1, 3))
    angles = np.empty((count, m.sections, 2))
    seconds = np.empty(count)
    for t, target in enumerate(targets):
        start = time.perf_counter()
        _reach_tip_to_base(p, target, lengths)
        joints[t] = p
        angles[t] = joints_to_angles(m, joints[t], tolerance=FABRIK_LENGTH_TOLERANCE)
        seconds[t] = time.perf_counter() - start
    return _result(
        m,
        "fabrik_forward_pass",
        targets,
        joints,
        angles,
        seconds,
        np.ones(count, dtype=int),
        np.ones(count, dtype=bool),
        {"passes_per_step": 1},
    )


def fabrik(m: Manipulator, tip_points, *, tol: float = 1e-9, max_iterations: int = 1000) -> BaselineResult:
    """Full FABRIK with the base joint held on the rail line.

    Per step, from the previous arrangement, iterate until the tip is within ``tol`` of the
    target or ``max_iterations`` is reached:

    1. tip-to-base pass: tip on the target, each joint j = N-1..0 on the line from the new joint
       j+1 towards its old place, at L_{j+1} (Aristidou's "forward reaching");
    2. the base joint projected onto the rail line: x = 0, z = base_height, y clipped to
       [0, rail_stroke] (the base slides along the rail, a prismatic root);
    3. base-to-tip pass: from the base, each joint j+1 on the line from the new joint j towards
       its old place, at L_{j+1} (Aristidou's "backward reaching").

    Every step ends after a base-to-tip pass, so the base is exactly on the rail and every link
    length is exact; the tip error is what is left.

    Parameters
    ----------
    m : Manipulator
    tip_points : array_like, shape (T, 3)
        Tip points visited in turn, mm.
    tol : float
        Tip error (mm) at which a step stops.
    max_iterations : int
        Largest number of (tip-to-base, base-to-tip) pass pairs per step; a step that reaches it
        is reported with ``converged`` False.

    Returns
    -------
    BaselineResult
        ``iterations`` counts the pass pairs of every step. FABRIK knows no joint limits:
        ``limit_violations`` counts the steps that break them.
    """
    if not tol > 0:
        raise InputError(f"tol: expected > 0, got {tol!r}")
    if max_iterations < 1:
        raise InputError(f"max_iterations: expected >= 1, got {max_iterations!r}")
    targets = _tip_points(tip_points)
    lengths = [float(v) for v in m.length]
    h, stroke = m.base_height, m.rail_stroke
    p = _straight(m).tolist()
    count = len(targets)
    joints = np.empty((count, m.sections + 1, 3))
    angles = np.empty((count, m.sections, 2))
    seconds = np.empty(count)
    iterations = np.zeros(count, dtype=int)
    converged = np.zeros(count, dtype=bool)
    for t, target in enumerate(targets):
        start = time.perf_counter()
        gx, gy, gz = (float(v) for v in target)
        error = math.dist(p[-1], (gx, gy, gz))
        done = 0
        while error >= tol and done < max_iterations:
            _reach_tip_to_base(p, (gx, gy, gz), lengths)
            _reach_base_to_tip(p, (0.0, min(max(p[0][1], 0.0), stroke), h), lengths)
            error = math.dist(p[-1], (gx, gy, gz))
            done += 1
        joints[t] = p
        angles[t] = joints_to_angles(m, joints[t], tolerance=FABRIK_LENGTH_TOLERANCE)
        seconds[t] = time.perf_counter() - start
        iterations[t], converged[t] = done, error < tol
    return _result(
        m,
        "fabrik",
        targets,
        joints,
        angles,
        seconds,
        iterations,
        converged,
        {"tol": tol, "max_iterations": max_iterations},
    )


# -- numerical FTL --------------------------------------------------------------------------------
