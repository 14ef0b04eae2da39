"""Per-node timelines decoded from a log's frames: TPDO1, RPDO1, SDO, EMCY, heartbeat, NMT, SYNC."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..._core import canopen as _co
from ..frames import CanFrame
from .read import read_log
from .records import Log, LogEvent, LogRecord


class StatusSample(NamedTuple):
    """A TPDO1: statusword, the CiA 402 state it codes, position actual (counts)."""

    time: float
    statusword: int
    state: str
    position: int


class TargetSample(NamedTuple):
    """An RPDO1: controlword and target position (counts)."""

    time: float
    controlword: int
    target: int


class SdoEvent(NamedTuple):
    """An SDO request (``direction="request"``, host -> drive) or answer (``"response"``).

    ``kind``: ``download`` (a write; ``value`` and ``size`` set), ``upload`` (a read request),
    ``download done``, ``upload data`` (``value``), ``abort`` (``abort_code``, ``text``), or
    ``unsupported`` / ``invalid``."""

    time: float
    direction: str
    kind: str
    index: int
    sub: int
    value: int | None
    size: int
    abort_code: int | None
    text: str


class EmcyEvent(NamedTuple):
    """An EMCY: error code (0 = error reset), error register, the code in words."""

    time: float
    code: int
    register: int
    message: str


class HeartbeatSample(NamedTuple):
    """A heartbeat or boot-up: the NMT state in words (``operational``, ``boot-up``, ...)."""

    time: float
    state: str


class NmtEvent(NamedTuple):
    """An NMT command (node 0 = every node)."""

    time: float
    command: str
    node: int


@dataclass
class AxisTimeline:
    """Everything a log says about one node, in time order (s from the log's first timed frame)."""

    node: int
    status: list[StatusSample] = field(default_factory=list)
    targets: list[TargetSample] = field(default_factory=list)
    sdo: list[SdoEvent] = field(default_factory=list)
    emcy: list[EmcyEvent] = field(default_factory=list)
    heartbeat: list[HeartbeatSample] = field(default_factory=list)
    nmt: list[NmtEvent] = field(default_factory=list)

    @property
    def sdo_writes(self) -> list[SdoEvent]:
        """The host's SDO downloads to this node."""
        return [e for e in self.sdo if e.direction == "request" and e.kind == "download"]

    @property
    def sdo_aborts(self) -> list[SdoEvent]:
        return [e for e in self.sdo if e.kind == "abort"]

    @property
    def faults(self) -> list[EmcyEvent]:
        """EMCYs other than error reset."""
        return [e for e in self.emcy if e.code != 0]

    def positions(self) -> tuple[np.ndarray, np.ndarray]:
        """(times s, position actual counts) from TPDO1."""
        return (
            np.array([s.time for s in self.status], dtype=float),
            np.array([s.position for s in self.status], dtype=np.int64),
        )

    def target_positions(self) -> tuple[np.ndarray, np.ndarray]:
        """(times s, target counts) from RPDO1."""
        return (
            np.array([s.time for s in self.targets], dtype=float),
            np.array([s.target for s in self.targets], dtype=np.int64),
        )

    def state_changes(self) -> list[tuple[float, str]]:
        """(time, state) whenever the TPDO1 state differs from the one before."""
        out: list[tuple[float, str]] = []
        for s in self.status:
            if not out or out[-1][1] != s.state:
                out.append((s.time, s.state))
        return out

    def summary(self) -> str:
        last = self.status[-1] if self.status else None
        parts = [f"node {self.node:>3}"]
        if last:
            parts.append(f"{len(self.status)} TPDO1, last {last.state} at {last.position} counts")
        if self.targets:
            parts.append(f"{len(self.targets)} RPDO1, last target {self.targets[-1].target}")
        if self.sdo:
            parts.append(f"{len(self.sdo_writes)} SDO writes, {len(self.sdo_aborts)} aborts")
        if self.emcy:
            parts.append(f"{len(self.faults)} EMCY faults")
        if self.heartbeat:
            parts.append(f"{len(self.heartbeat)} heartbeats, last {self.heartbeat[-1].state}")
        return ", ".join(parts)


@dataclass
class Timelines:
    """Per-node timelines of a log (see :class:`AxisTimeline`), the SYNC times, the NMT commands
    and the frames that fit nothing known.

    ``t0_ns`` is the time (as the log gives it) that the timelines count from."""

    axes: dict[int, AxisTimeline]
    sync: np.ndarray
    nmt: list[NmtEvent]
    other: list[LogRecord]
    events: list[LogEvent]
    t0_ns: int

    def __getitem__(self, node: int) -> AxisTimeline:
        try:
            return self.axes[node]
        except KeyError:
            known = ", ".join(map(str, sorted(self.axes))) or "none"
            raise KeyError(f"node {node} does not appear in the log (nodes: {known})") from None

    def __contains__(self, node: int) -> bool:
        return node in self.axes

    @property
    def nodes(self) -> list[int]:
        return sorted(self.axes)

    def summary(self) -> str:
        lines = [
            f"{len(self.axes)} nodes, {len(self.sync)} SYNC, {len(self.nmt)} NMT, {len(self.other)} other"
        ]
        lines += [self.axes[n].summary() for n in self.nodes]
        return "\n".join(lines)


def decode_timelines(log: Log | Iterable[LogRecord]) -> Timelines:
    """Per-node timelines of a log's frames (see :class:`Timelines`)."""
    records = list(log.records if isinstance(log, Log) else log)
    events = list(log.events) if isinstance(log, Log) else []
    t0 = next((r.time_ns for r in records if r.time_ns is not None), 0)
    axes: dict[int, AxisTimeline] = {}
    sync: list[float] = []
    nmt: list[NmtEvent] = []
    other: list[LogRecord] = []
    last = t0

    def axis(node: int) -> AxisTimeline:
        if node not in axes:
            axes[node] = AxisTimeline(node)
        return axes[node]

    F = _co.CobFunction
    for r in records:
        if r.time_ns is not None:
            last = r.time_ns
        t = (last - t0) * 1e-9
        f = r.frame
        cob = _co.classify(f.id)
        fn = cob.function
        if fn == F.sync:
            sync.append(t)
        elif fn == F.nmt:
            msg = _co.decode_nmt(f)
            if msg is None:
                other.append(r)
                continue
            event = NmtEvent(t, _co.nmt_command_name(msg.command), msg.node)
            nmt.append(event)
            if msg.node:
                axis(msg.node).nmt.append(event)
            else:
                for a in axes.values():
                    a.nmt.append(event)
        elif fn == F.tpdo1 and (fb := _co.decode_tpdo1(f)) is not None:
            state = _co.drive_state_name(fb.state)
            axis(fb.node).status.append(StatusSample(t, fb.statusword, state, fb.position_actual))
        elif fn == F.rpdo1 and (sp := _co.decode_rpdo1(f)) is not None:
            axis(sp.node).targets.append(TargetSample(t, sp.controlword, sp.target_position))
        elif fn == F.sdo_rx:
            axis(cob.node).sdo.append(_sdo_request(t, f))
        elif fn == F.sdo_tx:
            axis(cob.node).sdo.append(_sdo_response(t, f))
        elif fn == F.emcy and (e := _co.decode_emcy(f)) is not None:
            axis(e.node).emcy.append(EmcyEvent(t, e.error_code, e.error_register, e.message))
        elif fn == F.heartbeat and (h := _co.decode_heartbeat(f)) is not None:
            axis(h.node).heartbeat.append(HeartbeatSample(t, _co.nmt_state_name(h.state)))
        else:
            other.append(r)
    return Timelines(dict(sorted(axes.items())), np.array(sync, dtype=float), nmt, other, events, t0)


def read_timelines(path, format: str = "auto") -> Timelines:
    """:func:`decode_timelines` of :func:`read_log`."""
    return decode_timelines(read_log(path, format))


def _sdo_request(t: float, f: CanFrame) -> SdoEvent:
    r = _co.decode_sdo_request(f)
    K = _co.SdoRequestKind
    if r.kind == K.download:
        return SdoEvent(
            t,
            "request",
            "download",
            r.index,
            r.sub,
            r.value,
            r.size,
            None,
            f"write 0x{r.index:04X}:{r.sub:02X} = {r.value}",
        )
    if r.kind == K.upload:
        return SdoEvent(
            t, "request", "upload", r.index, r.sub, None, 0, None, f"read 0x{r.index:04X}:{r.sub:02X}"
        )
    if r.kind == K.abort:
        words = _co.sdo_abort_message(r.abort_code)
        return SdoEvent(t, "request", "abort", r.index, r.sub, None, 0, r.abort_code, words)
    return SdoEvent(
        t, "request", "unsupported", r.index, r.sub, None, 0, None, "segmented, block or malformed"
    )


def _sdo_response(t: float, f: CanFrame) -> SdoEvent:
    r = _co.decode_sdo_response(f)
    K = _co.SdoResponseKind
    if r.kind == K.download_done:
        return SdoEvent(t, "response", "download done", r.index, r.sub, None, 0, None, "written")
    if r.kind == K.upload_expedited:
        return SdoEvent(t, "response", "upload data", r.index, r.sub, r.value, r.size, None, f"= {r.value}")
    if r.kind == K.abort:
        words = _co.sdo_abort_message(r.abort_code)
        return SdoEvent(t, "response", "abort", r.index, r.sub, None, 0, r.abort_code, words)
    if r.kind == K.upload_segmented:
        return SdoEvent(t, "response", "upload segmented", r.index, r.sub, None, 0, None, "segmented upload")
    return SdoEvent(t, "response", "invalid", r.index, r.sub, None, 0, None, "malformed SDO answer")
