"""The prior work's numerical follow-the-leader as a baseline: a constrained optimisation per step
(scipy SLSQP), the joints as close to the path as possible with the tip on target."""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.optimize import minimize

from ..errors import InputError
from ..kinematics import forward_frames, forward_kinematics, tip_jacobian
from ..manipulator import Manipulator
from .result import (
    BaselineResult,
    _closest_on_path,
    _result,
    _tip_points,
    baseline_path,
)

__all__ = ["numerical_ftl"]


def _path_objective(x: np.ndarray, m: Manipulator, path: np.ndarray) -> tuple[float, np.ndarray]:
    """Sum of squared joint distances from the path and its gradient w.r.t. (angles, base).

    With c_j the closest path point of a_j, d/dx |a_j - c_j|^2 = 2 (a_j - c_j) . da_j/dx (the
    closest point's own motion is orthogonal to a_j - c_j, or c_j sits at a vertex and does
    not move). Joint i turns every a_k, k >= i, about an axis u through a_{i-1}, so
    da_k/dq = u x (a_k - a_{i-1}) and the sum over k collapses, by the triple product, to
    u . sum_{k>=i} (a_k - a_{i-1}) x r_k: O(N) with reverse cumulative sums.
    """
    n = m.sections
    q = x[:-1].reshape(n, 2)
    a = forward_kinematics(m, q, x[-1])
    _, c = _closest_on_path(a, path)
    r = 2.0 * (a - c)
    value = 0.25 * float(np.einsum("jk,jk->", r, r))
    frames = forward_frames(m, q)  # R_0..R_N; joint i rotates about axes of R_{i-1}
    yaw_axis = frames[:-1, :, 2]  # z of R_{i-1}
    # x of R_{i-1} Rz(alpha_i) = cos(alpha_i) x_{i-1} + sin(alpha_i) y_{i-1}
    pitch_axis = np.cos(q[:, :1]) * frames[:-1, :, 0] + np.sin(q[:, :1]) * frames[:-1, :, 1]
    # tail_r[i] = sum_{k >= i+1} r_k, tail_m[i] = sum_{k >= i+1} a_k x r_k, for joints i+1 = 1..N
    tail_r = np.cumsum(r[:0:-1], axis=0)[::-1]
    tail_m = np.cumsum(np.cross(a[:0:-1], r[:0:-1]), axis=0)[::-1]
    moment = tail_m - np.cross(a[:-1], tail_r)
    grad = np.empty(2 * n + 1)
    grad[0:-1:2] = np.einsum("ik,ik->i", yaw_axis, moment)
    grad[1:-1:2] = np.einsum("ik,ik->i", pitch_axis, moment)
    grad[-1] = r[:, 1].sum()
    return value, grad


