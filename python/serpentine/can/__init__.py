"""CANopen on python-can: the plan runner, simulated drives on a virtual bus, CAN logs.

The protocol logic is the C++ core's (``serpentine._core.canopen``): the sans-IO
:class:`Controller` of the serpentine-can executable, the CiA 402 :class:`DriveSimulator` and
:class:`DriveNetwork`, the frame codecs. This package puts them on python-can buses::

    from serpentine import can as scan
    network = scan.SimulatedNetwork.for_plan(plan)       # 19 simulated drives at the start
    result = scan.run_plan(plan, network.host_bus(), clock=network.clock())
    print("\\n".join(result.summary_lines()))

    # real drives through any python-can adapter
    result = scan.run_plan("helix.plan", scan.open_bus("pcan:PCAN_USBBUS1", bitrate=500000))

    timelines = scan.read_timelines("run.log")           # candump or Vector ASC
    t, position = timelines[5].positions()

Modules: :mod:`~serpentine.can.runner` (PlanRunner, run_plan), :mod:`~serpentine.can.network`
(SimulatedNetwork), :mod:`~serpentine.can.logs` (read/write candump and ASC, timelines),
:mod:`~serpentine.can.history` (the SQLite run history), :mod:`~serpentine.can.frames`
(CanFrame <-> can.Message, open_bus).
"""

from .._core import canopen as core
from .drives import (
    DriveObjects,
    DriveSetup,
    NodeProbe,
    PdoLayout,
    Prober,
    ProbeVerdict,
    drive_objects,
    drive_setups,
    parse_eds_option,
    parse_node_list,
    probe_drives,
)
from .frames import CanFrame, UnsupportedFrame, from_message, open_bus, parse_bus_spec, to_message
from .history import History, HistoryError, HistoryRow
from .logs import (
    AxisTimeline,
    Log,
    LogRecord,
    LogSyntaxError,
    Timelines,
    decode_timelines,
    format_asc,
    parse_log,
    read_log,
    read_timelines,
    write_asc,
    write_candump_log,
)
from .network import (
    CSP_DRIVE_MODES,
    DriveConfig,
    DriveNetwork,
    DriveSimulator,
    HostBus,
    SimulatedClock,
    SimulatedNetwork,
)
from .runner import (
    Controller,
    ControllerConfig,
    MonotonicClock,
    PlanRunner,
    RunProgress,
    RunResult,
    bus_event_of_error_frame,
    default_config,
    exit_code_of,
    run_plan,
)

__all__ = [
    "DriveObjects",
    "DriveSetup",
    "PdoLayout",
    "drive_objects",
    "drive_setups",
    "parse_eds_option",
    "NodeProbe",
    "Prober",
    "ProbeVerdict",
    "parse_node_list",
    "probe_drives",
    "core",
    "CanFrame",
    "UnsupportedFrame",
    "to_message",
    "from_message",
    "open_bus",
    "parse_bus_spec",
    "History",
    "HistoryError",
    "HistoryRow",
    "Log",
    "LogRecord",
    "LogSyntaxError",
    "read_log",
    "parse_log",
    "write_candump_log",
    "format_asc",
    "write_asc",
    "AxisTimeline",
    "Timelines",
    "decode_timelines",
    "read_timelines",
    "CSP_DRIVE_MODES",
    "DriveConfig",
    "DriveNetwork",
    "DriveSimulator",
    "SimulatedNetwork",
    "SimulatedClock",
    "HostBus",
    "Controller",
    "ControllerConfig",
    "MonotonicClock",
    "PlanRunner",
    "RunProgress",
    "RunResult",
    "run_plan",
    "default_config",
    "exit_code_of",
    "bus_event_of_error_frame",
]
