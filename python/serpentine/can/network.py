"""Simulated CiA 402 drives behind a python-can bus.

:class:`SimulatedNetwork` puts the core's :class:`DriveNetwork` (one :class:`DriveSimulator` per
node, with every fault injection) on python-can's ``virtual`` interface: whatever a host sends
on a bus of the same channel reaches the drives, and the drives' frames come back on it. Two
ways to run it:

- cooperatively, in simulated time: :meth:`SimulatedNetwork.step` delivers the host's frames,
  lets the drives run and puts their answers on the bus; :meth:`SimulatedNetwork.clock` is a
  clock whose ``sleep_until`` does exactly that, so a plan runner on it is deterministic and
  runs as fast as the CPU allows (the serpentine-can executable's ``--dry-run`` cycle:
  receive, tick, send, drives advance, 1 ms later);
- in real time, in a background thread (:meth:`SimulatedNetwork.start`), for a host that runs
  on the monotonic clock.

Host frames that the drives refuse with an injected push-back (``DriveNetwork.push_back_next_sends``,
``DriveSimulator.push_back_next_frames``) stay queued and are retried in order at the next step:
on a virtual bus the sender cannot be told. :meth:`SimulatedNetwork.host_bus` gives a host bus
whose ``send`` can be made to fail with ENOBUFS (:meth:`HostBus.refuse_sends`) to test a host's
retry.
"""

from __future__ import annotations

import errno
import itertools
import threading
import time
from collections import deque
from collections.abc import Sequence

import can
import numpy as np
from can.interfaces.virtual import VirtualBus

from .._core import canopen as _co
from .frames import CanFrame, UnsupportedFrame, from_message, to_message

__all__ = [
    "CSP_DRIVE_MODES",
    "DriveConfig",
    "DriveNetwork",
    "DriveSimulator",
    "SimulatedNetwork",
    "SimulatedClock",
    "HostBus",
]

DriveConfig = _co.DriveConfig
DriveNetwork = _co.DriveNetwork
DriveSimulator = _co.DriveSimulator

#: 0x6502 of a drive with profile position (bit 0) and cyclic synchronous position (bit 7).
CSP_DRIVE_MODES = 0x81

_channels = itertools.count(1)


class HostBus(VirtualBus):
    """A python-can virtual bus for the host side of a :class:`SimulatedNetwork` (made by
    :meth:`SimulatedNetwork.host_bus`) whose ``send`` can be made to fail like a full SocketCAN TX
    queue: ``can.CanOperationError`` with error_code ENOBUFS."""

    def __init__(self, channel: str, **kwargs):
        kwargs.setdefault("preserve_timestamps", True)
        super().__init__(channel=channel, **kwargs)
        self._refuse = 0

    def refuse_sends(self, count: int) -> None:
        """The next ``count`` sends raise ``can.CanOperationError`` (ENOBUFS) and send nothing."""
        self._refuse = int(count)

    def send(self, msg, timeout=None):
        if self._refuse > 0:
            self._refuse -= 1
            raise can.CanOperationError("Transmit buffer full (simulated)", error_code=errno.ENOBUFS)
        return super().send(msg, timeout)


class SimulatedClock:
    """Simulated time for a plan runner: ``now_ns()`` is the time set last, ``sleep_until(t)``
    lets the simulated drives run (``on_advance(now_ns, t)``) and sets the time to ``t``."""

    def __init__(self, start_ns: int = 0, on_advance=None):
        self._now = int(start_ns)
        self._on_advance = on_advance
        self.simulated = True

    def now_ns(self) -> int:
        return self._now

    def sleep_until(self, deadline_ns: int) -> None:
        deadline_ns = int(deadline_ns)
        if self._on_advance is not None:
            self._on_advance(self._now, deadline_ns)
        self._now = max(self._now, deadline_ns)


