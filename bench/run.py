"""The benchmarks of issues 3 and 4 in one command: ``python bench/run.py``.

It builds ``bench/planner_bench.cpp`` and ``bench/can_bench.cpp`` (and serpentine-can for the
real-time row) with CMake (Release, ``-O3 -DNDEBUG``) into ``build/bench``, reusing a configure
that is already there, runs them, runs the Python benchmarks in this process and prints two
markdown tables to stdout, the planner's and CAN's, every number measured in this run (progress
goes to stderr):

- C++: per-step time of the geometric planner for N = 6, 10, 100, 1000 (``steer_relative`` with
  the yaw alternating +-1e-4 rad, median of repeated batches), per section, and after 1e5 steps of
  path against the start;
- Python: one ``Planner.advance`` for the same N, split into the compiled call, the arrays it
  copies out and the Python layer; every single-step method (advance, steer, steer_relative,
  move_tip_to, aim, retract(1)) at N = 10 against the 10 µs target; a whole ``Planner.follow``
  of the helix scenario per step;
- baselines on the same tip points (those of the geometric planner's run of the helix): our
  FABRIK (single forward pass, and full FABRIK with the base on the rail), the SLSQP numerical
  FTL, and pyfabrik's FABRIK, with time per step, tip error, the largest distance of a joint from
  the path, and how many times slower than the geometric planner they are in Python and in C++;
- the targets of the issue, PASS or FAIL;
- CAN (issue 4, ``bench/can_bench.py``, a second table): the compute time of one control cycle of
  the plan executor over a whole helix plan against 19 simulated drives in simulated time (median,
  p99, max, jitter, per phase), frames per plan step and per second, the bus load at 1 Mbit/s and
  500 kbit/s (nominal and worst-case stuff bits, over the run and in the busiest 100 ms window), and
  the real-time loop of ``serpentine-can`` against ``serpentine-can-sim`` over a socketpair;
- teleop (issue 12, ``bench/teleop_bench.py``, a third table): input-to-first-set-point latency and
  per-period cost of the teleop executor + set-point stream at N = 6 and 10, and velocity continuity.

Timings use ``time.perf_counter_ns`` and ``std::chrono::steady_clock``, warm-ups and medians. The
benchmarks only print: nothing here asserts a timing. The whole run takes well under a minute on
two cores, the CAN section about 15 s of it (a first build adds about a minute).

Options
-------
--build-dir DIR   CMake build directory (default: build/bench under the repository).
--no-build        Run the executables already built in the build directory.
--scenario NAME   Scenario whose geometric-planner tips the baselines follow (default: helix).
--tips T          Use the first T of those tip points (default: all of them; helix: 200).
--repeats R       Timed batches per measurement (default 21; C++ uses max(R, 31)).
--quick           A smoke run: fewer repeats, 40 tip points, 2e4 steps of path growth.
--json FILE       Also write every number measured to FILE.
--only SECTION    Run only this section: planner, can or teleop.
--skip SECTION    Leave this section out (planner, can or teleop).
--can-runs R      Timed runs of the whole plan in simulated time (default 11; --quick 3).
--can-scenario S  Scenario whose whole run is the CAN plan (default: helix).
--rt-steps K      Steps of that plan run in real time over a socketpair (default 20; 0: not run).
--rt-sched        Run that with serpentine-can --rt (mlockall, SCHED_FIFO).

pyfabrik (``pip install pyfabrik``) is optional: without it its row says how to install it.
"""

from __future__ import annotations

import argparse
import gc
import importlib.machinery
import json
import math
import os
import platform
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the bench's own modules, however run.py is loaded
from python_timing import (  # noqa: E402
    ADVANCE_STEP,
    SECTION_LENGTH,
    python_advance,
    python_follow,
    python_single_steps,
)

ROOT = Path(__file__).resolve().parent.parent
SECTIONS = (6, 10, 100, 1000)
PYFABRIK_TOLERANCE = 1e-9  # mm, the tolerance of our full FABRIK
PYFABRIK_TIME_LIMIT = 90  # s: pyfabrik's loop has no iteration limit of its own

# The targets.
CPP_STEP_TARGET_NS = 1000.0  # N = 10
PYTHON_STEP_TARGET_NS = 10_000.0  # N = 10, one step through the public Planner
LINEAR_EXPONENT_MAX = 1.1  # d log(time) / d log(N) from N = 100 to 1000
SLSQP_SPEEDUP_TARGET = 1e4


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


