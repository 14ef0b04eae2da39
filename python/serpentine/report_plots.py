"""Figures of a measured run against its plan (matplotlib Agg, written to files; no screen needed).

Every figure takes a :class:`~serpentine.measured.MeasuredRun`; lengths are in mm and angles in
degrees. :func:`save_report_figures` writes all of them into a folder.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .measured import MeasuredRun, angles_vs_feed, section_errors

__all__ = [
    "plot_arm_comparison",
    "plot_position_errors",
    "plot_joint_angles",
    "plot_max_errors",
    "plot_axis_velocities",
    "save_report_figures",
    "default_steps",
    "REPORT_FIGURES",
]

#: File name of every figure :func:`save_report_figures` writes, by key.
REPORT_FIGURES = {
    "arm": "arm_ideal_vs_measured.png",
    "position_error": "position_error.png",
    "joint_angles": "joint_angles.png",
    "max_error": "max_error.png",
}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _section_colours(plt, n: int):
    return plt.cm.viridis(np.linspace(0.0, 0.9, n)) if n > 10 else [plt.cm.tab10(k) for k in range(n)]


def _rejected_rug(ax, x, ok, label="rejected sample"):
    """Short ticks along the bottom of ``ax`` where samples were rejected."""
    bad = ~ok
    if bad.any():
        ax.plot(
            x[bad],
            np.zeros(int(bad.sum())),
            "|",
            color="red",
            ms=12,
            mew=1.5,
            transform=ax.get_xaxis_transform(),
            label=f"{label} ({int(bad.sum())})",
            clip_on=False,
        )


def default_steps(run: MeasuredRun, count: int = 4) -> list[int]:
    """``count`` step numbers spread over the run, the last one included."""
    last = int(round(float(np.nanmax(run.step[run.ok]))))
    return sorted({int(round(s)) for s in np.linspace(last / count, last, count)})


def plot_arm_comparison(
    run: MeasuredRun,
    out: str | Path,
    *,
    steps: list[int] | None = None,
    magnify: float | None = None,
    title: str = "",
) -> Path:
    """Ideal and measured arm at a few steps in the top (XY) and side (YZ) projections.

    The upper row is to true size; the lower row draws the measured arm with its deviation from
    the ideal one magnified (``magnify``, default so that the largest error shows as about 15 %
    of the arm's width in the figure), since errors of millimetres vanish at the scale of a metre.
    """
    plt = _pyplot()
    out = Path(out)
    steps = default_steps(run) if steps is None else list(steps)
    samples = [run.sample_at_step(s) for s in steps]
    ideal = run.ideal_joints[samples]
    measured = run.measured_joints[samples]
    worst = float(np.nanmax(np.linalg.norm(measured - ideal, axis=-1)))
    if magnify is None:
        span = float(np.ptp(np.concatenate(list(ideal)), axis=0)[[0, 2]].max())
        magnify = max(1.0, round(0.15 * max(span, 50.0) / max(worst, 1e-6)))
    colours = plt.cm.plasma(np.linspace(0.0, 0.8, len(steps)))

    # The magnified row only when it magnifies: at x1 it would repeat the true-size row.
    scales = (1.0, magnify) if magnify > 1 else (1.0,)
    fig, axes = plt.subplots(
        len(scales), 2, figsize=(13, 2.0 + 4.5 * len(scales)), squeeze=False, layout="constrained"
    )
    fig.suptitle(title or "ideal (planned) and measured arm")
    views = ((1, 0, "top view (XY)", "x (mm)"), (1, 2, "side view (YZ)", "z (mm, up)"))
    for row, scale in enumerate(scales):
        for col, (i, j, name, ylabel) in enumerate(views):
            ax = axes[row, col]
            for s, k, a, b, c in zip(steps, samples, ideal, measured, colours, strict=True):
                shown = a + scale * (b - a)
                ax.plot(a[:, i], a[:, j], "-o", color=c, lw=1.6, ms=3, label=f"step {s}: ideal")
                ax.plot(
                    shown[:, i],
                    shown[:, j],
                    "--s",
                    color=c,
                    lw=1.2,
                    ms=3,
                    mfc="none",
                    label=f"step {s}: measured (sample {k})",
                )
            ax.set_xlabel("y (mm, along the rail)")
            ax.set_ylabel(ylabel)
            what = "deviation true size" if row == 0 else f"deviation magnified x{magnify:g}"
            ax.set_title(f"{name}, {what}; axes not to scale")
            ax.grid(True, alpha=0.3)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(steps), fontsize=8, frameon=False)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def plot_position_errors(run: MeasuredRun, out: str | Path, *, title: str = "") -> Path:
    """Position error of every section's distal joint against the plan position (steps)."""
    plt = _pyplot()
    out = Path(out)
    n = run.sections
    colours = _section_colours(plt, n)
    fig, ax = plt.subplots(figsize=(12, 5.5), layout="constrained")
    for j in range(n):
        ax.plot(run.step, run.position_error[:, j], lw=1.1, color=colours[j], label=f"section {j + 1}")
    _rejected_rug(ax, run.step, run.ok)
    ax.set_xlabel("step (fraction: progress through the step, from the feed)")
    ax.set_ylabel("position error |a_j measured - a_j ideal| (mm)")
    ax.set_title(title or "position error of every section's distal joint")
    ax.set_xlim(float(np.nanmin(run.step)), float(np.nanmax(run.step)))
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    # outside the axes, so that it covers no data: every section's error spans the whole run
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def plot_joint_angles(run: MeasuredRun, out: str | Path, *, title: str = "") -> Path:
    """Yaw and pitch of every joint against the feed: planned (lines) and measured (dots), and
    the measured - planned error below."""
    plt = _pyplot()
    out = Path(out)
    series = angles_vs_feed(run)
    n = run.sections
    colours = _section_colours(plt, n)
    deg = 180.0 / math.pi
    fig, axes = plt.subplots(2, 2, figsize=(13, 9.5), sharex=True, layout="constrained")
    fig.suptitle(title or "joint angles against the feed distance")
    ok = series.ok
    for col, axis_name in enumerate(("yaw alpha", "pitch theta")):
        top, bottom = axes[0, col], axes[1, col]
        for j in range(n):
            top.plot(
                series.planned_feed,
                series.planned[:, j, col] * deg,
                "-",
                color=colours[j],
                lw=1.4,
            )
            top.plot(
                series.measured_feed[ok],
                series.measured[ok, j, col] * deg,
                ".",
                color=colours[j],
                ms=2.5,
            )
            bottom.plot(
                series.measured_feed,
                series.error[:, j, col] * deg,
                "-",
                color=colours[j],
                lw=1.0,
            )
        _rejected_rug(bottom, series.measured_feed, ok)
        top.set_title(f"{axis_name}: planned (lines) and measured (dots)")
        top.set_ylabel(f"{axis_name} (deg)")
        bottom.set_title(f"{axis_name}: measured - planned")
        bottom.set_ylabel(f"{axis_name} error (deg)")
        bottom.set_xlabel("feed: base displacement along the rail (mm)")
        for ax in (top, bottom):
            ax.grid(True, alpha=0.3)
    # One legend for all four panels, below them: a colour per joint, then what the marks are.
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=colours[j], lw=2, label=f"joint {j + 1}") for j in range(n)]
    handles += [
        Line2D([], [], color="0.3", lw=1.4, label="planned"),
        Line2D([], [], color="0.3", ls="none", marker=".", ms=6, label="measured"),
    ]
    rejected = int((~ok).sum())
    if rejected:
        handles.append(
            Line2D(
                [],
                [],
                color="red",
                ls="none",
                marker="|",
                ms=10,
                mew=1.5,
                label=f"rejected sample ({rejected})",
            )
        )
    fig.legend(
        handles=handles, loc="outside lower center", ncol=min(len(handles), 10), fontsize=8, frameon=False
    )
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def plot_max_errors(run: MeasuredRun, out: str | Path, *, title: str = "") -> Path:
    """Bar chart per section: the maximum, RMS and final position error (mm)."""
    plt = _pyplot()
    out = Path(out)
    e = section_errors(run)
    n = run.sections
    x = np.arange(1, n + 1)
    width = 0.27
    fig, ax = plt.subplots(figsize=(max(7.0, 0.9 * n + 3), 5), layout="constrained")
    bars = ax.bar(x - width, e.max, width, label="maximum", color="tab:red")
    ax.bar(x, e.rms, width, label="RMS", color="tab:blue")
    ax.bar(x + width, e.final, width, label="at the end of the run", color="tab:gray")
    for rect, value in zip(bars, e.max, strict=True):
        ax.annotate(
            f"{value:.2f}",
            (rect.get_x() + rect.get_width() / 2, rect.get_height()),
            ha="center",
            va="bottom",
            fontsize=8,
        )
    ax.set_xticks(x, [f"{k}" for k in x])
    ax.set_xlabel("section (error of its distal joint point)")
    ax.set_ylabel("position error (mm)")
    ax.set_title(title or "position error per section over the run")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def plot_axis_velocities(
    t, velocity, out: str | Path, *, sections: int, stops=None, title: str = "", note: str = ""
) -> Path:
    """The velocity of every axis over time: the 3N cables (mm/s of length change, a colour per
    section, its three cables solid, dashed, dotted) above, the feed (mm/s of base displacement)
    below. ``t`` (K,) s, ``velocity`` (K, 3N+1) mm/s; ``stops`` (3N+1,) the stops mid-path of
    every axis, counted in the legend; ``note`` a line under the title."""
    plt = _pyplot()
    out = Path(out)
    t = np.asarray(t, dtype=float)
    v = np.asarray(velocity, dtype=float)
    colours = _section_colours(plt, sections)
    fig, (top, bottom) = plt.subplots(
        2, 1, figsize=(13, 8), sharex=True, layout="constrained", gridspec_kw={"height_ratios": [3, 1]}
    )
    fig.suptitle((title or "drive velocities over time") + (f"\n{note}" if note else ""))
    styles = ("-", "--", ":")
    for k in range(sections):
        for c in range(3):
            a = 3 * k + c
            label = f"section {k + 1}" if c == 0 else None
            top.plot(t, v[:, a], styles[c], color=colours[k], lw=0.9, label=label)
    feed = v.shape[1] - 1
    bottom.plot(t, v[:, feed], "-", color="0.2", lw=1.0, label="feed")
    if stops is not None:
        stops = np.asarray(stops)
        cable_stops = int(stops[:feed].sum())
        top.set_title(f"cables: length change rate ({cable_stops} stops mid-path over {feed} cables)")
        bottom.set_title(f"feed: base velocity ({int(stops[feed])} stops mid-path)")
    else:
        top.set_title("cables: length change rate")
        bottom.set_title("feed: base velocity")
    top.set_ylabel("cable velocity (mm/s)")
    bottom.set_ylabel("feed velocity (mm/s)")
    bottom.set_xlabel("time (s)")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
        ax.axhline(0.0, color="0.5", lw=0.6)
    top.legend(loc="upper right", fontsize=8, ncol=min(sections, 6))
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def save_report_figures(run: MeasuredRun, folder: str | Path, *, title: str = "") -> dict[str, Path]:
    """Write every figure of :data:`REPORT_FIGURES` into ``folder``; returns their paths by key."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    prefix = f"{title}: " if title else ""
    return {
        "arm": plot_arm_comparison(
            run, folder / REPORT_FIGURES["arm"], title=prefix + "ideal (planned) and measured arm"
        ),
        "position_error": plot_position_errors(
            run, folder / REPORT_FIGURES["position_error"], title=prefix + "position error per section"
        ),
        "joint_angles": plot_joint_angles(
            run, folder / REPORT_FIGURES["joint_angles"], title=prefix + "joint angles against the feed"
        ),
        "max_error": plot_max_errors(
            run, folder / REPORT_FIGURES["max_error"], title=prefix + "position error per section"
        ),
    }
