"""The coupled cable model (docs/design.md §15) and drive scaling (cable/feed mm <-> motor counts)."""

from __future__ import annotations

import numpy as np

from . import _core
from ._arrays import as_array, batch
from .errors import CableSolveError, InputError
from .manipulator import Manipulator

__all__ = ["cable_displacements", "cable_jacobian", "cable_angles", "axis_counts", "counts_to_mm"]


def cable_displacements(m: Manipulator, angles) -> np.ndarray:
    """Length change of every cable, coupled across every joint it crosses.

    Parameters
    ----------
    m : Manipulator
    angles : array_like, shape (..., N, 2)

    Returns
    -------
    numpy.ndarray, shape (..., N, 3)
        Row k-1, column i: cable i of section k, mm (positive = longer than straight).
    """
    a = as_array("angles", angles, (m.sections, 2))
    flat, lead = batch(a, 2)
    return _core.cable_displacements(m.model, flat).reshape(lead + (m.sections, 3))


def cable_jacobian(m: Manipulator, angles) -> np.ndarray:
    """d(cable displacements)/d(angles), shape (3N, 2N): row 3(k-1)+i, column 2(j-1)+axis."""
    a = as_array("angles", angles, (m.sections, 2), batched=False)
    return _core.cable_jacobian(m.model, a)


def cable_angles(
    m: Manipulator, displacements, *, tolerance: float = 1e-12, max_iterations: int = 100
) -> np.ndarray:
    """The cable inverse: cable displacements (N, 3) -> angles (N, 2).

    Every cable is matched to ``tolerance`` relative to the size of its section's displacements,
    ``tolerance * (1 + max |dl_k|)`` mm (1e-12 mm for small ones).

    Solved proximal section first (each section's three cables fix its joint once the joints
    before it are known), batched over leading dimensions.

    Raises
    ------
    CableSolveError
        When no angles reproduce the displacements within ``tolerance``: the message names the
        section and the residual. The solver never returns a silent guess.
    """
    number = (int, float, np.integer, np.floating)
    if isinstance(tolerance, bool) or not isinstance(tolerance, number) or not 0 < tolerance < 1:
        raise InputError(f"tolerance: expected a relative tolerance 0 < tolerance < 1, got {tolerance!r}")
    if (
        isinstance(max_iterations, bool)
        or not isinstance(max_iterations, (int, np.integer))
        or max_iterations < 1
    ):
        raise InputError(f"max_iterations: expected a whole number >= 1, got {max_iterations!r}")
    d = as_array("displacements", displacements, (m.sections, 3))
    flat, lead = batch(d, 2)
    out = np.empty(flat.shape[:1] + (m.sections, 2))
    for t, dl in enumerate(flat):
        angles, converged, section, residual, _ = _core.cable_angles(
            m.model, dl, float(tolerance), int(max_iterations)
        )
        if not converged:
            where = f" (configuration {tuple(int(i) for i in np.unravel_index(t, lead))})" if lead else ""
            raise CableSolveError(
                f"cable inverse failed at section {section}{where}: residual {residual:.3g} mm, more than "
                f"{tolerance:g} x (1 + the section's largest displacement) (the three cable lengths of that "
                "section match no joint angle)"
            )
        out[t] = angles
    return out.reshape(lead + (m.sections, 2))


def axis_counts(m: Manipulator, displacements, base: float = 0.0) -> np.ndarray:
    """Absolute motor targets in counts, int64, shape (3N+1,): 3N cables (section-major), then the feed."""
    d = as_array("displacements", displacements, (m.sections, 3), batched=False)
    base = float(as_array("base", base, (), batched=False))
    return np.asarray(_core.axis_counts(m.model, d, base), dtype=np.int64)


def counts_to_mm(m: Manipulator, counts) -> np.ndarray:
    """Axis positions in mm (cable length changes, then the base displacement) from counts (..., 3N+1)."""
    c = as_array("counts", counts, (m.axes,))
    per_mm = np.array([_core.counts_per_mm(m.model, a) for a in range(m.axes)])
    return c / per_mm
