"""What each drive of the bus has, for the bring-up (docs/design.md §9).

A drive's EDS or DCF (CiA 306) says which objects it has; the controller then writes only those,
skips the optional ones it lacks (and says so in :attr:`RunResult.notes`) and refuses, naming the
node, the object and the file, a drive without one it needs (0x6040, 0x6041, 0x6060, 0x6064,
0x607A, ...). The file is read with the `canopen` package's ``import_od`` (the well-kept EDS
parser of the Python CANopen world); the C++ executable reads the same files with its own small
INI reader (:func:`serpentine._core.canopen.parse_eds`), and the tests check that both find the
same objects. Without an EDS the bring-up probes the drive by SDO upload.

On the command line an EDS goes with its node: ``--eds 5=drives/epos4.eds`` (repeatable).

What is on a bus, and whether each drive is ready for serpentine, :func:`probe_drives` finds
out with the C++ prober (``serpentine-can probe``'s): every node asked at once by SDO upload, so
a scan of 1..127 takes about one SDO timeout::

    prober = scan.probe_drives(scan.open_bus("pcan:PCAN_USBBUS1", bitrate=500000), nodes=range(1, 20))
    for node in prober.nodes:
        print(node.describe(prober.sdo_timeout_ns))
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable, Mapping

from .._core import canopen as _co

__all__ = [
    "DriveObjects",
    "DriveSetup",
    "PdoLayout",
    "NodeProbe",
    "Prober",
    "ProbeVerdict",
    "drive_objects",
    "drive_setups",
    "parse_eds_option",
    "parse_node_list",
    "probe_drives",
]

DriveObjects = _co.DriveObjects
DriveSetup = _co.DriveSetup
PdoLayout = _co.PdoLayout
NodeProbe = _co.NodeProbe
Prober = _co.Prober
ProbeVerdict = _co.ProbeVerdict


def drive_objects(path) -> DriveObjects:
    """The objects of the EDS / DCF at ``path`` (index, sub-index, access), read with
    ``canopen.import_od``. ValueError naming the file when it cannot be read."""
    try:
        import canopen
    except ImportError as exc:  # pragma: no cover - a dependency of serpentine
        raise ValueError("reading an EDS needs the 'canopen' package (pip install canopen)") from exc
    path = os.fspath(path)
    try:
        od = canopen.import_od(path)
    except Exception as exc:  # import_od raises what configparser and its own checks raise
        raise ValueError(f"{path}: not a readable EDS / DCF: {exc}") from exc
    entries = []
    for index in od:
        obj = od[index]
        if isinstance(obj, canopen.objectdictionary.ODVariable):
            entries.append((index, 0, obj.access_type))
        else:
            entries.extend((index, var.subindex, var.access_type) for var in obj.values())
    return DriveObjects.from_entries(entries, path)


def drive_setups(eds: Mapping[int, object] | None = None, *, pdo: PdoLayout | None = None) -> list:
    """A :class:`DriveSetup` per node of ``eds`` ({node: path}) with its objects, and the PDO
    layout ``pdo`` (default: RPDO1 / TPDO1, TPDO on every SYNC)."""
    layout = PdoLayout() if pdo is None else pdo
    return [DriveSetup(int(node), layout, drive_objects(path)) for node, path in sorted((eds or {}).items())]


def parse_eds_option(text: str) -> tuple[int, str]:
    """``"NODE=FILE"`` -> (node, file); ValueError saying what was expected."""
    node, sep, path = text.partition("=")
    if not sep or not path:
        raise ValueError(f"expected NODE=FILE (e.g. 5=drive.eds), got {text!r}")
    try:
        number = int(node, 0)
    except ValueError:
        raise ValueError(f"NODE: expected a node id 1..127, got {node!r}") from None
    if not 1 <= number <= 127:
        raise ValueError(f"NODE: expected a node id 1..127, got {number}")
    if not os.path.isfile(path):
        raise ValueError(f"{path}: no such file")
    return number, path


def probe_drives(bus, nodes: Iterable[int] | None = None, *, sdo_timeout_ms: float = 100.0) -> Prober:
    """Probe ``nodes`` (default 1..127) on the python-can ``bus`` and return the finished
    :class:`Prober` (``.nodes``: a :class:`NodeProbe` each, ``.describe_scan()``). Runs on the
    monotonic clock; a frame the bus cannot take now (ENOBUFS) is sent again a millisecond later.
    Nothing is written to any drive."""
    import can

    from .frames import UnsupportedFrame, from_message, to_message

    prober = Prober(list(nodes or []), int(sdo_timeout_ms * 1e6))
    now = time.monotonic_ns()
    prober.start(now)
    while not prober.tick(now):
        while prober.tx_pending():
            try:
                bus.send(to_message(prober.tx_front()))
            except can.CanOperationError:
                break  # a full TX queue: the rest next time round
            prober.tx_pop(time.monotonic_ns())
        message = bus.recv(timeout=0.001)
        while message is not None:
            try:
                prober.receive(from_message(message), time.monotonic_ns())
            except UnsupportedFrame:
                pass  # error, remote or 29-bit frames are nobody's SDO answer
            message = bus.recv(timeout=0)
        now = time.monotonic_ns()
    return prober


def parse_node_list(text: str) -> list[int]:
    """``"1-19,25"`` -> [1, ..., 19, 25] (the C++ reader of ``serpentine-can probe --nodes``);
    ValueError naming the item for anything else."""
    return _co.parse_node_list(text)
