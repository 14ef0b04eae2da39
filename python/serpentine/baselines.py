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

import math
import time
import types
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from ._arrays import as_array
from .errors import InputError
from .kinematics import check_limits, forward_frames, forward_kinematics, joints_to_angles, tip_jacobian
from .manipulator import Manipulator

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

#: Link-length tolerance (mm) used to turn FABRIK joint points into angles. FABRIK places every
#: joint at exactly L_j from its neighbour, so only rounding (~1e-13 mm) is left.
FABRIK_LENGTH_TOLERANCE = 1e-9

# Largest number of point-segment pairs distance_to_path evaluates at once (memory bound).
_PAIRS_PER_CHUNK = 1 << 20


# -- results --------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class BaselineResult:
    """The arrangements a baseline produced, one per tip point, and its metrics per step.

    Every array is read-only. T is the number of tip points, N the number of sections.
    """

    method: str
    """Name of the baseline ("fabrik_forward_pass", "fabrik" or "numerical_ftl")."""
    joints: np.ndarray
    """(T, N+1, 3) joint points a_0..a_N after every step, mm."""
    angles: np.ndarray
    """(T, N, 2) joint angles (alpha_j, theta_j) after every step, rad."""
    base: np.ndarray
    """(T,) y of the base joint a_0 (the feed displacement when a_0 is on the rail), mm."""
    targets: np.ndarray
    """(T, 3) the tip points, mm."""
    path: np.ndarray
    """(T+2, 3) the full path polyline (:func:`baseline_path`); step t is measured against
    ``path[: t + 3]``."""
    tip_error: np.ndarray
    """(T,) distance of the tip a_N from its target, mm."""
    max_deviation: np.ndarray
    """(T,) largest distance of any joint a_0..a_N from the path travelled so far, mm."""
    base_off_rail: np.ndarray
    """(T,) distance of a_0 from the rail line (x = 0, z = base_height), mm."""
    seconds: np.ndarray
    """(T,) wall time of every step (solve and conversion to joints and angles), s."""
    iterations: np.ndarray
    """(T,) iterations of every step: FABRIK pass pairs, SLSQP iterations; 1 for the single pass."""
    converged: np.ndarray
    """(T,) whether the step met its method's stopping criterion."""
    limit_violations: int
    """Number of steps whose angles break a joint limit (:func:`serpentine.check_limits`)."""
    settings: Mapping[str, object]
    """The tolerances and iteration limits the method ran with."""

    @property
    def steps(self) -> int:
        """Number of steps T."""
        return int(self.base.shape[0])

    def summary(self) -> dict[str, object]:
        """One table row: worst tip error, deviation and base offset, mean time per step."""
        return {
            "method": self.method,
            "steps": self.steps,
            "tip_error_max": float(self.tip_error.max()),
            "max_deviation": float(self.max_deviation.max()),
            "base_off_rail_max": float(self.base_off_rail.max()),
            "mean_seconds_per_step": float(self.seconds.mean()),
            "limit_violations": self.limit_violations,
            "converged_steps": int(self.converged.sum()),
        }


# -- the path -------------------------------------------------------------------------------------


def distance_to_path(points, path) -> np.ndarray:
    """Distance of every point from a polyline.

    Parameters
    ----------
    points : array_like, shape (..., 3)
        Points, mm.
    path : array_like, shape (M, 3)
        Polyline vertices, M >= 1 (a single vertex is a point; repeated vertices are allowed).

    Returns
    -------
    numpy.ndarray, shape (...)
        Euclidean distance of each point from the nearest point of any segment, mm.

    Raises
    ------
    InputError
        On a bad shape, an empty path or a non-finite value.
    """
    p = as_array("points", points, (3,))
    distance, _ = _closest_on_path(p.reshape(-1, 3), _as_path(path))
    return distance.reshape(p.shape[:-1])


def _as_path(path) -> np.ndarray:
    path = as_array("path", path, (3,))
    if path.ndim != 2 or path.shape[0] == 0:
        raise InputError(f"path: expected shape (M, 3) with M >= 1, got {path.shape}")
    return path


