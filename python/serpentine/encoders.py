"""The joint encoders: AS5048A 14-bit magnetic encoders in one SPI daisy chain (docs/design.md §12).

Layers, each usable alone:

- :class:`EncoderChain`: the chain as mounted on a :class:`~serpentine.Manipulator` (its
  ``encoder_order`` and ``encoder_zero``): builds the command windows and decodes a MISO window
  into (N, 2) joint angles through the C++ codec, raising :class:`EncoderFault` with the reason
  and the device.
- Transports, one chip-select window per :meth:`~SimulatedTransport.exchange` (bytes out, bytes
  in): :class:`SimulatedTransport` (the simulated chips of the C++ core, set from true joint
  angles) and :class:`FT232HTransport` (an FTDI FT232H through pyftdi, an optional dependency).
- :class:`Sampler`: samples every ``encoder_period`` on absolute monotonic deadlines, with the
  pipeline, periodic diagnostics, error-flag clearing, stale-data detection and the log of every
  rejection.
- The encoder log (:class:`EncoderLogWriter`, :func:`read_encoder_log`) and its analysis
  (:func:`angle_errors`, :func:`estimate_angle_offsets`, :func:`joint_position_errors`).

Chain conventions: device 0 is the chip wired to the master's MOSI; in every window the first
word sent goes to the last device and the first word received comes from the last device. A
response answers the command of the *previous* window, so one sample takes two windows:

==========  ==========================  ======================================================
window      MOSI (to every device)      MISO (what comes back)
==========  ==========================  ======================================================
1           read angle 0xFFFF           the answer to the NOP that ended the previous sample:
                                        data 0 on every device (checked: anything else means
                                        the transport returned an old window)
2           NOP 0x0000                  the angles latched when window 1 ended (decoded)
==========  ==========================  ======================================================

Every ``diagnostics_every`` samples window 1 reads the diagnostics register (0x7FFD), window 2
reads the angle while the diagnostics come back, and a third window (NOP) returns the angles.
When a device raises its error flag the sampler reads the error register (0x4001, which clears
it) and reads the sample again. Every exchange ends with a NOP, so the first window of the next
one has a known answer.

Encoder log format
------------------
JSON lines (UTF-8, one JSON object per line), written by :class:`EncoderLogWriter`. The first
line is the header::

    {"format": "serpentine-encoder-log", "version": 1, "joints": 6, "devices": 12,
     "order": ["1.yaw", "1.pitch", ...],         # joint and axis of every device, device 0 first
     "zero_offset_counts": [0, ...], "directions": [1, ...], "period_s": 0.05,
     "max_jump_rad": 0.18, "transport": "simulated", "manipulator": {...}}

``manipulator`` is :meth:`Manipulator.to_dict` (file units), so the analysis can rebuild the
arm. Then one line per sample::

    {"i": 0, "t_ns": 81237123456, "t": 0.0, "status": "ok", "device": null, "message": "",
     "angles": [[yaw, pitch], ...],              # rad, one pair per joint (joint 1 first); null if rejected
     "raw": [c0, c1, ...],                       # data bits of every device (counts), or null
     "reference": [[yaw, pitch], ...],           # optional: the angles the arm was commanded to
     "diagnostics": [{"device": 0, "agc": 128, "ocf": true, "cof": false,
                      "comp_low": false, "comp_high": false}, ...],   # on diagnostic samples only
     "notes": ["..."]}                           # optional: recovered faults (e.g. a cleared flag)

``t_ns`` is the monotonic clock (``time.monotonic_ns``) at the start of the sample and ``t`` the
seconds since the first sample. ``status`` is ``"ok"`` or the reason of the rejection: one of
:data:`REASONS`; ``device`` is the first device at fault (chain order) or null.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from . import _core
from ._arrays import as_array
from .errors import InputError, SerpentineError
from .manipulator import AXES, Manipulator

__all__ = [
    "COUNT",
    "SPI_MAX_HZ",
    "REASONS",
    "EncoderFault",
    "EncoderChain",
    "Transport",
    "SimulatedTransport",
    "FT232HTransport",
    "Sample",
    "EncoderEvent",
    "Sampler",
    "EncoderLogWriter",
    "EncoderLog",
    "read_encoder_log",
    "angle_errors",
    "estimate_angle_offsets",
    "joint_position_errors",
]

_enc = _core.encoders
logger = logging.getLogger("serpentine.encoders")
logger.addHandler(logging.NullHandler())  # the application decides where rejections go

#: One encoder count, rad (2 pi / 16384).
COUNT: float = _enc.RADIANS_PER_COUNT
#: The AS5048A's fastest SPI clock, Hz.
SPI_MAX_HZ: float = float(_enc.SPI_MAX_CLOCK_HZ)

#: Every reason a sample can be rejected for: the codec's (``wrong_length``, ``miso_stuck_low``,
#: ``miso_stuck_high``, ``bad_parity``, ``error_flag``, ``implausible_jump``) and the sampler's.
REASONS: dict[str, str] = {
    "wrong_length": "the window did not carry exactly 2 bytes per device",
    "miso_stuck_low": "every byte 0x00: MISO held low, or no chain powered",
    "miso_stuck_high": "every byte 0xFF: MISO floating high, or disconnected",
    "bad_parity": "a response word with odd parity: corrupted on the wire",
    "error_flag": "a chip latched an error from an earlier host transmission",
    "implausible_jump": "an angle moved further in one sample than the joint can",
    "stale_device": "a device kept the same reading while the others changed",
    "stale_transport": "the transport returned an old window instead of the chain's answer",
    "magnetic_field": "a chip reports its magnetic field out of range (or no start-up, CORDIC overflow)",
    "transport_error": "the transport raised an error",
}

# Faults worth a second read within the same sample.
_TRANSIENT = frozenset({"bad_parity", "error_flag", "stale_transport", "transport_error"})

_LOG_FORMAT = "serpentine-encoder-log"
_LOG_VERSION = 1


class EncoderFault(SerpentineError):
    """A window (or a sample) was rejected.

    Attributes
    ----------
    reason : str
        One of :data:`REASONS`.
    device : int or None
        First device at fault, chain order (device 0 at MOSI); None for a whole-window fault.
    status : serpentine._core.encoders.ChainStatus or None
        The codec's status, with the raw word, joint, axis and angles of a jump.
    """

    def __init__(self, reason: str, device: int | None, message: str, status=None):
        self.reason, self.device, self.status = reason, device, status
        super().__init__(message)


def _default_max_jump(m: Manipulator) -> float:
    """Four times what one cable drive at full speed can turn a joint by in one period.

    A cable at radius r and angle phi shortens by about r cos(phi') per radian of joint rotation,
    and of three cables 120 deg apart one always has |cos| >= cos 30 deg; the factor four covers
    the coupling of the sections (a distal joint moves with the proximal cables too) and margin.
    """
    rate = m.cable_max_velocity / (m.cable_radius * math.cos(math.pi / 6))
    return 4.0 * rate * m.encoder_period


class EncoderChain:
    """The encoder daisy chain of an arm: 2N devices in the order of ``m.encoder_order``.

    Parameters
    ----------
    m : Manipulator
        Gives the device order (``encoder_order``: 1-based joint and axis of every device, device
        0 first) and the zero offsets (``encoder_zero``: raw counts at zero angle).
    max_jump : float, optional
        Largest plausible change of an angle between two samples, rad; ``math.inf`` disables the
        check. Default: four times what one cable drive at full speed turns a joint by in one
        ``encoder_period`` (0.185 rad for the prototype).
    directions : sequence of int, optional
        +1 or -1 per device: the sense of the counts relative to the joint angle (default +1).
    """

    def __init__(
        self, m: Manipulator, *, max_jump: float | None = None, directions: Sequence[int] | None = None
    ):
        if not isinstance(m, Manipulator):
            raise InputError(f"m: expected a Manipulator, got {type(m).__name__}")
        devices = 2 * m.sections
        if directions is None:
            directions = [1] * devices
        directions = [int(d) for d in directions]
        if len(directions) != devices or any(d not in (1, -1) for d in directions):
            raise InputError(f"directions: expected {devices} values of +1 or -1, got {directions}")
        if max_jump is None:
            max_jump = _default_max_jump(m)
        if not (isinstance(max_jump, (int, float)) and max_jump > 0):
            raise InputError(f"max_jump: expected a number > 0 rad (or math.inf), got {max_jump!r}")
        self._m = m
        self._joint = np.array([j - 1 for j, _ in m.encoder_order], dtype=np.intp)
        self._axis = np.array([AXES.index(a) for _, a in m.encoder_order], dtype=np.intp)
        self._direction = np.array(directions, dtype=np.int64)
        self._zero = np.asarray(m.encoder_zero, dtype=np.int64)
        self._decoder = _enc.ChainDecoder(
            joints=m.sections,
            joint=self._joint.tolist(),
            axis=self._axis.tolist(),
            direction=directions,
            zero_offset=self._zero.tolist(),
            max_jump=float(max_jump),
        )
        self._windows = {}

    # -- description ----------------------------------------------------------------------------

    @property
    def manipulator(self) -> Manipulator:
        return self._m

    @property
    def joints(self) -> int:
        """N: rows of the angles."""
        return self._m.sections

    @property
    def devices(self) -> int:
        """Chips in the chain, 2N."""
        return self._decoder.devices

    @property
    def window_bytes(self) -> int:
        """Bytes of one chip-select window: 2 per device (2N x 16 bits)."""
        return self._decoder.window_bytes

    @property
    def max_jump(self) -> float:
        """Largest plausible change of an angle per sample, rad."""
        return self._decoder.max_jump

    @property
    def order(self) -> tuple[tuple[int, str], ...]:
        """(1-based joint, "yaw"/"pitch") of every device, device 0 first."""
        return self._m.encoder_order

    @property
    def zero_offsets(self) -> np.ndarray:
        """Raw counts of every device at zero angle."""
        return self._zero.copy()

    @property
    def directions(self) -> np.ndarray:
        return self._direction.copy()

    @property
    def decoder(self):
        """The C++ decoder (``serpentine._core.encoders.ChainDecoder``)."""
        return self._decoder

    def device_name(self, device: int) -> str:
        """``"J.axis"`` of ``device``, e.g. ``"3.pitch"``."""
        joint, axis = self.order[device]
        return f"{joint}.{axis}"

    # -- windows --------------------------------------------------------------------------------

    def command(self, word: int) -> bytes:
        """MOSI bytes of one window sending ``word`` (e.g. 0xFFFF read angle) to every device."""
        window = self._windows.get(word)
        if window is None:
            window = self._windows[word] = _enc.chain_command(word, self.devices)
        return window

    def words(self, miso: bytes) -> list[int]:
        """The response word of every device, device 0 first; raises EncoderFault on a wrong length."""
        if len(miso) != self.window_bytes:
            raise EncoderFault(
                "wrong_length", None, f"wrong length: expected {self.window_bytes} bytes, got {len(miso)}"
            )
        return _enc.chain_words(miso, self.devices)

    def check(self, miso: bytes, previous=None):
        """Decode one window without raising: -> (ChainStatus, angles (N, 2) or None).

        ``previous`` (N, 2) are the last accepted angles (NaN = unknown); with it a change beyond
        :attr:`max_jump` is rejected as ``implausible_jump``.
        """
        if previous is not None:
            previous = np.ascontiguousarray(previous, dtype=np.float64)
        return self._decoder.decode(bytes(miso), previous)

    def decode(self, miso: bytes, previous=None) -> np.ndarray:
        """Angles (N, 2) rad in (-pi, pi] from the window answering the read-angle commands.

        Raises
        ------
        EncoderFault
            With the reason (wrong_length, miso_stuck_low, miso_stuck_high, bad_parity,
            error_flag, implausible_jump), the device and the codec's message.
        """
        status, angles = self.check(miso, previous)
        if angles is None:
            raise EncoderFault(status.reason, status.device, status.message, status)
        return angles

    def counts(self, angles) -> np.ndarray:
        """Counts (float, wrapped to [0, 16384)) every device reads at the true ``angles`` (N, 2).

        The inverse of :meth:`decode` before rounding: zero offset + direction * angle / COUNT.
        """
        a = as_array("angles", angles, (self.joints, 2), batched=False)
        per_device = a[self._joint, self._axis]
        counts = self._zero + self._direction * per_device / COUNT
        full = float(_enc.COUNTS_PER_REVOLUTION)
        wrapped = np.mod(counts, full)
        return np.where(wrapped < full, wrapped, 0.0)  # the mod of a tiny negative rounds up to full

    def __repr__(self) -> str:
        names = " ".join(self.device_name(d) for d in range(self.devices))
        return f"EncoderChain({self.devices} devices: {names})"


# ---------------------------------------------------------------------------------------------
# Transports


class Transport(Protocol):
    """One chip-select window per call: clock ``mosi`` out, return what came in on MISO."""

    def exchange(self, mosi: bytes) -> bytes: ...

    def close(self) -> None: ...


class SimulatedTransport:
    """The simulated AS5048A chain of the C++ core behind the transport interface.

    The chips are set from true joint angles (:meth:`set_joint_angles`) through the chain's
    order, zero offsets and directions, so that decoding their answers recovers the angles to a
    count (the chips round to the nearest count).

    Parameters
    ----------
    chain : EncoderChain
    noise_counts : float
        Standard deviation of the Gaussian noise on every angle sample, counts.
    seed : int
        Seed of the noise (deterministic on every platform).
    """

    def __init__(self, chain: EncoderChain, *, noise_counts: float = 0.0, seed: int = 1):
        self.chain = chain
        self.chip = _enc.SimulatedChain(chain.devices, seed)
        self.chip.set_noise(float(noise_counts))
        self.exchanges = 0
        self._last: bytes | None = None
        self._repeat = False
        self._flips: list[tuple[int, int, int]] = []  # (exchange index, device, bit)

    def exchange(self, mosi: bytes) -> bytes:
        index = self.exchanges
        self.exchanges += 1
        if self._repeat and self._last is not None:
            return self._last  # the fault: an old buffer handed back, the chain never clocked
        due = [f for f in self._flips if f[0] == index]
        self._flips = [f for f in self._flips if f[0] > index]
        for _, device, bit in due:
            self.chip.flip_bit_in_next_response(device, bit)
        self._last = self.chip.transfer(bytes(mosi))
        return self._last

    def close(self) -> None:
        pass

    # -- the physical world ---------------------------------------------------------------------

    def set_joint_angles(self, angles) -> None:
        """Put every magnet at the true joint ``angles`` (N, 2), rad."""
        self.chip.set_angles(self.chain.counts(angles).tolist())

    def set_noise(self, stddev_counts: float) -> None:
        self.chip.set_noise(float(stddev_counts))

    def set_diagnostics(self, device: int, **fields) -> None:
        """What ``device`` reports in its diagnostics register; keywords of ``Diagnostics``
        (agc, offset_compensation_finished, cordic_overflow, comp_low, comp_high)."""
        self.chip.set_diagnostics(device, _enc.Diagnostics(**fields))

    # -- faults ---------------------------------------------------------------------------------

    def flip_bit(self, device: int, bit: int = 0, window: int = 0) -> None:
        """Corrupt bit ``bit`` of ``device``'s response in the ``window``-th next exchange (0 = the
        next one): a parity error at the host."""
        if not 0 <= device < self.chain.devices:
            raise IndexError(f"device: expected 0..{self.chain.devices - 1}, got {device}")
        self._flips.append((self.exchanges + int(window), int(device), int(bit)))

    def raise_error_flag(self, device: int, bits: int = _enc.ERROR_COMMAND_INVALID) -> None:
        """Latch ``bits`` of ``device``'s error register; the flag stays until 0x4001 is read."""
        self.chip.raise_error_flag(device, bits)

    def set_stale(self, device: int, stale: bool = True) -> None:
        """``device`` keeps answering the angle it last latched."""
        self.chip.set_stale(device, stale)

    def set_miso(self, line: str) -> None:
        """``"normal"``, ``"stuck_low"`` or ``"stuck_high"``."""
        self.chip.set_miso(getattr(_enc.MisoLine, line))

    def repeat_last_window(self, enabled: bool = True) -> None:
        """Transport fault: hand back the previous window's bytes instead of clocking the chain."""
        self._repeat = bool(enabled)

    def __repr__(self) -> str:
        return f"SimulatedTransport({self.chain.devices} devices)"


