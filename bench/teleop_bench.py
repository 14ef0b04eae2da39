"""The teleop benchmarks (issue 12 item 6) for bench/run.py: runs ``bench/teleop_bench`` (built from
bench/teleop_bench.cpp) and makes its table.

Rows per N (6 and 10): the input-to-first-set-point latency of the compute (one command through
the executor to the waypoint, p50 and p99), the whole period's cost (executor + the waypoint into
the set-point stream + that period's set-points) against the control period, and the velocity
continuity at constant input: the feed axis' slowest and fastest set-point velocity after the
start-up as a fraction of nominal (a stop and restart between periods would read near 0).
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

HEADER = ("what", "N", "p50", "p99", "max", "of period (p99)", "note")


def run(exe: Path, periods: int) -> list[dict]:
    """One JSON object per N from the bench binary."""
    if not exe.exists():
        raise SystemExit(f"bench: {exe} is missing (build the teleop_bench target, or drop --no-build)")
    command = [str(exe), "--periods", str(periods), "--json", "1"]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"bench: {exe} failed ({done.returncode}): {done.stderr.strip()}")
    return [json.loads(line) for line in done.stdout.splitlines() if line.strip()]


def _us(v: float) -> str:
    return f"{v:.1f} µs"


def report(results: list[dict], markdown) -> str:
    """The teleop table with its title and notes, as printed by run.py."""
    rows = []
    for r in results:
        n, period_us = str(r["sections"]), r["period_ms"] * 1e3
        rows.append(
            [
                "input → first set-point (compute)",
                n,
                _us(r["executor_p50_us"]),
                _us(r["executor_p99_us"]),
                "",
                f"{r['executor_p99_us'] / period_us:.2e}",
                "command → executor period → waypoint",
            ]
        )
        rows.append(
            [
                "per-period cost",
                n,
                _us(r["period_p50_us"]),
                _us(r["period_p99_us"]),
                _us(r["period_max_us"]),
                f"{r['period_p99_us'] / period_us:.2e}",
                f"executor + stream push + {r['setpoints_per_period']} set-points; {r['refused']} refused",
            ]
        )
        rows.append(
            [
                "velocity continuity (feed)",
                n,
                "",
                "",
                "",
                "",
                f"slowest {r['feed_slowest'] / r['feed_nominal']:.2f}, fastest "
                f"{r['feed_fastest'] / r['feed_nominal']:.2f} of nominal {r['feed_nominal']:.0f} counts/s",
            ]
        )
    first = results[0] if results else {"period_ms": 50, "periods": 0, "setpoints_per_period": 0}
    title = (
        f"Teleop (issue 12): executor + set-point stream, constant stick (full feed, yaw 0.3, pitch -0.2), "
        f"period {first['period_ms']:g} ms, {first['setpoints_per_period']} set-points per period"
    )
    notes = (
        f"{first['periods']} timed periods per N after 100 of start-up, steady_clock. 'of period' = p99 over "
        "the control period. Velocity continuity: the feed axis' velocity at every set-point after the "
        "start-up over nominal (tip_speed in counts/s); the base's share of a steered step varies, so the "
        "feed follows it above and below nominal, but never stops between periods."
    )
    return "\n".join([title, "", markdown(HEADER, rows), "", notes])
