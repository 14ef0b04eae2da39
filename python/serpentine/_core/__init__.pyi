"""
The compiled C++ core of serpentine. Use the Python package, not this module.
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import typing
from . import encoders
from . import canopen
from . import history
__all__: list[str] = ['AxisBinding', 'Command', 'ENCODER_COUNTS', 'FollowCursor', 'GamepadMap', 'GamepadState', 'InputLogError', 'InputLogReader', 'LARGEST_NODE_ID', 'MAX_COUNTS_PER_REV', 'MAX_PLAN_STEPS', 'MAX_SECTIONS', 'Model', 'PeriodResult', 'Planner', 'SetpointStream', 'Status', 'StepResult', 'TeleopExecutor', 'TeleopRates', 'arrangement_targets', 'axis_counts', 'axis_position_range', 'bend_angles', 'build_model', 'build_model_file', 'cable_angles', 'cable_displacements', 'cable_jacobian', 'canopen', 'check_limits', 'counts_per_mm', 'description_keys', 'drive_limits', 'encoder_entry', 'encoders', 'excerpt', 'find_profile_ending_within', 'format_plan', 'forward_frames', 'forward_kinematics', 'gap_length_range', 'history', 'input_log_line', 'joints_to_angles', 'leg_step_slack', 'leg_steps', 'max_follow_steps', 'min_step', 'model_entries', 'model_toml', 'plan_manipulator', 'plan_manipulator_keys', 'plan_steps', 'plan_timing', 'profile_durations', 'reach_excess', 'read_input_log_file', 'read_input_log_text', 'read_model_file', 'read_model_toml', 'read_plan_text', 'rewrite_plan_text', 'software_position_limits', 'teleop_steer_angle', 'time_parametrise', 'tip_jacobian', 'trapezoid_position']
class Model:
    """
    Immutable manipulator model of the C++ core (lengths mm, angles rad).
    """
    @staticmethod
    def prototype() -> Model:
        """
        The paper's 6 x 185 mm arm.
        """
    @property
    def angle_limits(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"]:
        ...
    @property
    def axes(self) -> int:
        ...
    @property
    def axis_direction(self) -> typing.Annotated[numpy.typing.NDArray[numpy.int32], "[m, 1]"]:
        ...
    @property
    def base_height(self) -> float:
        ...
    @property
    def cable_lead(self) -> float:
        ...
    @property
    def cable_phase(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
    @property
    def cable_radius(self) -> float:
        ...
    @property
    def counts_per_rev(self) -> float:
        ...
    @property
    def disc_offset(self) -> float:
        ...
    @property
    def encoder_axis(self) -> typing.Annotated[numpy.typing.NDArray[numpy.int32], "[m, 1]"]:
        """
        axis (0 yaw, 1 pitch) of every encoder of the chain
        """
    @property
    def encoder_joint(self) -> typing.Annotated[numpy.typing.NDArray[numpy.int32], "[m, 1]"]:
        """
        joint 1..N of every encoder of the chain
        """
    @property
    def encoder_period(self) -> float:
        """
        s
        """
    @property
    def encoder_zero(self) -> typing.Annotated[numpy.typing.NDArray[numpy.int32], "[m, 1]"]:
        """
        raw reading of every encoder at zero angle
        """
    @property
    def feed_lead(self) -> float:
        ...
    @property
    def lengths(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        ...
    @property
    def node_id(self) -> typing.Annotated[numpy.typing.NDArray[numpy.int32], "[m, 1]"]:
        ...
    @property
    def rail_stroke(self) -> float:
        ...
    @property
    def sections(self) -> int:
        ...
    @property
    def speeds(self) -> tuple[float, float, float, float]:
        """
        (cable_max_velocity, cable_max_acceleration, feed_max_velocity, feed_max_acceleration), mm/s and mm/s^2
        """
    @property
    def spi_frequency(self) -> float:
        """
        Hz
        """
    @property
    def total_bend_limit(self) -> float:
        ...
class Status:
    """
    Outcome of a planner step.
    
    Members:
    
      ok
    
      angle_limit
    
      rail_exit
    
      stroke
    
      unreachable
    
      invalid_input
    
      capacity
    
      history
    
      backward
    
      out_of_reach
    
      too_many_steps
    """
    __members__: typing.ClassVar[dict[str, Status]]
    angle_limit: typing.ClassVar[Status]
    backward: typing.ClassVar[Status]
    capacity: typing.ClassVar[Status]
    history: typing.ClassVar[Status]
    invalid_input: typing.ClassVar[Status]
    ok: typing.ClassVar[Status]
    out_of_reach: typing.ClassVar[Status]
    rail_exit: typing.ClassVar[Status]
    stroke: typing.ClassVar[Status]
    too_many_steps: typing.ClassVar[Status]
    unreachable: typing.ClassVar[Status]
    @typing.overload
    def __eq__(self, other: Status) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: Status) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class StepResult:
    """
    What a planner step did, or why it was refused.
    """
    @property
    def axis(self) -> str:
        ...
    @property
    def joint(self) -> int:
        ...
    @property
    def limit(self) -> float:
        ...
    @property
    def message(self) -> str:
        ...
    @property
    def ok(self) -> bool:
        ...
    @property
    def status(self) -> Status:
        ...
    @property
    def step(self) -> int:
        ...
    @property
    def target(self) -> int:
        ...
    @property
    def value(self) -> float:
        ...
class FollowCursor:
    """
    Where a follow stands between the slices Planner.follow_slice takes.
    """
    def __init__(self) -> None:
        ...
    @property
    def started(self) -> bool:
        ...
    @property
    def steps_taken(self) -> int:
        ...
    @property
    def target(self) -> int:
        ...
    @property
    def total_steps(self) -> float:
        ...
class Planner:
    """
    The geometric follow-the-leader planner of the C++ core.
    """
    def __init__(self, model: Model, path_capacity: typing.SupportsInt | typing.SupportsIndex = 4096, history_capacity: typing.SupportsInt | typing.SupportsIndex = 4096, track_deviation: bool = False) -> None:
        ...
    def advance(self, step: typing.SupportsFloat | typing.SupportsIndex) -> StepResult:
        ...
    def aim(self, direction: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> StepResult:
        ...
    def copy(self) -> Planner:
        """
        An independent copy (for trial runs).
        """
    def current(self) -> tuple:
        """
        (angles (N, 2), base mm, joints (N+1, 3), deviation (N,)) now, read-only.
        """
    def follow(self, targets: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], step: typing.SupportsFloat | typing.SupportsIndex) -> tuple[StepResult, int, int]:
        """
        (StepResult, target index reached, steps taken).
        """
    def follow_slice(self, targets: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], step: typing.SupportsFloat | typing.SupportsIndex, cursor: FollowCursor, max_steps: typing.SupportsInt | typing.SupportsIndex) -> tuple[StepResult, bool]:
        """
        At most max_steps more steps of the follow `cursor` holds: (StepResult, whether the follow is done). The same targets and step for every slice.
        """
    def follow_steps(self, targets: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], step: typing.SupportsFloat | typing.SupportsIndex) -> float:
        """
        Steps follow(targets, step) takes from the tip now (a float).
        """
    def history_arrays(self, start: typing.SupportsInt | typing.SupportsIndex, stop: typing.SupportsInt | typing.SupportsIndex) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]:
        """
        Angles (T, N, 2), base (T,) and section deviation (T, N; NaN when not tracked) of entries [start, stop), read-only.
        """
    def history_joints(self, start: typing.SupportsInt | typing.SupportsIndex, stop: typing.SupportsInt | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.float64]:
        """
        Joint points (T, N+1, 3) of entries [start, stop), exact on the path (read-only); valid for entries recorded since the last aim.
        """
    def move_tip_to(self, point: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> StepResult:
        ...
    def reserve(self, path_points: typing.SupportsInt | typing.SupportsIndex, history_entries: typing.SupportsInt | typing.SupportsIndex, undo_points: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
        """
        Grow the reserved storage (path points, history entries, undo points).
        """
    def retract(self, steps: typing.SupportsInt | typing.SupportsIndex) -> StepResult:
        ...
    def section_deviation(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        Chord deviation of every section now, mm.
        """
    def steer(self, direction: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], step: typing.SupportsFloat | typing.SupportsIndex) -> StepResult:
        ...
    def steer_relative(self, yaw: typing.SupportsFloat | typing.SupportsIndex, pitch: typing.SupportsFloat | typing.SupportsIndex, step: typing.SupportsFloat | typing.SupportsIndex) -> StepResult:
        ...
    @property
    def capacities(self) -> tuple[int, int, int]:
        """
        (path points, history entries, undo points) reserved.
        """
    @property
    def history_size(self) -> int:
        ...
    @property
    def path(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 3]"]:
        ...
    @property
    def path_size(self) -> int:
        """
        Points in the path.
        """
    @property
    def rail_exit(self) -> int:
        ...
    @property
    def segments_visited(self) -> int:
        """
        Path segments the joint searches looked at since the start.
        """
    @property
    def tip_direction(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        ...
class SetpointStream:
    """
    A set-point stream extended waypoint by waypoint (setpoint_stream.hpp).
    """
    def __init__(self, max_velocity: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], max_acceleration: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], start: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], period: typing.SupportsFloat | typing.SupportsIndex = 0.001, capacity: typing.SupportsInt | typing.SupportsIndex = 64, grid: typing.SupportsInt | typing.SupportsIndex = 16, margin: typing.SupportsFloat | typing.SupportsIndex = 0.97) -> None:
        ...
    def end(self) -> None:
        ...
    def halt(self) -> None:
        ...
    def next(self) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]]:
        """
        Advances one period: (set-points counts, velocities counts/s).
        """
    def push(self, targets: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> str:
        """
        Adds a waypoint; returns 'ok' or why not ('waypoint equals the last one', 'stream full: ...').
        """
    def resume(self) -> None:
        ...
    @property
    def halted(self) -> bool:
        ...
    @property
    def idle(self) -> bool:
        ...
    @property
    def moving(self) -> bool:
        ...
    @property
    def pending(self) -> int:
        ...
    @property
    def rest_time(self) -> float:
        ...
    @property
    def time(self) -> float:
        ...
class InputLogError(ValueError):
    pass
class Command:
    """
    One sample of the operator's input (docs/design.md §14).
    """
    aim: bool
    enable: bool
    quick_stop: bool
    def __copy__(self) -> Command:
        ...
    def __init__(self, *, t: typing.SupportsFloat | typing.SupportsIndex = 0.0, yaw: typing.SupportsFloat | typing.SupportsIndex = 0.0, pitch: typing.SupportsFloat | typing.SupportsIndex = 0.0, feed: typing.SupportsFloat | typing.SupportsIndex = 0.0, enable: bool = False, quick_stop: bool = False, aim: bool = False) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def feed(self) -> float:
        ...
    @feed.setter
    def feed(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def pitch(self) -> float:
        ...
    @pitch.setter
    def pitch(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def t(self) -> float:
        ...
    @t.setter
    def t(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def yaw(self) -> float:
        ...
    @yaw.setter
    def yaw(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class InputLogReader:
    """
    Reads an input log line by line (a pipe as lines come).
    """
    def __init__(self, source: str = 'input log') -> None:
        ...
    def read_line(self, line: str) -> Command:
        ...
    @property
    def line(self) -> int:
        ...
class AxisBinding:
    invert: bool
    def __init__(self) -> None:
        ...
    @property
    def code(self) -> int:
        ...
    @code.setter
    def code(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def maximum(self) -> float:
        ...
    @maximum.setter
    def maximum(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def minimum(self) -> float:
        ...
    @minimum.setter
    def minimum(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class GamepadMap:
    """
    Which axes and buttons make the command, and the dead zone.
    """
    feed: AxisBinding
    pitch: AxisBinding
    yaw: AxisBinding
    @staticmethod
    def xbox_evdev() -> GamepadMap:
        ...
    @staticmethod
    def xbox_js() -> GamepadMap:
        ...
    def __init__(self) -> None:
        ...
    @property
    def aim(self) -> int:
        ...
    @aim.setter
    def aim(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def dead_zone(self) -> float:
        ...
    @dead_zone.setter
    def dead_zone(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def enable(self) -> int:
        ...
    @enable.setter
    def enable(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def quick_stop(self) -> int:
        ...
    @quick_stop.setter
    def quick_stop(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class GamepadState:
    """
    A gamepad's state from the kernel's event records.
    """
    def __init__(self, map: GamepadMap) -> None:
        ...
    def apply_evdev_bytes(self, data: bytes) -> int:
        """
        Applies whole input_event records (24 bytes); returns the bytes used.
        """
    def apply_js_bytes(self, data: bytes) -> int:
        """
        Applies whole js_event records (8 bytes); returns the bytes used.
        """
    def command(self, t: typing.SupportsFloat | typing.SupportsIndex) -> Command:
        ...
class TeleopRates:
    """
    Rates at full deflection and the control period.
    """
    def __init__(self, *, period: typing.SupportsFloat | typing.SupportsIndex = 0.05, tip_speed: typing.SupportsFloat | typing.SupportsIndex = 20.0, turn_rate: typing.SupportsFloat | typing.SupportsIndex = 0.05235987755982988, aim_rate: typing.SupportsFloat | typing.SupportsIndex = 0.17453292519943295) -> None:
        ...
    @property
    def aim_rate(self) -> float:
        ...
    @aim_rate.setter
    def aim_rate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def period(self) -> float:
        ...
    @period.setter
    def period(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tip_speed(self) -> float:
        ...
    @tip_speed.setter
    def tip_speed(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def turn_rate(self) -> float:
        ...
    @turn_rate.setter
    def turn_rate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PeriodResult:
    """
    The outcome of one control period.
    """
    @property
    def axis(self) -> int:
        ...
    @property
    def event(self) -> str:
        ...
    @property
    def halt(self) -> bool:
        ...
    @property
    def message(self) -> str:
        ...
    @property
    def motion(self) -> str:
        ...
    @property
    def speed_ratio(self) -> float:
        ...
    @property
    def step(self) -> StepResult:
        ...
    @property
    def steps(self) -> int:
        ...
    @property
    def time(self) -> float:
        ...
    @property
    def waypoint(self) -> bool:
        ...
    @property
    def why(self) -> str:
        ...
class TeleopExecutor:
    """
    The online executor of manual navigation (sans-IO).
    """
    def __init__(self, start: Planner, limits: dict, rates: TeleopRates, max_steps: typing.SupportsInt | typing.SupportsIndex = 32768) -> None:
        ...
    def current(self) -> tuple:
        """
        (angles, base, joints, deviation) of the arrangement now.
        """
    def lost(self, now: typing.SupportsFloat | typing.SupportsIndex) -> PeriodResult:
        ...
    def period(self, command: Command, now: typing.SupportsFloat | typing.SupportsIndex) -> PeriodResult:
        ...
    def replay(self, log: collections.abc.Sequence[Command], on_period: collections.abc.Callable[[Command, PeriodResult], None]) -> None:
        """
        Flies the log on the control clock, calling on_period(command, result) after every period.
        """
    @property
    def ended(self) -> bool:
        ...
    @property
    def history_size(self) -> int:
        ...
    @property
    def session_start(self) -> int:
        ...
    @property
    def targets(self) -> typing.Annotated[numpy.typing.NDArray[numpy.int64], "[m, 1]"]:
        ...
def arrangement_targets(model: Model, angles: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], base: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.int64]:
    """
    Absolute targets (T, A) in counts of arrangements: angles (T, N, 2), base (T,) mm.
    """
def axis_counts(model: Model, displacements: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], base: typing.SupportsFloat | typing.SupportsIndex) -> typing.Annotated[numpy.typing.NDArray[numpy.int64], "[m, 1]"]:
    """
    Absolute targets in counts of every axis: 3N cables, then the feed. Raises ValueError naming the
    axis whose count is outside the drive's 32-bit range.
    """
def axis_position_range(model: Model) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]]:
    """
    Least and greatest position (mm) of every axis within the joint limits: (lo (A,), hi (A,)).
    """
def bend_angles(angles: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.float64]:
    """
    Total bend of every joint (T, N) of angles (T, N, 2).
    """
def build_model(keywords: dict) -> tuple:
    """
    A model from the constructor's keywords (API units; None or absent: the default):
    (model, None) or (None, (field, value, allowed)).
    """
def build_model_file(tables: dict, source: str) -> tuple:
    """
    A model from the nested dictionary of a description file (file units), as read_model_file.
    """
def cable_angles(model: Model, displacements: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-12, max_iterations: typing.SupportsInt | typing.SupportsIndex = 100) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 2]"], bool, int, float, int]:
    """
    Cable inverse: (N, 3) displacements -> (angles (N, 2), converged, failed section, residual mm, iterations).
    """
def cable_displacements(model: Model, angles: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.float64]:
    """
    Cable length changes (T, N, 3) mm of angles (T, N, 2).
    """
def cable_jacobian(model: Model, angles: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
    """
    d(cable displacements)/d(angles), (3N, 2N).
    """
def check_limits(model: Model, angles: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Any:
    """
    None when within limits, else (joint 1-based, axis name, value rad, limit rad) of the first violation.
    """
def counts_per_mm(model: Model, axis: typing.SupportsInt | typing.SupportsIndex) -> float:
    """
    Signed counts per mm of axis `axis`.
    """
def description_keys() -> list:
    """
    Every key of the description, in file order: (keyword, table, key, file-to-API factor, comment).
    """
def drive_limits(model: Model, cable_max_velocity: typing.SupportsFloat | typing.SupportsIndex, cable_max_acceleration: typing.SupportsFloat | typing.SupportsIndex, feed_max_velocity: typing.SupportsFloat | typing.SupportsIndex, feed_max_acceleration: typing.SupportsFloat | typing.SupportsIndex, end_tolerance: typing.SupportsFloat | typing.SupportsIndex = 0.001) -> dict:
    """
    Drive limits in counts (rounded down) from mm/s and mm/s^2, and the software position limits:
    dict of max_velocity, max_acceleration, min_position, max_position (int64, (A,)) and end_tolerance (s).
    """
def encoder_entry(text: str, sections: typing.SupportsInt | typing.SupportsIndex) -> typing.Any:
    """
    (joint, 'yaw' | 'pitch') of an encoder order entry "J.yaw" / "J.pitch" (J in 1..sections, digits
    only), or None: the rule of the description file and of the plan file.
    """
def excerpt(text: bytes, limit: typing.SupportsInt | typing.SupportsIndex = 60) -> str:
    """
    Text from a file as a message shows it: printable ASCII as is (a backslash doubled), other bytes
    as \\xNN, cut after `limit` characters with '...'.
    """
def find_profile_ending_within(distance: typing.SupportsInt | typing.SupportsIndex, earliest: typing.SupportsFloat | typing.SupportsIndex, latest: typing.SupportsFloat | typing.SupportsIndex, max_velocity: typing.SupportsInt | typing.SupportsIndex, max_acceleration: typing.SupportsInt | typing.SupportsIndex) -> typing.Any:
    """
    An integer (velocity, acceleration) within the limits whose move ends within [earliest, latest] s,
    or None when the integer units allow none (an exhaustive search).
    """
def format_plan(model: Model, entries: collections.abc.Sequence[tuple[str, str]], max_velocity: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], max_acceleration: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], min_position: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], max_position: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], end_tolerance: typing.SupportsFloat | typing.SupportsIndex, duration: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], target: typing.Annotated[numpy.typing.ArrayLike, numpy.int64, "[m, n]"], velocity: typing.Annotated[numpy.typing.ArrayLike, numpy.int64, "[m, n]"], acceleration: typing.Annotated[numpy.typing.ArrayLike, numpy.int64, "[m, n]"], base: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], angles: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, n]"], version: typing.SupportsInt | typing.SupportsIndex, motion: str, period: typing.SupportsFloat | typing.SupportsIndex, grid: typing.SupportsInt | typing.SupportsIndex, margin: typing.SupportsFloat | typing.SupportsIndex, capacity: typing.SupportsInt | typing.SupportsIndex, time: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], motion_duration: typing.SupportsFloat | typing.SupportsIndex) -> str:
    """
    The text of a plan file (the C++ writer): the manipulator lines as given, then the limits, the
    motion and the steps (version 1 only for a stop-and-go plan; times as given).
    """
def forward_frames(model: Model, angles: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.float64]:
    """
    Section frames R_0..R_N (T, N+1, 3, 3) in the base frame.
    """
def forward_kinematics(model: Model, angles: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], base: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> numpy.typing.NDArray[numpy.float64]:
    """
    Joint points (T, N+1, 3) of configurations (T, N, 2) with base displacements (T,).
    """
def gap_length_range(model: Model, alpha_limit: typing.SupportsFloat | typing.SupportsIndex, theta_limit: typing.SupportsFloat | typing.SupportsIndex, phi: typing.SupportsFloat | typing.SupportsIndex) -> tuple[float, float]:
    """
    Shortest and longest gap (mm) of cable angle phi across one joint within |alpha|, |theta| limits.
    """
def input_log_line(command: Command) -> str:
    """
    One input-log line (no newline).
    """
def joints_to_angles(model: Model, joints: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.int32]]:
    """
    Analytic inverse: joint points (T, N+1, 3) -> (angles (T, N, 2), max link length error (T,), section of that error (T,)).
    """
def leg_steps(distance: typing.SupportsFloat | typing.SupportsIndex, step: typing.SupportsFloat | typing.SupportsIndex) -> float:
    """
    Steps a follow leg of `distance` mm takes at `step` mm: ceil(distance / step) within leg_step_slack, 0 below min_step.
    """
def model_entries(model: ...) -> list:
    """
    ("<table>.<key>", TOML value text) of every key as the file writes it.
    """
def model_toml(model: ...) -> str:
    """
    The commented description file of the model (what `serpentine init` writes).
    """
def plan_manipulator(arm: Model, end_tolerance: typing.SupportsFloat | typing.SupportsIndex) -> tuple[Model, list, dict]:
    """
    The arm as a plan file describes it: (model, [("<table>.<key>", value text)], drive limits dict).
    """
def plan_manipulator_keys() -> list[str]:
    """
    The manipulator keys of the plan format ("<table>.<key>"), in the order they are written.
    """
def plan_steps(model: Model, max_velocity: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], max_acceleration: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], min_position: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], max_position: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], end_tolerance: typing.SupportsFloat | typing.SupportsIndex, angles: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], base: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> dict:
    """
    Targets and synchronised profiles of a sequence of arrangements (step 0 is the start, moving nothing):
    dict of target, velocity, acceleration (int64 (T, A)), duration, end_spread, end_error (s, (T,)) and
    pacing_axis ((T,), -1 when nothing moves). Raises ValueError naming the step and axis of a target beyond
    the software limits.
    """
