"""Continuous motion through the Python runner (the C++ controller in cyclic synchronous position on
a python-can bus, docs/design.md §15): the helix streams through every step on simulated CSP drives
without an axis stopping, with every step completed on its targets; a drive without CSP makes the
run stop-and-go and says so; and `serpentine-can run --motion continuous --dry-run` sends the same
frames as the Python runner."""

import numpy as np
import pytest

pytest.importorskip("can")

from serpentine import can as scan  # noqa: E402
from serpentine import plan as splan  # noqa: E402
from serpentine import scenarios  # noqa: E402
from serpentine._core import canopen as co  # noqa: E402

CSP = 0x81  # 0x6502: profile position and cyclic synchronous position


@pytest.fixture(scope="module")
def helix(tmp_path_factory):
    s = scenarios.get("helix")
    _, arrs = s.run()
    path = tmp_path_factory.mktemp("plans") / "helix.plan"
    splan.write_plan(path, s.manipulator, arrs)
    return path, splan.read_plan(path)


def csp_network(plan, without_csp=()):
    """The plan's drives at its start, with CSP (0x6502 = 0x81) but for the axes `without_csp`."""
    configs = []
    for a, (node, at) in enumerate(zip(plan.node_ids, plan.target[0], strict=True)):
        c = scan.DriveConfig(node_id=int(node), initial_position=int(at))
        c.supported_modes = 0x1 if a in without_csp else CSP
        configs.append(c)
    return scan.SimulatedNetwork(configs)


def axis_stops(velocities, threshold=0.0):
    """Times an axis comes to rest (|v| <= threshold) between two stretches of motion in the same
    direction (bench/continuous_bench.py's rule: a reversal passes through zero, a stop need not)."""
    stops = 0
    for v in np.asarray(velocities).T:
        moving = np.abs(v) > threshold
        for e in np.flatnonzero(np.diff(moving.astype(int)) == -1):  # moving -> rest
            later = np.flatnonzero(moving[e + 1 :])
            if later.size and np.sign(v[e]) == np.sign(v[e + 1 + later[0]]):
                stops += 1
    return stops


def run_continuous(path, plan, *, every_cycle=None, **kwargs):
    net = csp_network(plan)
    holder = {}

    def on_cycle(now):
        if every_cycle is not None:
            every_cycle(holder["runner"], net, now)

    runner = scan.PlanRunner(
        path, net.host_bus(), clock=net.clock(), on_cycle=on_cycle, motion="continuous", **kwargs
    )
    holder["runner"] = runner
    try:
        return runner.run(), runner, net
    finally:
        net.close()


def test_the_helix_runs_continuously_without_an_axis_stopping(helix):
    path, plan = helix
    steps, velocities = [], []

    def on_progress(p):
        if p.event == "step":
            steps.append(p.completed_step)

    def every_cycle(runner, net, now):
        c = runner.controller
        if c.phase == co.ControllerPhase.streaming and 1 <= c.completed_step < plan.steps - 2:
            velocities.append([c.set_point_velocity(a) for a in range(c.axes)])

    result, runner, net = run_continuous(
        path, plan, every_cycle=every_cycle, progress=on_progress, record_frames=True
    )
    assert result.completed, result.reason
    assert runner.controller.continuous
    assert steps == list(range(plan.steps))
    np.testing.assert_array_equal(net.positions(), plan.target[-1])
    v = np.asarray(velocities)
    assert v.shape[0] > 1000
    assert (np.abs(v).max(axis=1) > 0).all(), "the arm stands still mid-path"
    assert axis_stops(v) == 0, "an axis comes to rest between two moves in the same direction"
    stop_and_go = float(plan.duration.sum())
    motion = result.duration_s
    assert motion < 0.5 * stop_and_go, (motion, stop_and_go)
    print(
        f"helix in CSP: {motion:.2f} s run ({result.motion_s:.2f} s from enabled), stop-and-go plan "
        f"{stop_and_go:.2f} s, max following error {runner.controller.stats.max_following_error} counts"
    )
    assert runner.controller.stats.max_following_error <= 2
    # no profile: every RPDO1 in the stream is controlword 0x0F with a new 0x607A
    rpdo = [f for _, f in runner.sent_frames() if co.classify(f.id).function == co.CobFunction.rpdo1]
    assert all(f.data[0] & 0x10 == 0 for f in rpdo)