def _spi_controller_class():
    try:
        from pyftdi.spi import SpiController
    except ImportError as exc:
        raise ImportError(
            "FT232HTransport needs pyftdi, which is not installed: pip install pyftdi "
            "(an optional dependency of serpentine)"
        ) from exc
    return SpiController


class FT232HTransport:
    """An FTDI FT232H (MPSSE) as SPI master of the encoder chain, through pyftdi.

    SPI mode 1 (CPOL 0, CPHA 1), MSB first, one chip-select window of 2N x 16 bits per exchange,
    full duplex. pyftdi is imported only here; it is an optional dependency.

    Parameters
    ----------
    url : str
        pyftdi device URL, e.g. ``"ftdi://ftdi:232h/1"``.
    devices : int
        Chips in the chain (2N); exchanges of another length are passed through (and rejected by
        the decoder), since the chain would shift them into the wrong chips.
    frequency : float
        SPI clock, Hz. The AS5048A allows at most 10 MHz: a faster request is lowered to 10 MHz
        with a warning.
    cs : int
        Chip-select line (0 = ADBUS3).
    controller : object, optional
        A ``pyftdi.spi.SpiController`` (or a stand-in with ``configure(url, **kwargs)`` and
        ``get_port(cs, freq, mode)``); default a new ``SpiController``.
    """

    def __init__(
        self,
        url: str = "ftdi://ftdi:232h/1",
        devices: int = int(_enc.DEFAULT_CHAIN_DEVICES),
        *,
        frequency: float = 1.0e6,
        cs: int = 0,
        controller=None,
    ):
        if isinstance(devices, bool) or not isinstance(devices, int) or devices < 1:
            raise InputError(f"devices: expected a whole number >= 1, got {devices!r}")
        if isinstance(cs, bool) or not isinstance(cs, int) or not 0 <= cs <= 4:
            raise InputError(f"cs: expected a chip-select line 0..4, got {cs!r}")
        frequency = float(frequency)
        if not (math.isfinite(frequency) and frequency > 0):
            raise InputError(f"frequency: expected a number > 0 Hz, got {frequency!r}")
        if frequency > SPI_MAX_HZ:
            warnings.warn(
                f"SPI clock {frequency / 1e6:g} MHz requested: the AS5048A allows at most "
                f"{SPI_MAX_HZ / 1e6:g} MHz, lowered to {SPI_MAX_HZ / 1e6:g} MHz",
                RuntimeWarning,
                stacklevel=2,
            )
            frequency = SPI_MAX_HZ
        if controller is None:
            controller = _spi_controller_class()()
        self.url = url
        self.devices = devices
        self.mode = int(_enc.SPI_MODE)
        self.cs = cs
        self.window_bytes = int(_enc.chain_bytes(devices))
        self._controller = controller
        controller.configure(url, cs_count=cs + 1, frequency=frequency)
        self._port = controller.get_port(cs=cs, freq=frequency, mode=self.mode)
        #: The clock the adapter actually runs at (the MPSSE divides 60 MHz), Hz.
        self.frequency = float(getattr(self._port, "frequency", frequency))

    def exchange(self, mosi: bytes) -> bytes:
        """One chip-select window, full duplex: as many bytes in as out."""
        mosi = bytes(mosi)
        return bytes(self._port.exchange(mosi, len(mosi), duplex=True))

    def close(self) -> None:
        close = getattr(self._controller, "close", None) or getattr(self._controller, "terminate", None)
        if close is not None:
            close()

    def __enter__(self) -> FT232HTransport:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return (
            f"FT232HTransport({self.url!r}, {self.devices} devices, mode {self.mode}, {self.frequency:g} Hz)"
        )


