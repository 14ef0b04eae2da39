"""serpentine: follow-the-leader planning, the cable model, CANopen control and analysis for
rigid-backbone, cable-driven serpentine (snake-arm) manipulators.

Conventions (docs/design.md §3): base frame with Y along the rail and Z up; lengths in mm; angles in
radians, stored per joint as (yaw alpha, pitch theta).
"""

from . import analysis, baselines, encoders, plan, scenarios
from .cables import axis_counts, cable_angles, cable_displacements, cable_jacobian, counts_to_mm
from .errors import CableSolveError, InputError, ManipulatorError, SerpentineError
from .kinematics import (
    LimitViolation,
    bend_angles,
    check_limits,
    forward_frames,
    forward_kinematics,
    joints_to_angles,
    tip_jacobian,
)
from .manipulator import Manipulator
from .planner import Arrangement, FeasibilityReport, Planner, PlanningError

__version__ = "0.1.0"

__all__ = [
    "analysis",
    "baselines",
    "encoders",
    "plan",
    "scenarios",
    "Manipulator",
    "Planner",
    "Arrangement",
    "PlanningError",
    "FeasibilityReport",
    "forward_kinematics",
    "forward_frames",
    "joints_to_angles",
    "tip_jacobian",
    "bend_angles",
    "check_limits",
    "LimitViolation",
    "cable_displacements",
    "cable_jacobian",
    "cable_angles",
    "axis_counts",
    "counts_to_mm",
    "InputError",
    "ManipulatorError",
    "CableSolveError",
    "SerpentineError",
]