# -- serpentine -----------------------------------------------------------------------------------


def import_serpentine():
    """The in-tree package when its compiled module was built into it (``python/serpentine/_core``
    plus an extension suffix, e.g. by an in-tree CMake build), else the installed one. The
    committed ``python/serpentine/_core/`` folder holds only type stubs: taking the tree for it
    would import the stubs' folder as an empty namespace package in place of the module."""
    in_tree = ROOT / "python"
    compiled = [
        in_tree / "serpentine" / f"_core{suffix}" for suffix in importlib.machinery.EXTENSION_SUFFIXES
    ]
    if any(p.is_file() for p in compiled):
        sys.path.insert(0, str(in_tree))
    try:
        import serpentine
        import serpentine.baselines
        import serpentine.scenarios
    except ImportError as exc:
        sys.exit(
            f"bench: cannot import serpentine ({exc}).\n"
            "Install it first: pip install . (README, Install and first run)."
        )
    return serpentine


# -- C++ ------------------------------------------------------------------------------------------


def _cache_value(cache: Path, name: str) -> str | None:
    for line in cache.read_text().splitlines():
        key, _, value = line.partition("=")
        if key.split(":")[0] == name:
            return value
    return None


def build_cpp(build_dir: Path, targets: list[str], optional: tuple[str, ...] = ()) -> list[str]:
    """Configure (only when needed) and build ``targets`` (each must build) and ``optional`` ones
    (serpentine-can needs SQLite3); returns the optional targets that did not build."""
    if shutil.which("cmake") is None:
        sys.exit("bench: cmake not found (pip install cmake ninja, or apt-get install cmake)")
    cache = build_dir / "CMakeCache.txt"
    fresh = not cache.exists()
    if (
        fresh
        or _cache_value(cache, "SERPENTINE_BUILD_BENCH") != "ON"
        or (_cache_value(cache, "CMAKE_BUILD_TYPE") != "Release")
        or (optional and _cache_value(cache, "SERPENTINE_BUILD_EXECUTABLES") != "ON")
    ):
        command = ["cmake", "-S", str(ROOT), "-B", str(build_dir), "-DCMAKE_BUILD_TYPE=Release"]
        executables = "ON" if optional else "OFF"  # serpentine-can and serpentine-can-sim
        command += ["-DSERPENTINE_BUILD_BENCH=ON", f"-DSERPENTINE_BUILD_EXECUTABLES={executables}"]
        if fresh and shutil.which("ninja"):
            command += ["-G", "Ninja"]
        log(f"configure: {' '.join(command)}")
        _run(command)
    jobs = str(os.cpu_count() or 2)
    log(f"build: cmake --build {build_dir} --target {' '.join(targets)}")
    _run(["cmake", "--build", str(build_dir), "--target", *targets, "-j", jobs])
    failed = []
    for target in optional:
        log(f"build: cmake --build {build_dir} --target {target}")
        done = subprocess.run(
            ["cmake", "--build", str(build_dir), "--target", target, "-j", jobs],
            capture_output=True,
            text=True,
        )
        if done.returncode != 0:
            log(f"build: {target} did not build; its row is skipped")
            failed.append(target)
    return failed


def _run(command: list[str]) -> str:
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        sys.stderr.write(done.stdout + done.stderr)
        sys.exit(f"bench: {command[0]} failed ({done.returncode})")
    return done.stdout


def run_cpp(exe: Path, m, follow: dict[str, tuple[np.ndarray, float]], workdir: Path, args) -> dict:
    """Runs planner_bench --json; ``follow`` maps a name to (points, step), followed by the arm m."""
    if not exe.exists():
        sys.exit(f"bench: {exe} does not exist (run without --no-build)")
    # planner_bench makes the arm as Manipulator::uniform(N, L): equal sections, 30 deg limits.
    if np.ptp(m.length) > 0 or not np.allclose(m.angle_limits, math.radians(30.0)):
        sys.exit("bench: the scenario's arm is not uniform (equal sections, 30 deg limits): choose another")
    command = [str(exe), "--json", "--sections", ",".join(map(str, SECTIONS))]
    command += ["--follow-sections", str(m.sections), "--follow-length", repr(float(m.length[0]))]
    command += ["--length", str(SECTION_LENGTH), "--repeats", str(max(args.repeats, 31))]
    command += ["--growth-steps", str(args.growth_steps), "--growth-lengths", f"{SECTION_LENGTH:g},1000"]
    for name, (points, step) in follow.items():
        file = workdir / f"{name}.csv"
        np.savetxt(file, points, fmt="%.17g", delimiter=",")
        command += ["--follow", name, str(file), repr(step)]
    log("C++: planner_bench")
    return json.loads(_run(command))