# ---------------------------------------------------------------------------------------------
# The sampler


@dataclass(frozen=True, eq=False)
class Sample:
    """One encoder sample.

    Attributes
    ----------
    index : int
        0, 1, ... in the order taken.
    t_ns : int
        Monotonic clock at the start of the sample, ns.
    status : str
        ``"ok"`` or the reason of the rejection (one of :data:`REASONS`).
    angles : numpy.ndarray or None
        (N, 2) joint angles, rad; None when rejected.
    device : int or None
        First device at fault, chain order.
    message : str
        The rejection in words ("" when ok).
    raw : numpy.ndarray or None
        (2N,) data bits (counts) of every device in the angle window, when the window was whole
        and its parity good.
    diagnostics : tuple of dict or None
        Per device on diagnostic samples: agc, ocf, cof, comp_low, comp_high.
    notes : tuple of str
        Faults recovered within the sample (a cleared error flag, a retried read).
    reference : numpy.ndarray or None
        (N, 2) angles the arm was commanded to, when the caller gave them.
    """

    index: int
    t_ns: int
    status: str
    angles: np.ndarray | None
    device: int | None = None
    message: str = ""
    raw: np.ndarray | None = None
    diagnostics: tuple[dict, ...] | None = None
    notes: tuple[str, ...] = ()
    reference: np.ndarray | None = None

    @property
    def ok(self) -> bool:
        return self.status == "ok"


