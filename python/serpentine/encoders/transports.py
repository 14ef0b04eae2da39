"""The encoder chain's transports, one chip-select window per ``exchange`` (bytes out, bytes in):
the simulated chips of the C++ core and an FTDI FT232H through pyftdi."""

from __future__ import annotations

import math
import warnings
from typing import Protocol

from .. import _core
from ..errors import InputError
from .chain import SPI_MAX_HZ, EncoderChain

__all__ = ["Transport", "SimulatedTransport", "FT232HTransport"]

_enc = _core.encoders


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
