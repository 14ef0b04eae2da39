"""The plan runner (the C++ controller on a python-can bus) against simulated drives: a helix plan
runs to the end with every axis at every target when its step is reported; injected faults
(heartbeat stop, EMCY, SDO abort, following error, bus-off, ENOBUFS, an operator stop) halt every
axis with the reason in words and the executable's exit code; the history is written as
serpentine-can writes it."""

import sqlite3

import numpy as np
import pytest

pytest.importorskip("can")

from serpentine import can as scan  # noqa: E402
from serpentine import plan as splan  # noqa: E402
from serpentine import scenarios  # noqa: E402
from serpentine._core import canopen as co  # noqa: E402


@pytest.fixture(scope="module")
def helix_plan(tmp_path_factory):
    s = scenarios.get("helix")
    _, arrs = s.run()
    path = tmp_path_factory.mktemp("plans") / "helix20.plan"
    splan.write_plan(path, s.manipulator, arrs[:20], motion="stop_and_go")  # profile position, step by step
    return path


@pytest.fixture(scope="module")
def plan(helix_plan):
    return splan.read_plan(helix_plan)


def run(plan_path, plan, *, inject=None, network=None, **kwargs):
    """Runs the plan on simulated drives in simulated time; `inject(runner, network, now)` is
    called every cycle."""
    net = network or scan.SimulatedNetwork.for_plan(plan)
    holder = {}

    def on_cycle(now):
        if inject is not None:
            inject(holder["runner"], net, now)

    runner = scan.PlanRunner(plan_path, net.host_bus(), clock=net.clock(), on_cycle=on_cycle, **kwargs)
    holder["runner"] = runner
    try:
        return runner.run(), runner, net
    finally:
        net.close()


def test_a_helix_plan_runs_with_every_axis_at_every_target(helix_plan, plan):
    seen = []
    net = scan.SimulatedNetwork.for_plan(plan)

    def on_progress(p):
        if p.event == "step":
            seen.append(p.completed_step)
            np.testing.assert_array_equal(net.positions(), plan.target[p.completed_step])
            assert not any(net.drives[i].moving for i in range(len(net.drives)))

    result, runner, _ = run(helix_plan, plan, network=net, progress=on_progress, record_frames=True)
    assert result.completed, result.reason
    assert result.exit_code == 0 and result.reason == "" and result.fault is None
    assert seen == list(range(plan.steps))
    assert result.steps_completed == plan.steps == 20
    np.testing.assert_array_equal(net.positions(), plan.target[-1])
    # every moving axis got its new set-points, each step once; the drives took every target
    rpdo = [f for _, f in runner.sent_frames() if co.classify(f.id).function == co.CobFunction.rpdo1]
    set_points = [co.decode_rpdo1(f) for f in rpdo if f.data[0] & 0x10]
    moves = int((np.diff(plan.target, axis=0) != 0).sum()) + plan.target.shape[1]  # + step 0
    assert len(set_points) == moves
    assert result.duration_s == pytest.approx(plan.duration.sum(), rel=0.1)
    assert result.frames_sent == len(runner.sent_frames())
    assert result.frames_received == sum(1 for *_, d in runner.frames if d == "Rx")
    assert 0 <= result.max_following_error <= 1.0 and result.following_error_axis >= 0
    assert result.overruns == 0
    text = "\n".join(result.summary_lines())
    assert "20 of 20 completed" in text and "faults             none" in text


def test_the_drives_end_disarmed(helix_plan, plan):
    result, runner, net = run(helix_plan, plan, record_frames=True)
    tx = [f for _, f in runner.sent_frames()]
    assert tx[-1] == co.nmt_frame(co.NmtCommand.enter_pre_operational)
    assert net.drive(1).nmt_state == co.NmtState.pre_operational
    assert net.drive(19).drive_state == co.DriveState.operation_enabled  # stays enabled at the last target


def at_step(step, phase, action):
    """An injection that fires once, in the first cycle of `step` in `phase`."""
    done = []

    def inject(runner, net, now):
        c = runner.controller
        if not done and c.step == step and c.phase == phase:
            done.append(now)
            action(net, now)

    return inject