# -- the same tip points for every method -------------------------------------------------------


def geometric_run(sp, m, tips: np.ndarray, step: float, repeats: int) -> dict:
    """The geometric planner through the tip points (one step each): its metrics and time per step."""
    from serpentine.baselines import baseline_path, distance_to_path

    times, arrangements = [], []
    for k in range(2 + repeats):
        p = sp.Planner(m, track_deviation=False)
        start = time.perf_counter_ns()
        arrangements = p.follow(tips, step)
        elapsed = time.perf_counter_ns() - start
        if k >= 2:
            times.append(elapsed / len(tips))
    if len(arrangements) != len(tips):
        raise RuntimeError(f"geometric planner took {len(arrangements)} steps for {len(tips)} tip points")
    joints = np.array([a.joints for a in arrangements])
    return {
        "ns": statistics.median(times),
        **_metrics(m, tips, joints, baseline_path(m, tips), distance_to_path),
    }


def _metrics(m, tips, joints, path, distance_to_path) -> dict:
    deviation = max(distance_to_path(joints[t], path[: t + 3]).max() for t in range(len(tips)))
    off_rail = np.hypot(joints[:, 0, 0], joints[:, 0, 2] - m.base_height)
    return {
        "tip_error": float(np.linalg.norm(joints[:, -1] - tips, axis=1).max()),
        "max_deviation": float(deviation),
        "base_off_rail": float(off_rail.max()),
    }


def baseline_rows(sp, m, tips: np.ndarray) -> dict[str, dict]:
    """Our three baselines; time per step is the mean of their per-step wall times."""
    from serpentine import baselines

    out = {}
    for name in ("fabrik_forward_pass", "fabrik", "numerical_ftl"):
        method = baselines.METHODS[name]
        method(m, tips[:5])  # warm-up
        log(f"Python: baseline {name} on {len(tips)} tip points")
        r = method(m, tips)
        out[name] = {
            "ns": float(r.seconds.mean() * 1e9),
            "tip_error": float(r.tip_error.max()),
            "max_deviation": float(r.max_deviation.max()),
            "base_off_rail": float(r.base_off_rail.max()),
            "limit_violations": int(r.limit_violations),
            "converged": int(r.converged.sum()),
            "iterations_mean": float(r.iterations.mean()),
        }
    return out


def pyfabrik_row(sp, m, tips: np.ndarray, base: np.ndarray) -> dict:
    """pyfabrik's Fabrik3D with the same link lengths, moved to every tip point in turn.

    pyfabrik holds its root fixed and knows no rail, path or joint limits. Its root is carried
    along the rail by the feed of the geometric planner's run (the arm rides on the base, so the
    chain is solved relative to the base joint); every move starts from the previous solution.
    """
    try:
        import pyfabrik
        import vectormath
    except ImportError:
        log("Python: pyfabrik is not installed (pip install pyfabrik): its row is skipped")
        return {"missing": "pyfabrik is not installed: pip install pyfabrik"}
    from serpentine.baselines import baseline_path, distance_to_path

    class Vector3(vectormath.Vector3):
        """vectormath 0.2.2's __array_wrap__ predates numpy 2, which then hands pyfabrik bare
        ndarrays (no ``.length``); this one keeps 3-vectors as vectors under numpy 1 and 2."""

        def __array_wrap__(self, array, context=None, return_scalar=False):
            return array.view(Vector3) if array.shape == (3,) else array.view(np.ndarray)

    start_joints = sp.forward_kinematics(m, np.zeros((m.sections, 2)), 0.0)
    root = start_joints[0]
    chain = pyfabrik.Fabrik3D([Vector3(*(p - root)) for p in start_joints], tolerance=PYFABRIK_TOLERANCE)
    if not np.allclose(chain.lengths, m.length, rtol=0, atol=1e-12):
        raise RuntimeError(f"pyfabrik link lengths {chain.lengths}, expected {m.length}")
    log(f"Python: pyfabrik on {len(tips)} tip points")
    joints = np.empty((len(tips), m.sections + 1, 3))
    seconds, iterations = np.empty(len(tips)), np.empty(len(tips))

    def timeout(signum, frame):
        raise TimeoutError

    t = 0
    previous = signal.signal(signal.SIGALRM, timeout)
    signal.alarm(PYFABRIK_TIME_LIMIT)
    try:
        for t, (tip, b) in enumerate(zip(tips, base, strict=True)):
            rail = np.array([0.0, b, m.base_height])
            target = Vector3(*(tip - rail))
            start = time.perf_counter_ns()
            iterations[t] = chain.move_to(target)
            seconds[t] = (time.perf_counter_ns() - start) * 1e-9
            joints[t] = np.array(chain.joints, dtype=float) + rail
    except TimeoutError:
        return {"missing": f"pyfabrik did not finish within {PYFABRIK_TIME_LIMIT} s (stopped at tip {t})"}
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    angles = [sp.joints_to_angles(m, j, tolerance=1e-9) for j in joints]
    return {
        "ns": float(seconds.mean() * 1e9),
        **_metrics(m, tips, joints, baseline_path(m, tips), distance_to_path),
        "limit_violations": sum(sp.check_limits(m, q) is not None for q in angles),
        "iterations_mean": float(iterations.mean()),
        "version": getattr(pyfabrik, "__version__", _dist_version("pyfabrik")),
    }


