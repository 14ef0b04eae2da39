"""Figures of follow-the-leader runs (matplotlib, written to files; no screen needed)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .planner import Arrangement

__all__ = ["plot_run"]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_run(
    path: np.ndarray,
    arrangements: Sequence[Arrangement],
    out: str | Path,
    *,
    title: str = "",
    targets: np.ndarray | None = None,
    every: int | None = None,
    chamber=None,
) -> Path:
    """Save a figure of a run: the arrangements overlaid on the path in 3-D, its top (XY) and
    side (YZ) projections, and the chord deviation of every section per step.

    Parameters
    ----------
    path : (M, 3) array
        The path polyline, mm (the planner's ``path``).
    arrangements : sequence of Arrangement
    out : path of the image to write (PNG, PDF, SVG: by its suffix)
    title : str
    targets : (K, 3) array, optional
        Target points to mark.
    every : int, optional
        Draw every ``every``-th arrangement (default: about 25 of them).
    chamber : scenarios.Chamber, optional
        A wall with a hole to draw in the projections.
    """
    plt = _pyplot()
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    out = Path(out)
    arrangements = list(arrangements)
    every = every or max(1, len(arrangements) // 25)
    index = list(range(0, len(arrangements), every))
    if index[-1] != len(arrangements) - 1:
        index.append(len(arrangements) - 1)
    shown = [arrangements[i] for i in index]
    # Only the part of the path the arm has been on is worth drawing: not the rail far behind.
    y0 = min(a.joints[0, 1] for a in arrangements) - 50.0
    path = path[path[:, 1] >= y0] if np.any(path[:, 1] >= y0) else path
    # Arrangement k (0-based) is the arm after step k + 1; the colour says which step.
    cmap = plt.get_cmap("viridis")
    norm = Normalize(1, max(len(arrangements), 2))
    colours = [cmap(norm(i + 1)) for i in index]

    fig = plt.figure(figsize=(13, 10), layout="constrained")
    fig.suptitle(title or "follow-the-leader run")
    ax3 = fig.add_subplot(2, 2, 1, projection="3d")
    top = fig.add_subplot(2, 2, 2)
    side = fig.add_subplot(2, 2, 3)
    dev = fig.add_subplot(2, 2, 4)

    # The path goes on top of the arrangements (which lie on it), thin and dashed, so that
    # both show; the final arrangement is drawn over everything.
    path_style = dict(color="k", lw=0.9, ls=(0, (4, 3)), label="path", zorder=5)
    final_style = dict(color="crimson", lw=1.8, label="final arrangement", zorder=6)
    for ax, (i, j, names) in (
        (top, (1, 0, ("y (mm, along the rail)", "x (mm)"))),
        (side, (1, 2, ("y (mm, along the rail)", "z (mm, up)"))),
    ):
        for a, c in zip(shown, colours, strict=True):
            ax.plot(a.joints[:, i], a.joints[:, j], "-o", color=c, lw=1, ms=2.5, zorder=2)
        ax.plot(path[:, i], path[:, j], **path_style)
        ax.plot(arrangements[-1].joints[:, i], arrangements[-1].joints[:, j], "-o", ms=4, **final_style)
        if targets is not None:
            ax.plot(targets[:, i], targets[:, j], "x", color="darkorange", ms=5, label="targets", zorder=4)
        if chamber is not None:
            lo, hi = chamber.centre[j] - chamber.radius, chamber.centre[j] + chamber.radius
            span = ax.get_ylim()
            ax.plot([chamber.wall_y] * 2, [span[0], lo], color="k", lw=4, label="wall")
            ax.plot([chamber.wall_y] * 2, [hi, span[1]], color="k", lw=4)
        ax.set_xlabel(names[0])
        ax.set_ylabel(names[1])
        ax.grid(True, alpha=0.3)
    top.set_title("top view (XY), axes not to scale")
    side.set_title("side view (YZ), axes not to scale")

    for a, c in zip(shown, colours, strict=True):
        ax3.plot(a.joints[:, 0], a.joints[:, 1], a.joints[:, 2], "-o", color=c, lw=1, ms=2)
    ax3.plot(path[:, 0], path[:, 1], path[:, 2], **path_style)
    last = arrangements[-1].joints
    ax3.plot(last[:, 0], last[:, 1], last[:, 2], "-o", ms=3, **final_style)
    ax3.set_title(f"{len(shown)} of {len(arrangements)} arrangements on the path")
    lo, hi = np.vstack([path, last]).min(axis=0), np.vstack([path, last]).max(axis=0)
    extent = np.maximum(hi - lo, 1.0)
    box = np.maximum(extent, 0.4 * extent.max())  # thin dimensions stay readable
    ax3.set_box_aspect(box)
    # Few ticks on a short axis, so that its labels do not run into each other.
    for axis, length, name in zip((ax3.xaxis, ax3.yaxis, ax3.zaxis), box / box.max(), "xyz", strict=True):
        axis.set_major_locator(plt.MaxNLocator(nbins=max(2, int(round(5 * length))), steps=[1, 2, 5, 10]))
        axis.set_label_text(f"{name} (mm)")
        axis.labelpad = 8
    ax3.tick_params(labelsize=7, pad=1)
    fig.colorbar(
        ScalarMappable(norm=norm, cmap=cmap),
        ax=ax3,
        shrink=0.75,
        pad=0.12,
        label="step (arrangement after it)",
    )

    d = np.array([a.deviation for a in arrangements])
    steps = np.arange(1, len(arrangements) + 1)
    if np.all(np.isnan(d)):
        dev.text(0.5, 0.5, "deviation not tracked", ha="center", va="center", transform=dev.transAxes)
    else:
        # the maximum as a wide pale band under the sections, so that none of them is hidden
        dev.plot(
            steps, np.nanmax(d, axis=1), color="0.75", lw=6, solid_capstyle="butt", label="max", zorder=1
        )
        for k in range(d.shape[1]):
            dev.plot(steps, d[:, k], lw=1.1, label=f"section {k + 1}", zorder=2)
        dev.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, borderaxespad=0)
    dev.set_xlabel("step")
    dev.set_ylabel("chord deviation from the path (mm)")
    dev.set_title("deviation of every section per step")
    dev.grid(True, alpha=0.3)
    handles, labels = top.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8, frameon=False)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