class SimulatedNetwork:
    """Simulated drives (a :class:`DriveNetwork`) on a python-can ``virtual`` channel.

    Parameters
    ----------
    drives : DriveNetwork or sequence of DriveConfig
    channel : str, optional
        The virtual channel; default a fresh one (``serpentine-sim-N``), so that networks in one
        process do not hear each other.

    Attributes
    ----------
    drives : DriveNetwork
        The simulated drives: observe them, inject faults (``network.drive(5).stop_heartbeat()``).
    bus : can.BusABC
        The drives' side of the virtual channel.
    channel : str
    frames_from_host, frames_to_host : int
        Frames delivered to the drives and put on the bus by them.
    """

    def __init__(self, drives: DriveNetwork | Sequence[DriveConfig], *, channel: str | None = None):
        self.drives = drives if isinstance(drives, DriveNetwork) else DriveNetwork(list(drives))
        self.channel = channel or f"serpentine-sim-{next(_channels)}"
        self.bus = VirtualBus(channel=self.channel, preserve_timestamps=True)
        self._pending: deque[CanFrame] = deque()
        self._host_buses: list = []
        self.frames_from_host = 0
        self.frames_to_host = 0
        self.frames_refused = 0  # deliveries refused by injected push-back (retried)
        self.foreign_messages = 0  # error, remote, extended or FD messages on the channel (ignored)
        self.now_ns: int | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._lock = threading.RLock()

    # -- construction ---------------------------------------------------------------------------

    @classmethod
    def for_plan(cls, plan, *, at_step: int = 0, offset=0, channel: str | None = None, **config):
        """The drives of a plan (its node ids), standing at the targets of step ``at_step``
        (+ ``offset`` counts: a number or one per axis). ``config``: further DriveConfig fields for
        every drive (``heartbeat_producer_ms=...``, ``position_window=...``)."""
        targets = np.asarray(plan.target[at_step], dtype=np.int64) + np.asarray(offset, dtype=np.int64)
        if plan.motion == "continuous":  # drives that can run it: profile and cyclic synchronous position
            config.setdefault("supported_modes", CSP_DRIVE_MODES)
        return cls.for_nodes(plan.node_ids, positions=targets, channel=channel, **config)

    @classmethod
    def for_manipulator(cls, m, *, positions=None, channel: str | None = None, **config):
        """One drive per axis of the manipulator (its node ids), at ``positions`` counts (default 0)."""
        return cls.for_nodes(m.node_ids, positions=positions, channel=channel, **config)

    @classmethod
    def for_nodes(cls, node_ids, *, positions=None, channel: str | None = None, **config):
        """One drive per node id, at ``positions`` counts (default 0)."""
        nodes = [int(n) for n in node_ids]
        where = np.zeros(len(nodes), dtype=np.int64) if positions is None else np.asarray(positions, np.int64)
        if where.shape != (len(nodes),):
            raise ValueError(f"positions: expected shape ({len(nodes)},), got {where.shape}")
        modes = config.pop("supported_modes", None)  # a property, not a constructor argument
        configs = [
            DriveConfig(node_id=n, initial_position=int(p), **config)
            for n, p in zip(nodes, where, strict=True)
        ]
        if modes is not None:
            for c in configs:
                c.supported_modes = modes
        return cls(configs, channel=channel)

    # -- access -----------------------------------------------------------------------------------

    def host_bus(self, **kwargs):
        """A new python-can bus on this channel for the host (see :class:`HostBus`)."""
        bus = HostBus(self.channel, **kwargs)
        self._host_buses.append(bus)
        return bus

    def drive(self, node: int) -> DriveSimulator:
        """The simulated drive with this node id (KeyError when there is none)."""
        d = self.drives.find(node)
        if d is None:
            raise KeyError(f"no simulated drive with node id {node} (nodes: {self.drives.node_ids})")
        return d

    __getitem__ = drive

    @property
    def node_ids(self) -> list[int]:
        return self.drives.node_ids

    def positions(self) -> np.ndarray:
        """Position actual of every drive, counts, in configuration order."""
        return np.array([self.drives[i].position_actual for i in range(len(self.drives))], dtype=np.int64)

    def clock(self, start_ns: int = 0) -> SimulatedClock:
        """A simulated clock driving this network: ``sleep_until(t)`` is ``step(now, t)``."""
        return SimulatedClock(start_ns, on_advance=lambda now, until: self.step(now, until))

    # -- cooperative ------------------------------------------------------------------------------

    def step(self, now_ns: int, until_ns: int | None = None) -> int:
        """Delivers the host's frames at ``now_ns``, lets the drives run to ``now_ns``, and puts on
        the bus the frames they send by ``until_ns`` (default ``now_ns``). Returns how many frames
        went either way."""
        with self._lock:
            now_ns = int(now_ns)
            self.now_ns = now_ns
            moved = self._deliver(now_ns)
            self.drives.tick(now_ns)
            moved += self._emit(now_ns if until_ns is None else int(until_ns))
            return moved

    def _deliver(self, now_ns: int) -> int:
        while True:
            msg = self.bus.recv(timeout=0)
            if msg is None:
                break
            try:
                self._pending.append(from_message(msg))
            except UnsupportedFrame:
                self.foreign_messages += 1
        delivered = 0
        while self._pending:
            if self.drives.send(self._pending[0], now_ns) == _co.TxStatus.queue_full:
                self.frames_refused += 1
                break
            self._pending.popleft()
            delivered += 1
        self.frames_from_host += delivered
        return delivered

    def _emit(self, now_ns: int) -> int:
        frames = self.drives.collect(now_ns)
        stamp = now_ns * 1e-9
        for frame in frames:
            self.bus.send(to_message(frame, stamp))
        self.frames_to_host += len(frames)
        return len(frames)

    # -- real time --------------------------------------------------------------------------------

    def start(self, period: float = 0.001) -> SimulatedNetwork:
        """Runs the drives in a background thread on the monotonic clock: a host frame is delivered
        as soon as it arrives, the drives run every ``period`` s. Stop with :meth:`stop`."""
        if self._thread is not None:
            raise RuntimeError("the simulated network is already running")
        if not period > 0:
            raise ValueError(f"period: expected > 0 s, got {period}")
        self._stop.clear()
        self._thread = threading.Thread(
            target=self._run, args=(float(period),), name=self.channel, daemon=True
        )
        self._thread.start()
        return self

    def _run(self, period: float) -> None:
        period_ns = round(period * 1e9)
        deadline = time.monotonic_ns()
        while not self._stop.is_set():
            with self._lock:
                now = time.monotonic_ns()
                self.now_ns = now
                self._deliver(now)
                self.drives.tick(now)
                self._emit(now)
            deadline += period_ns
            now = time.monotonic_ns()
            if deadline < now:
                deadline = now
            # Wake early for a host frame: it is then delivered with little latency.
            msg = self.bus.recv(timeout=(deadline - now) * 1e-9)
            if msg is not None:
                try:
                    self._pending.append(from_message(msg))
                except UnsupportedFrame:
                    self.foreign_messages += 1

    def stop(self) -> None:
        """Stops the background thread (if running)."""
        if self._thread is None:
            return
        self._stop.set()
        self._thread.join()
        self._thread = None

    @property
    def running(self) -> bool:
        return self._thread is not None

    def close(self) -> None:
        """Stops the thread and shuts the buses (the drives' and every host bus made here) down."""
        self.stop()
        for bus in self._host_buses:
            bus.shutdown()
        self._host_buses.clear()
        self.bus.shutdown()

    def __enter__(self) -> SimulatedNetwork:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "running" if self.running else "cooperative"
        return f"SimulatedNetwork({len(self.drives)} drives on virtual:{self.channel}, {state})"