def assert_stopped(result, net, kind, *words):
    """Stopped by `kind`, every drive still, the reason naming the fault class and `words`."""
    assert not result.completed
    assert result.fault.kind == kind
    assert co.fault_class_name(kind) in result.reason, result.reason
    for w in words:
        assert w in result.reason, result.reason
    assert result.exit_code == 9 + int(kind)
    assert not any(net.drives[i].moving for i in range(len(net.drives)))


def test_a_heartbeat_that_stops_halts_every_axis_with_the_reason(helix_plan, plan):
    inject = at_step(3, co.ControllerPhase.moving, lambda net, now: net.drive(5).stop_heartbeat())
    result, runner, net = run(helix_plan, plan, inject=inject, record_frames=True)
    assert_stopped(result, net, co.FaultClass.heartbeat_missing, "node 5 (axis 4)", "2.5 producer periods")
    assert result.exit_code == 10
    assert result.fault.reaction == co.Reaction.quick_stop and result.standstill_confirmed
    assert result.completed_step in (2, 3)
    # after the fault: quick stop (0x02) to every axis, no new set-point
    t_fault = result.fault.time_ns
    after = [co.decode_rpdo1(f) for t, f in runner.sent_frames() if t >= t_fault and f.id & 0x780 == 0x200]
    assert {s.node for s in after} == set(range(1, 20)) and all(s.controlword == 0x02 for s in after)
    assert "reaction           quick stop on every axis" in "\n".join(result.summary_lines())


def test_an_emcy_halts_with_the_code_in_words(helix_plan, plan):
    inject = at_step(2, co.ControllerPhase.moving, lambda net, now: net.drive(17).raise_fault(now, 0x2310))
    result, _, net = run(helix_plan, plan, inject=inject)
    assert_stopped(result, net, co.FaultClass.emcy, "node 17 (axis 16)", "0x2310 (continuous over-current)")
    assert result.fault.node == 17 and result.fault.step == 2
    assert result.exit_code == 11


def test_an_sdo_abort_in_the_bring_up_stops_before_anything_moves(helix_plan, plan):
    def inject(runner, net, now):
        if now == 0:
            net.drive(3).abort_next_sdo(0x06010000)

    result, _, net = run(helix_plan, plan, inject=inject)
    assert_stopped(result, net, co.FaultClass.sdo_abort, "node 3 (axis 2)", "0x1000:00")
    assert "unsupported access to an object (0x06010000)" in result.reason
    assert result.fault.reaction == co.Reaction.none and result.fault.step == -1
    assert result.completed_step == -1 and result.motion_s < 0


def test_an_sdo_abort_between_steps_quick_stops(helix_plan, plan):
    # the feed's profile velocity changes from step 1 to step 2, so step 2 starts with an SDO to node 19
    assert plan.velocity[2, 18] != plan.velocity[1, 18]
    inject = at_step(1, co.ControllerPhase.moving, lambda net, now: net.drive(19).abort_next_sdo(0x06090031))
    result, _, net = run(helix_plan, plan, inject=inject)
    assert_stopped(result, net, co.FaultClass.sdo_abort, "node 19 (axis 18)", "0x6081:00")
    assert "value of parameter written too high" in result.reason
    assert result.completed_step == 1 and result.fault.reaction == co.Reaction.quick_stop


def test_a_following_error_halts(helix_plan, plan):
    inject = at_step(
        4, co.ControllerPhase.moving, lambda net, now: net.drive(18).raise_following_error(50_000)
    )
    result, _, net = run(helix_plan, plan, inject=inject)
    assert_stopped(result, net, co.FaultClass.following_error, "node 18 (axis 17)")


def test_bus_off_from_an_error_frame_halts(helix_plan, plan):
    import can

    def inject(runner, net, now):
        c = runner.controller
        if c.step == 2 and c.phase == co.ControllerPhase.moving and not getattr(inject, "done", False):
            inject.done = True
            net.bus.send(can.Message(arbitration_id=0x040, is_error_frame=True, data=bytes(8)))

    result, _, net = run(helix_plan, plan, inject=inject)
    assert_stopped(result, net, co.FaultClass.bus_error, "bus-off")
    assert result.exit_code == 16