def _dist_version(name: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(name)
    except PackageNotFoundError:
        return "?"


# -- the table ------------------------------------------------------------------------------------


def fmt_time(ns: float) -> str:
    if ns >= 1e6:
        return f"{ns / 1e6:.3g} ms"
    if ns >= 1e3:
        return f"{ns / 1e3:.3g} µs"
    return f"{ns:.3g} ns"


def fmt_mm(v: float | None) -> str:
    if v is None:
        return ""
    return "0" if v == 0 else f"{v:.2g}"


def _sci(v: float) -> str:
    mantissa, exponent = f"{v:.2e}".split("e")
    return f"{float(mantissa):g}e{int(exponent)}"


def fmt_ratio(r: float) -> str:
    return f"×{r:.3g}" if r < 1e3 else f"×{_sci(r)}"


def check(ok: bool) -> str:
    return "**PASS**" if ok else "**FAIL**"


HEADER = ("measurement", "N", "time / step", "/ section", "tip error mm", "max dev mm", "ratio", "note")


def build_table(cpp: dict, py: dict, settings: dict) -> tuple[list[list[str]], dict[str, bool]]:
    """The rows of the table (columns as HEADER) and the verdict on every target of the issue."""
    rows: list[list[str]] = []

    def add(what, n, time="", per="", tip="", dev="", ratio="", note=""):
        rows.append([what, str(n), time, per, tip, dev, ratio, note])

    by_n = {s["n"]: s for s in cpp["sections"]}
    first = SECTIONS[0]
    for n in SECTIONS:
        s = by_n[n]
        add(
            "C++ steer_relative, yaw ±1e-4 rad",
            n,
            fmt_time(s["steer_ns"]),
            fmt_time(s["steer_ns"] / n),
            ratio=f"{s['steer_ns'] / by_n[first]['steer_ns']:.3g} vs N={first}",
            note=f"p10–p90 {fmt_time(s['steer_p10_ns'])}–{fmt_time(s['steer_p90_ns'])}; "
            f"advance on the rail {fmt_time(s['advance_ns'])}",
        )
    growth_ratios = []
    for g in cpp["growth"]:
        growth_ratios.append(g["late_ns"] / g["early_ns"])
        # Joints behind the tip that have reached the finely stepped path during the late batches;
        # at the start every one is still on the path's first (rail) segment.
        travel = np.array([0, (g["batches"] + 1) * g["batch_steps"]]) + g["late_from_step"]
        on_path = np.minimum(travel * cpp["settings"]["step_mm"] // g["length_mm"], g["n"]).astype(int)
        if on_path[1] == 0:
            why = "no joint leaves the first path segment: the same search work at both ends"
        else:
            joints = f"{on_path[0]}–{on_path[1]}" if on_path[0] != on_path[1] else str(on_path[0])
            why = (
                f"by then {joints} joints are on the steered path, none at the start: a sphere test more each"
            )
        add(
            f"C++ same, L = {g['length_mm']:g} mm: after {_sci(g['late_from_step'])} steps vs start",
            g["n"],
            f"{fmt_time(g['late_ns'])} vs {fmt_time(g['early_ns'])}",
            ratio=f"{growth_ratios[-1]:.3f}",
            note=f"{g['batches']} alternate batches of {g['batch_steps']} steps each; {why}",
        )

    for a in py["advance"]:
        n = a["n"]
        layer = a["public_ns"] - a["core_ns"] - a["current_ns"]
        add(
            "Python Planner.advance (one step)",
            n,
            fmt_time(a["public_ns"]),
            fmt_time(a["public_ns"] / n),
            ratio=f"{fmt_ratio(a['public_ns'] / by_n[n]['advance_ns'])} C++ advance",
            note=f"compiled call {fmt_time(a['core_ns'])} + arrays out {fmt_time(a['current_ns'])} "
            f"+ Python layer {fmt_time(layer)}",
        )
    follow_cpp = {f["name"]: f for f in cpp["follow"]}
    scenario_cpp, tips_cpp = follow_cpp["scenario"], follow_cpp["tips"]["ns_per_step"]
    f, name, sections = py["follow"], settings["scenario"], settings["sections"]
    add(
        f"Python Planner.follow({name}), per step",
        sections,
        fmt_time(f["public_ns"]),
        ratio=f"{fmt_ratio(f['public_ns'] / scenario_cpp['ns_per_step'])} C++ follow",
        note=f"{f['steps']} steps; the compiled follow alone {fmt_time(f['core_ns'])} per step",
    )
    add(
        f"C++ follow({name}), per step",
        sections,
        fmt_time(scenario_cpp["ns_per_step"]),
        note=f"{scenario_cpp['steps']} steps through {scenario_cpp['targets']} targets",
    )

    geo, tips = py["geometric"], settings["tips"]
    tip, dev = fmt_mm(geo["tip_error"]), fmt_mm(geo["max_deviation"])
    add(
        f"geometric planner, C++, {tips} tip points",
        sections,
        fmt_time(tips_cpp),
        tip=tip,
        dev=dev,
        ratio="×1",
    )
    add(
        "geometric planner, Python follow",
        sections,
        fmt_time(geo["ns"]),
        tip=tip,
        dev=dev,
        ratio=f"{fmt_ratio(geo['ns'] / tips_cpp)} C++",
        note=f"base off rail {fmt_mm(geo['base_off_rail'])} mm; the C++ row computes the same steps",
    )
    labels = {
        "fabrik_forward_pass": "FABRIK forward pass (ours)",
        "fabrik": "FABRIK, base on the rail (ours)",
        "numerical_ftl": "numerical FTL, SLSQP (ours)",
        "pyfabrik": "pyfabrik Fabrik3D (third party)",
    }
    for key, label in labels.items():
        b = py["baselines"][key]
        if "missing" in b:
            add(label, sections, "skipped", note=b["missing"])
            continue
        note = f"base off rail {fmt_mm(b['base_off_rail'])} mm; {b['limit_violations']} steps beyond limits"
        if key == "numerical_ftl":
            note += f"; {b['converged']}/{tips} converged, {b['iterations_mean']:.3g} iterations per step"
        elif key == "fabrik":
            note += f"; {b['iterations_mean']:.3g} pass pairs per step"
        elif key == "pyfabrik":
            note += (
                f"; fixed root, carried along the rail by the geometric run's feed; "
                f"{b['iterations_mean']:.3g} iterations per step; pyfabrik {b['version']}"
            )
        add(
            label,
            sections,
            fmt_time(b["ns"]),
            tip=fmt_mm(b["tip_error"]),
            dev=fmt_mm(b["max_deviation"]),
            ratio=f"{fmt_ratio(b['ns'] / geo['ns'])} Py, {fmt_ratio(b['ns'] / tips_cpp)} C++",
            note=note,
        )

    verdicts = {}
    cpp10 = by_n[10]["steer_ns"]
    verdicts["cpp_step"] = cpp10 <= CPP_STEP_TARGET_NS
    add(
        "target: ≤ 1 µs per step in C++",
        10,
        fmt_time(cpp10),
        ratio=f"{cpp10 / CPP_STEP_TARGET_NS:.3g} of target",
        note=f"{check(verdicts['cpp_step'])} steer_relative (advance {fmt_time(by_n[10]['advance_ns'])}; "
        f"follow of the tip points {fmt_time(tips_cpp)} at N={sections})",
    )
    single = py["single_steps"]
    verdicts["python_step"] = all(ns <= PYTHON_STEP_TARGET_NS for ns in single.values())
    for name, ns in single.items():
        add(
            f"target: ≤ 10 µs per Planner.{name} through Python",
            10,
            fmt_time(ns),
            ratio=f"{ns / PYTHON_STEP_TARGET_NS:.3g} of target",
            note=f"{check(ns <= PYTHON_STEP_TARGET_NS)} one step, its arrangement kept in the history",
        )
    lo, hi = SECTIONS[-2], SECTIONS[-1]
    exponent = math.log(by_n[hi]["steer_ns"] / by_n[lo]["steer_ns"]) / math.log(hi / lo)
    per_section = [by_n[n]["steer_ns"] / n for n in SECTIONS]
    verdicts["linear"] = exponent <= LINEAR_EXPONENT_MAX
    add(
        "target: linear in N (C++)",
        f"{lo}→{hi}",
        per=f"{fmt_time(min(per_section))}–{fmt_time(max(per_section))}",
        ratio=f"exponent {exponent:.3f}",
        note=f"{check(verdicts['linear'])} time ∝ N^k with k ≤ {LINEAR_EXPONENT_MAX}; after "
        f"{_sci(cpp['growth'][0]['late_from_step'])} steps of path / at the start: "
        f"{', '.join(f'{r:.3f}' for r in growth_ratios)}",
    )
    slsqp = py["baselines"]["numerical_ftl"]
    speedup = slsqp["ns"] / tips_cpp
    # Equal tip error: the planner lands on the tip at least as closely as SLSQP does.
    equal_error = geo["tip_error"] <= max(slsqp["tip_error"], 1e-9)
    verdicts["slsqp"] = speedup >= SLSQP_SPEEDUP_TARGET and equal_error
    through_python = fmt_ratio(slsqp["ns"] / geo["ns"])
    add(
        "target: ≥ 1e4× faster than SLSQP at equal tip error",
        sections,
        f"{fmt_time(slsqp['ns'])} vs {fmt_time(tips_cpp)}",
        tip=f"{fmt_mm(slsqp['tip_error'])} vs {fmt_mm(geo['tip_error'])}",
        ratio=fmt_ratio(speedup),
        note=f"{check(verdicts['slsqp'])} the C++ planner; through Python {through_python}",
    )
    return rows, verdicts


def markdown(header: tuple[str, ...], rows: list[list[str]]) -> str:
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]

    def line(cells):
        return "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    return "\n".join([line(header), "|" + "|".join("-" * (w + 2) for w in widths) + "|", *map(line, rows)])


# -- main -----------------------------------------------------------------------------------------


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python bench/run.py",
        description="Build and run the serpentine benchmarks; print the planner table and the CAN table.",
    )
    parser.add_argument("--build-dir", type=Path, default=ROOT / "build" / "bench")
    parser.add_argument("--no-build", action="store_true", help="use the executables already built")
    parser.add_argument("--scenario", default="helix", help="scenario the baselines follow (default helix)")
    parser.add_argument("--tips", type=int, default=None, help="use the first T tip points (default all)")
    parser.add_argument("--repeats", type=int, default=21, help="timed batches per measurement")
    parser.add_argument("--quick", action="store_true", help="a smoke run: fewer repeats and tip points")
    parser.add_argument("--json", type=Path, default=None, help="also write every number to this file")
    sections = ("planner", "can", "continuous", "teleop")
    parser.add_argument("--only", choices=sections, default=None, help="run only this section")
    parser.add_argument(
        "--skip", choices=sections, action="append", default=[], help="leave this section out"
    )
    parser.add_argument("--can-runs", type=int, default=None, help="timed simulated runs of the CAN plan")
    parser.add_argument("--can-scenario", default="helix", help="scenario whose run is the CAN plan")
    parser.add_argument("--rt-steps", type=int, default=20, help="steps run in real time (0: none)")
    parser.add_argument("--rt-sched", action="store_true", help="serpentine-can --rt for the real-time run")
    args = parser.parse_args(argv)
    args.sections = [s for s in sections if s not in args.skip and args.only in (None, s)]
    if not args.sections:
        parser.error("--only / --skip: nothing left to run")
    args.can_runs = args.can_runs or (3 if args.quick else 11)
    if args.can_runs < 1 or args.rt_steps < 0:
        parser.error("--can-runs: expected at least 1; --rt-steps: expected 0 or more")
    args.growth_steps = 20_000 if args.quick else 100_000
    if args.quick:
        args.repeats = min(args.repeats, 5)
        args.tips = args.tips or 40
    if args.repeats < 3:
        parser.error("--repeats: expected at least 3")
    return args