def plan_timing(model: Model, max_velocity: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], max_acceleration: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], min_position: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], max_position: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], end_tolerance: typing.SupportsFloat | typing.SupportsIndex, target: typing.Annotated[numpy.typing.ArrayLike, numpy.int64, "[m, n]"], duration: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[m, 1]"], motion: str, period: typing.SupportsFloat | typing.SupportsIndex = 0.01, grid: typing.SupportsInt | typing.SupportsIndex = 16, margin: typing.SupportsFloat | typing.SupportsIndex = 0.97, capacity: typing.SupportsInt | typing.SupportsIndex = 64) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], float]:
    """
    When the plan's motion passes every step (plan_timing.hpp): (time s (M,), motion duration s).
    Raises ValueError naming a parameter no plan file takes ('sync_period_s: ...').
    """
def profile_durations(distance: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], velocity: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], acceleration: typing.Annotated[numpy.typing.ArrayLike, numpy.int64]) -> numpy.typing.NDArray[numpy.float64]:
    """
    How long each drive takes (s) to move distance counts from rest to rest with the given profile
    velocity and acceleration (elementwise; 0 for no move, inf when it could never end).
    """
def reach_excess(model: Model, target: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> float:
    """
    How far `target` lies beyond the reach of the rail and the arm, mm (<= 0 within it).
    """
def read_input_log_file(path: str) -> list[Command]:
    """
    Every command of an input-log file.
    """
def read_input_log_text(text: str, source: str = 'input log') -> list[Command]:
    """
    Every command of an input log's text; raises InputLogError(message, line, key).
    """
def read_model_file(path: str) -> tuple:
    """
    A model from a description file: (model, None) or (None, (field, value, allowed)).
    """
def read_model_toml(text: str, source: str) -> tuple:
    """
    A model from a description file's text, as read_model_file.
    """
def read_plan_text(text: str, verify_arrangements: bool = True, expected: Model = None) -> tuple:
    """
    The C++ plan reader: (None, plan dict) or ((line, field, message), None).
    """
def rewrite_plan_text(text: str, replan: bool = False) -> str:
    """
    Read a plan with the C++ reader and write it with the C++ writer; with replan, the steps are first
    computed again in C++ from the arrangements.
    """
def software_position_limits(model: Model) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.int64], "[m, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.int64], "[m, 1]"]]:
    """
    Software position limits 0x607D (counts) of every axis from the joint limits: (min (A,), max (A,)).
    """