@dataclass(frozen=True)
class EncoderEvent:
    """A rejected read: a rejected sample, or a failed attempt the sampler recovered from."""

    index: int
    t_ns: int
    reason: str
    device: int | None
    message: str
    recovered: bool


@dataclass
class _Attempt:
    status: str = "ok"
    device: int | None = None
    message: str = ""
    angles: np.ndarray | None = None
    raw: np.ndarray | None = None
    diagnostics: tuple[dict, ...] | None = None
    flagged: list[int] = field(default_factory=list)  # devices with the error flag up


class Sampler:
    """Samples the encoder chain on a fixed period, checking everything.

    Parameters
    ----------
    chain : EncoderChain
    transport : Transport
        :class:`SimulatedTransport`, :class:`FT232HTransport` or anything with ``exchange``.
    period : float, optional
        Sampling period, s (default the arm's ``encoder_period``, 50 ms for the prototype).
    diagnostics_every : int or None
        Read the diagnostics register (AGC, magnetic field flags) every this many samples (and on
        every sample while a device reports its field out of range); None never.
    stale_samples : int or None
        M: a device whose reading has not changed for M samples while more than half of the
        others changed within those M samples is rejected as stale; None disables the check. A
        real chip's reading jitters by a count or so, so a frozen one is not reading.
    retries : int
        Re-reads within a sample after a transient fault (bad parity, an error flag once cleared,
        an old window).
    reacquire_after : int
        After this many consecutive implausible jumps the last accepted angles are forgotten
        and the next sample is taken as it comes (logged), so a real fast move cannot lock the
        sampler out for ever.
    clock : callable
        Monotonic clock in ns (default ``time.monotonic_ns``); injectable for tests.
    sleep : callable
        Sleeps for a number of seconds (default ``time.sleep``).
    log : EncoderLogWriter, optional
        Every sample is written to it.
    """

    def __init__(
        self,
        chain: EncoderChain,
        transport: Transport,
        *,
        period: float | None = None,
        diagnostics_every: int | None = 20,
        stale_samples: int | None = 20,
        retries: int = 1,
        reacquire_after: int = 5,
        clock: Callable[[], int] = time.monotonic_ns,
        sleep: Callable[[float], None] = time.sleep,
        log: EncoderLogWriter | None = None,
    ):
        period = chain.manipulator.encoder_period if period is None else period
        if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
            raise InputError(f"period: expected a number > 0 s, got {period!r}")
        for name, value in (("diagnostics_every", diagnostics_every), ("stale_samples", stale_samples)):
            if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
                raise InputError(f"{name}: expected a whole number >= 1 or None, got {value!r}")
        for name, value in (("retries", retries), ("reacquire_after", reacquire_after)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise InputError(f"{name}: expected a whole number >= 0, got {value!r}")
        self.chain = chain
        self.transport = transport
        self.period = float(period)
        self.diagnostics_every = diagnostics_every
        self.stale_samples = stale_samples
        self.retries = retries
        self.reacquire_after = reacquire_after
        self.clock = clock
        self.sleep = sleep
        self.log = log
        #: Every rejected read, in order (recovered attempts included).
        self.events: list[EncoderEvent] = []
        #: Samples taken, and rejected per reason.
        self.samples_taken = 0
        self.rejections: dict[str, int] = {}
        #: Deadlines missed by more than one period (those periods are skipped, not caught up).
        self.overruns = 0
        self._previous: np.ndarray | None = None  # last accepted angles, for the jump check
        self._jump_streak = 0
        self._synced = False
        self._field_bad = False
        self._last_raw: np.ndarray | None = None
        self._since_change = np.zeros(chain.devices, dtype=np.int64)
        self._read_angle = chain.command(_enc.READ_ANGLE)
        self._read_diagnostics = chain.command(_enc.READ_DIAGNOSTICS)
        self._clear_error = chain.command(_enc.CLEAR_ERROR_FLAG)
        self._nop = chain.command(_enc.NOP)

    # -- public ---------------------------------------------------------------------------------

    def sample(self, reference=None) -> Sample:
        """Take one sample now. ``reference``: optional (N, 2) commanded angles to log with it."""
        if reference is not None:
            reference = as_array("reference", reference, (self.chain.joints, 2), batched=False).copy()
        index = self.samples_taken
        t_ns = int(self.clock())
        diagnostics_due = self._field_bad or (
            self.diagnostics_every is not None and index % self.diagnostics_every == 0
        )
        first_event = len(self.events)
        notes: list[str] = []
        for round_ in range(self.retries + 1):
            attempt = self._attempt(diagnostics_due)
            if attempt.status == "ok":
                break
            self._event(index, t_ns, attempt)
            if attempt.status == "error_flag":
                notes.append(self._clear_error_flags(attempt.flagged))
            if attempt.status not in _TRANSIENT or round_ == self.retries:
                break
            notes.append(f"{attempt.status} (device {attempt.device}): read again")
        # Once per sample, not per attempt: a re-read within the sample has had no time to change.
        if attempt.raw is not None and attempt.status in ("ok", "implausible_jump"):
            stale = self._stale_update(attempt.raw)
            if stale is not None and attempt.status == "ok":
                attempt.status, attempt.device, attempt.message = "stale_device", stale[0], stale[1]
                self._event(index, t_ns, attempt)
        if attempt.status == "ok":
            for k in range(first_event, len(self.events)):
                self.events[k] = dataclasses.replace(self.events[k], recovered=True)
        sample = Sample(
            index=index,
            t_ns=t_ns,
            status=attempt.status,
            angles=attempt.angles if attempt.status == "ok" else None,
            device=attempt.device,
            message=attempt.message,
            raw=attempt.raw,
            diagnostics=attempt.diagnostics,
            notes=tuple(notes),
            reference=reference,
        )
        self._account(sample)
        if self.log is not None:
            self.log.write(sample)
        return sample

    def iter_samples(
        self, n: int | None = None, *, before: Callable[[int], object] | None = None
    ) -> Iterator[Sample]:
        """Samples on absolute deadlines ``start + k * period``; ``n`` of them (None: for ever).

        ``before(i)``, when given, is called before waiting for sample i's deadline (to move a
        simulated arm, say); what it returns, if not None, is logged as the sample's reference
        angles (N, 2). A deadline missed by more than a period counts as an overrun and the
        missed periods are skipped, so a stall does not cause a burst of samples.
        """
        period_ns = round(self.period * 1e9)
        start = None
        k = 0
        i = 0
        while n is None or i < n:
            reference = before(i) if before is not None else None
            if start is None:
                start = int(self.clock())  # the schedule starts once the first sample is ready
            deadline = start + k * period_ns
            now = int(self.clock())
            if now < deadline:
                self.sleep((deadline - now) / 1e9)
            elif now - deadline >= period_ns:
                missed = (now - deadline) // period_ns
                self.overruns += missed
                k += missed
            yield self.sample(reference)
            k += 1
            i += 1

    def run(self, n: int, *, before: Callable[[int], object] | None = None) -> list[Sample]:
        """``n`` samples on the period (see :meth:`iter_samples`)."""
        return list(self.iter_samples(n, before=before))

    # -- one attempt ----------------------------------------------------------------------------

    def _exchange(self, mosi: bytes) -> bytes:
        return bytes(self.transport.exchange(mosi))

    def _attempt(self, diagnostics_due: bool) -> _Attempt:
        chain = self.chain
        try:
            if not self._synced:
                self._exchange(self._nop)  # from here on the chain's answer to the next window is known
            self._synced = False  # until this attempt has ended with its NOP
            first = self._exchange(self._read_diagnostics if diagnostics_due else self._read_angle)
            bad = self._check_first_window(first)
            if bad is not None:
                return bad
            diagnostics = None
            if diagnostics_due:
                window = self._exchange(self._read_angle)
                status = _enc.check_chain_window(window, chain.devices)
                if not status.ok:
                    return self._window_fault(status, window, "diagnostics window")
                diagnostics = self._diagnostics(window)
            angles_window = self._exchange(self._nop)
            self._synced = True
        except OSError as exc:  # pyftdi's errors are OSErrors; so are those of most transports
            self._synced = False
            return _Attempt("transport_error", None, f"transport error: {exc}")

        status, angles = chain.check(angles_window, self._previous)
        attempt = _Attempt(diagnostics=diagnostics)
        if status.ok or status.reason == "implausible_jump":
            attempt.raw = np.array([w & _enc.DATA_MASK for w in chain.words(angles_window)], dtype=np.int64)
        if not status.ok:
            fault = self._window_fault(status, angles_window, "angle window")
            fault.raw, fault.diagnostics = attempt.raw, diagnostics
            return fault
        if diagnostics is not None:
            field = [d for d in diagnostics if not d["ok"]]
            self._field_bad = bool(field)
            if field:
                d = field[0]
                attempt.status, attempt.device = "magnetic_field", d["device"]
                attempt.message = (
                    f"magnetic field: device {d['device']} ({chain.device_name(d['device'])}) reports "
                    + ", ".join(_field_problems(d))
                    + f" (AGC {d['agc']}; {len(field)} device{'s' if len(field) != 1 else ''} at fault)"
                )
                return attempt
        attempt.angles = angles
        return attempt

    def _check_first_window(self, window: bytes) -> _Attempt | None:
        """The first window answers the NOP that ended the previous exchange: data 0 everywhere."""
        chain = self.chain
        status = _enc.check_chain_window(window, chain.devices)
        reason = status.reason
        if reason in ("wrong_length", "miso_stuck_high", "bad_parity"):
            return self._window_fault(status, window, "first window")
        for device, word in enumerate(chain.words(window)):
            if word & _enc.DATA_MASK:
                self._synced = False
                return _Attempt(
                    "stale_transport",
                    device,
                    f"stale transport: device {device} answered word 0x{word:04X} in the first window of the "
                    "sample, where the chain can only answer the previous NOP with data 0: the transport "
                    "returned an old window",
                )
        return None

    def _window_fault(self, status, window: bytes, where: str) -> _Attempt:
        attempt = _Attempt(status.reason, status.device, f"{status.message} ({where})")
        if status.reason == "error_flag":
            words = self.chain.words(window)
            attempt.flagged = [d for d, w in enumerate(words) if w & _enc.ERROR_FLAG_BIT]
        return attempt

    def _diagnostics(self, window: bytes) -> tuple[dict, ...]:
        out = []
        for device, word in enumerate(self.chain.words(window)):
            d = _enc.decode_diagnostics(word & _enc.DATA_MASK)
            out.append(
                {
                    "device": device,
                    "agc": int(d.agc),
                    "ocf": bool(d.offset_compensation_finished),
                    "cof": bool(d.cordic_overflow),
                    "comp_low": bool(d.comp_low),
                    "comp_high": bool(d.comp_high),
                    "ok": bool(d.magnetic_field_ok),
                }
            )
        return tuple(out)

    def _clear_error_flags(self, flagged: list[int]) -> str:
        """Read the error register of every device (0x4001 clears it); returns what was found."""
        try:
            self._synced = False
            self._exchange(self._clear_error)
            window = self._exchange(self._nop)  # answers 0x4001 with the error register's bits
            self._synced = True
        except OSError as exc:
            self._synced = False
            return f"error flag: clearing failed ({exc})"
        found = []
        status = _enc.check_chain_window(window, self.chain.devices)
        words = self.chain.words(window) if status.reason != "wrong_length" else []
        for device in flagged:
            if device < len(words) and _enc.has_even_parity(words[device]):
                bits = _enc.decode_error_register(words[device] & _enc.DATA_MASK)
                what = [
                    n.replace("_", " ")
                    for n in ("framing_error", "command_invalid", "parity_error")
                    if getattr(bits, n)
                ]
                found.append(
                    f"device {device} ({self.chain.device_name(device)}): {', '.join(what) or 'no bits'}"
                )
            else:
                found.append(f"device {device} ({self.chain.device_name(device)}): unreadable")
        return "error flag cleared (0x4001): " + "; ".join(found)

    def _stale_update(self, raw: np.ndarray | None) -> tuple[int, str] | None:
        if raw is None:
            return None
        if self._last_raw is None:
            self._since_change[:] = 0
        else:
            changed = raw != self._last_raw
            self._since_change[changed] = 0
            self._since_change[~changed] += 1
        self._last_raw = raw
        m = self.stale_samples
        if m is None:
            return None
        frozen = np.flatnonzero(self._since_change >= m)
        devices = self.chain.devices
        for device in frozen:
            others = np.delete(self._since_change, device)
            moving = int(np.count_nonzero(others < m))
            if 2 * moving > devices - 1:
                name = self.chain.device_name(device)
                return int(device), (
                    f"stale device: device {device} ({name}) has read {raw[device]} counts for "
                    f"{self._since_change[device]} samples while {moving} of the other {devices - 1} "
                    "devices changed"
                )
        return None

    # -- book-keeping ---------------------------------------------------------------------------

    def _event(self, index: int, t_ns: int, attempt: _Attempt) -> None:
        self.events.append(EncoderEvent(index, t_ns, attempt.status, attempt.device, attempt.message, False))

    def _account(self, sample: Sample) -> None:
        self.samples_taken += 1
        if sample.ok:
            self._previous = sample.angles
            self._jump_streak = 0
            for note in sample.notes:
                logger.info("encoder sample %d: %s", sample.index, note)
            return
        self.rejections[sample.status] = self.rejections.get(sample.status, 0) + 1
        logger.warning("encoder sample %d rejected: %s", sample.index, sample.message)
        if sample.status == "implausible_jump":
            self._jump_streak += 1
            if self._jump_streak >= self.reacquire_after and self._previous is not None:
                logger.warning(
                    "encoder: %d implausible jumps in a row, forgetting the last accepted angles",
                    self._jump_streak,
                )
                self._previous = None
                self._jump_streak = 0


def _field_problems(d: dict) -> list[str]:
    out = []
    if not d["ocf"]:
        out.append("offset compensation not finished")
    if d["cof"]:
        out.append("CORDIC overflow")
    if d["comp_low"]:
        out.append("field too strong (COMP low)")
    if d["comp_high"]:
        out.append("field too weak (COMP high)")
    return out


# ---------------------------------------------------------------------------------------------
# The encoder log


class EncoderLogWriter:
    """Writes the encoder log (JSON lines; the format is in this module's docstring).

    Parameters
    ----------
    path : str or Path
    chain : EncoderChain
    transport : str
        What the samples came from, in words (``"simulated"``, ``"ftdi://ftdi:232h/1"``).
    period : float, optional
        Sampling period, s (default the arm's ``encoder_period``).
    """

    def __init__(self, path, chain: EncoderChain, *, transport: str = "", period: float | None = None):
        self.path = Path(path)
        self._t0: int | None = None
        self._file = self.path.open("w", encoding="utf-8")
        m = chain.manipulator
        header = {
            "format": _LOG_FORMAT,
            "version": _LOG_VERSION,
            "joints": chain.joints,
            "devices": chain.devices,
            "order": [chain.device_name(d) for d in range(chain.devices)],
            "zero_offset_counts": chain.zero_offsets.tolist(),
            "directions": chain.directions.tolist(),
            "period_s": float(m.encoder_period if period is None else period),
            "max_jump_rad": chain.max_jump if math.isfinite(chain.max_jump) else None,
            "transport": str(transport),
            "manipulator": m.to_dict(),
        }
        self._line(header)

    def write(self, sample: Sample) -> None:
        if self._t0 is None:
            self._t0 = sample.t_ns
        record = {
            "i": sample.index,
            "t_ns": sample.t_ns,
            "t": (sample.t_ns - self._t0) / 1e9,
            "status": sample.status,
            "device": sample.device,
            "message": sample.message,
            "angles": None if sample.angles is None else sample.angles.tolist(),
            "raw": None if sample.raw is None else sample.raw.tolist(),
        }
        if sample.reference is not None:
            record["reference"] = sample.reference.tolist()
        if sample.diagnostics is not None:
            record["diagnostics"] = [{k: v for k, v in d.items() if k != "ok"} for d in sample.diagnostics]
        if sample.notes:
            record["notes"] = list(sample.notes)
        self._line(record)

    def _line(self, record: dict) -> None:
        self._file.write(json.dumps(record, default=_json_default) + "\n")
        self._file.flush()

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> EncoderLogWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} to the encoder log")


