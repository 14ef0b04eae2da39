"""Zero offsets of the encoder chain, measured on the straight arm, and recorded in its file.

Every AS5048A reads its magnet's angle from wherever the magnet was mounted, so the reading of
a straight joint (alpha = theta = 0) is some raw count per device: ``[encoders]
zero_offset_counts`` of the manipulator file. :func:`measure_zero_offsets` samples the chain
while the arm stands straight and still, through the real :class:`~serpentine.encoders.Sampler`
(which rejects bad parity, error flags, a stuck MISO, stale devices and the like), rejects the
samples that do not show an arm at rest (a device more than :data:`OUTLIER_COUNTS` from its
median), and averages the rest on the circle (a magnet mounted near 0 reads 16383 and 0 in turn).
:func:`write_zero_offsets` puts the result into the TOML file, keeping every other line,
comment and layout of it (tomlkit).
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .encoders import EncoderChain, Sampler
from .errors import InputError, ManipulatorError, SerpentineError
from .manipulator import ENCODER_COUNTS, Manipulator

__all__ = [
    "ZeroMeasurement",
    "ZeroingError",
    "measure_zero_offsets",
    "write_zero_offsets",
    "OUTLIER_COUNTS",
    "MIN_ACCEPTED_FRACTION",
]

#: A still arm's readings stay within a few counts of their median (noise, vibration); a sample
#: with any device further than this (about 0.35 deg) is not the arm at rest and is left out.
OUTLIER_COUNTS = 16
#: At least this share of the samples taken must be usable, else the measurement is refused.
MIN_ACCEPTED_FRACTION = 0.5


class ZeroingError(SerpentineError):
    """Too few usable samples to tell the zero offsets: the chain or the arm is not ready."""


@dataclass(frozen=True, eq=False)
class ZeroMeasurement:
    """The zero offsets measured on the straight arm.

    Attributes
    ----------
    offsets : numpy.ndarray
        (2N,) int, raw counts 0..16383 of every device at zero angle, chain order (device 0 =
        nearest the master's MOSI).
    spread : numpy.ndarray
        (2N,) float, counts: the standard deviation of every device's accepted readings.
    samples : int
        Samples taken.
    accepted : int
        Samples averaged.
    rejected : dict of str -> int
        Samples left out, by reason: the sampler's reasons, and ``"not_at_rest"`` for a sample
        with a device more than :data:`OUTLIER_COUNTS` from its median.
    """

    offsets: np.ndarray
    spread: np.ndarray
    samples: int
    accepted: int
    rejected: dict[str, int]


def measure_zero_offsets(
    m: Manipulator,
    transport,
    samples: int = 50,
    *,
    period: float | None = None,
    clock: Callable[[], int] | None = None,
    sleep: Callable[[float], None] | None = None,
) -> ZeroMeasurement:
    """Sample the chain of ``m`` through ``transport`` ``samples`` times, the arm standing
    straight and still, and return the raw counts of every device (see the module's docstring).

    Raises :class:`ZeroingError` when fewer than :data:`MIN_ACCEPTED_FRACTION` of the samples are
    usable, naming the reasons.
    """
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise InputError(f"samples: expected a whole number >= 1, got {samples!r}")
    chain = EncoderChain(m)
    timing = {k: v for k, v in (("clock", clock), ("sleep", sleep)) if v is not None}
    sampler = Sampler(chain, transport, period=period, **timing)
    rejected: dict[str, int] = {}
    raw = []
    for s in sampler.iter_samples(samples):
        if s.ok and s.raw is not None:
            raw.append(np.asarray(s.raw, dtype=np.int64))
        else:
            rejected[s.status] = rejected.get(s.status, 0) + 1
    readings = np.array(raw, dtype=np.int64).reshape(-1, chain.devices)
    if len(readings):
        centre = _circular_median(readings)
        at_rest = np.all(np.abs(_wrapped(readings - centre)) <= OUTLIER_COUNTS, axis=1)
        if not at_rest.all():
            rejected["not_at_rest"] = int(np.count_nonzero(~at_rest))
        readings = readings[at_rest]
    needed = max(1, math.ceil(MIN_ACCEPTED_FRACTION * samples))
    if len(readings) < needed:
        reasons = ", ".join(f"{k} {v}" for k, v in sorted(rejected.items()))
        raise ZeroingError(
            f"only {len(readings)} of {samples} samples were usable ({reasons}); at least {needed} "
            "are needed: check the chain and hold the arm straight and still"
        )
    centre = _circular_median(readings)
    deviation = _wrapped(readings - centre)
    offsets = np.mod(np.rint(centre + deviation.mean(axis=0)), ENCODER_COUNTS).astype(np.int64)
    return ZeroMeasurement(
        offsets=offsets,
        spread=deviation.std(axis=0),
        samples=samples,
        accepted=len(readings),
        rejected=dict(sorted(rejected.items())),
    )


def _wrapped(counts: np.ndarray) -> np.ndarray:
    """Count differences wrapped into [-8192, 8192): the short way round the circle."""
    half = ENCODER_COUNTS // 2
    return np.mod(counts + half, ENCODER_COUNTS) - half


def _circular_median(readings: np.ndarray) -> np.ndarray:
    """Per device, the median of the readings taken relative to their circular mean, so that a
    device reading on both sides of 0 has its median near 0, not near 8192."""
    phase = readings * (2 * np.pi / ENCODER_COUNTS)
    mean = np.arctan2(np.sin(phase).mean(axis=0), np.cos(phase).mean(axis=0))
    reference = np.rint(mean * ENCODER_COUNTS / (2 * np.pi)).astype(np.int64)
    return reference + np.median(_wrapped(readings - reference), axis=0)


def write_zero_offsets(path: str | Path, offsets) -> str:
    """Set ``[encoders] zero_offset_counts`` of the manipulator file ``path`` to ``offsets``
    (one per device, chain order), keeping every other line and comment of the file. The file
    is replaced only once the new text reads back as a valid description with those offsets.

    Returns the value the file held before (its TOML text, or ``"none (the prototype's 0)"``).
    Raises :class:`ManipulatorError` when the file cannot be read or is not a valid description.
    """
    import tomlkit
    import tomlkit.exceptions

    path = Path(path)
    m = Manipulator.from_toml(path)  # valid to begin with, so a refusal below is about offsets
    offsets = [int(v) for v in np.asarray(offsets).reshape(-1)]
    if len(offsets) != 2 * m.sections:
        raise InputError(f"offsets: expected {2 * m.sections} values (2 per joint), got {len(offsets)}")
    text = path.read_text(encoding="utf-8")
    try:
        doc = tomlkit.parse(text)
    except tomlkit.exceptions.ParseError as exc:  # tomllib took it: only a reader disagreement
        raise ManipulatorError(str(path), "<file>", f"TOML that tomlkit can edit ({exc})") from None
    if "encoders" not in doc:
        doc.add(tomlkit.nl())
        doc.add("encoders", tomlkit.table())
    table = doc["encoders"]
    before = table.get("zero_offset_counts")
    comment = getattr(getattr(before, "trivia", None), "comment", "")
    old = "none (the prototype's 0)" if before is None else before.as_string().strip()
    value = tomlkit.array(offsets)
    value.multiline(len(offsets) > 16)
    table["zero_offset_counts"] = value
    if comment:
        table["zero_offset_counts"].comment(comment.lstrip("# "))
    new_text = tomlkit.dumps(doc)
    written = Manipulator.from_dict(tomlkit.parse(new_text).unwrap(), source=str(path))
    if list(written.encoder_zero) != offsets:
        raise AssertionError(f"{path}: the edited file does not hold the offsets written")
    _replace(path, new_text)
    return old


def _replace(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically, keeping the file's permissions."""
    mode = path.stat().st_mode & 0o7777
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