def test_error_frames_map_to_bus_events():
    import can

    def event(id_, data=b""):
        return scan.bus_event_of_error_frame(can.Message(arbitration_id=id_, is_error_frame=True, data=data))

    assert event(0x040) == co.BusEvent.bus_off
    assert event(0x004, b"\x00\x01") == co.BusEvent.controller_overflow
    assert event(0x004, b"\x00\x20") == co.BusEvent.error_passive
    assert event(0x004, b"\x00\x08") == co.BusEvent.error_warning
    assert event(0x020) == co.BusEvent.no_ack
    assert event(0x100) == co.BusEvent.restarted
    assert event(0x000) == co.BusEvent.other


def test_a_transient_full_tx_queue_is_retried_and_a_lasting_one_is_a_fault(helix_plan, plan):
    net = scan.SimulatedNetwork.for_plan(plan)
    host = net.host_bus()
    holder = {}

    def on_cycle(now):
        c = holder["runner"].controller
        if c.step == 1 and c.phase == co.ControllerPhase.moving and "brief" not in holder:
            holder["brief"] = now
            host.refuse_sends(3)  # about 3 cycles of ENOBUFS: retried
        if c.step == 5 and c.phase == co.ControllerPhase.moving and "long" not in holder:
            holder["long"] = now
            host.refuse_sends(10**9)  # the adapter is stuck

    runner = scan.PlanRunner(helix_plan, host, clock=net.clock(), on_cycle=on_cycle)
    holder["runner"] = runner
    try:
        result = runner.run()
    finally:
        net.close()
    assert result.stats.tx_blocked > 3
    assert result.completed_step >= 4
    assert result.fault.kind == co.FaultClass.tx_queue_full
    assert co.fault_class_name(co.FaultClass.tx_queue_full) in result.reason and result.exit_code == 17


def test_an_operator_stop_halts_on_the_ramps_and_exits_like_sigint(helix_plan, plan):
    inject = at_step(6, co.ControllerPhase.moving, lambda net, now: None)

    def stop(runner, net, now):
        inject(runner, net, now)
        c = runner.controller
        if c.step == 6 and c.phase == co.ControllerPhase.moving:
            runner.request_stop("SIGINT", signal=2)

    result, _, net = run(helix_plan, plan, inject=stop)
    assert result.fault.kind == co.FaultClass.operator_stop
    assert result.fault.reaction == co.Reaction.halt
    assert "operator stop" in result.reason and "SIGINT" in result.reason and result.exit_code == 130
    assert result.standstill_confirmed


def test_drives_away_from_the_start_are_refused_or_approached(helix_plan, plan):
    off = scan.SimulatedNetwork.for_plan(plan, offset=500)
    result, _, _ = run(helix_plan, plan, network=off)
    assert result.fault.kind == co.FaultClass.start_mismatch
    assert "node 1 (axis 0)" in result.reason and "500" in result.reason
    off = scan.SimulatedNetwork.for_plan(plan, offset=500)
    result, _, net = run(helix_plan, plan, network=off, config=scan.default_config(approach=True, steps=3))
    assert result.completed, result.reason
    assert result.last_step == 2
    np.testing.assert_array_equal(net.positions(), plan.target[2])


def test_the_history_holds_one_durable_row_per_step(helix_plan, plan, tmp_path):
    db = tmp_path / "run.sqlite"
    result, _, _ = run(helix_plan, plan, history=db, config=scan.default_config(steps=6))
    assert result.completed and result.history == str(db)
    with scan.History(db) as h:
        assert h.steps() == list(range(6))
        assert h.pragma("journal_mode") == "wal"
        assert h.meta("schema") == "serpentine-history" and h.meta("schema_version") == "1"
        assert h.meta("plan_text") == helix_plan.read_text()
        assert h.meta("node_ids") == " ".join(map(str, range(1, 20)))
        rows = h.rows()
        np.testing.assert_array_equal(rows[5].targets, plan.target[5])
        assert rows[5].base_mm == pytest.approx(plan.base[5])
        assert [e[1] for e in h.events()] == ["run", "end"]
    with sqlite3.connect(db) as raw:
        (alpha,) = raw.execute("SELECT alpha_rad FROM step_joints WHERE step = 3 AND joint = 6").fetchone()
        assert alpha == plan.angles[3, 5, 0]
        elapsed = [r[0] for r in raw.execute("SELECT elapsed_s FROM steps ORDER BY step")]
        assert elapsed == sorted(elapsed) and elapsed[0] >= 0
    # a second run on a history beyond the start is refused, as serpentine-can refuses it
    with pytest.raises(scan.HistoryError, match="the arm is not at a start; retract it first"):
        run(helix_plan, plan, history=db)


