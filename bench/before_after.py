"""The same Python benchmark rows on two installed builds of serpentine, in one run, and one table
of their ratios (issue 9: "same or better speed, bench before and after, in one run").

    python bench/before_after.py --before /tmp/old-venv/bin/python [--after .venv/bin/python]

Each interpreter runs this file with ``--measure`` in a scratch folder outside the checkout (so
that ``import serpentine`` is the build installed in that environment, not the source tree) and
prints its rows as JSON; this process prints the markdown table: per row the median time of one
operation before and after, and after / before (below 1: faster). The rows use only the public
API both builds share: the manipulator (constructed, and loaded from its TOML file), one planner
step, a whole follow of the helix, its plan file written and read back, history writes (one
durable transaction per step), and ``serpentine-can run --dry-run`` of that plan (the executable
next to each interpreter: plan reader, controller and simulated drives in C++). The before
build is an older commit installed into a throwaway venv, e.g.::

    git archive 1ffd207 | tar -x -C /tmp/old && python3 -m venv /tmp/venv
    /tmp/venv/bin/pip install /tmp/old

Nothing here asserts a timing.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _median_s(call, repeats: int, calls: int = 1) -> float:
    """Median over ``repeats`` batches (after one warm-up) of the time of one call, s."""
    times = []
    for batch in range(repeats + 1):
        start = time.perf_counter_ns()
        for _ in range(calls):
            call()
        if batch:
            times.append((time.perf_counter_ns() - start) / calls * 1e-9)
    return statistics.median(times)


def measure(repeats: int) -> dict[str, float]:
    """Every row, in this interpreter's serpentine: seconds per operation."""
    with tempfile.TemporaryDirectory(prefix="serpentine-before-after-") as scratch:
        return _rows(Path(scratch), repeats)


def _rows(scratch: Path, repeats: int) -> dict[str, float]:
    import serpentine
    from serpentine import plan as splan
    from serpentine import scenarios
    from serpentine.can.history import History
    from serpentine.manipulator import Manipulator
    from serpentine.planner import Planner

    rows: dict[str, float] = {"version": serpentine.__file__}  # type: ignore[dict-item]
    rows["Manipulator() (the prototype)"] = _median_s(Manipulator, repeats, calls=200)
    toml = scratch / "arm.toml"
    toml.write_text(Manipulator().to_toml(), encoding="utf-8")
    rows["Manipulator.from_toml"] = _median_s(lambda: Manipulator.from_toml(toml), repeats, calls=50)

    planner = Planner(Manipulator())
    yaw = [1e-4]

    def steer() -> None:  # alternating yaw: the arm stays near straight however many calls
        yaw[0] = -yaw[0]
        planner.steer_relative(yaw[0], 0.0, 0.01)

    rows["Planner.steer_relative (the prototype)"] = _median_s(steer, repeats, calls=2000)
    scenario = scenarios.get("helix")
    rows["follow of the helix (Scenario.run)"] = _median_s(scenario.run, max(3, repeats // 3))
    _, arrangements = scenario.run()
    path = scratch / "helix.plan"
    rows["write_plan, helix (201 steps)"] = _median_s(
        lambda: splan.write_plan(path, scenario.manipulator, arrangements), repeats
    )
    rows["read_plan, helix (201 steps)"] = _median_s(lambda: splan.read_plan(path), repeats)
    plan = splan.read_plan(path)
    text = path.read_text(encoding="utf-8")

    def history_writes() -> None:
        db = scratch / "history.sqlite"
        for suffix in ("", "-wal", "-shm"):
            Path(f"{db}{suffix}").unlink(missing_ok=True)
        with History(db) as h:
            h.begin_run(plan, str(path), text)
            for step in range(1, 21):
                h.insert_step(plan, step, time.time(), 0.1 * step)

    per_run = _median_s(history_writes, max(3, repeats // 3))
    rows["history: begin_run + 20 insert_step, per step"] = per_run / 21
    executable = Path(sys.executable).parent / "serpentine-can"
    if executable.is_file():
        dry_run = [str(executable), "run", str(path), "--dry-run", str(scratch / "dry.log")]
        rows["serpentine-can run --dry-run, helix (process)"] = _median_s(
            lambda: subprocess.run(dry_run, capture_output=True, check=True), max(3, repeats // 3)
        )
    return rows


def _measured(python: str, repeats: int) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as cwd:
        result = subprocess.run(
            [python, str(Path(__file__).resolve()), "--measure", "--repeats", str(repeats)],
            cwd=cwd,
            capture_output=True,
            text=True,
        )
    if result.returncode != 0:
        raise SystemExit(f"{python}: the measurement failed:\n{result.stderr}")
    return json.loads(result.stdout)


def _time(s: float) -> str:
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6)):
        if s >= scale:
            return f"{s / scale:.3g} {unit}"
    return f"{s * 1e9:.3g} ns"


def table(before: dict[str, float], after: dict[str, float]) -> str:
    lines = ["| row | before | after | after / before |", "|---|---:|---:|---:|"]
    for name, old in before.items():
        if name == "version" or name not in after:
            continue
        lines.append(f"| {name} | {_time(old)} | {_time(after[name])} | {after[name] / old:.2f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--before", metavar="PYTHON", help="the interpreter of the older build")
    p.add_argument("--after", metavar="PYTHON", default=sys.executable, help="the newer (default: this one)")
    p.add_argument("--repeats", type=int, default=9, help="timed batches per row (default 9)")
    p.add_argument("--rounds", type=int, default=3, help="alternating runs of each build (default 3)")
    p.add_argument("--measure", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.measure:
        print(json.dumps(measure(args.repeats)))
        return 0
    if args.before is None:
        p.error("expected --before PYTHON (the interpreter of the build to compare with)")
    # Alternating (before, after, before, ...) and the best of the rounds, so that a burst of
    # load on a shared machine does not land on one build only.
    runs = {"before": [], "after": []}
    for _ in range(args.rounds):
        for name, python in (("before", args.before), ("after", args.after)):
            print(f"measuring {name}: {python}", file=sys.stderr)
            runs[name].append(_measured(python, args.repeats))
    best = {
        name: {k: (min(r[k] for r in rs) if k != "version" else rs[0][k]) for k in rs[0]}
        for name, rs in runs.items()
    }
    print(f"before: {best['before']['version']}\nafter:  {best['after']['version']}\n")
    print(table(best["before"], best["after"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
