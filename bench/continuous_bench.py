"""Continuous motion benchmarks (issue 11, item 5), for bench/run.py.

- the helix plan traversed stop-and-go (every step rest to rest, the executor today), continuous
  (trajectory.hpp) and by toppra's time-optimal parametrisation (cubic spline through the same
  set-points): duration, ratio to toppra, axis stops mid-path, and how far the joints stray
  from the follow-the-leader path between the set-points (cable inverse, forward kinematics);
- the CAN bus load at 1 Mbit/s of cyclic synchronous position: one SYNC, 19 RPDOs and 19 TPDOs
  every SYNC period, for candidate periods and PDO layouts (worst-case bit stuffing), from
  which the period is chosen.
"""

from __future__ import annotations

import time

import numpy as np

BITRATE = 1_000_000  # bit/s
HEARTBEAT_PERIOD = 0.1  # s, assumed for the 19 heartbeat producers (1 data byte each)
CANDIDATE_PERIODS = (1e-3, 2e-3, 4e-3, 5e-3, 8e-3, 10e-3, 20e-3)
# RPDO / TPDO data bytes of the layouts compared: position (INTEGER32) with or without the
# controlword / statusword (UNSIGNED16) in the same PDO. The statusword stays in the cyclic TPDO
# (fault and following error, bit 13, every SYNC); the controlword changes only with the state,
# so it can go in an event-driven RPDO of its own.
LAYOUTS = {
    "RPDO 607A+6040 (6 B), TPDO 6064+6041 (6 B)": (6, 6),
    "RPDO 607A (4 B), TPDO 6064+6041 (6 B)": (4, 6),
}
LOAD_CEILING = 0.5  # worst-case share of the bus the cyclic traffic may take
# What the controller's continuous mode sends (docs/design.md §9.7, controller_stream.hpp): every
# SYNC, RPDO1 = controlword 0x6040 + target 0x607A (6 bytes) to every axis, TPDO1 = position
# actual 0x6064 + statusword 0x6041 (6 bytes) back, at a 10 ms SYNC.
CONTROLLER_LAYOUT = "RPDO 607A+6040 (6 B), TPDO 6064+6041 (6 B)"
CONTROLLER_PERIOD = 10e-3


