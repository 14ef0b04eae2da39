"""The AS5048A chain as mounted on an arm (:class:`EncoderChain`): its command windows and the
decoding of a MISO window into joint angles through the C++ codec, with the reasons a window is
rejected (:class:`EncoderFault`, :data:`REASONS`)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .. import _core
from .._arrays import as_array
from ..errors import InputError, SerpentineError
from ..manipulator import AXES, Manipulator

__all__ = ["COUNT", "SPI_MAX_HZ", "REASONS", "EncoderFault", "EncoderChain"]

_enc = _core.encoders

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
