"""
The sans-IO CANopen core: CAN frames, candump text, CiA 301 / CiA 402 codecs, and a CiA 402 drive
simulator with fault injection. Times are ints of monotonic nanoseconds chosen by the caller.
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import serpentine._core
import typing
__all__: list[str] = ['BusEvent', 'CanFrame', 'CobFunction', 'CobId', 'Controller', 'ControllerConfig', 'ControllerEvent', 'ControllerPhase', 'ControllerStats', 'ControllerStatus', 'DriveConfig', 'DriveCounters', 'DriveFeedback', 'DriveNetwork', 'DriveObjects', 'DriveSetPoint', 'DriveSetup', 'DriveSimulator', 'DriveState', 'Emcy', 'Fault', 'FaultClass', 'Heartbeat', 'MotionMode', 'NmtCommand', 'NmtMessage', 'NmtState', 'NodeProbe', 'OBJECT', 'ParseError', 'ParsedFrame', 'PdoLayout', 'PdoMap', 'ProbeVerdict', 'Prober', 'Reaction', 'ReceiveStatus', 'SDO_ABORT', 'STATUSWORD', 'SdoRequest', 'SdoRequestKind', 'SdoResponse', 'SdoResponseKind', 'TxStatus', 'bus_event_is_fatal', 'classify', 'controlword_towards_operation_enabled', 'decode_emcy', 'decode_heartbeat', 'decode_nmt', 'decode_rpdo1', 'decode_sdo_request', 'decode_sdo_response', 'decode_statusword', 'decode_tpdo1', 'drive_state_name', 'emcy_code_message', 'emcy_frame', 'fault_class_name', 'format_candump', 'format_candump_log', 'heartbeat_frame', 'nmt_command_name', 'nmt_frame', 'nmt_state_name', 'parse_candump', 'parse_eds', 'parse_node_list', 'phase_name', 'reaction_name', 'reaction_of', 'rpdo1_frame', 'sdo_abort_frame', 'sdo_abort_message', 'sdo_download_request', 'sdo_download_response', 'sdo_upload_request', 'sdo_upload_response', 'sync_frame', 'tpdo1_frame']
class PdoLayout:
    """
    Which RPDO / TPDO of a drive the controller uses and how they are sent (pdo_config.hpp).
    """
    def __init__(self, *, rpdo: typing.SupportsInt | typing.SupportsIndex = 1, tpdo: typing.SupportsInt | typing.SupportsIndex = 1, rpdo_transmission: typing.SupportsInt | typing.SupportsIndex = 255, tpdo_transmission: typing.SupportsInt | typing.SupportsIndex = 1, disable_other_tpdos: bool = True) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def disable_other_tpdos(self) -> bool:
        ...
    @property
    def rpdo(self) -> int:
        ...
    @property
    def rpdo_transmission(self) -> int:
        ...
    @property
    def tpdo(self) -> int:
        ...
    @property
    def tpdo_transmission(self) -> int:
        ...
class DriveObjects:
    """
    The objects of a drive as its EDS / DCF lists them; DriveObjects() knows nothing (the bring-up probes by SDO).
    """
    @staticmethod
    def from_entries(entries: collections.abc.Sequence[tuple[typing.SupportsInt | typing.SupportsIndex, typing.SupportsInt | typing.SupportsIndex, str]], source: str) -> DriveObjects:
        """
        From (index, sub, access) triples, access one of ro, wo, rw, rwr, rww, const.
        """
    def __init__(self) -> None:
        ...
    def __len__(self) -> int:
        ...
    def __repr__(self) -> str:
        ...
    def entries(self) -> list[tuple[int, int, str]]:
        """
        (index, sub, access) of every object, sorted.
        """
    def has(self, index: typing.SupportsInt | typing.SupportsIndex, sub: typing.SupportsInt | typing.SupportsIndex) -> bool:
        """
        Whether the drive has it (always True when nothing is known).
        """
    @property
    def known(self) -> bool:
        ...
    @property
    def source(self) -> str:
        ...
class DriveSetup:
    """
    One drive as the bring-up sees it: node, PDO layout, objects.
    """
    def __init__(self, node: typing.SupportsInt | typing.SupportsIndex, pdo: PdoLayout = ..., objects: DriveObjects = ...) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def node(self) -> int:
        ...
    @property
    def objects(self) -> DriveObjects:
        ...
    @property
    def pdo(self) -> PdoLayout:
        ...
class PdoMap:
    """
    The PDOs a simulated drive starts with.
    
    Members:
    
      factory
    
      serpentine
    """
    __members__: typing.ClassVar[dict[str, PdoMap]]
    factory: typing.ClassVar[PdoMap]
    serpentine: typing.ClassVar[PdoMap]
    @typing.overload
    def __eq__(self, other: PdoMap) -> bool:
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
    def __ne__(self, other: PdoMap) -> bool:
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
class CobFunction:
    """
    What a COB id is, by the predefined connection set.
    
    Members:
    
      nmt
    
      sync
    
      emcy
    
      tpdo1
    
      tpdo2
    
      tpdo3
    
      tpdo4
    
      rpdo1
    
      rpdo2
    
      rpdo3
    
      rpdo4
    
      sdo_tx : server -> client: a drive's SDO answer (0x580 + node)
    
      sdo_rx : client -> server: the host's SDO request (0x600 + node)
    
      heartbeat
    
      other : TIME, LSS, or an id that names no node
    """
    __members__: typing.ClassVar[dict[str, CobFunction]]
    emcy: typing.ClassVar[CobFunction]
    heartbeat: typing.ClassVar[CobFunction]
    nmt: typing.ClassVar[CobFunction]
    other: typing.ClassVar[CobFunction]
    rpdo1: typing.ClassVar[CobFunction]
    rpdo2: typing.ClassVar[CobFunction]
    rpdo3: typing.ClassVar[CobFunction]
    rpdo4: typing.ClassVar[CobFunction]
    sdo_rx: typing.ClassVar[CobFunction]
    sdo_tx: typing.ClassVar[CobFunction]
    sync: typing.ClassVar[CobFunction]
    tpdo1: typing.ClassVar[CobFunction]
    tpdo2: typing.ClassVar[CobFunction]
    tpdo3: typing.ClassVar[CobFunction]
    tpdo4: typing.ClassVar[CobFunction]
    @typing.overload
    def __eq__(self, other: CobFunction) -> bool:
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
    def __ne__(self, other: CobFunction) -> bool:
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
class NmtCommand:
    """
    NMT commands (first byte of an id 0x000 frame).
    
    Members:
    
      start
    
      stop
    
      enter_pre_operational
    
      reset_node
    
      reset_communication
    """
    __members__: typing.ClassVar[dict[str, NmtCommand]]
    enter_pre_operational: typing.ClassVar[NmtCommand]
    reset_communication: typing.ClassVar[NmtCommand]
    reset_node: typing.ClassVar[NmtCommand]
    start: typing.ClassVar[NmtCommand]
    stop: typing.ClassVar[NmtCommand]
    @typing.overload
    def __eq__(self, other: NmtCommand) -> bool:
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
    def __ne__(self, other: NmtCommand) -> bool:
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
class NmtState:
    """
    NMT state byte of a heartbeat.
    
    Members:
    
      boot_up
    
      stopped
    
      operational
    
      pre_operational
    """
    __members__: typing.ClassVar[dict[str, NmtState]]
    boot_up: typing.ClassVar[NmtState]
    operational: typing.ClassVar[NmtState]
    pre_operational: typing.ClassVar[NmtState]
    stopped: typing.ClassVar[NmtState]
    @typing.overload
    def __eq__(self, other: NmtState) -> bool:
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
    def __ne__(self, other: NmtState) -> bool:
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
class DriveState:
    """
    CiA 402 drive state, as the statusword codes it.
    
    Members:
    
      not_ready_to_switch_on
    
      switch_on_disabled
    
      ready_to_switch_on
    
      switched_on
    
      operation_enabled
    
      quick_stop_active
    
      fault_reaction_active
    
      fault
    
      unknown : a statusword matching no pattern
    """
    __members__: typing.ClassVar[dict[str, DriveState]]
    fault: typing.ClassVar[DriveState]
    fault_reaction_active: typing.ClassVar[DriveState]
    not_ready_to_switch_on: typing.ClassVar[DriveState]
    operation_enabled: typing.ClassVar[DriveState]
    quick_stop_active: typing.ClassVar[DriveState]
    ready_to_switch_on: typing.ClassVar[DriveState]
    switch_on_disabled: typing.ClassVar[DriveState]
    switched_on: typing.ClassVar[DriveState]
    unknown: typing.ClassVar[DriveState]
    @typing.overload
    def __eq__(self, other: DriveState) -> bool:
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
    def __ne__(self, other: DriveState) -> bool:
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
class ParseError:
    """
    Why a candump line was refused.
    
    Members:
    
      none
    
      empty_line
    
      bad_timestamp
    
      missing_interface
    
      missing_id
    
      bad_id
    
      extended_id
    
      remote_frame
    
      fd_frame
    
      bad_dlc
    
      bad_data
    
      too_many_bytes
    
      dlc_mismatch
    
      trailing_characters
    """
    __members__: typing.ClassVar[dict[str, ParseError]]
    bad_data: typing.ClassVar[ParseError]
    bad_dlc: typing.ClassVar[ParseError]
    bad_id: typing.ClassVar[ParseError]
    bad_timestamp: typing.ClassVar[ParseError]
    dlc_mismatch: typing.ClassVar[ParseError]
    empty_line: typing.ClassVar[ParseError]
    extended_id: typing.ClassVar[ParseError]
    fd_frame: typing.ClassVar[ParseError]
    missing_id: typing.ClassVar[ParseError]
    missing_interface: typing.ClassVar[ParseError]
    none: typing.ClassVar[ParseError]
    remote_frame: typing.ClassVar[ParseError]
    too_many_bytes: typing.ClassVar[ParseError]
    trailing_characters: typing.ClassVar[ParseError]
    @typing.overload
    def __eq__(self, other: ParseError) -> bool:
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
    def __ne__(self, other: ParseError) -> bool:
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
class ReceiveStatus:
    """
    What became of a frame offered to a simulated drive.
    
    Members:
    
      accepted
    
      ignored : not for this drive, or the drive is off
    
      dropped : lost on the way (injected)
    
      tx_queue_full : refused before it left the host (injected)
    """
    __members__: typing.ClassVar[dict[str, ReceiveStatus]]
    accepted: typing.ClassVar[ReceiveStatus]
    dropped: typing.ClassVar[ReceiveStatus]
    ignored: typing.ClassVar[ReceiveStatus]
    tx_queue_full: typing.ClassVar[ReceiveStatus]
    @typing.overload
    def __eq__(self, other: ReceiveStatus) -> bool:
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
    def __ne__(self, other: ReceiveStatus) -> bool:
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
class TxStatus:
    """
    What a send on the simulated bus reports, as a SocketCAN write would.
    
    Members:
    
      sent
    
      queue_full : ENOBUFS: nothing was sent, try again later
    """
    __members__: typing.ClassVar[dict[str, TxStatus]]
    queue_full: typing.ClassVar[TxStatus]
    sent: typing.ClassVar[TxStatus]
    @typing.overload
    def __eq__(self, other: TxStatus) -> bool:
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
    def __ne__(self, other: TxStatus) -> bool:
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
class CanFrame:
    """
    One classical CAN data frame with an 11-bit id (immutable). Equal when id and data are.
    """
    def __eq__(self, arg0: CanFrame) -> bool:
        ...
    def __getstate__(self) -> tuple[int, bytes]:
        ...
    def __hash__(self) -> int:
        ...
    def __init__(self, id: typing.SupportsInt | typing.SupportsIndex, data: typing.Any = b'') -> None:
        """
        A frame from its id (0..0x7FF) and up to 8 data bytes (bytes, bytearray or ints 0..255).
        """
    def __ne__(self, arg0: CanFrame) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def data(self) -> bytes:
        """
        The data bytes (dlc of them).
        """
    @property
    def dlc(self) -> int:
        """
        Number of data bytes, 0..8.
        """
    @property
    def id(self) -> int:
        """
        11-bit identifier.
        """
class CobId:
    """
    A COB id taken apart: the function and the node (0 for NMT and SYNC).
    """
    def __repr__(self) -> str:
        ...
    @property
    def function(self) -> CobFunction:
        ...
    @property
    def node(self) -> int:
        ...
class ParsedFrame:
    """
    The outcome of parse_candump: a frame and its time, or the error and its column.
    """
    def __bool__(self) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def column(self) -> int:
        """
        0-based offset into the line where the error was found.
        """
    @property
    def error(self) -> ParseError:
        """
        ParseError.none when the line was a frame.
        """
    @property
    def frame(self) -> typing.Any:
        """
        The frame, or None on error.
        """
    @property
    def interface(self) -> str:
        """
        Interface name ('can0'); empty on early errors.
        """
    @property
    def message(self) -> str:
        """
        The error in words.
        """
    @property
    def ok(self) -> bool:
        ...
    @property
    def time_ns(self) -> typing.Any:
        """
        From the '(seconds.fraction)' prefix, ns; None when the line has none.
        """
class NmtMessage:
    """
    A decoded NMT command.
    """
    def __repr__(self) -> str:
        ...
    def addresses(self, node: typing.SupportsInt | typing.SupportsIndex) -> bool:
        """
        Whether node `node` must obey it.
        """
    @property
    def command(self) -> NmtCommand:
        ...
    @property
    def node(self) -> int:
        """
        0 = every node.
        """
class Heartbeat:
    """
    A decoded heartbeat (or boot-up).
    """
    def __repr__(self) -> str:
        ...
    @property
    def node(self) -> int:
        ...
    @property
    def state(self) -> NmtState:
        ...
class Emcy:
    """
    A decoded emergency message.
    """
    def __repr__(self) -> str:
        ...
    @property
    def error_code(self) -> int:
        ...
    @property
    def error_register(self) -> int:
        ...
    @property
    def message(self) -> str:
        """
        The error code in words.
        """
    @property
    def node(self) -> int:
        ...
class DriveFeedback:
    """
    A decoded TPDO1: statusword and position actual.
    """
    def __repr__(self) -> str:
        ...
    @property
    def node(self) -> int:
        ...
    @property
    def position_actual(self) -> int:
        """
        counts
        """
    @property
    def state(self) -> DriveState:
        ...
    @property
    def statusword(self) -> int:
        ...
class DriveSetPoint:
    """
    A decoded RPDO1: controlword and target position.
    """
    def __repr__(self) -> str:
        ...
    @property
    def controlword(self) -> int:
        ...
    @property
    def node(self) -> int:
        ...
    @property
    def target_position(self) -> int:
        """
        counts
        """
class SdoRequestKind:
    """
    What an SDO request is, as a server sees it.
    
    Members:
    
      download : expedited initiate download
    
      upload : initiate upload
    
      abort
    
      unsupported : segmented, block, unknown, or not 8 bytes
    """
    __members__: typing.ClassVar[dict[str, SdoRequestKind]]
    abort: typing.ClassVar[SdoRequestKind]
    download: typing.ClassVar[SdoRequestKind]
    unsupported: typing.ClassVar[SdoRequestKind]
    upload: typing.ClassVar[SdoRequestKind]
    @typing.overload
    def __eq__(self, other: SdoRequestKind) -> bool:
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
    def __ne__(self, other: SdoRequestKind) -> bool:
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
class SdoRequest:
    """
    A decoded SDO request (client -> server).
    """
    def __repr__(self) -> str:
        ...
    @property
    def abort_code(self) -> int:
        ...
    @property
    def index(self) -> int:
        ...
    @property
    def kind(self) -> SdoRequestKind:
        ...
    @property
    def size(self) -> int:
        """
        1..4, or 0 when not indicated.
        """
    @property
    def sub(self) -> int:
        ...
    @property
    def value(self) -> int:
        """
        Raw unsigned value (downloads).
        """
class SdoResponseKind:
    """
    What an SDO answer is, as a client sees it.
    
    Members:
    
      download_done
    
      upload_expedited
    
      upload_segmented
    
      abort
    
      invalid
    """
    __members__: typing.ClassVar[dict[str, SdoResponseKind]]
    abort: typing.ClassVar[SdoResponseKind]
    download_done: typing.ClassVar[SdoResponseKind]
    invalid: typing.ClassVar[SdoResponseKind]
    upload_expedited: typing.ClassVar[SdoResponseKind]
    upload_segmented: typing.ClassVar[SdoResponseKind]
    @typing.overload
    def __eq__(self, other: SdoResponseKind) -> bool:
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
    def __ne__(self, other: SdoResponseKind) -> bool:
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
class SdoResponse:
    """
    A decoded SDO answer (server -> client).
    """
    def __repr__(self) -> str:
        ...
    @property
    def abort_code(self) -> int:
        ...
    @property
    def index(self) -> int:
        ...
    @property
    def kind(self) -> SdoResponseKind:
        ...
    @property
    def size(self) -> int:
        ...
    @property
    def sub(self) -> int:
        ...
    @property
    def value(self) -> int:
        """
        Raw unsigned value (uploads).
        """
class DriveConfig:
    """
    What a simulated drive starts with (and returns to on an NMT reset node or a reboot).
    
    Units: positions in counts, velocities in counts/s, accelerations in counts/s^2, times in ns.
    """
    def __copy__(self) -> DriveConfig:
        ...
    def __deepcopy__(self, memo: dict) -> DriveConfig:
        ...
    def __init__(self, *, node_id: typing.SupportsInt | typing.SupportsIndex = 1, device_type: typing.SupportsInt | typing.SupportsIndex = 131474, heartbeat_producer_ms: typing.SupportsInt | typing.SupportsIndex = 0, consumer_heartbeat: typing.SupportsInt | typing.SupportsIndex = 0, mode_of_operation: typing.SupportsInt | typing.SupportsIndex = 0, initial_position: typing.SupportsInt | typing.SupportsIndex = 0, profile_velocity: typing.SupportsInt | typing.SupportsIndex = 100000, profile_acceleration: typing.SupportsInt | typing.SupportsIndex = 1000000, profile_deceleration: typing.SupportsInt | typing.SupportsIndex = 1000000, max_profile_velocity: typing.SupportsInt | typing.SupportsIndex = 10000000, quick_stop_deceleration: typing.SupportsInt | typing.SupportsIndex = 10000000, following_error_window: typing.SupportsInt | typing.SupportsIndex = 10000, position_window: typing.SupportsInt | typing.SupportsIndex = 0, min_position_limit: typing.SupportsInt | typing.SupportsIndex = -2147483648, max_position_limit: typing.SupportsInt | typing.SupportsIndex = 2147483647, fault_reaction_ns: typing.SupportsInt | typing.SupportsIndex = 1000000, pdo_map: PdoMap = ...) -> None:
        """
        A drive configuration; every field is a keyword, checked against its CANopen range.
        """
    def __repr__(self) -> str:
        ...
    @property
    def absent_objects(self) -> list[int]:
        """
        Objects this drive lacks (it answers abort 0x06020000), e.g. [0x607F, 0x605A].
        """
    @absent_objects.setter
    def absent_objects(self, arg1: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex]) -> None:
        ...
    @property
    def consumer_entries(self) -> int:
        """
        0x1016:0, 1..4.
        """
    @consumer_entries.setter
    def consumer_entries(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def consumer_heartbeat(self) -> int:
        """
        0x1016:1 at power-on: node << 16 | ms (0 = not monitored).
        """
    @consumer_heartbeat.setter
    def consumer_heartbeat(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def device_type(self) -> int:
        """
        0x1000; default 0x00020192 (CiA 402 servo drive).
        """
    @device_type.setter
    def device_type(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def fault_reaction_ns(self) -> int:
        """
        Time spent in fault reaction active, ns.
        """
    @fault_reaction_ns.setter
    def fault_reaction_ns(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def following_error_window(self) -> int:
        """
        0x6065, counts; 0xFFFFFFFF switches monitoring off.
        """
    @following_error_window.setter
    def following_error_window(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def heartbeat_producer_ms(self) -> int:
        """
        0x1017 at power-on, ms (0 = no heartbeat).
        """
    @heartbeat_producer_ms.setter
    def heartbeat_producer_ms(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def initial_position(self) -> int:
        """
        Position at power-on, counts; kept over reboots (an absolute encoder).
        """
    @initial_position.setter
    def initial_position(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_position_limit(self) -> int:
        """
        0x607D:2 at power-on, counts.
        """
    @max_position_limit.setter
    def max_position_limit(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_profile_velocity(self) -> int:
        """
        0x607F, counts/s.
        """
    @max_profile_velocity.setter
    def max_profile_velocity(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def min_position_limit(self) -> int:
        """
        0x607D:1 at power-on, counts.
        """
    @min_position_limit.setter
    def min_position_limit(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def mode_of_operation(self) -> int:
        """
        0x6060 at power-on (0 = none, 1 = profile position).
        """
    @mode_of_operation.setter
    def mode_of_operation(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def mode_switch_ns(self) -> int:
        """
        0x6061 follows 0x6060 this much later, ns.
        """
    @mode_switch_ns.setter
    def mode_switch_ns(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def node_id(self) -> int:
        """
        CANopen node id, 1..127.
        """
    @node_id.setter
    def node_id(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def other_consumer(self) -> int:
        """
        0x1016:2 at power-on (another node watched): node << 16 | ms.
        """
    @other_consumer.setter
    def other_consumer(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def pdo_map(self) -> PdoMap:
        """
        The PDOs it starts with (PdoMap.factory: as shipped).
        """
    @pdo_map.setter
    def pdo_map(self, arg0: PdoMap) -> None:
        ...
    @property
    def position_window(self) -> int:
        """
        |actual - target| within which the target counts as reached, counts.
        """
    @position_window.setter
    def position_window(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def profile_acceleration(self) -> int:
        """
        0x6083, counts/s^2.
        """
    @profile_acceleration.setter
    def profile_acceleration(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def profile_deceleration(self) -> int:
        """
        0x6084, counts/s^2.
        """
    @profile_deceleration.setter
    def profile_deceleration(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def profile_velocity(self) -> int:
        """
        0x6081, counts/s.
        """
    @profile_velocity.setter
    def profile_velocity(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def quick_stop_deceleration(self) -> int:
        """
        Quick stop ramp, counts/s^2.
        """
    @quick_stop_deceleration.setter
    def quick_stop_deceleration(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def supported_modes(self) -> int:
        """
        0x6502; bit 0 = profile position.
        """
    @supported_modes.setter
    def supported_modes(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class DriveCounters:
    """
    What a simulated drive has seen and sent.
    """
    def __repr__(self) -> str:
        ...
    @property
    def frames_dropped(self) -> int:
        ...
    @property
    def sdo_aborts(self) -> int:
        """
        Aborts this drive sent.
        """
    @property
    def sdo_requests(self) -> int:
        ...
class DriveSimulator:
    """
    A CiA 402 servo drive on CANopen, simulated without I/O: frames and time in (receive, tick), frames
    out (collect). Boots into pre-operational with a boot-up message on the first tick. Calls must come
    with non-decreasing times (an earlier time counts as the latest one seen).
    """
    def __init__(self, config: DriveConfig = ...) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def abort_next_sdo(self, abort_code: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        The next SDO request is answered with this abort and not executed.
        """
    def collect(self, now_ns: typing.SupportsInt | typing.SupportsIndex) -> list[CanFrame]:
        """
        The frames due by `now_ns`, oldest first (they leave the outbox).
        """
    def delay_responses(self, delay_ns: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        Answers (SDO, TPDO, PDO-length EMCY) leave `delay_ns` after their request; 0 ends it.
        """
    def drop_next_frames(self, count: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        The next `count` frames meant for this drive are lost on the way.
        """
    def push_back_next_frames(self, count: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        The next `count` frames addressed to this drive alone are refused with tx_queue_full (ENOBUFS).
        """
    def raise_fault(self, now_ns: typing.SupportsInt | typing.SupportsIndex, error_code: typing.SupportsInt | typing.SupportsIndex = 4096) -> None:
        """
        A drive fault: EMCY `error_code` now, fault reaction active, then fault.
        """
    def raise_following_error(self, lag_counts: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        The actual position trails the demand by `lag_counts`; beyond 0x6065 while enabled: statusword
        bit 13 and EMCY 0x8611. 0 removes the lag.
        """
    def reboot(self, now_ns: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        Power cycle: boot-up, pre-operational, switch on disabled, the dictionary back to the config.
        """
    def receive(self, frame: CanFrame, now_ns: typing.SupportsInt | typing.SupportsIndex) -> ReceiveStatus:
        """
        One frame from the bus; advances the drive to `now_ns` first, as tick would.
        """
    def stop_heartbeat(self, stopped: bool = True) -> None:
        """
        The heartbeat producer falls silent (True) or resumes (False).
        """
    def tick(self, now_ns: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        Lets time pass: boot-up on the first call, motion, fault reaction, heartbeats.
        """
    @property
    def active_target(self) -> int:
        """
        The target of the move being run (or last run), counts.
        """
    @property
    def config(self) -> DriveConfig:
        """
        The configuration (a copy).
        """
    @property
    def controlword(self) -> int:
        """
        0x6040 last received.
        """
    @property
    def counters(self) -> DriveCounters:
        """
        DriveCounters (a copy).
        """
    @property
    def drive_state(self) -> DriveState:
        ...
    @property
    def error_register(self) -> int:
        """
        0x1001.
        """
    @property
    def heartbeat_producer_ms(self) -> int:
        """
        0x1017.
        """
    @property
    def mode_of_operation_display(self) -> int:
        ...
    @property
    def moving(self) -> bool:
        ...
    @property
    def nmt_state(self) -> NmtState:
        ...
    @property
    def node_id(self) -> int:
        ...
    @property
    def position_actual(self) -> int:
        """
        0x6064, counts.
        """
    @property
    def statusword(self) -> int:
        """
        0x6041 as the drive reports it now.
        """
class DriveNetwork:
    """
    Simulated drives on one simulated bus: every frame the host sends reaches every drive; the drives'
    frames come back drive by drive, in the order they were configured. Drives do not hear one another.
    """
    @staticmethod
    def consecutive(first_node: typing.SupportsInt | typing.SupportsIndex, count: typing.SupportsInt | typing.SupportsIndex, base: DriveConfig = ...) -> DriveNetwork:
        """
        `count` drives with node ids first_node, first_node + 1, ..., all else as in `base`.
        """
    def __getitem__(self, index: typing.SupportsInt | typing.SupportsIndex) -> DriveSimulator:
        """
        The drive at `index` (configuration order; negative counts from the end).
        """
    def __init__(self, configs: collections.abc.Sequence[DriveConfig]) -> None:
        """
        One drive per configuration; ValueError for an invalid or repeated node id.
        """
    def __len__(self) -> int:
        ...
    def __repr__(self) -> str:
        ...
    def collect(self, now_ns: typing.SupportsInt | typing.SupportsIndex) -> list[CanFrame]:
        """
        Every frame due by `now_ns` from every drive, drive by drive.
        """
    def find(self, node: typing.SupportsInt | typing.SupportsIndex) -> DriveSimulator:
        """
        The drive with this node id, or None.
        """
    def push_back_next_sends(self, count: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        The next `count` sends fail with TxStatus.queue_full, whatever they carry.
        """
    def send(self, frame: CanFrame, now_ns: typing.SupportsInt | typing.SupportsIndex) -> TxStatus:
        """
        Puts a host frame on the bus; TxStatus.queue_full when push-back is injected (then nobody got it).
        """
    def tick(self, now_ns: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        Lets time pass on every drive.
        """
    @property
    def frames_sent(self) -> int:
        """
        Host frames that reached the bus.
        """
    @property
    def node_ids(self) -> list[int]:
        """
        Node ids in configuration order.
        """
class FaultClass:
    """
    What stopped a run (the first fault wins).
    
    Members:
    
      none
    
      heartbeat_missing
    
      emcy
    
      drive_fault
    
      following_error
    
      sdo_abort
    
      sdo_timeout
    
      bus_error
    
      tx_queue_full
    
      unexpected_boot_up
    
      step_overrun
    
      bring_up
    
      set_point_refused
    
      start_mismatch
    
      pdo_timeout
    
      history
    
      operator_stop
    """
    __members__: typing.ClassVar[dict[str, FaultClass]]
    bring_up: typing.ClassVar[FaultClass]
    bus_error: typing.ClassVar[FaultClass]
    drive_fault: typing.ClassVar[FaultClass]
    emcy: typing.ClassVar[FaultClass]
    following_error: typing.ClassVar[FaultClass]
    heartbeat_missing: typing.ClassVar[FaultClass]
    history: typing.ClassVar[FaultClass]
    none: typing.ClassVar[FaultClass]
    operator_stop: typing.ClassVar[FaultClass]
    pdo_timeout: typing.ClassVar[FaultClass]
    sdo_abort: typing.ClassVar[FaultClass]
    sdo_timeout: typing.ClassVar[FaultClass]
    set_point_refused: typing.ClassVar[FaultClass]
    start_mismatch: typing.ClassVar[FaultClass]
    step_overrun: typing.ClassVar[FaultClass]
    tx_queue_full: typing.ClassVar[FaultClass]
    unexpected_boot_up: typing.ClassVar[FaultClass]
    @typing.overload
    def __eq__(self, other: FaultClass) -> bool:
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
    def __ne__(self, other: FaultClass) -> bool:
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
class Reaction:
    """
    The safe reaction to a fault.
    
    Members:
    
      none : before NMT start: nothing can move
    
      quick_stop : controlword 0x02 on every axis
    
      halt : controlword 0x10F on every axis (operator stop, history)
    """
    __members__: typing.ClassVar[dict[str, Reaction]]
    halt: typing.ClassVar[Reaction]
    none: typing.ClassVar[Reaction]
    quick_stop: typing.ClassVar[Reaction]
    @typing.overload
    def __eq__(self, other: Reaction) -> bool:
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
    def __ne__(self, other: Reaction) -> bool:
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
class BusEvent:
    """
    What a bus backend reports besides frames.
    
    Members:
    
      bus_off
    
      error_passive
    
      error_warning
    
      controller_overflow
    
      protocol_violation
    
      no_ack
    
      transceiver
    
      restarted
    
      closed
    
      io_error
    
      other
    """
    __members__: typing.ClassVar[dict[str, BusEvent]]
    bus_off: typing.ClassVar[BusEvent]
    closed: typing.ClassVar[BusEvent]
    controller_overflow: typing.ClassVar[BusEvent]
    error_passive: typing.ClassVar[BusEvent]
    error_warning: typing.ClassVar[BusEvent]
    io_error: typing.ClassVar[BusEvent]
    no_ack: typing.ClassVar[BusEvent]
    other: typing.ClassVar[BusEvent]
    protocol_violation: typing.ClassVar[BusEvent]
    restarted: typing.ClassVar[BusEvent]
    transceiver: typing.ClassVar[BusEvent]
    @typing.overload
    def __eq__(self, other: BusEvent) -> bool:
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
    def __ne__(self, other: BusEvent) -> bool:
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
class ControllerPhase:
    """
    Where the controller is in a run.
    
    Members:
    
      idle
    
      pre_operational
    
      configuring
    
      starting
    
      enabling
    
      profiles
    
      moving
    
      streaming
    
      holding
    
      disarming
    
      completed
    
      stopping
    
      stopped
    """
    __members__: typing.ClassVar[dict[str, ControllerPhase]]
    completed: typing.ClassVar[ControllerPhase]
    configuring: typing.ClassVar[ControllerPhase]
    disarming: typing.ClassVar[ControllerPhase]
    enabling: typing.ClassVar[ControllerPhase]
    holding: typing.ClassVar[ControllerPhase]
    idle: typing.ClassVar[ControllerPhase]
    moving: typing.ClassVar[ControllerPhase]
    pre_operational: typing.ClassVar[ControllerPhase]
    profiles: typing.ClassVar[ControllerPhase]
    starting: typing.ClassVar[ControllerPhase]
    stopped: typing.ClassVar[ControllerPhase]
    stopping: typing.ClassVar[ControllerPhase]
    streaming: typing.ClassVar[ControllerPhase]
    @typing.overload
    def __eq__(self, other: ControllerPhase) -> bool:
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
    def __ne__(self, other: ControllerPhase) -> bool:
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
class MotionMode:
    """
    How the steps run on the drives (docs/design.md §9, §15).
    
    Members:
    
      profile_position : stop-and-go: one profile position move per step (0x6060 = 1)
    
      continuous : cyclic synchronous position (0x6060 = 8): a streamed set-point every SYNC
    """
    __members__: typing.ClassVar[dict[str, MotionMode]]
    continuous: typing.ClassVar[MotionMode]
    profile_position: typing.ClassVar[MotionMode]
    @typing.overload
    def __eq__(self, other: MotionMode) -> bool:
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
    def __ne__(self, other: MotionMode) -> bool:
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
class ControllerStatus:
    """
    What tick reports.
    
    Members:
    
      running
    
      completed : every step done, drives disarmed
    
      stopped : a fault or an operator stop: see Controller.fault
    """
    __members__: typing.ClassVar[dict[str, ControllerStatus]]
    completed: typing.ClassVar[ControllerStatus]
    running: typing.ClassVar[ControllerStatus]
    stopped: typing.ClassVar[ControllerStatus]
    @typing.overload
    def __eq__(self, other: ControllerStatus) -> bool:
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
    def __ne__(self, other: ControllerStatus) -> bool:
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
class Fault:
    """
    What went wrong, with the numbers a person needs; str() puts it into words.
    """
    def __bool__(self) -> bool:
        ...
    def __init__(self) -> None:
        """
        No fault.
        """
    def __repr__(self) -> str:
        ...
    def __str__(self) -> str:
        ...
    @property
    def axis(self) -> int:
        """
        -1 when no axis is at fault.
        """
    @property
    def code(self) -> int:
        """
        EMCY code, SDO abort code, statusword, ... (see the kind).
        """
    @property
    def description(self) -> str:
        """
        The fault in words.
        """
    @property
    def detail(self) -> str:
        ...
    @property
    def elapsed_ns(self) -> int:
        ...
    @property
    def expected(self) -> int:
        ...
    @property
    def extra(self) -> int:
        ...
    @property
    def index(self) -> int:
        """
        SDO object, when one is involved.
        """
    @property
    def kind(self) -> FaultClass:
        ...
    @property
    def node(self) -> int:
        """
        0 when no axis is at fault.
        """
    @property
    def phase(self) -> ControllerPhase:
        ...
    @property
    def reaction(self) -> Reaction:
        ...
    @property
    def step(self) -> int:
        """
        The step being run, -1 during the bring-up.
        """
    @property
    def sub(self) -> int:
        ...
    @property
    def time_ns(self) -> int:
        ...
    @property
    def value(self) -> int:
        ...
class ControllerStats:
    """
    Counters of a run.
    """
    @property
    def bus_events(self) -> int:
        ...
    @property
    def emcy_resets(self) -> int:
        ...
    @property
    def emcys_received(self) -> int:
        ...
    @property
    def frames_received(self) -> int:
        ...
    @property
    def frames_sent(self) -> int:
        ...
    @property
    def heartbeats_received(self) -> int:
        ...
    @property
    def heartbeats_sent(self) -> int:
        ...
    @property
    def ignored_frames(self) -> int:
        ...
    @property
    def max_following_error(self) -> int:
        """
        Counts, continuous: the largest |0x6064 - set-point of the SYNC before| seen.
        """
    @property
    def max_tx_queue(self) -> int:
        ...
    @property
    def nmt_sent(self) -> int:
        ...
    @property
    def rpdos_sent(self) -> int:
        ...
    @property
    def sdo_requests_sent(self) -> int:
        ...
    @property
    def sdo_responses_received(self) -> int:
        ...
    @property
    def sdo_writes_skipped(self) -> int:
        """
        Profile values the drive already had.
        """
    @property
    def suppressed_faults(self) -> int:
        """
        Faults after the first.
        """
    @property
    def syncs_sent(self) -> int:
        ...
    @property
    def tpdos_received(self) -> int:
        ...
    @property
    def tx_blocked(self) -> int:
        """
        ENOBUFS answers, retried.
        """
class ControllerConfig:
    """
    Timing and policy of a run; times in ns unless the name says ms.
    """
    def __copy__(self) -> ControllerConfig:
        ...
    def __deepcopy__(self, memo: dict) -> ControllerConfig:
        ...
    def __init__(self, **kwargs) -> None:
        """
        A configuration: the defaults, with any field given as a keyword.
        """
    def validation_error(self) -> str:
        """
        Empty when usable, else what is wrong.
        """
    @property
    def abort_connection_option(self) -> int:
        """
        0x6007: what a drive does when it loses our heartbeat (3: quick stop).
        """
    @abort_connection_option.setter
    def abort_connection_option(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def approach_speed_fraction(self) -> float:
        """
        Of the drive limits, for the approach move.
        """
    @approach_speed_fraction.setter
    def approach_speed_fraction(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def approach_start(self) -> bool:
        """
        Move to step 0 instead of requiring the drives to be there.
        """
    @approach_start.setter
    def approach_start(self, arg0: bool) -> None:
        ...
    @property
    def disarm_at_end(self) -> bool:
        """
        0x1016:1 = 0 and NMT pre-operational when done.
        """
    @disarm_at_end.setter
    def disarm_at_end(self, arg0: bool) -> None:
        ...
    @property
    def drive_consumer_ms(self) -> int:
        """
        0x1016:1 of every drive: our heartbeat within this.
        """
    @drive_consumer_ms.setter
    def drive_consumer_ms(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def drive_heartbeat_ms(self) -> int:
        """
        0x1017 of every drive.
        """
    @drive_heartbeat_ms.setter
    def drive_heartbeat_ms(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def drives(self) -> list[DriveSetup]:
        """
        DriveSetup per node (PDO layout, objects from an EDS); other nodes: default PDOs, probed.
        """
    @drives.setter
    def drives(self, arg0: collections.abc.Sequence[DriveSetup]) -> None:
        ...
    @property
    def following_error_window(self) -> int:
        """
        Counts, continuous: 0x6065, and the controller's own |actual - set-point| check.
        """
    @following_error_window.setter
    def following_error_window(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def hold_after_step(self) -> bool:
        """
        Wait for step_recorded(k) before step k + 1.
        """
    @hold_after_step.setter
    def hold_after_step(self, arg0: bool) -> None:
        ...
    @property
    def host_heartbeat_ms(self) -> int:
        """
        Our heartbeat period.
        """
    @host_heartbeat_ms.setter
    def host_heartbeat_ms(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def host_node_id(self) -> int:
        """
        Our node id: our heartbeat is 0x700 + this.
        """
    @host_node_id.setter
    def host_node_id(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def last_step(self) -> int:
        """
        Run steps 0..last_step (-1: all).
        """
    @last_step.setter
    def last_step(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def lookahead(self) -> int:
        """
        Continuous with hold_after_step: no step past the last recorded + this is streamed.
        """
    @lookahead.setter
    def lookahead(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def mode_timeout_ns(self) -> int:
        """
        0x6061 polled until it shows profile position, this long.
        """
    @mode_timeout_ns.setter
    def mode_timeout_ns(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def motion(self) -> MotionMode:
        """
        MotionMode: continuous asks every drive for CSP (0x6502 bit 7); one without it makes the
        whole run profile position (a note per such drive).
        """
    @motion.setter
    def motion(self, arg0: MotionMode) -> None:
        ...
    @property
    def online(self) -> bool:
        """
        Continuous: the waypoints come from push_waypoint(), not from the plan's rows.
        """
    @online.setter
    def online(self, arg0: bool) -> None:
        ...
    @property
    def pdo_timeout_ns(self) -> int:
        """
        TPDO1 silence while SYNCs go out.
        """
    @pdo_timeout_ns.setter
    def pdo_timeout_ns(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def quick_stop_deceleration_factor(self) -> float:
        """
        0x6085 = this x the drive's max acceleration.
        """
    @quick_stop_deceleration_factor.setter
    def quick_stop_deceleration_factor(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def quick_stop_option(self) -> int:
        """
        0x605A written at bring-up (2: quick stop ramp, then switch on disabled).
        """
    @quick_stop_option.setter
    def quick_stop_option(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def record_timeout_ns(self) -> int:
        """
        hold_after_step: step_recorded within this.
        """
    @record_timeout_ns.setter
    def record_timeout_ns(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def sdo_timeout_ns(self) -> int:
        """
        Per expedited transfer.
        """
    @sdo_timeout_ns.setter
    def sdo_timeout_ns(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def set_point_timeout_ns(self) -> int:
        """
        New set-point -> acknowledge.
        """
    @set_point_timeout_ns.setter
    def set_point_timeout_ns(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def settle_ns(self) -> int:
        """
        Wait after NMT enter pre-operational.
        """
    @settle_ns.setter
    def settle_ns(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def standstill_velocity(self) -> float:
        """
        Counts/s: after a fault an axis stands still only when it moves at most this.
        """
    @standstill_velocity.setter
    def standstill_velocity(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def start_window(self) -> int:
        """
        Counts: the drives must be this near step 0.
        """
    @start_window.setter
    def start_window(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def state_timeout_ns(self) -> int:
        """
        Per FSA transition; also the first TPDO1.
        """
    @state_timeout_ns.setter
    def state_timeout_ns(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def step_margin_fraction(self) -> float:
        """
        Step deadline: ... + this fraction of the duration.
        """
    @step_margin_fraction.setter
    def step_margin_fraction(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def step_margin_ns(self) -> int:
        """
        Step deadline: duration + tolerance + this (+ the fraction).
        """
    @step_margin_ns.setter
    def step_margin_ns(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def stop_timeout_ns(self) -> int:
        """
        Standstill after a fault confirmed within this.
        """
    @stop_timeout_ns.setter
    def stop_timeout_ns(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def stream_capacity(self) -> int:
        """
        Continuous: waypoints the set-point stream holds at once (its look-ahead window).
        """
    @stream_capacity.setter
    def stream_capacity(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def stream_grid(self) -> int:
        """
        Continuous: phase-plane grid points per segment.
        """
    @stream_grid.setter
    def stream_grid(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def stream_margin(self) -> float:
        """
        Continuous: share of every velocity and acceleration limit the stream uses, (0, 1].
        """
    @stream_margin.setter
    def stream_margin(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def sync_period_ns(self) -> int:
        """
        SYNC period, and so TPDO1 of every drive.
        """
    @sync_period_ns.setter
    def sync_period_ns(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def target_window(self) -> int:
        """
        Counts: |actual - target| for a step to be done.
        """
    @target_window.setter
    def target_window(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def tx_deadline_ns(self) -> int:
        """
        ENOBUFS retried this long.
        """
    @tx_deadline_ns.setter
    def tx_deadline_ns(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
class ControllerEvent:
    """
    What the controller told its observer.
    """
    class Kind:
        """
        Members:
        
          step_completed
        
          fault_raised
        
          phase_changed
        
          note
        """
        __members__: typing.ClassVar[dict[str, ControllerEvent.Kind]]
        fault_raised: typing.ClassVar[ControllerEvent.Kind]
        note: typing.ClassVar[ControllerEvent.Kind]
        phase_changed: typing.ClassVar[ControllerEvent.Kind]
        step_completed: typing.ClassVar[ControllerEvent.Kind]
        @typing.overload
        def __eq__(self, other: ControllerEvent.Kind) -> bool:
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
        def __ne__(self, other: ControllerEvent.Kind) -> bool:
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
    def __repr__(self) -> str:
        ...
    @property
    def kind(self) -> ControllerEvent.Kind:
        ...
    @property
    def node(self) -> int:
        """
        note: the node.
        """
    @property
    def phase(self) -> ControllerPhase:
        """
        phase_changed: the new phase.
        """
    @property
    def routine(self) -> bool:
        """
        note: what a healthy bring-up always says (a PDO written, a zero error register).
        """
    @property
    def step(self) -> int:
        """
        step_completed: the step; fault_raised: the step run.
        """
    @property
    def text(self) -> str:
        """
        note: what the bring-up found, in words (bring_up.hpp).
        """
    @property
    def time_ns(self) -> int:
        ...
class Controller:
    """
    The sans-IO plan executor of the serpentine-can executable: frames and time in (start, receive,
    bus_event, tick), frames out (tx_front / tx_pop / tx_blocked). It reads the plan text with the C++
    reader, as the executable does. Observer calls are queued: take them with events().
    """
    def __init__(self, plan_text: str, config: ControllerConfig = ..., expected: serpentine._core.Model = None, verify_arrangements: bool = True) -> None:
        """
        ValueError for a plan the C++ reader refuses (line, field, reason) or a configuration or plan the
        controller cannot run. `expected` (a Model) refuses a plan made for another arm.
        """
    def bus_event(self, event: BusEvent, now_ns: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        An event of the bus backend (error frame, connection closed).
        """
    def consumer_sub(self, axis: typing.SupportsInt | typing.SupportsIndex) -> int:
        """
        The 0x1016 sub-index our heartbeat entry went to (0: none).
        """
    def controlword(self, axis: typing.SupportsInt | typing.SupportsIndex) -> int:
        """
        The last controlword sent to an axis.
        """
    def end_waypoints(self) -> None:
        """
        Online: no more waypoints for now; the axes stop at the last one, within the limits.
        """
    def events(self) -> list[ControllerEvent]:
        """
        The observer calls since the last call, oldest first.
        """
    def finish(self, now_ns: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        Online: the session is over; at rest on the last waypoint, disarm and complete.
        """
    def halt_motion(self) -> None:
        """
        Online: brake along the path now, as hard as the limits allow.
        """
    def history_failed(self, now_ns: typing.SupportsInt | typing.SupportsIndex, why: str = '') -> None:
        """
        The caller could not record a step: halt.
        """
    def node(self, axis: typing.SupportsInt | typing.SupportsIndex) -> int:
        """
        The node id of an axis.
        """
    def position(self, axis: typing.SupportsInt | typing.SupportsIndex) -> int:
        """
        The last TPDO1 position actual of an axis, counts.
        """
    def push_waypoint(self, targets: typing.Annotated[numpy.typing.ArrayLike, numpy.float64]) -> str:
        """
        Online: one more waypoint (absolute counts per axis), step `waypoints`. Returns 'ok' or why
        not ('stream full: ...' push again later, 'waypoint equals the last one' no step, ...).
        """
    def receive(self, frame: CanFrame, now_ns: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        A frame from the bus.
        """
    def request_quick_stop(self, now_ns: typing.SupportsInt | typing.SupportsIndex, why: str = '') -> None:
        """
        Operator quick stop: 0x02 on every axis (the fault reaction), then stop.
        """
    def request_stop(self, now_ns: typing.SupportsInt | typing.SupportsIndex, why: str = '') -> None:
        """
        Operator stop: halt every axis and stop.
        """
    def resume_motion(self) -> None:
        """
        Online: go on along the path after halt_motion().
        """
    def set_point(self, axis: typing.SupportsInt | typing.SupportsIndex) -> int:
        """
        The last target (0x607A) sent to an axis, counts.
        """
    def set_point_velocity(self, axis: typing.SupportsInt | typing.SupportsIndex) -> float:
        """
        Continuous: the stream's velocity of an axis at its last set-point, counts/s.
        """
    def start(self, now_ns: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        Begins the bring-up.
        """
    def statusword(self, axis: typing.SupportsInt | typing.SupportsIndex) -> int:
        """
        The last TPDO1 statusword of an axis.
        """
    def step_recorded(self, step: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        With hold_after_step: step `step` is durable; the next one may start.
        """
    def target(self, step: typing.SupportsInt | typing.SupportsIndex, axis: typing.SupportsInt | typing.SupportsIndex) -> int:
        """
        The plan's target of an axis in a step, counts.
        """
    def tick(self, now_ns: typing.SupportsInt | typing.SupportsIndex) -> ControllerStatus:
        """
        Lets time pass: timeouts, SYNC, heartbeat, the state machine. Call once per cycle.
        """
    def tx_blocked(self, now_ns: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        The front frame was refused (ENOBUFS): it stays; past tx_deadline_ns it is a fault.
        """
    def tx_front(self) -> CanFrame:
        """
        The oldest frame to send (IndexError when none).
        """
    def tx_pop(self, now_ns: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        The front frame went out.
        """
    @property
    def approach_duration(self) -> float:
        """
        Duration of the approach move (approach_start), s.
        """
    @property
    def axes(self) -> int:
        ...
    @property
    def axes_standing_still(self) -> int:
        ...
    @property
    def braking(self) -> bool:
        """
        Continuous: a halt brakes through the stream.
        """
    @property
    def completed_step(self) -> int:
        """
        The last step completed, -1 for none.
        """
    @property
    def config(self) -> ControllerConfig:
        ...
    @property
    def continuous(self) -> bool:
        """
        After the bring-up: the steps stream in CSP (False: profile position, asked for or fallen back to).
        """
    @property
    def enabled_ns(self) -> int:
        """
        When every drive was operation enabled, or -1.
        """
    @property
    def fault(self) -> Fault:
        """
        The first fault (a copy).
        """
    @property
    def last_step(self) -> int:
        ...
    @property
    def phase(self) -> ControllerPhase:
        ...
    @property
    def plan_duration(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        Duration of every step, s.
        """
    @property
    def standstill_confirmed(self) -> bool:
        ...
    @property
    def start_ns(self) -> int:
        ...
    @property
    def stats(self) -> ControllerStats:
        """
        ControllerStats (a copy).
        """
    @property
    def status(self) -> ControllerStatus:
        ...
    @property
    def step(self) -> int:
        """
        The step being run (or last run), -1 during the bring-up.
        """
    @property
    def steps(self) -> int:
        """
        Steps in the plan.
        """
    @property
    def stream_time(self) -> float:
        """
        Continuous: the set-point stream's time, s.
        """
    @property
    def streaming(self) -> bool:
        """
        Online: step 0 done and waypoints are taken.
        """
    @property
    def tx_pending(self) -> bool:
        ...
    @property
    def tx_size(self) -> int:
        ...
    @property
    def waypoints(self) -> int:
        """
        Online: waypoints so far, the start included (the next push is this step).
        """
class ProbeVerdict:
    """
    What a probe made of a node.
    
    Members:
    
      absent : no answer to 0x1000 within the SDO timeout
    
      ready : a CiA 402 drive with profile position and every object needed
    
      unfit : answered, but serpentine cannot run it: see reasons()
    """
    __members__: typing.ClassVar[dict[str, ProbeVerdict]]
    absent: typing.ClassVar[ProbeVerdict]
    ready: typing.ClassVar[ProbeVerdict]
    unfit: typing.ClassVar[ProbeVerdict]
    @typing.overload
    def __eq__(self, other: ProbeVerdict) -> bool:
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
    def __ne__(self, other: ProbeVerdict) -> bool:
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
class NodeProbe:
    """
    Everything one node answered to a probe, in the order asked.
    """
    def describe(self, sdo_timeout_ns: typing.SupportsInt | typing.SupportsIndex = 100000000) -> str:
        """
        The node as a table (what serpentine-can probe prints).
        """
    def layout(self) -> tuple[int, int, bool]:
        """
        (rpdo, tpdo, fits): the PDO numbers the bring-up would take with the drive's EDS, and whether their maps hold its two objects.
        """
    def pdo(self, receive: bool, number: typing.SupportsInt | typing.SupportsIndex) -> dict:
        """
        RPDO (receive=True) or TPDO `number` as the node has it: {present, cob_id, enabled, transmission, mapping: [(index, sub, bits)]}.
        """
    def reads(self) -> list[tuple[int, int, str, int, int]]:
        """
        [(index, sub, result, value, abort_code)] in the order asked; result is 'value', 'absent', 'aborted', 'no answer' or 'error'.
        """
    def reasons(self) -> list[str]:
        """
        Why serpentine cannot run the drive, one line each (empty: it can).
        """
    def value(self, index: typing.SupportsInt | typing.SupportsIndex, sub: typing.SupportsInt | typing.SupportsIndex = 0) -> int | None:
        """
        The value index:sub answered, or None (absent, aborted, no answer, or not asked).
        """
    @property
    def node(self) -> int:
        ...
    @property
    def verdict(self) -> ProbeVerdict:
        ...
class Prober:
    """
    The sans-IO bus prober: every node asked at once, one SDO upload outstanding per node. start, then receive every frame, tick with the time, and send tx_front / tx_pop while tx_pending; done when tick returns True.
    """
    def __init__(self, nodes: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex] = [], sdo_timeout_ns: typing.SupportsInt | typing.SupportsIndex = 100000000) -> None:
        """
        Probe `nodes` (empty: 1..127); a node that does not answer 0x1000 within `sdo_timeout_ns` is absent.
        """
    def describe_scan(self) -> str:
        """
        One line: nodes, time, ready / unfit / absent.
        """
    def node(self, id: typing.SupportsInt | typing.SupportsIndex) -> NodeProbe:
        ...
    def receive(self, frame: CanFrame, now_ns: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        Offer a received frame (anything; only SDO answers of probed nodes are taken).
        """
    def start(self, now_ns: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def tick(self, now_ns: typing.SupportsInt | typing.SupportsIndex) -> bool:
        """
        Declare timeouts; True once every node is done.
        """
    def tx_front(self) -> CanFrame:
        """
        The next frame to send.
        """
    def tx_pending(self) -> bool:
        ...
    def tx_pop(self, now_ns: typing.SupportsInt | typing.SupportsIndex) -> None:
        """
        The front frame was sent at `now_ns` (its timeout counts from here).
        """
    @property
    def done(self) -> bool:
        ...
    @property
    def frames_sent(self) -> int:
        ...
    @property
    def nodes(self) -> list[NodeProbe]:
        """
        A NodeProbe per node asked, in the order asked.
        """
    @property
    def sdo_timeout_ns(self) -> int:
        ...
def bus_event_is_fatal(event: BusEvent) -> bool:
    """
    Whether the event stops the arm.
    """
def classify(id: typing.SupportsInt | typing.SupportsIndex) -> CobId:
    """
    What a received id is: function (id >> 7) and node (the low 7 bits).
    """
def controlword_towards_operation_enabled(state: DriveState, previous: typing.SupportsInt | typing.SupportsIndex) -> typing.Any:
    """
    The host's next controlword on the way to operation enabled (0x06 -> 0x07 -> 0x0F; from fault 0x00
    then 0x80), or None while the drive is in a state it leaves by itself.
    """
def decode_emcy(frame: CanFrame) -> typing.Any:
    """
    Emcy, or None unless an 8-byte EMCY of a valid node.
    """
def decode_heartbeat(frame: CanFrame) -> typing.Any:
    """
    Heartbeat, or None unless a heartbeat of a valid node with a known state.
    """
def decode_nmt(frame: CanFrame) -> typing.Any:
    """
    NmtMessage, or None unless a well-formed NMT command.
    """
def decode_rpdo1(frame: CanFrame) -> typing.Any:
    """
    DriveSetPoint, or None unless an RPDO1 with the 6 mapped bytes.
    """
def decode_sdo_request(frame: CanFrame) -> SdoRequest:
    """
    The SDO request in a frame's data (kind unsupported when it is none).
    """
def decode_sdo_response(frame: CanFrame) -> SdoResponse:
    """
    The SDO answer in a frame's data (kind invalid when it is none).
    """
def decode_statusword(statusword: typing.SupportsInt | typing.SupportsIndex) -> DriveState:
    """
    The CiA 402 state a statusword codes (DriveState.unknown for none).
    """
def decode_tpdo1(frame: CanFrame) -> typing.Any:
    """
    DriveFeedback, or None unless a TPDO1 with the 6 mapped bytes.
    """
def drive_state_name(state: DriveState) -> str:
    """
    'operation enabled', 'fault', ...
    """
def emcy_code_message(code: typing.SupportsInt | typing.SupportsIndex) -> str:
    """
    An EMCY error code in words: the exact code when well known, else its class.
    """
def emcy_frame(node: typing.SupportsInt | typing.SupportsIndex, error_code: typing.SupportsInt | typing.SupportsIndex, error_register: typing.SupportsInt | typing.SupportsIndex, manufacturer: typing.Any = b'') -> CanFrame:
    """
    EMCY: id 0x080 + node, [code LE, error register, 5 manufacturer bytes].
    """
def fault_class_name(kind: FaultClass) -> str:
    """
    'heartbeat missing', 'EMCY', ...
    """
def format_candump(frame: CanFrame, interface: str = 'can0') -> str:
    """
    candump's screen layout: 'can0  601   [8]  2F 60 60 00 01 00 00 00'.
    """
def format_candump_log(frame: CanFrame, time_ns: typing.SupportsInt | typing.SupportsIndex, interface: str = 'can0') -> str:
    """
    candump's log layout (candump -l, canplayer): '(1436509052.249713) can0 601#2F60600001000000'.
    The time is printed in microseconds (truncated from ns).
    """
def heartbeat_frame(node: typing.SupportsInt | typing.SupportsIndex, state: NmtState) -> CanFrame:
    """
    Heartbeat (boot-up with NmtState.boot_up): id 0x700 + node, [state].
    """
def nmt_command_name(command: NmtCommand) -> str:
    """
    'start remote node', ...
    """
def nmt_frame(command: NmtCommand, node: typing.SupportsInt | typing.SupportsIndex = 0) -> CanFrame:
    """
    NMT command to `node` (0 = every node): id 0x000, [command, node].
    """
def nmt_state_name(state: NmtState) -> str:
    """
    'operational', 'pre-operational', ...
    """
def parse_candump(line: str) -> ParsedFrame:
    """
    Parses one candump line, in the log layout '(t) can0 601#2F60...' or the screen layout
    'can0  601   [8]  2F 60 ...', each with or without a leading '(t)'. Never raises: see .ok,
    .error, .message and .column.
    """
def parse_eds(text: str, source: str = 'EDS') -> DriveObjects:
    """
    The objects of an EDS / DCF text (the C++ reader serpentine-can uses); ValueError naming the line.
    """
def parse_node_list(text: str) -> list[int]:
    """
    '1-19,25' -> [1, ..., 19, 25]; ValueError naming the item for anything else.
    """
def phase_name(phase: ControllerPhase) -> str:
    ...
def reaction_name(reaction: Reaction) -> str:
    ...
def reaction_of(kind: FaultClass) -> Reaction:
    """
    The reaction of a fault class once drives are started.
    """
def rpdo1_frame(node: typing.SupportsInt | typing.SupportsIndex, controlword: typing.SupportsInt | typing.SupportsIndex, target_position: typing.SupportsInt | typing.SupportsIndex) -> CanFrame:
    """
    RPDO1 of this project: id 0x200 + node, [controlword LE16, target position LE32].
    """
def sdo_abort_frame(cob_id: typing.SupportsInt | typing.SupportsIndex, index: typing.SupportsInt | typing.SupportsIndex, sub: typing.SupportsInt | typing.SupportsIndex, code: typing.SupportsInt | typing.SupportsIndex) -> CanFrame:
    """
    SDO abort on channel `cob_id` (0x600 + node from a client, 0x580 + node from a server).
    """
def sdo_abort_message(code: typing.SupportsInt | typing.SupportsIndex) -> str:
    """
    An SDO abort code in words (CiA 301).
    """
def sdo_download_request(node: typing.SupportsInt | typing.SupportsIndex, index: typing.SupportsInt | typing.SupportsIndex, sub: typing.SupportsInt | typing.SupportsIndex, value: typing.SupportsInt | typing.SupportsIndex, size: typing.SupportsInt | typing.SupportsIndex) -> CanFrame:
    """
    Expedited SDO download of `value` (size 1..4 bytes; negative values in two's complement) to
    index:sub of `node`: id 0x600 + node, command 0x2F/0x2B/0x27/0x23.
    """
def sdo_download_response(node: typing.SupportsInt | typing.SupportsIndex, index: typing.SupportsInt | typing.SupportsIndex, sub: typing.SupportsInt | typing.SupportsIndex) -> CanFrame:
    """
    A server's download confirmation: id 0x580 + node, 0x60.
    """
def sdo_upload_request(node: typing.SupportsInt | typing.SupportsIndex, index: typing.SupportsInt | typing.SupportsIndex, sub: typing.SupportsInt | typing.SupportsIndex) -> CanFrame:
    """
    SDO upload request: id 0x600 + node, command 0x40.
    """
def sdo_upload_response(node: typing.SupportsInt | typing.SupportsIndex, index: typing.SupportsInt | typing.SupportsIndex, sub: typing.SupportsInt | typing.SupportsIndex, value: typing.SupportsInt | typing.SupportsIndex, size: typing.SupportsInt | typing.SupportsIndex) -> CanFrame:
    """
    A server's expedited upload answer: id 0x580 + node, command 0x4F/0x4B/0x47/0x43.
    """
def sync_frame() -> CanFrame:
    """
    SYNC: id 0x080, no data.
    """
def tpdo1_frame(node: typing.SupportsInt | typing.SupportsIndex, statusword: typing.SupportsInt | typing.SupportsIndex, position_actual: typing.SupportsInt | typing.SupportsIndex) -> CanFrame:
    """
    TPDO1 of this project: id 0x180 + node, [statusword LE16, position actual LE32].
    """
OBJECT: dict = {'device_type': 4096, 'error_register': 4097, 'consumer_heartbeat_time': 4118, 'producer_heartbeat_time': 4119, 'controlword': 24640, 'statusword': 24641, 'modes_of_operation': 24672, 'modes_of_operation_display': 24673, 'position_actual': 24676, 'following_error_window': 24677, 'target_position': 24698, 'software_position_limit': 24701, 'max_profile_velocity': 24703, 'profile_velocity': 24705, 'profile_acceleration': 24707, 'profile_deceleration': 24708}
SDO_ABORT: dict = {'toggle_bit': 84082688, 'timeout': 84148224, 'command_specifier': 84148225, 'out_of_memory': 84148229, 'unsupported_access': 100728832, 'write_only': 100728833, 'read_only': 100728834, 'no_object': 100794368, 'cannot_map': 100925505, 'pdo_length': 100925506, 'parameter_incompatibility': 100925507, 'internal_incompatibility': 100925511, 'hardware_error': 101056512, 'length_mismatch': 101122064, 'length_too_high': 101122066, 'length_too_low': 101122067, 'no_sub_index': 101253137, 'value_range': 101253168, 'value_too_high': 101253169, 'value_too_low': 101253170, 'max_below_min': 101253174, 'resource_unavailable': 101318691, 'general': 134217728, 'cannot_store': 134217760, 'local_control': 134217761, 'device_state': 134217762, 'no_dictionary': 134217763, 'no_data': 134217764}
STATUSWORD: dict = {'ready_to_switch_on': 1, 'switched_on': 2, 'operation_enabled': 4, 'fault': 8, 'voltage_enabled': 16, 'quick_stop': 32, 'switch_on_disabled': 64, 'warning': 128, 'remote': 512, 'target_reached': 1024, 'internal_limit_active': 2048, 'set_point_acknowledge': 4096, 'following_error': 8192}