def _closest_on_path(points: np.ndarray, path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distances (P,) and closest path points (P, 3) of points (P, 3) from the polyline (M, 3)."""
    start = path[:-1] if path.shape[0] > 1 else path
    along = path[1:] - path[:-1] if path.shape[0] > 1 else np.zeros((1, 3))
    squared = np.einsum("sk,sk->s", along, along)
    # A repeated vertex gives a zero-length segment: project onto its start instead of 0/0.
    inverse = np.divide(1.0, squared, out=np.zeros_like(squared), where=squared > 0.0)
    distance = np.empty(points.shape[0])
    closest = np.empty_like(points)
    chunk = max(1, _PAIRS_PER_CHUNK // start.shape[0])
    for lo in range(0, points.shape[0], chunk):
        p = points[lo : lo + chunk]
        offset = p[:, None, :] - start[None]  # (P, S, 3)
        t = np.clip(np.einsum("psk,sk->ps", offset, along) * inverse, 0.0, 1.0)
        foot = start[None] + t[..., None] * along[None]
        gap = np.einsum("psk,psk->ps", p[:, None, :] - foot, p[:, None, :] - foot)
        best = np.argmin(gap, axis=1)
        rows = np.arange(p.shape[0])
        closest[lo : lo + chunk] = foot[rows, best]
        distance[lo : lo + chunk] = np.sqrt(gap[rows, best])
    return distance, closest


def baseline_path(m: Manipulator, tip_points) -> np.ndarray:
    """The path polyline the baselines follow and are measured against.

    Parameters
    ----------
    m : Manipulator
    tip_points : array_like, shape (T, 3)
        The tip points, mm, in the order the tip visits them.

    Returns
    -------
    numpy.ndarray, shape (T+2, 3)
        ``(0, -arm_length, base_height)`` (the rail far behind the base), the initial straight
        tip ``(0, arm_length, base_height)``, then the tip points.
    """
    targets = _tip_points(tip_points)
    h, length = m.base_height, m.arm_length
    return np.vstack([[0.0, -length, h], [0.0, length, h], targets])


def _tip_points(tip_points) -> np.ndarray:
    targets = as_array("tip_points", tip_points, (3,))
    if targets.ndim != 2 or targets.shape[0] == 0:
        raise InputError(f"tip_points: expected shape (T, 3) with T >= 1, got {targets.shape}")
    return targets


def _straight(m: Manipulator) -> np.ndarray:
    return forward_kinematics(m, np.zeros((m.sections, 2)), 0.0)


def _off_rail(m: Manipulator, points: np.ndarray) -> np.ndarray:
    return np.hypot(points[..., 0], points[..., 2] - m.base_height)


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.flags.writeable = False
    return a


def _result(
    m: Manipulator,
    method: str,
    targets: np.ndarray,
    joints: np.ndarray,
    angles: np.ndarray,
    seconds: np.ndarray,
    iterations: np.ndarray,
    converged: np.ndarray,
    settings: dict,
) -> BaselineResult:
    path = baseline_path(m, targets)
    deviation = np.array([distance_to_path(joints[t], path[: t + 3]).max() for t in range(len(targets))])
    violations = sum(check_limits(m, q) is not None for q in angles)
    return BaselineResult(
        method=method,
        joints=_frozen(joints),
        angles=_frozen(angles),
        base=_frozen(joints[:, 0, 1].copy()),
        targets=_frozen(targets.copy()),
        path=_frozen(path),
        tip_error=_frozen(np.linalg.norm(joints[:, -1] - targets, axis=1)),
        max_deviation=_frozen(deviation),
        base_off_rail=_frozen(_off_rail(m, joints[:, 0])),
        seconds=_frozen(seconds),
        iterations=_frozen(iterations),
        converged=_frozen(converged),
        limit_violations=int(violations),
        settings=types.MappingProxyType(dict(settings)),
    )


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
