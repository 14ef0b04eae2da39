"""The sampler: reads the chain every ``encoder_period`` on absolute monotonic deadlines, with the
pipeline, periodic diagnostics, error-flag clearing, stale-data detection and the log of every
rejection (:class:`Sampler`, :class:`Sample`, :class:`EncoderEvent`)."""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .. import _core
from .._arrays import as_array
from ..errors import InputError
from .chain import EncoderChain
from .transports import Transport

if TYPE_CHECKING:
    from .log import EncoderLogWriter

__all__ = ["Sample", "EncoderEvent", "Sampler"]

_enc = _core.encoders
logger = logging.getLogger("serpentine.encoders")
logger.addHandler(logging.NullHandler())  # the application decides where rejections go

# Faults worth a second read within the same sample.
_TRANSIENT = frozenset({"bad_parity", "error_flag", "stale_transport", "transport_error"})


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