@dataclass(frozen=True, eq=False)
class EncoderLog:
    """An encoder log read back (:func:`read_encoder_log`), as arrays over the T samples.

    Attributes
    ----------
    header : dict
        The header line.
    index, t_ns : numpy.ndarray, shape (T,)
        Sample numbers and monotonic time, ns (int64).
    t : numpy.ndarray, shape (T,)
        Seconds since the first sample.
    status : tuple of str
        ``"ok"`` or the reason, per sample.
    device : numpy.ndarray, shape (T,)
        First device at fault, -1 for none.
    message : tuple of str
    angles : numpy.ndarray, shape (T, N, 2)
        Rad; NaN for rejected samples.
    raw : numpy.ndarray, shape (T, 2N)
        Counts; -1 where the window was unusable.
    reference : numpy.ndarray, shape (T, N, 2)
        Commanded angles, rad; NaN where the log has none.
    diagnostics : tuple
        Per sample: the list of per-device diagnostics dicts, or None.
    notes : tuple
        Per sample: a tuple of strings.
    """

    header: dict
    index: np.ndarray
    t_ns: np.ndarray
    t: np.ndarray
    status: tuple[str, ...]
    device: np.ndarray
    message: tuple[str, ...]
    angles: np.ndarray
    raw: np.ndarray
    reference: np.ndarray
    diagnostics: tuple
    notes: tuple

    @property
    def ok(self) -> np.ndarray:
        """(T,) True for accepted samples."""
        return np.array([s == "ok" for s in self.status], dtype=bool)

    @property
    def joints(self) -> int:
        return int(self.header["joints"])

    @property
    def manipulator(self) -> Manipulator:
        """The arm the log was taken on (from the header)."""
        return Manipulator.from_dict(self.header["manipulator"], source="encoder log header")

    def rejections(self) -> dict[str, int]:
        """Rejected samples per reason."""
        out: dict[str, int] = {}
        for s in self.status:
            if s != "ok":
                out[s] = out.get(s, 0) + 1
        return out

    def __len__(self) -> int:
        return len(self.status)