def planner_section(args, sp, exe: Path) -> tuple[str, dict, dict[str, bool]]:
    """The planner benchmarks (issue 3): the table and its notes, the numbers, the verdicts."""
    from serpentine.scenarios import SCENARIOS

    if args.scenario not in SCENARIOS:
        sys.exit(f"bench: no scenario {args.scenario!r}; there are: {', '.join(SCENARIOS)}")
    scenario = SCENARIOS[args.scenario]
    if scenario.script is not None:
        sys.exit(f"bench: scenario {args.scenario!r} is scripted; choose one that follows target points")
    m = scenario.manipulator

    # The tip points every method follows: the geometric planner's own run of the scenario.
    run = sp.Planner(m, track_deviation=False).follow(scenario.targets, scenario.step)
    tips = np.array([a.tip for a in run])[: args.tips]
    base = np.array([a.base for a in run])[: len(tips)]
    start = sp.Planner(m, track_deviation=False).current.tip
    gaps = np.linalg.norm(np.diff(np.vstack([start, tips]), axis=0), axis=1)
    tip_step = max(scenario.step, float(gaps.max()))  # one step per tip point

    with tempfile.TemporaryDirectory() as workdir:
        follow = {"scenario": (np.asarray(scenario.targets), scenario.step), "tips": (tips, tip_step)}
        cpp = run_cpp(exe, m, follow, Path(workdir), args)

    gc.collect()
    python_advance(sp, SECTIONS[0], args.repeats)  # warms the heap up to size: the first run grows it
    py: dict = {"advance": []}
    for n in SECTIONS:
        log(f"Python: Planner.advance, N = {n}")
        py["advance"].append(python_advance(sp, n, args.repeats))
    log("Python: every single-step Planner method, N = 10")
    py["single_steps"] = python_single_steps(sp, args.repeats)
    log(f"Python: Planner.follow({args.scenario})")
    py["follow"] = python_follow(sp, scenario, args.repeats)
    py["geometric"] = geometric_run(sp, m, tips, tip_step, args.repeats)
    py["baselines"] = baseline_rows(sp, m, tips)
    py["baselines"]["pyfabrik"] = pyfabrik_row(sp, m, tips, base)

    settings = {"scenario": args.scenario, "sections": m.sections, "tips": len(tips)}
    rows, verdicts = build_table(cpp, py, settings)
    notes = (
        f"Medians of repeated batches ({args.repeats} in Python, {max(args.repeats, 31)} in C++). C++ steps: "
        f"{SECTION_LENGTH:g} mm sections, {cpp['settings']['step_mm']:g} mm per step; Python advance "
        f"{ADVANCE_STEP:g} mm along the rail. Tip points: the geometric planner's {len(tips)} steps "
        f"of {args.scenario!r}; max dev = largest distance of a joint from the path travelled so far; "
        "baseline times are the mean of their per-step times. Ratio: C++ rows, the time over that of "
        "N=6; path rows, after / at the start; Python rows, over the C++ step; baselines, times slower "
        "than the geometric planner through Python and in C++; targets, measured over target."
    )
    text = "\n".join([markdown(HEADER, rows), "", notes])
    return text, {"cpp": cpp, "python": py}, verdicts