def test_a_drive_without_csp_makes_the_run_stop_and_go_and_says_so(tmp_path):
    s = scenarios.get("helix")
    _, arrs = s.run()
    path = tmp_path / "helix5.plan"
    splan.write_plan(path, s.manipulator, arrs[:5])
    plan = splan.read_plan(path)
    with csp_network(plan, without_csp=(2,)) as net:
        runner = scan.PlanRunner(path, net.host_bus(), clock=net.clock(), motion="continuous")
        result = runner.run()
        np.testing.assert_array_equal(net.positions(), plan.target[-1])
    assert result.completed, result.reason
    assert not runner.controller.continuous
    said = "\n".join(runner.notes)
    assert (
        "lacks cyclic synchronous position (bit 7): the whole run falls back to profile position" in said
    ), said


def test_motion_is_checked():
    with pytest.raises(ValueError, match="motion: expected 'profile' or 'continuous', got 'fast'"):
        scan.default_config(motion="fast")


def test_the_executables_continuous_dry_run_sends_the_same_frames(tmp_path):
    from test_can_dry_run import EXECUTABLE, dry_run

    if EXECUTABLE is None:
        pytest.skip("serpentine-can is not built (see test_can_dry_run.py)")
    s = scenarios.get("helix")
    _, arrs = s.run()
    path = tmp_path / "helix20.plan"
    splan.write_plan(path, s.manipulator, arrs[:20])
    plan = splan.read_plan(path)
    code, log, stderr = dry_run(path, tmp_path / "exe.log", "--motion", "continuous")
    assert code == 0, stderr
    assert "continuous" in stderr
    with csp_network(plan) as net:
        runner = scan.PlanRunner(
            path,
            net.host_bus(),
            clock=net.clock(),
            config=scan.default_config(motion="continuous"),
            record_frames=True,
        )
        result = runner.run()
    assert result.completed, result.reason
    assert runner.controller.continuous
    theirs = [r.frame for r in log]
    ours = [f for _, f in runner.sent_frames()]
    assert len(ours) == len(theirs)
    first = next((i for i, (a, b) in enumerate(zip(ours, theirs, strict=True)) if a != b), None)
    assert first is None, f"frame {first}: Python {ours[first]!r}, serpentine-can {theirs[first]!r}"


def test_online_waypoints_through_the_bindings(tmp_path):
    """The teleop executor's use: the plan gives the start and the limits, waypoints are pushed live."""
    s = scenarios.get("helix")
    _, arrs = s.run()
    path = tmp_path / "helix10.plan"
    splan.write_plan(path, s.manipulator, arrs[:10])
    plan = splan.read_plan(path)
    config = scan.default_config(motion="continuous")
    config.online = True
    c = co.Controller(path.read_text(), config)
    drives = []
    for node, at in zip(plan.node_ids, plan.target[0], strict=True):
        d = co.DriveConfig(node_id=int(node), initial_position=int(at))
        d.supported_modes = CSP
        drives.append(d)
    net = co.DriveNetwork(drives)
    now = 0
    steps = []

    def cycle():
        nonlocal now
        for f in net.collect(now):
            c.receive(f, now)
        c.tick(now)
        while c.tx_pending:
            net.send(c.tx_front(), now)
            c.tx_pop(now)
        net.tick(now)
        steps.extend(e.step for e in c.events() if e.kind == co.ControllerEvent.Kind.step_completed)
        now += 1_000_000

    c.start(now)
    while not c.streaming and now < 5_000_000_000:
        cycle()
    assert c.streaming and c.continuous and c.waypoints == 1
    assert c.push_waypoint(np.asarray(plan.target[0], float)) == "waypoint equals the last one"
    # With hold_after_step (a history), at most `lookahead` waypoints past the last recorded step
    # are taken: the rest is pushed again as steps are recorded, as the teleop executor does.
    k, refused = 1, 0
    while len(steps) < plan.steps and now < 30_000_000_000:
        while k < plan.steps:
            status = c.push_waypoint(np.asarray(plan.target[k], float))
            if status != "ok":
                assert status.startswith("stream full"), status
                refused += 1
                break
            k += 1
            if k == plan.steps:
                c.end_waypoints()
        cycle()
        if steps:
            c.step_recorded(steps[-1])
    assert refused > 0 and c.waypoints == plan.steps
    assert steps == list(range(plan.steps))
    c.finish(now)
    assert c.push_waypoint(np.asarray(plan.target[0], float)).startswith("the controller is not streaming")
    while c.status == co.ControllerStatus.running and now < 40_000_000_000:
        cycle()
    assert c.status == co.ControllerStatus.completed, str(c.fault)
    np.testing.assert_array_equal([net[i].position_actual for i in range(len(net))], plan.target[-1])