def numerical_ftl(
    m: Manipulator,
    tip_points,
    *,
    ftol: float = 1e-10,
    maxiter: int = 200,
) -> BaselineResult:
    """The prior work's numerical FTL: one constrained optimisation per step (scipy SLSQP).

    Per step, from the previous arrangement, over x = (alpha_1, theta_1, ..., theta_N, base):

    - minimise sum_{j=0..N} dist(a_j(x), path)^2, the path being the polyline travelled so far
      (:func:`baseline_path` through the current tip point);
    - subject to a_N(x) = target (three equality constraints);
    - with bounds abs(alpha_j) <= yaw_limit_j, abs(theta_j) <= pitch_limit_j, base in
      [0, rail_stroke], and, when the manipulator has a total bend limit, the inequality
      cos(alpha_j) cos(theta_j) >= cos(total_bend_limit).

    Gradients are analytic: the objective's through the per-joint Jacobians (O(N), see
    ``_path_objective``), the tip constraint's from :func:`serpentine.tip_jacobian` with the
    base column (0, 1, 0). The base variable and the objective are scaled by the mean section
    length (``settings["length_scale_mm"]``); the constraint stays in mm.

    Parameters
    ----------
    m : Manipulator
    tip_points : array_like, shape (T, 3)
        Tip points visited in turn, mm.
    ftol : float
        SLSQP's accuracy goal: it stops when the scaled objective (squared distances in units of
        the squared mean section length) changes by less than this, with the constraint
        violation (sum of abs(tip - target) components, mm) also below it.
    maxiter : int
        SLSQP iteration limit per step.

    Returns
    -------
    BaselineResult
        ``iterations`` and ``converged`` are SLSQP's ``nit`` and ``success``; a step that fails
        is kept as SLSQP left it and the next step starts from there.

    Notes
    -----
    Each objective evaluation measures every joint against every path segment, so a step costs
    O(N M) for a path of M points and grows as the path does, unlike the geometric planner.
    """
    if not ftol > 0:
        raise InputError(f"ftol: expected > 0, got {ftol!r}")
    if maxiter < 1:
        raise InputError(f"maxiter: expected >= 1, got {maxiter!r}")
    targets = _tip_points(tip_points)
    path = baseline_path(m, targets)
    n = m.sections
    # Scaled variables and objective: the base in units of the mean section length (so a unit
    # step moves the tip as far as a unit angle step does) and squared distances in units of
    # its square. Unscaled (mm and mm^2) SLSQP ends many steps of a sharp turn with "positive
    # directional derivative in linesearch", the tip left short of its target.
    scale = float(m.length.mean())
    to_physical = np.ones(2 * n + 1)
    to_physical[-1] = scale
    lower = np.append(-m.angle_limits.ravel(), 0.0)
    upper = np.append(m.angle_limits.ravel(), m.rail_stroke / scale)
    bounds = list(zip(lower, upper, strict=True))
    base_column = np.array([[0.0], [scale], [0.0]])
    count = len(targets)
    joints = np.empty((count, n + 1, 3))
    angles = np.empty((count, n, 2))
    seconds = np.empty(count)
    iterations = np.zeros(count, dtype=int)
    converged = np.zeros(count, dtype=bool)
    y = np.zeros(2 * n + 1)
    for t, target in enumerate(targets):
        travelled = path[: t + 3]

        def objective(y, travelled=travelled):
            value, grad = _path_objective(y * to_physical, m, travelled)
            return value / scale**2, grad * to_physical / scale**2

        def tip_gap(y, target=target):
            return forward_kinematics(m, y[:-1].reshape(n, 2), y[-1] * scale)[-1] - target

        def tip_gap_jacobian(y):
            return np.hstack([tip_jacobian(m, y[:-1].reshape(n, 2))[:3], base_column])

        constraints = [{"type": "eq", "fun": tip_gap, "jac": tip_gap_jacobian}]
        if m.total_bend_limit is not None:
            constraints.append(_bend_constraint(n, math.cos(m.total_bend_limit)))
        start = time.perf_counter()
        res = minimize(
            objective,
            y,
            jac=True,
            method="SLSQP",
            bounds=bounds,
            constraints=constraints,
            options={"ftol": ftol, "maxiter": maxiter},
        )
        y = np.clip(res.x, lower, upper)
        angles[t] = y[:-1].reshape(n, 2)
        joints[t] = forward_kinematics(m, angles[t], y[-1] * scale)
        seconds[t] = time.perf_counter() - start
        iterations[t], converged[t] = res.nit, res.success
    return _result(
        m,
        "numerical_ftl",
        targets,
        joints,
        angles,
        seconds,
        iterations,
        converged,
        {
            "method": "SLSQP",
            "ftol": ftol,
            "maxiter": maxiter,
            "length_scale_mm": scale,
            "objective_gradient": "analytic (per-joint Jacobians)",
            "constraint_jacobian": "analytic (tip_jacobian)",
        },
    )


def _bend_constraint(n: int, cos_limit: float) -> dict:
    def fun(x):
        q = x[:-1].reshape(n, 2)
        return np.cos(q[:, 0]) * np.cos(q[:, 1]) - cos_limit

    def jac(x):
        q = x[:-1].reshape(n, 2)
        out = np.zeros((n, 2 * n + 1))
        rows = np.arange(n)
        out[rows, 2 * rows] = -np.sin(q[:, 0]) * np.cos(q[:, 1])
        out[rows, 2 * rows + 1] = -np.cos(q[:, 0]) * np.sin(q[:, 1])
        return out

    return {"type": "ineq", "fun": fun, "jac": jac}