def frame_bits(data_bytes: int, worst: bool = True) -> int:
    """Bits on the bus of a CAN 2.0A data frame with `data_bytes` bytes, interframe space
    included: 47 + 8 n, plus the worst-case stuff bits floor((34 + 8 n - 1) / 4)."""
    n = 8 * data_bytes
    return 47 + n + ((34 + n - 1) // 4 if worst else 0)


def bus_load(period: float, rpdo_bytes: int, tpdo_bytes: int, axes: int = 19) -> float:
    """Share of a 1 Mbit/s bus taken by SYNC + `axes` RPDOs + `axes` TPDOs every `period`, plus
    the heartbeats, worst-case stuffing."""
    per_sync = frame_bits(0) + axes * (frame_bits(rpdo_bytes) + frame_bits(tpdo_bytes))
    heartbeat = axes * frame_bits(1) / HEARTBEAT_PERIOD
    return (per_sync / period + heartbeat) / BITRATE


def stop_and_go_stops(target: np.ndarray) -> int:
    """Stops of the stop-and-go executor: every step ends at rest, so an axis that moves in two
    consecutive steps in the same direction stops between them."""
    d = np.sign(np.diff(target, axis=0))
    return int(((d[1:] * d[:-1]) > 0).sum())


def run(scenario_name: str = "helix", period: float = 1e-3) -> dict:
    """Every number of the section."""
    from serpentine import scenarios
    from serpentine.demo.motion import axis_stops, toppra_duration
    from serpentine.plan import plan_motion
    from serpentine.trajectory import joint_path_deviation, plan_trajectory

    scenario = scenarios.get(scenario_name)
    planner, arrangements = scenario.run()
    m = scenario.manipulator
    plan = plan_motion(m, arrangements)
    demo_plan = plan_motion(m, planner.history)  # the start and the 200 steps: what the demo runs
    v = plan.limits.max_velocity.astype(float)
    started = time.perf_counter()
    motion = plan_trajectory(plan, period=period)
    compute = time.perf_counter() - started
    exact = plan_trajectory(plan, period=period, margin=1.0)
    started = time.perf_counter()
    optimum = toppra_duration(plan)
    toppra_time = time.perf_counter() - started
    every = max(1, int(round(3e-3 / period)))  # a sample every 3 ms: ~30 per set-point
    deviation = joint_path_deviation(m, motion.positions[::every], planner.path)
    step_deviation = joint_path_deviation(m, plan.target, planner.path)
    loads = {
        name: {f"{p * 1e3:g} ms": bus_load(p, r, t) for p in CANDIDATE_PERIODS}
        for name, (r, t) in LAYOUTS.items()
    }
    return {
        "scenario": scenario_name,
        "setpoints": int(plan.steps),
        "period": period,
        "stop_and_go": {"duration": float(plan.duration.sum()), "stops": stop_and_go_stops(plan.target)},
        "continuous": {
            "duration": motion.duration,
            "margin_1_duration": exact.duration,
            "stops": int(axis_stops(motion.velocities, 1.0).sum()),
            "path_stops": motion.stops,
            "compute_s": compute,
            "max_joint_deviation_mm": float(deviation.max()),
            "at_setpoints_mm": float(step_deviation.max()),
        },
        "toppra": {"duration": optimum, "compute_s": toppra_time},
        "velocity_bound": float((np.abs(np.diff(plan.target, axis=0)).sum(axis=0) / v).max()),
        "plan_file": {
            "duration": demo_plan.motion_duration,
            "period": demo_plan.stream.period,
            "capacity": demo_plan.stream.capacity,
        },
        "bus_load": loads,
        "controller_bus_load": bus_load(CONTROLLER_PERIOD, *LAYOUTS[CONTROLLER_LAYOUT]),
    }


def choose_period(loads: dict) -> tuple[str, str, float]:
    """The shortest candidate period whose worst-case load stays under LOAD_CEILING, and its layout."""
    best = None
    for layout, by_period in loads.items():
        for label, load in by_period.items():
            p = float(label.split()[0])
            if load <= LOAD_CEILING and (best is None or p < best[2] or (p == best[2] and load < best[3])):
                best = (layout, label, p, load)
    return (best[0], best[1], best[3]) if best else ("", "", float("nan"))


def report(numbers: dict, markdown) -> str:
    """The section's tables and notes."""
    sg, c, tp = numbers["stop_and_go"], numbers["continuous"], numbers["toppra"]
    optimum = tp["duration"]

    def ratio(t):
        return f"{t / optimum:.3f}x" if optimum else "toppra missing"

    header = ("helix motion", "duration", "vs toppra", "axis stops mid-path", "max joint dev from path")
    rows = [
        [
            "stop-and-go (profile position, today)",
            f"{sg['duration']:.2f} s",
            ratio(sg["duration"]),
            str(sg["stops"]),
            f"{c['at_setpoints_mm']:.3f} mm (at set-points)",
        ],
        [
            "continuous (trajectory.hpp, margin 0.97)",
            f"{c['duration']:.2f} s",
            ratio(c["duration"]),
            str(c["stops"]),
            f"{c['max_joint_deviation_mm']:.3f} mm",
        ],
        ["continuous, margin 1", f"{c['margin_1_duration']:.2f} s", ratio(c["margin_1_duration"]), "", ""],
        [
            f"the plan file's continuous motion ({numbers['plan_file']['period'] * 1e3:g} ms SYNC, "
            f"window {numbers['plan_file']['capacity']})",
            f"{numbers['plan_file']['duration']:.2f} s",
            ratio(numbers["plan_file"]["duration"]),
            "",
            "",
        ],
        [
            "toppra 0.6 optimum (cubic spline, 2001 grid points)",
            f"{optimum:.2f} s" if optimum else "n/a",
            "1.000x" if optimum else "",
            "",
            "",
        ],
        [
            "velocity bound (busiest axis at top speed)",
            f"{numbers['velocity_bound']:.2f} s",
            ratio(numbers["velocity_bound"]),
            "",
            "",
        ],
    ]
    periods = list(next(iter(numbers["bus_load"].values())).keys())
    load_header = ("CSP bus load at 1 Mbit/s (worst-case stuffing)", *periods)
    load_rows = [
        [
            name + (" (the controller's)" if name == CONTROLLER_LAYOUT else ""),
            *(f"{v * 100:.0f} %" for v in by.values()),
        ]
        for name, by in numbers["bus_load"].items()
    ]
    layout, period, load = choose_period(numbers["bus_load"])
    notes = (
        f"{numbers['setpoints']} set-points of the {numbers['scenario']!r} plan, "
        f"{numbers['period'] * 1e3:g} ms samples; the continuous plan took {c['compute_s']:.2f} s to compute "
        f"(toppra {tp['compute_s']:.2f} s). "
        "Axis stops: an axis under 1 count/s between two stretches of motion in the same direction (an "
        "axis whose own set-points nearly turn back slows to near 0 there too). Joint deviation: "
        "every 3 ms sample through the cable inverse and the forward kinematics, distance to the path. "
        f"Bus: SYNC + 19 RPDOs + 19 TPDOs per period plus 19 heartbeats every {HEARTBEAT_PERIOD * 1e3:g} ms; "
        f"the shortest period under {LOAD_CEILING * 100:.0f} % (room for SDO, EMCY and retries): {period} "
        f"with {layout} ({load * 100:.0f} %). The controller's continuous mode sends {CONTROLLER_LAYOUT} "
        f"at a {CONTROLLER_PERIOD * 1e3:g} ms SYNC: {numbers['controller_bus_load'] * 100:.0f} % "
        "(the controlword in every RPDO1; a 4-byte target RPDO would save the difference)."
    )
    return "\n".join([markdown(header, rows), "", markdown(load_header, load_rows), "", notes])