def can_section(args, unbuilt: list[str]) -> tuple[str, dict]:
    """The CAN benchmarks (issue 4, bench/can_bench.py): the table with its notes, the numbers."""
    if str(Path(__file__).parent) not in sys.path:
        sys.path.insert(0, str(Path(__file__).parent))
    import can_bench

    with tempfile.TemporaryDirectory() as workdir:
        plans = can_bench.write_plans(args.can_scenario, Path(workdir), args.rt_steps)
        exe = args.build_dir / "bench" / "can_bench"
        sim = can_bench.run_simulated(exe, plans["path"], args.can_runs)
        rt = floor = None
        if args.rt_steps > 0:
            if unbuilt:
                rt = {"missing": f"{', '.join(unbuilt)} did not build (needs SQLite3: libsqlite3-dev)"}
            else:
                rt = can_bench.run_realtime(args.build_dir / "cpp" / "src" / "can", plans, args.rt_sched)
                floor = can_bench.run_sleep_latency(exe, 2 if args.quick else 5)
    plans = {k: str(v) if isinstance(v, Path) else v for k, v in plans.items()}
    numbers = {"simulated": sim, "realtime": rt, "sleep_latency": floor, "plans": plans}
    return can_bench.report(sim, rt, plans, markdown, floor), numbers


