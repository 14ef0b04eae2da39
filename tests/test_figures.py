"""The figures read as they should: tick labels apart, the step colours explained, the path and
every section visible, legends off the data, whole steps in the summary."""

import io

import matplotlib
import numpy as np
import pytest
from matplotlib.figure import Figure

from serpentine import demo, measured, plots, report_plots, scenarios
from serpentine.planner import Planner

matplotlib.use("Agg")


@pytest.fixture
def saved(monkeypatch):
    """Every figure saved while the fixture is active, drawn, before it is closed."""
    figures = []
    original = Figure.savefig

    def keep(self, *args, **kwargs):
        original(self, *args, **kwargs)
        figures.append(self)

    monkeypatch.setattr(Figure, "savefig", keep)
    return figures


@pytest.fixture(scope="module")
def helix_run():
    s = scenarios.get("helix")
    planner = Planner(s.manipulator, track_deviation=True)
    _, arrangements = s.run(planner)
    return s, planner, arrangements


@pytest.fixture(scope="module")
def measured_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    result = demo.run_demo(out, quick=True, executor="ideal-drives", stream=io.StringIO(), figures=False)
    return result.run, out


def _renderer(fig):
    """A renderer of the figure as drawn (closed figures have lost their canvas)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_renderer()


def _tick_gaps(ax3, name, renderer):
    """Pixels between neighbouring tick labels along the projected 3-D axis ``name``: the
    distance of their ticks on the screen less what the widest label takes along it."""
    from mpl_toolkits.mplot3d import proj3d

    axis = getattr(ax3, f"{name}axis")
    limits = [ax3.get_xlim(), ax3.get_ylim(), ax3.get_zlim()]
    k = "xyz".index(name)
    ticks = [t for t in axis.get_majorticklocs() if min(limits[k]) <= t <= max(limits[k])]
    points = []
    for t in ticks:
        at = [sum(lim) / 2 for lim in limits]
        at[k] = t
        x, y, _ = proj3d.proj_transform(*at, ax3.get_proj())
        points.append(ax3.transData.transform((x, y)))
    boxes = [t.get_window_extent(renderer) for t in axis.get_ticklabels() if t.get_visible() and t.get_text()]
    width, height = max(b.width for b in boxes), max(b.height for b in boxes)
    gaps = []
    for a, b in zip(points[:-1], points[1:], strict=True):
        d = np.asarray(b) - np.asarray(a)
        length = float(np.hypot(*d))
        gaps.append(length - abs(width * d[0] / length) - abs(height * d[1] / length))
    return gaps


@pytest.mark.parametrize("steps", [30, None], ids=["30 steps", "whole helix"])
def test_run_figure(helix_run, saved, tmp_path, steps):
    s, planner, arrangements = helix_run
    arrangements = arrangements[:steps]
    plots.plot_run(planner.path, arrangements, tmp_path / "run.png", targets=s.targets)
    (fig,) = saved
    renderer = _renderer(fig)
    ax3 = next(ax for ax in fig.axes if ax.name == "3d")
    # the 3-D panel's tick labels do not run into each other, on any axis
    for name in "xyz":
        gaps = _tick_gaps(ax3, name, renderer)
        assert gaps and min(gaps) > 4.0, (name, gaps)
    # a colour bar says which step each arrangement's colour is
    bars = [
        ax
        for ax in fig.axes
        if "step" in ax.get_ylabel() and ax not in (ax3,) and ax.get_label() == "<colorbar>"
    ]
    assert bars, [ax.get_label() for ax in fig.axes]
    lo, hi = bars[0].get_ylim()
    assert lo <= 1 and hi == pytest.approx(len(arrangements))
    # the path is drawn over the arrangements in both projections, so it shows
    for ax in fig.axes:
        lines = {line.get_label(): line for line in ax.get_lines()}
        if "path" in lines and ax is not ax3:
            others = [line.get_zorder() for line in ax.get_lines() if line.get_label().startswith("_")]
            assert lines["path"].get_zorder() > max(others)
    # the maximum does not hide the section that is the maximum
    dev = next(ax for ax in fig.axes if ax.get_xlabel() == "step")
    lines = {line.get_label(): line for line in dev.get_lines()}
    assert all(lines["max"].get_zorder() < lines[f"section {k}"].get_zorder() for k in range(1, 7))
    assert lines["max"].get_linewidth() > lines["section 6"].get_linewidth()


def _legend_boxes(fig, renderer):
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert legends
    return [legend.get_window_extent(renderer) for legend in legends]


@pytest.mark.parametrize("name", ["position_error", "joint_angles"])
def test_report_legends_cover_no_data(measured_run, saved, tmp_path, name):
    run, _ = measured_run
    draw = {
        "position_error": report_plots.plot_position_errors,
        "joint_angles": report_plots.plot_joint_angles,
    }
    draw[name](run, tmp_path / f"{name}.png")
    (fig,) = saved
    renderer = _renderer(fig)
    for legend in _legend_boxes(fig, renderer):
        for ax in fig.axes:
            assert not legend.overlaps(ax.get_window_extent(renderer)), (name, ax.get_title())


def test_arm_comparison_draws_no_row_that_repeats_another(measured_run, saved, tmp_path):
    run, _ = measured_run
    report_plots.plot_arm_comparison(run, tmp_path / "arm.png", magnify=1)
    (fig,) = saved
    titles = [ax.get_title() for ax in fig.axes]
    assert len(titles) == len(set(titles)) == 2
    report_plots.plot_arm_comparison(run, tmp_path / "arm.png", magnify=20)
    assert len(saved[1].axes) == 4


def test_summary_names_whole_steps(measured_run):
    run, out = measured_run
    rows = measured.summary_rows(run)
    e = measured.section_errors(run)
    for row, step in zip(rows, e.max_step, strict=True):
        assert isinstance(row["max_in_step"], int)
        assert row["max_in_step"] - 1 < step <= row["max_in_step"]  # the step under way
    table = measured.format_summary_table(rows, markdown=True)
    header = [c.strip() for c in table[0].strip("|").split("|")]
    column = header.index("in step")
    for line in table[2:]:
        assert "." not in line.strip("|").split("|")[column]
    text = (out / "summary.md").read_text()
    assert "| in step |" in text and "| at step |" not in text
    assert np.all(np.diff([r["section"] for r in rows]) == 1)