def test_the_history_records_a_fault(helix_plan, plan, tmp_path):
    db = tmp_path / "fault.sqlite"
    inject = at_step(3, co.ControllerPhase.moving, lambda net, now: net.drive(2).stop_heartbeat())
    result, _, _ = run(helix_plan, plan, history=db, inject=inject)
    assert not result.completed
    with scan.History(db) as h:
        assert h.steps() == list(range(result.completed_step + 1))
        kinds = [e[1] for e in h.events()]
        assert kinds == ["run", "fault"]
        assert h.events()[-1][3].startswith("heartbeat missing: ") and "node 2 (axis 1)" in h.events()[-1][3]


def test_another_programs_database_is_refused(tmp_path):
    db = tmp_path / "other.sqlite"
    with sqlite3.connect(db) as raw:
        raw.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)")
        raw.execute("INSERT INTO meta VALUES ('schema', 'something-else')")
    with pytest.raises(scan.HistoryError, match="is not a serpentine history"):
        scan.History(db)


def test_a_plan_in_memory_runs_too(plan):
    short = splan.plan_motion(plan.manipulator, (plan.angles[:4], plan.base[:4]))
    net = scan.SimulatedNetwork.for_plan(short)
    try:
        result = scan.run_plan(short, net.host_bus(), clock=net.clock())
    finally:
        net.close()
    assert result.completed and result.steps_completed == 4


def test_a_real_time_run_against_drives_in_a_thread(helix_plan, plan):
    with scan.SimulatedNetwork.for_plan(plan) as net:
        net.start(period=0.001)
        # The drives answer from a Python thread: on a loaded machine it can stall past the 100 ms
        # SDO timeout somewhere in the ~60 transfers of each drive's bring-up.
        config = scan.default_config(steps=2, sdo_timeout_ms=1000)
        result = scan.run_plan(helix_plan, net.host_bus(), config=config, time_limit=20)
    assert result.completed, result.reason
    assert result.duration_s > plan.duration[:2].sum()


def test_the_callers_config_is_not_changed_and_a_runner_runs_once(helix_plan, plan, tmp_path):
    config = scan.default_config(steps=2)
    config.hold_after_step = False
    net = scan.SimulatedNetwork.for_plan(plan)
    try:
        runner = scan.PlanRunner(
            helix_plan, net.host_bus(), clock=net.clock(), config=config, history=tmp_path / "h"
        )
        assert runner.config.hold_after_step and not config.hold_after_step
        assert runner.run().completed
        with pytest.raises(RuntimeError, match="has run already"):
            runner.run()
    finally:
        net.close()


def test_bad_arguments_are_refused(helix_plan, plan):
    with scan.SimulatedNetwork.for_plan(plan) as net:
        with pytest.raises(ValueError, match="period"):
            scan.PlanRunner(helix_plan, net.host_bus(), period=0)
        bad = scan.default_config()
        bad.host_heartbeat_ms = 0
        with pytest.raises(ValueError, match="controller config: heartbeat"):
            scan.PlanRunner(helix_plan, net.host_bus(), config=bad)
        with pytest.raises(splan.PlanFileError):
            scan.PlanRunner(helix_plan.parent / "missing.plan", net.host_bus())
    with pytest.raises(ValueError, match="sync_ms"):
        scan.default_config(sync_ms=0)


def test_ctrl_c_halts_the_drives_instead_of_raising(helix_plan, plan):
    import os
    import signal

    def inject(runner, net, now):
        c = runner.controller
        if c.step == 3 and c.phase == co.ControllerPhase.moving and not getattr(inject, "sent", False):
            inject.sent = True
            os.kill(os.getpid(), signal.SIGINT)

    before = signal.getsignal(signal.SIGINT)
    result, _, net = run(helix_plan, plan, inject=inject)
    assert signal.getsignal(signal.SIGINT) is before
    assert result.fault.kind == co.FaultClass.operator_stop and result.exit_code == 130
    assert result.fault.reaction == co.Reaction.halt and result.standstill_confirmed
    assert not any(net.drives[i].moving for i in range(len(net.drives)))
