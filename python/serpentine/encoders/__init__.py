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

The modules: :mod:`.chain` (the chain and its faults), :mod:`.transports`, :mod:`.sampler`,
:mod:`.log` (the encoder log, its format and its analysis).
"""

from .chain import COUNT, REASONS, SPI_MAX_HZ, EncoderChain, EncoderFault
from .log import (
    EncoderLog,
    EncoderLogWriter,
    angle_errors,
    estimate_angle_offsets,
    joint_position_errors,
    read_encoder_log,
)
from .sampler import EncoderEvent, Sample, Sampler
from .transports import FT232HTransport, SimulatedTransport, Transport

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