def teleop_steer_angle(model: Model, rates: TeleopRates) -> float:
    """
    The steering angle at full deflection, rad.
    """
def time_parametrise(setpoints: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], max_velocity: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], max_acceleration: typing.Annotated[numpy.typing.ArrayLike, numpy.float64], period: typing.SupportsFloat | typing.SupportsIndex = 0.001, grid: typing.SupportsInt | typing.SupportsIndex = 16, margin: typing.SupportsFloat | typing.SupportsIndex = 0.97) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], float, int]:
    """
    The continuous trajectory through `setpoints` (K, A) counts within every axis' limits
    (counts/s, counts/s^2), sampled every `period` s: (positions (T, A), velocities (T, A),
    duration s, stops mid-path). See trajectory.hpp.
    """
def tip_jacobian(model: Model, angles: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[6, n]"]:
    """
    Tip Jacobian (6, 2N): linear rows then angular rows.
    """
def trapezoid_position(distance: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], velocity: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], acceleration: typing.Annotated[numpy.typing.ArrayLike, numpy.int64], t: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> typing.Any:
    """
    Where a drive is (counts from its start, signed as distance) t s into the rest-to-rest profile of
    distance counts with the given profile velocity and acceleration (numpy broadcasting; 0 before the
    start or for a profile that cannot move, distance once it is over).
    """
ENCODER_COUNTS: int = 16384
LARGEST_NODE_ID: int = 127
MAX_COUNTS_PER_REV: int = 4294967295
MAX_PLAN_STEPS: int = 1000000
MAX_SECTIONS: int = 10000
leg_step_slack: float = 1e-09
max_follow_steps: float = 1000000.0
min_step: float = 1e-09
