"""Measured against ideal: how far the real arm is from the planned one, section by section.

Inputs are what a run leaves behind:

- the **plan** (or the planned arrangements): per step the angles (N, 2) and the base (mm);
- the **encoder samples**: per sample the measured joint angles (N, 2) and its status (rejected
  samples, ``status != "ok"``, carry no angles and are skipped, never interpolated over);
- the **feed**: the base displacement at every sample, from the feed drive's position
  (counts -> mm through :func:`serpentine.counts_to_mm`), since the feed axis is the only sensor
  of the base.

The ideal arm at a sample is the planned arm at the same feed distance. Within a step every axis
runs a trapezoid scaled by its share of the move, so all axes, the feed among them, are at the
same fraction of their move at every instant: the feed's progress through the step *is* the
step's progress, and the ideal angles are the planned angles of the two arrangements blended by
it. (The blend is linear in joint space; for steps of a few mm it differs from the angles a rigid
arm reaches with linearly blended cable positions by about 2e-6 rad, two hundred times less than
an encoder count. Mid-step, whole-number profile velocities and accelerations put a short move up
to some per cent ahead of or behind the others, about 1e-4 rad of joint angle, a quarter count;
at the step ends the comparison is exact.) The step a sample falls in is given (the executor
knows it) or found from the feed when the planned base never moves backwards.

Errors are measured minus ideal: angle errors wrapped to (-pi, pi], and the position error of
section j as the distance between the measured and ideal joint point a_j (the distal end of
section j, both in the base frame, by forward kinematics with the measured feed). Position errors
accumulate along the chain, so they normally grow from section 1 to the tip.

The drive log (the drives' positions over a run) is :mod:`serpentine.drive_log`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .cables import counts_to_mm
from .drive_log import DriveLog, read_drive_log, write_drive_log
from .encoders import EncoderLog, angle_errors, read_encoder_log
from .errors import InputError
from .kinematics import forward_kinematics
from .manipulator import Manipulator

__all__ = [
    "MeasuredRun",
    "SectionErrors",
    "AngleSeries",
    "DriveLog",
    "planned_arrays",
    "locate_steps",
    "ideal_angles",
    "compare",
    "from_logs",
    "section_errors",
    "angles_vs_feed",
    "summary_rows",
    "format_summary_table",
    "summary_dict",
    "write_drive_log",
    "read_drive_log",
]

# ---------------------------------------------------------------------------------------------
# The comparison


@dataclass(frozen=True, eq=False)
class MeasuredRun:
    """A run's measurements set against the plan, sample by sample (K samples, M planned steps).

    Attributes
    ----------
    manipulator : Manipulator
    planned_angles : numpy.ndarray, shape (M, N, 2)
        Planned angles of every step (step 0 is the start), rad.
    planned_base : numpy.ndarray, shape (M,)
        Planned base displacement of every step, mm.
    t : numpy.ndarray, shape (K,)
        Sample times, s.
    status : tuple of str
        ``"ok"`` or the reason the sample was rejected.
    feed : numpy.ndarray, shape (K,)
        Measured base displacement (feed drive position), mm.
    step : numpy.ndarray, shape (K,)
        Where in the plan each sample lies, in steps: ``s - 1 + phase`` while step s runs
        (0 = the start, M - 1 = the end of the last step).
    measured_angles, ideal_angles : numpy.ndarray, shape (K, N, 2)
        Rad; the measured ones NaN for rejected samples.
    measured_joints, ideal_joints : numpy.ndarray, shape (K, N + 1, 3)
        Joint points a_0..a_N by forward kinematics with the measured feed, mm.
    angle_error : numpy.ndarray, shape (K, N, 2)
        Measured - ideal, wrapped to (-pi, pi], rad; NaN for rejected samples.
    position_error : numpy.ndarray, shape (K, N)
        Column j-1: distance of the measured a_j from the ideal a_j (the distal end of section j), mm.
    """

    manipulator: Manipulator
    planned_angles: np.ndarray
    planned_base: np.ndarray
    t: np.ndarray
    status: tuple[str, ...]
    feed: np.ndarray
    step: np.ndarray
    measured_angles: np.ndarray
    ideal_angles: np.ndarray
    measured_joints: np.ndarray
    ideal_joints: np.ndarray
    angle_error: np.ndarray
    position_error: np.ndarray

    @property
    def ok(self) -> np.ndarray:
        """(K,) True for accepted samples."""
        return np.array([s == "ok" for s in self.status], dtype=bool)

    @property
    def samples(self) -> int:
        return len(self.status)

    @property
    def sections(self) -> int:
        return self.manipulator.sections

    def rejections(self) -> dict[str, int]:
        """Rejected samples per reason."""
        out: dict[str, int] = {}
        for s in self.status:
            if s != "ok":
                out[s] = out.get(s, 0) + 1
        return dict(sorted(out.items()))

    def sample_at_step(self, step: float) -> int:
        """Index of the accepted sample nearest to plan position ``step`` (in steps, see :attr:`step`)."""
        ok = np.flatnonzero(self.ok)
        return int(ok[np.argmin(np.abs(self.step[ok] - step))])

    def errors(self) -> SectionErrors:
        """The per-section error statistics (:func:`section_errors`)."""
        return section_errors(self)

    def __repr__(self) -> str:
        e = section_errors(self)
        return (
            f"MeasuredRun({self.samples} samples, {int(self.ok.sum())} accepted, "
            f"max error {np.nanmax(e.max):.3f} mm at section {int(np.nanargmax(e.max)) + 1})"
        )


def planned_arrays(planned) -> tuple[np.ndarray, np.ndarray]:
    """(angles (M, N, 2), base (M,)) from a :class:`~serpentine.plan.Plan`, a sequence of
    arrangements (objects with ``.angles`` and ``.base``) or a pair of arrays."""
    if hasattr(planned, "angles") and hasattr(planned, "base") and not hasattr(planned, "joints"):
        angles, base = planned.angles, planned.base  # a Plan
    elif isinstance(planned, tuple) and len(planned) == 2:
        angles, base = planned
    else:
        items = list(planned)
        if not items:
            raise InputError("planned: expected at least one arrangement, got none")
        angles = np.array([a.angles for a in items])
        base = np.array([a.base for a in items])
    angles = np.asarray(angles, dtype=float)
    base = np.asarray(base, dtype=float).reshape(-1)
    if angles.ndim != 3 or angles.shape[-1] != 2 or angles.shape[0] != base.shape[0]:
        raise InputError(
            f"planned: expected angles (M, N, 2) and base (M,), got {angles.shape} and {base.shape}"
        )
    return angles, base


def locate_steps(planned_base, feed) -> np.ndarray:
    """The step in progress (1..M-1) at every feed distance, for a plan whose base never moves back.

    A feed equal to the end of a step counts as that step (at its end). Raises InputError when
    the planned base decreases anywhere: then the feed does not tell the steps apart and the
    caller must give them.
    """
    base = np.asarray(planned_base, dtype=float)
    if base.shape[0] < 2:
        return np.zeros(np.shape(feed), dtype=np.int64)
    if np.any(np.diff(base) < 0):
        raise InputError(
            "step: the planned base moves backwards, so the feed cannot tell which step a sample "
            "belongs to; give the step of every sample"
        )
    s = np.searchsorted(base, np.asarray(feed, dtype=float), side="left")
    return np.clip(s, 1, base.shape[0] - 1).astype(np.int64)


def ideal_angles(planned_angles, planned_base, feed, step=None) -> tuple[np.ndarray, np.ndarray]:
    """The planned angles at every sample's feed: -> (angles (K, N, 2), plan position (K,) in steps).

    ``step`` (K,) is the step in progress at each sample (0 before the first step starts), or
    None to find it from the feed (:func:`locate_steps`). The phase within step s is the feed's
    progress from base[s-1] to base[s], clipped to [0, 1]; a step that does not move the feed is
    taken at its end.
    """
    angles = np.asarray(planned_angles, dtype=float)
    base = np.asarray(planned_base, dtype=float)
    feed = np.asarray(feed, dtype=float)
    m_steps = base.shape[0]
    if step is None:
        step = locate_steps(base, feed)
    step = np.asarray(step, dtype=np.int64)
    if step.shape != feed.shape:
        raise InputError(f"step: expected shape {feed.shape}, got {step.shape}")
    if step.size and (step.min() < 0 or step.max() > m_steps - 1):
        raise InputError(f"step: expected values 0..{m_steps - 1}, got {step.min()}..{step.max()}")
    if m_steps == 1:
        return np.broadcast_to(angles[0], feed.shape + angles.shape[1:]).copy(), np.zeros(feed.shape)
    s = np.maximum(step, 1)
    start, end = base[s - 1], base[s]
    travel = end - start
    moving = np.abs(travel) > 1e-9
    phase = np.where(moving, (feed - start) / np.where(moving, travel, 1.0), 1.0)
    phase = np.clip(phase, 0.0, 1.0)
    phase = np.where(step == 0, 0.0, phase)  # before the first step: at the start
    w = phase[:, None, None]
    blended = (1.0 - w) * angles[s - 1] + w * angles[s]
    return blended, (s - 1 + phase).astype(float)


def compare(
    m: Manipulator,
    planned,
    measured_angles,
    feed,
    *,
    t=None,
    status: Sequence[str] | None = None,
    step=None,
) -> MeasuredRun:
    """Set measured angles against the plan (see the module docstring).

    Parameters
    ----------
    m : Manipulator
    planned : Plan, sequence of Arrangement, or (angles (M, N, 2), base (M,))
    measured_angles : array_like, shape (K, N, 2)
        Rad; NaN (or any value, when ``status`` says rejected) where a sample was rejected.
    feed : array_like, shape (K,)
        Measured base displacement at every sample, mm.
    t : array_like (K,), optional
        Sample times, s (default 0, 1, 2, ...).
    status : sequence of str (K,), optional
        ``"ok"`` or the rejection reason per sample (default: ok where the angles are finite,
        ``"missing"`` elsewhere).
    step : array_like (K,) of int, optional
        The step in progress at every sample (see :func:`ideal_angles`).

    Raises
    ------
    InputError
        On inconsistent shapes, or when no sample was accepted.
    """
    if not isinstance(m, Manipulator):
        raise InputError(f"m: expected a Manipulator, got {type(m).__name__}")
    n = m.sections
    p_angles, p_base = planned_arrays(planned)
    if p_angles.shape[1] != n:
        raise InputError(f"planned: expected angles of {n} joints, got {p_angles.shape[1]}")
    q = np.array(measured_angles, dtype=float)
    if q.ndim != 3 or q.shape[1:] != (n, 2):
        raise InputError(f"measured_angles: expected shape (K, {n}, 2), got {q.shape}")
    k = q.shape[0]
    feed = np.asarray(feed, dtype=float).reshape(-1)
    if feed.shape != (k,):
        raise InputError(f"feed: expected shape ({k},), got {feed.shape}")
    if status is None:
        status = tuple("ok" if np.all(np.isfinite(a)) else "missing" for a in q)
    status = tuple(str(s) for s in status)
    if len(status) != k:
        raise InputError(f"status: expected {k} entries, got {len(status)}")
    ok = np.array([s == "ok" for s in status], dtype=bool)
    # A sample is used only when accepted and whole: a rejected one is never half-trusted.
    ok &= np.all(np.isfinite(q), axis=(1, 2)) & np.isfinite(feed)
    status = tuple(s if good or s != "ok" else "missing" for s, good in zip(status, ok, strict=True))
    if not ok.any():
        raise InputError(f"measured_angles: none of the {k} samples was accepted; nothing to compare")
    q[~ok] = np.nan
    t = np.arange(k, dtype=float) if t is None else np.asarray(t, dtype=float).reshape(-1)
    if t.shape != (k,):
        raise InputError(f"t: expected shape ({k},), got {t.shape}")
    feed_for_ideal = np.where(np.isfinite(feed), feed, p_base[0])
    ideal, where = ideal_angles(p_angles, p_base, feed_for_ideal, step)
    ideal_joints = forward_kinematics(m, ideal, feed_for_ideal)
    measured_joints = np.full_like(ideal_joints, np.nan)
    measured_joints[ok] = forward_kinematics(m, q[ok], feed[ok])
    errors = angle_errors(q, ideal)
    position = np.linalg.norm(measured_joints[:, 1:, :] - ideal_joints[:, 1:, :], axis=-1)
    return MeasuredRun(
        manipulator=m,
        planned_angles=p_angles,
        planned_base=p_base,
        t=t,
        status=status,
        feed=feed,
        step=where,
        measured_angles=q,
        ideal_angles=ideal,
        measured_joints=measured_joints,
        ideal_joints=ideal_joints,
        angle_error=errors,
        position_error=position,
    )


def from_logs(plan, encoder_log, drive_log, *, m: Manipulator | None = None) -> MeasuredRun:
    """The comparison from files: a plan, an encoder log and a drive log on the same clock.

    Parameters
    ----------
    plan : Plan, or path of a plan file
    encoder_log : EncoderLog, or path of one (:func:`serpentine.encoders.read_encoder_log`)
    drive_log : DriveLog, or path of one (:func:`read_drive_log`)
        The feed at every encoder sample is interpolated linearly in time between its rows; the
        step in progress is that of the last row at or before the sample.
    m : Manipulator, optional
        Default: the arm the plan describes.
    """
    from .plan import Plan, read_plan

    if not isinstance(plan, Plan):
        plan = read_plan(plan)
    m = plan.manipulator if m is None else m
    log = encoder_log if isinstance(encoder_log, EncoderLog) else read_encoder_log(encoder_log)
    drives = drive_log if isinstance(drive_log, DriveLog) else read_drive_log(drive_log)
    if drives.positions.shape[1] != m.axes:
        raise InputError(f"drive log: expected {m.axes} axes, got {drives.positions.shape[1]}")
    if len(log) == 0:
        raise InputError("encoder log: no samples")
    t = log.t_ns / 1e9
    feed_mm = counts_to_mm(m, drives.positions.astype(float))[:, -1]
    feed = np.interp(t, drives.t, feed_mm)
    row = np.clip(np.searchsorted(drives.t, t + 1e-12, side="right") - 1, 0, len(drives.t) - 1)
    return compare(m, plan, log.angles, feed, t=t, status=log.status, step=drives.step[row])


# ---------------------------------------------------------------------------------------------
# Statistics


@dataclass(frozen=True, eq=False)
class SectionErrors:
    """Per-section position error over a run (accepted samples only), mm; every array (N,).

    Attributes
    ----------
    max : numpy.ndarray
        Largest error of the section's distal joint point a_j.
    max_sample : numpy.ndarray of int
        Sample index of it.
    max_step : numpy.ndarray
        Plan position (steps) of it.
    rms, mean : numpy.ndarray
        Over the accepted samples.
    final : numpy.ndarray
        At the last accepted sample (the arm at the end of the run).
    max_angle_error : numpy.ndarray, shape (N, 2)
        Largest abs(yaw error), abs(pitch error) of every joint, rad.
    mean_angle_error : numpy.ndarray, shape (N, 2)
        Mean yaw and pitch error of every joint (a fixed offset shows here), rad.
    """

    max: np.ndarray
    max_sample: np.ndarray
    max_step: np.ndarray
    rms: np.ndarray
    mean: np.ndarray
    final: np.ndarray
    max_angle_error: np.ndarray
    mean_angle_error: np.ndarray


def section_errors(run: MeasuredRun) -> SectionErrors:
    """The maximum (and RMS, mean, final) position error of every section and the angle errors."""
    ok = run.ok
    e = run.position_error[ok]
    index = np.flatnonzero(ok)
    arg = np.argmax(e, axis=0)
    max_sample = index[arg]
    a = run.angle_error[ok]
    return SectionErrors(
        max=e.max(axis=0),
        max_sample=max_sample,
        max_step=run.step[max_sample],
        rms=np.sqrt(np.mean(e**2, axis=0)),
        mean=e.mean(axis=0),
        final=e[-1],
        max_angle_error=np.abs(a).max(axis=0),
        mean_angle_error=a.mean(axis=0),
    )


@dataclass(frozen=True, eq=False)
class AngleSeries:
    """The angles of every joint against the feed: planned per step, measured per sample.

    Attributes
    ----------
    planned_feed : numpy.ndarray (M,)
    planned : numpy.ndarray (M, N, 2), rad
    measured_feed : numpy.ndarray (K,)
    measured : numpy.ndarray (K, N, 2), rad (NaN where rejected)
    error : numpy.ndarray (K, N, 2), rad
    ok : numpy.ndarray (K,) of bool
    """

    planned_feed: np.ndarray
    planned: np.ndarray
    measured_feed: np.ndarray
    measured: np.ndarray
    error: np.ndarray
    ok: np.ndarray


def angles_vs_feed(run: MeasuredRun) -> AngleSeries:
    """The angles of all joints against the feed distance (mm), planned and measured."""
    return AngleSeries(
        planned_feed=run.planned_base,
        planned=run.planned_angles,
        measured_feed=run.feed,
        measured=run.measured_angles,
        error=run.angle_error,
        ok=run.ok,
    )


def summary_rows(run: MeasuredRun) -> list[dict]:
    """One row per section: position errors (mm) and its joint's angle errors (deg).

    Where the maximum was measured: ``max_in_step``, the plan step under way (step s moves the
    arm from arrangement s - 1 to s; 0 is the start), and ``max_at_s``, the time since the first
    sample; ``max_at_step`` is the plan position in fractional steps (``MeasuredRun.step``)."""
    e = section_errors(run)
    rows = []
    for j in range(run.sections):
        rows.append(
            {
                "section": j + 1,
                "max_error_mm": float(e.max[j]),
                "max_at_step": float(e.max_step[j]),
                "max_in_step": int(math.ceil(e.max_step[j] - 1e-9)),
                "max_at_s": float(run.t[e.max_sample[j]] - run.t[0]),
                "rms_error_mm": float(e.rms[j]),
                "final_error_mm": float(e.final[j]),
                "max_yaw_error_deg": math.degrees(e.max_angle_error[j, 0]),
                "max_pitch_error_deg": math.degrees(e.max_angle_error[j, 1]),
                "mean_yaw_error_deg": math.degrees(e.mean_angle_error[j, 0]),
                "mean_pitch_error_deg": math.degrees(e.mean_angle_error[j, 1]),
            }
        )
    return rows


_TABLE = (
    ("section", "section", "{:d}"),
    ("max_error_mm", "max mm", "{:.3f}"),
    ("max_in_step", "in step", "{:d}"),
    ("max_at_s", "at t s", "{:.2f}"),
    ("rms_error_mm", "rms mm", "{:.3f}"),
    ("final_error_mm", "final mm", "{:.3f}"),
    ("max_yaw_error_deg", "max yaw err deg", "{:.3f}"),
    ("max_pitch_error_deg", "max pitch err deg", "{:.3f}"),
    ("mean_yaw_error_deg", "mean yaw err deg", "{:+.3f}"),
    ("mean_pitch_error_deg", "mean pitch err deg", "{:+.3f}"),
)


def format_summary_table(rows: list[dict], *, markdown: bool = False) -> list[str]:
    """The rows of :func:`summary_rows` as aligned text lines, or as a Markdown table."""
    cells = [[fmt.format(r[key]) for key, _, fmt in _TABLE] for r in rows]
    names = [name for _, name, _ in _TABLE]
    if markdown:
        out = ["| " + " | ".join(names) + " |", "|" + "|".join("---:" for _ in names) + "|"]
        return out + ["| " + " | ".join(c) + " |" for c in cells]
    widths = [max(len(names[i]), *(len(c[i]) for c in cells)) for i in range(len(names))]
    line = "  ".join
    return [line(n.rjust(w) for n, w in zip(names, widths, strict=True))] + [
        line(v.rjust(w) for v, w in zip(c, widths, strict=True)) for c in cells
    ]


def summary_dict(run: MeasuredRun) -> dict:
    """The numbers of a run, JSON-ready: samples, rejections, per-section rows, the worst."""
    rows = summary_rows(run)
    worst = max(rows, key=lambda r: r["max_error_mm"])
    return {
        "samples": run.samples,
        "accepted": int(run.ok.sum()),
        "rejected": run.rejections(),
        "planned_steps": int(run.planned_base.shape[0]),
        "duration_s": float(run.t[-1] - run.t[0]) if run.samples else 0.0,
        "feed_travel_mm": float(np.nanmax(run.feed) - np.nanmin(run.feed)),
        "max_error_mm": worst["max_error_mm"],
        "max_error_section": worst["section"],
        "tip_final_error_mm": rows[-1]["final_error_mm"],
        "sections": rows,
    }