def read_encoder_log(path) -> EncoderLog:
    """Read an encoder log written by :class:`EncoderLogWriter`.

    Raises :class:`InputError` naming the line when the file is not such a log.
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise InputError(f"{path}: cannot read the file ({exc.strerror})") from None
    records = []
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError as exc:
            raise InputError(f"{path}:{number}: expected a JSON object per line ({exc.msg})") from None
    if not records or records[0].get("format") != _LOG_FORMAT:
        raise InputError(f"{path}:1: expected the header of a {_LOG_FORMAT} (JSON lines), got {lines[:1]}")
    header = records[0]
    if header.get("version") != _LOG_VERSION:
        raise InputError(f"{path}:1: expected version {_LOG_VERSION}, got {header.get('version')!r}")
    n, d = int(header["joints"]), int(header["devices"])
    samples = records[1:]
    count = len(samples)
    angles = np.full((count, n, 2), np.nan)
    reference = np.full((count, n, 2), np.nan)
    raw = np.full((count, d), -1, dtype=np.int64)
    for k, r in enumerate(samples):
        if r.get("angles") is not None:
            angles[k] = r["angles"]
        if r.get("reference") is not None:
            reference[k] = r["reference"]
        if r.get("raw") is not None:
            raw[k] = r["raw"]
    t_ns = np.array([r["t_ns"] for r in samples], dtype=np.int64)
    return EncoderLog(
        header=header,
        index=np.array([r["i"] for r in samples], dtype=np.int64),
        t_ns=t_ns,
        t=(t_ns - t_ns[0]) / 1e9 if count else np.zeros(0),
        status=tuple(r["status"] for r in samples),
        device=np.array([-1 if r.get("device") is None else r["device"] for r in samples], dtype=np.int64),
        message=tuple(r.get("message", "") for r in samples),
        angles=angles,
        raw=raw,
        reference=reference,
        diagnostics=tuple(r.get("diagnostics") for r in samples),
        notes=tuple(tuple(r.get("notes", ())) for r in samples),
    )


# ---------------------------------------------------------------------------------------------
# Analysis: measured against commanded


def angle_errors(measured, reference) -> np.ndarray:
    """measured - reference, wrapped to (-pi, pi], shape (..., N, 2); NaN stays NaN."""
    measured, reference = np.asarray(measured, dtype=float), np.asarray(reference, dtype=float)
    return -np.remainder(np.pi - (measured - reference), 2 * np.pi) + np.pi


def estimate_angle_offsets(measured, reference=None) -> np.ndarray:
    """Fixed per-joint angle offsets (N, 2) rad: the mean of measured - reference over the samples.

    ``measured`` is an :class:`EncoderLog` (its accepted angles against its logged reference, or
    against ``reference`` (T, N, 2) when given) or an array (T, N, 2); NaN samples are skipped.
    Encoder quantisation is half a count at most per sample, so the estimate is good to better
    than a count.
    """
    if isinstance(measured, EncoderLog):
        reference = measured.reference if reference is None else reference
        measured = measured.angles
    if reference is None:
        raise InputError("reference: expected the commanded angles (T, N, 2), got None")
    errors = angle_errors(measured, reference)
    if errors.ndim != 3 or errors.shape[-1] != 2:
        raise InputError(f"measured, reference: expected shape (T, N, 2), got {errors.shape}")
    usable = np.all(np.isfinite(errors), axis=(1, 2))
    if not usable.any():
        raise InputError("measured, reference: no sample has both an accepted reading and a reference")
    return errors[usable].mean(axis=0)


def joint_position_errors(m: Manipulator, measured, reference) -> np.ndarray:
    """Distance between the joint points a_1..a_N of ``measured`` and ``reference`` angles, mm.

    Shapes (..., N, 2) -> (..., N): column j-1 is the error of a_j, the distal end of section j.
    The base displacement moves both alike, so it does not enter.
    """
    from .kinematics import forward_kinematics

    a = forward_kinematics(m, measured)
    b = forward_kinematics(m, reference)
    return np.linalg.norm(a[..., 1:, :] - b[..., 1:, :], axis=-1)
