"""What every baseline is measured by: the path the geometric planner would hold, the distance of
the joints from it, and the :class:`BaselineResult` of a run."""

from __future__ import annotations

import types
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .._arrays import as_array
from ..errors import InputError
from ..kinematics import check_limits, forward_kinematics
from ..manipulator import Manipulator

__all__ = ["BaselineResult", "distance_to_path", "baseline_path"]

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
