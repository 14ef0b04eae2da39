"""The encoder log, JSON lines of every sample (:class:`EncoderLogWriter`, :func:`read_encoder_log`),
and its analysis (:func:`angle_errors`, :func:`estimate_angle_offsets`, :func:`joint_position_errors`).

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

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import _core
from ..errors import InputError
from ..manipulator import Manipulator
from .chain import EncoderChain
from .sampler import Sample

__all__ = [
    "EncoderLogWriter",
    "EncoderLog",
    "read_encoder_log",
    "angle_errors",
    "estimate_angle_offsets",
    "joint_position_errors",
]

_enc = _core.encoders

_LOG_FORMAT = "serpentine-encoder-log"
_LOG_VERSION = 1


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
    from ..kinematics import forward_kinematics

    a = forward_kinematics(m, measured)
    b = forward_kinematics(m, reference)
    return np.linalg.norm(a[..., 1:, :] - b[..., 1:, :], axis=-1)
