"""The Python rows of the planner benchmark (bench/run.py): time per call of the public
Planner's steps and of a whole follow, against the compiled planner underneath."""

from __future__ import annotations

import itertools
import statistics
import time
from collections.abc import Callable

import numpy as np

SECTION_LENGTH = 185.0  # mm, every section, as the prototype
ADVANCE_STEP = 0.01  # mm per Python advance: on the rail axis, far from the stroke


def per_call_ns(call: Callable[[], object], calls: int, repeats: int, warmup: int = 1) -> float:
    """Median over ``repeats`` batches of ``calls`` calls of the time per call, ns."""
    times = []
    for batch in range(warmup + repeats):
        start = time.perf_counter_ns()
        for _ in range(calls):
            call()
        elapsed = time.perf_counter_ns() - start
        if batch >= warmup:
            times.append(elapsed / calls)
    return statistics.median(times)


def python_advance(sp, n: int, repeats: int) -> dict:
    """One step through Python: the public Planner.advance, and the parts it is made of."""
    from serpentine import _core

    m = sp.Manipulator(sections=n, length=SECTION_LENGTH)
    calls = max(20, 2000 // n)
    public = sp.Planner(m, track_deviation=False)
    ns_public = per_call_ns(lambda: public.advance(ADVANCE_STEP), calls, repeats)
    steps = (repeats + 1) * calls + 16
    core = _core.Planner(m.model, path_capacity=steps, history_capacity=steps, track_deviation=False)
    ns_core = per_call_ns(lambda: core.advance(ADVANCE_STEP), calls, repeats)
    ns_current = per_call_ns(core.current, calls, repeats)
    if core.history_size != steps - 16 + 1:  # the public planner raises on a refusal itself
        raise RuntimeError(f"advance N = {n}: steps of the compiled planner were refused")
    return {"n": n, "public_ns": ns_public, "core_ns": ns_core, "current_ns": ns_current}


#: The single-step methods of the public Planner, each measured at N = 10 against the issue's
#: 10 us target: what a joystick loop calls once per control period.
SINGLE_STEPS = ("advance", "steer", "steer_relative", "move_tip_to", "aim", "retract(1)")


def python_single_steps(sp, repeats: int, n: int = 10) -> dict[str, float]:
    """ns per call of every single-step method of the public Planner (arguments as a caller
    has them: floats, and numpy float64 3-vectors made before the timing)."""
    m = sp.Manipulator(sections=n, length=SECTION_LENGTH)
    calls, ahead = 1000, np.array([0.0, 1.0, 0.0])

    def along_the_rail(p):  # move_tip_to one point further on per call
        tip = p.current.tip
        points = iter([tip + ADVANCE_STEP * (k + 1) * ahead for k in range((repeats + 1) * calls)])
        return lambda: p.move_tip_to(next(points))

    def turning(p):  # aim the distal section +-0.5 deg about its joint, in turn
        p.advance(1.0)
        turns = itertools.cycle([np.array([0.0087, 1.0, 0.0]), np.array([-0.0087, 1.0, 0.0])])
        return lambda: p.aim(next(turns))

    setups = {
        "advance": lambda p: lambda: p.advance(ADVANCE_STEP),
        "steer": lambda p: lambda: p.steer(ahead, ADVANCE_STEP),
        "steer_relative": lambda p: lambda: p.steer_relative(0.0, 0.0, ADVANCE_STEP),
        "move_tip_to": along_the_rail,
        "aim": turning,
    }
    out = {}
    for name in SINGLE_STEPS:
        p = sp.Planner(m, track_deviation=False)
        if name == "retract(1)":
            out[name] = _retract_ns(p, calls, repeats)
        else:
            out[name] = per_call_ns(setups[name](p), calls, repeats)
    return out


def _retract_ns(p, calls: int, repeats: int) -> float:
    """ns per retract(1), each batch stepping back over ``calls`` steps advanced before it."""
    times = []
    for batch in range(repeats + 1):
        for _ in range(calls):
            p.advance(ADVANCE_STEP)
        start = time.perf_counter_ns()
        for _ in range(calls):
            p.retract(1)
        if batch > 0:
            times.append((time.perf_counter_ns() - start) / calls)
    return statistics.median(times)


def python_follow(sp, scenario, repeats: int) -> dict:
    """A whole follow of the scenario through the public Planner and through the compiled one."""
    from serpentine import _core

    m, targets, step = scenario.manipulator, np.asarray(scenario.targets), scenario.step
    times, core_times, steps = [], [], 0
    for k in range(2 + repeats):
        p = sp.Planner(m, track_deviation=False)
        start = time.perf_counter_ns()
        arrangements = p.follow(targets, step)
        elapsed = time.perf_counter_ns() - start
        steps = len(arrangements)
        core = _core.Planner(m.model, path_capacity=steps + 16, history_capacity=steps + 16)
        start = time.perf_counter_ns()
        result, _, taken = core.follow(targets, step)
        core_elapsed = time.perf_counter_ns() - start
        if not result.ok or taken != steps:
            raise RuntimeError(f"follow {scenario.name}: {result.message}")
        if k >= 2:
            times.append(elapsed / steps)
            core_times.append(core_elapsed / steps)
    return {"steps": steps, "public_ns": statistics.median(times), "core_ns": statistics.median(core_times)}