def continuous_section() -> tuple[str, dict]:
    """The continuous-motion benchmarks (issue 11, bench/continuous_bench.py): tables, numbers."""
    if str(Path(__file__).parent) not in sys.path:
        sys.path.insert(0, str(Path(__file__).parent))
    import continuous_bench

    log("continuous: the helix stop-and-go, continuous and by toppra; CSP bus load")
    numbers = continuous_bench.run()
    return continuous_bench.report(numbers, markdown), numbers


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    started = time.perf_counter()
    busy = busy_cores()
    if busy > 0.2:
        log(f"bench: warning: {busy:.2f} cores busy with other work: it will show in the timings")
    sp = import_serpentine()

    benches = (("planner", "planner_bench"), ("can", "can_bench"), ("teleop", "teleop_bench"))
    targets = [t for s, t in benches if s in args.sections]
    optional = ("serpentine-can", "serpentine-can-sim") if "can" in args.sections and args.rt_steps else ()
    unbuilt: list[str] = []
    if not args.no_build and targets:
        unbuilt = build_cpp(args.build_dir, targets, optional)

    texts, numbers, verdicts, compiler = [], {}, {}, ""
    if "planner" in args.sections:
        text, numbers["planner"], verdicts = planner_section(
            args, sp, args.build_dir / "bench" / "planner_bench"
        )
        texts.append(text)
        build = numbers["planner"]["cpp"]["build"]
        compiler = f"{build['compiler']} (optimised {build['optimised']}, assertions {build['assertions']})"
    if "can" in args.sections:
        text, numbers["can"] = can_section(args, unbuilt)
        texts.append(text)
        compiler = compiler or f"{numbers['can']['simulated']['build']['compiler']}"
    if "continuous" in args.sections:
        text, numbers["continuous"] = continuous_section()
        texts.append(text)
    if "teleop" in args.sections:
        sys.path.insert(0, str(Path(__file__).parent))
        import teleop_bench

        exe = args.build_dir / "bench" / "teleop_bench"
        numbers["teleop"] = teleop_bench.run(exe, 300 if args.quick else 1000)
        texts.append(teleop_bench.report(numbers["teleop"], markdown))

    cpu = _cpu_model()
    print(
        f"serpentine benchmarks — {cpu}, {os.cpu_count()} cores; {compiler}; "
        f"Python {platform.python_version()}, numpy {np.__version__}; serpentine from "
        f"{Path(sp.__file__).parent}; {busy:.2f} cores busy with other work at the start"
    )
    for text in texts:
        print()
        print(text)
    elapsed = time.perf_counter() - started
    met = f"{sum(verdicts.values())}/{len(verdicts)} targets met; " if verdicts else ""
    print()
    print(f"{met}whole run {elapsed:.0f} s.")
    if args.json:
        if "planner" in numbers:  # the layout of issue 3's file, with the CAN numbers beside it
            numbers = {**numbers.pop("planner"), **numbers, "verdicts": verdicts}
        args.json.write_text(json.dumps(numbers, indent=2) + "\n")
    return 0


def busy_cores(interval: float = 0.5) -> float:
    """Cores' worth of CPU time others used while this process slept ``interval`` s (Linux)."""

    def sample():
        fields = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
        return sum(fields), fields[3] + fields[4]  # all, idle + iowait (in clock ticks)

    try:
        total0, idle0 = sample()
        time.sleep(interval)
        total1, idle1 = sample()
    except (OSError, ValueError, IndexError):
        return os.getloadavg()[0] if hasattr(os, "getloadavg") else 0.0
    cores = os.cpu_count() or 1
    return cores * (1.0 - (idle1 - idle0) / max(total1 - total0, 1))


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


if __name__ == "__main__":
    sys.exit(main())
