"""The demo's report: what :func:`serpentine.demo.run_demo` returns (:class:`DemoResult`, with
the terminal summary) and the words of ``summary.md``."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..manipulator import Manipulator
from .executors import Execution
from .world import Imperfections

__all__ = ["DemoResult"]


@dataclass(eq=False)
class DemoResult:
    """What :func:`run_demo` made.

    Attributes
    ----------
    out : Path
        The report folder.
    files : dict of str -> Path
        Every file of the report, by what it is.
    summary : dict
        The numbers (``summary.json``).
    run : serpentine.measured.MeasuredRun
    execution : Execution
    timings : dict of str -> float
        Wall time of every stage, s.
    """

    out: Path
    files: dict[str, Path]
    summary: dict
    run: object
    execution: Execution
    timings: dict[str, float]

    def lines(self) -> list[str]:
        """The terminal summary."""
        s = self.summary
        m = s["measured"]
        rows = [
            ("scenario", f"{s['scenario']}: {s['description']}"),
            ("arm", s["arm"]),
            ("executor", s["executor"]["label"]),
            ("plan", f"{s['plan']['steps']} steps after step 0 (the start), {_plan_motion(s['plan'])}"),
            (
                "encoder samples",
                f"{m['samples']} every {s['encoder_period_s'] * 1e3:g} ms, {m['accepted']} accepted, "
                f"{sum(m['rejected'].values())} rejected"
                + (f" ({', '.join(f'{k} {v}' for k, v in m['rejected'].items())})" if m["rejected"] else ""),
            ),
            ("motion", _executed(s["motion"])),
            ("joints", f"within {s['motion']['max_joint_deviation_mm']:.3f} mm of the path"),
            ("max error", f"{m['max_error_mm']:.3f} mm (section {m['max_error_section']})"),
            ("per section", " ".join(f"{r['max_error_mm']:.2f}" for r in m["sections"]) + " mm (max)"),
            ("tip at the end", f"{m['tip_final_error_mm']:.3f} mm"),
            (
                "wall time",
                f"{self.timings['total']:.1f} s ("
                + ", ".join(f"{k} {v:.1f}" for k, v in self.timings.items() if k != "total")
                + ")",
            ),
            ("report", str(self.out)),
        ]
        width = max(len(k) for k, _ in rows)
        return [f"{k:<{width}}  {v}" for k, v in rows]


def _plan_motion(plan: dict) -> str:
    if plan["motion"] == "continuous":
        return f"{plan['duration_s']:.2f} s of continuous motion ({plan['stop_and_go_s']:.2f} s stop-and-go)"
    return f"{plan['duration_s']:.2f} s of stop-and-go motion"


def _executed(motion: dict) -> str:
    toppra = (
        f" ({motion['ratio_to_toppra']:.2f}x toppra's optimum {motion['toppra_s']:.2f} s)"
        if motion["toppra_s"]
        else " (toppra not installed: no optimum to compare)"
    )
    return (
        f"{motion['executed_s']:.2f} s until every step completed{toppra}, "
        f"{motion['axis_stops']} axis stops mid-path"
    )


def imperfections_json(imp: Imperfections, m: Manipulator) -> dict:
    d = asdict(imp)
    d["encoder_faults"] = [asdict(f) for f in imp.encoder_faults]
    d["cable_stiffness_n_per_mm"] = imp.cable_stiffness(m)[:, 0].tolist()
    d["assembly_offsets_deg"] = np.degrees(imp.assembly_offsets(m)).tolist()
    return d


def markdown(summary: dict, run, imp: Imperfections, m: Manipulator, execution: Execution, sampler) -> str:
    from ..measured import format_summary_table, summary_rows

    s = summary
    meas = s["measured"]
    lines = [
        f"# serpentine demo: {s['scenario']}",
        "",
        f"{s['description']}; arm {s['arm']}.",
        "",
        "## What ran",
        "",
        f"- plan: `{s['plan']['file']}`, {s['plan']['steps']} steps after step 0 (the start), "
        f"{_plan_motion(s['plan'])}, base travel {s['plan']['base_travel_mm']:.1f} mm",
        f"- execution: **{execution.label}**: {execution.description}",
        f"- motion: the plan moves {s['motion']['plan'].replace('_', ' ')} "
        f"({s['motion']['planned_s']:.2f} s planned; {s['motion']['stop_and_go_planned_s']:.2f} s "
        f"stop and go); the drives took **{_executed(s['motion'])}**; every joint within "
        f"**{s['motion']['max_joint_deviation_mm']:.3f} mm** of the follow-the-leader path (the drives' "
        "positions every 30 ms through the cable inverse and the forward kinematics); "
        f"axis stops mid-path: {s['motion']['axis_stops']} ({s['motion']['axes_stopping']} of "
        f"{m.axes} axes; an axis at rest between two stretches of motion in the same direction, "
        f"from the drives' positions every {s['motion']['sample_period_s'] * 1e3:g} ms: "
        f"{s['motion']['rest']}); peak velocities "
        f"{s['motion']['peak_cable_velocity_mm_s']:.2f} mm/s (cables), "
        f"{s['motion']['peak_feed_velocity_mm_s']:.2f} mm/s (feed)",
    ]
    lines += [f"  - {note}" for note in execution.notes]
    if not execution.over_can:
        lines.append("  - **No CAN frames were exchanged in this run.**")
    lines += [
        f"- the simulated arm, driven by the drives' positions every {s['encoder_period_s'] * 1e3:g} ms:",
    ]
    lines += [f"  - {line}" for line in imp.lines(m, meas["samples"])]
    rejected = ", ".join(f"{k} {v}" for k, v in meas["rejected"].items()) or "none"
    lines += [
        f"- encoders: the real sampler on the simulated chain, {meas['samples']} samples over "
        f"{s['simulated_time_s']:.2f} s of simulated time; {meas['accepted']} accepted, "
        f"rejected: {rejected}; {s['sampler']['events']} faulty reads in all (recovered ones "
        f"included), {s['sampler']['overruns']} overruns",
        "",
        "## Measured against ideal",
        "",
        f"Largest position error **{meas['max_error_mm']:.3f} mm** (section {meas['max_error_section']}); "
        f"the tip is {meas['tip_final_error_mm']:.3f} mm from where the plan puts it at the end. "
        "Position error of section j: distance of the measured joint point a_j (its distal end) from the "
        "ideal one, by forward kinematics of the encoder angles and the feed drive's position, against "
        "the planned arrangement at the same feed. Rejected samples are left out.",
        "",
    ]
    lines += format_summary_table(summary_rows(run), markdown=True)
    lines += [
        "",
        "*in step*: the plan step under way when the maximum was measured (step s moves the arm "
        "from arrangement s - 1 to s); *at t s*: its time from the first sample.",
    ]
    lines += ["", "## Figures", ""]
    for key, name in s["files"].items():
        if key.startswith("figure: "):
            lines += [f"### {key[8:].capitalize()}", "", f"![{key[8:]}]({name})", ""]
    lines += ["## Files", ""]
    lines += [f"- `{name}`: {key}" for key, name in s["files"].items()]
    lines += [
        "",
        "## Wall time",
        "",
        ", ".join(f"{k} {v:.2f} s" for k, v in s["timings_s"].items()),
        "",
    ]
    return "\n".join(lines)
