// The controller's continuous mode (controller_stream.hpp, docs/design.md §15) against simulated
// CSP drives, in simulated time: the bring-up in cyclic synchronous position (or the fallback to
// profile position when one drive lacks it), a plan streamed with its steps completed as they are
// passed, and the online waypoints of the teleop executor.

#include "controller_bench.hpp"
#include "serpentine/trajectory.hpp"

using namespace controller_test;

namespace {

// The SDO downloads to `node` of one object, as their values in order.
std::vector<std::uint32_t> downloads(const Bench& bench, std::uint8_t node, std::uint16_t index,
                                     std::uint8_t sub) {
  std::vector<std::uint32_t> values;
  for (const CanFrame& f : bench.sent)
    if (f.id == cob::sdo_rx(node) && (f.data[0] & 0xE0) == 0x20 && get_u16(&f.data[1]) == index &&
        f.data[3] == sub)
      values.push_back(get_u32(&f.data[4]));
  return values;
}

}  // namespace

TEST(ControllerConfig, ContinuousFieldsAreValidated) {
  ControllerConfig c = continuous_config();
  EXPECT_EQ(c.validation_error(), "");
  c.sync_period_ns = 2'500'000;
  EXPECT_NE(c.validation_error().find("sync_period_ns: continuous motion writes it to 0x60C2:1 in ms"),
            std::string::npos)
      << c.validation_error();
  c = continuous_config();
  c.following_error_window = 0;
  EXPECT_NE(c.validation_error().find("following_error_window: expected > 0 counts, got 0"),
            std::string::npos);
  c = continuous_config();
  c.stream.capacity = 1;
  EXPECT_NE(c.validation_error().find("stream.capacity: expected 2 .. 4096 waypoints, got 1"),
            std::string::npos);
  c = continuous_config();
  c.stream.margin = 1.5;
  EXPECT_NE(c.validation_error().find("stream.margin"), std::string::npos);
  c = continuous_config();
  c.lookahead = 0;
  EXPECT_NE(c.validation_error().find("lookahead: expected at least 1 step, got 0"), std::string::npos);
  ControllerConfig pp;
  pp.online = true;
  EXPECT_EQ(pp.validation_error(), "online: waypoints pushed online need motion = continuous");
}

TEST(ControllerCsp, BringsUpEveryDriveInCyclicSynchronousPosition) {
  const Plan& plan = plan5();
  Bench bench(plan, continuous_config(), csp_drives(plan));
  ASSERT_TRUE(bench.run_until([&] { return bench.controller.phase() == ControllerPhase::streaming; }))
      << bench.fault_text();
  EXPECT_TRUE(bench.controller.continuous());
  for (std::size_t a = 0; a < bench.net.size(); ++a) {
    const std::uint8_t node = bench.controller.node(static_cast<int>(a));
    EXPECT_EQ(downloads(bench, node, 0x6060, 0), std::vector<std::uint32_t>{8}) << "node " << int(node);
    EXPECT_EQ(downloads(bench, node, 0x60C2, 1), std::vector<std::uint32_t>{10});
    EXPECT_EQ(downloads(bench, node, 0x60C2, 2), std::vector<std::uint32_t>{0xFD});
    EXPECT_EQ(downloads(bench, node, 0x6065, 0), std::vector<std::uint32_t>{5000});
    EXPECT_TRUE(downloads(bench, node, 0x6081, 0).empty());  // no profile in CSP
    EXPECT_TRUE(downloads(bench, node, 0x6083, 0).empty());
    EXPECT_EQ(downloads(bench, node, 0x6084, 0).size(), 1u);  // the halt ramp, once
    EXPECT_EQ(bench.net[a].mode_of_operation_display(), 8);
  }
}

TEST(ControllerCsp, OneDriveWithoutCspMakesTheWholeRunProfilePositionAndSaysSo) {
  const Plan& plan = plan5();
  std::vector<DriveConfig> drives = csp_drives(plan);
  drives[3].supported_modes = 0x1;  // profile position only
  Bench bench(plan, continuous_config(), drives);
  ASSERT_EQ(bench.run(), ControllerStatus::completed) << bench.fault_text();
  EXPECT_FALSE(bench.controller.continuous());
  EXPECT_EQ(bench.recorder.steps, (std::vector<int>{0, 1, 2, 3, 4}));
  int no_csp = 0;
  for (const DriveNote& n : bench.recorder.notes)
    if (n.kind == NoteKind::no_csp) {
      ++no_csp;
      EXPECT_EQ(n.axis, 3);
    }
  EXPECT_EQ(no_csp, 1);
  EXPECT_NE(bench.recorder.notes_text().find(
                "0x6502 (supported drive modes) = 0x00000001 lacks cyclic synchronous position (bit 7): the "
                "whole run falls back to profile position (stop-and-go)"),
            std::string::npos)
      << bench.recorder.notes_text();
  for (std::size_t a = 0; a < bench.net.size(); ++a) {
    EXPECT_EQ(downloads(bench, bench.controller.node(static_cast<int>(a)), 0x6060, 0),
              std::vector<std::uint32_t>{1});
    EXPECT_EQ(bench.net[a].position_actual(), plan.target(4, static_cast<int>(a)));
  }
}

TEST(ControllerCsp, OnlineWaypointsNeedCspOnEveryDrive) {
  const Plan& plan = plan5();
  std::vector<DriveConfig> drives = csp_drives(plan);
  drives[0].supported_modes = 0x1;
  ControllerConfig c = continuous_config();
  c.online = true;
  Bench bench(plan, c, drives);
  ASSERT_EQ(bench.run(), ControllerStatus::stopped);
  EXPECT_EQ(bench.controller.fault().kind, FaultClass::bring_up);
  EXPECT_NE(bench.fault_text().find("online waypoints need cyclic synchronous position"), std::string::npos)
      << bench.fault_text();
}

TEST(ControllerCsp, StreamsAPlanAndCompletesEveryStepOnEveryTarget) {
  const Plan& plan = plan5();
  Bench bench(plan, continuous_config(), csp_drives(plan));
  std::vector<std::int64_t> completed_ns;
  std::size_t last_step_sent = 0;
  bench.recorder.on_step = [&](int step) {
    completed_ns.push_back(bench.now);
    if (step == 4) last_step_sent = bench.sent.size();
  };
  ASSERT_EQ(bench.run(), ControllerStatus::completed) << bench.fault_text();
  EXPECT_TRUE(bench.controller.continuous());
  EXPECT_EQ(bench.recorder.steps, (std::vector<int>{0, 1, 2, 3, 4}));
  for (std::size_t a = 0; a < bench.net.size(); ++a)
    EXPECT_EQ(bench.net[a].position_actual(), plan.target(4, static_cast<int>(a))) << "axis " << a;
  EXPECT_LE(bench.controller.stats().max_following_error, 2);
  // After the last step, until NMT stops the PDOs: the standing set-point after every SYNC (a
  // CSP drive expects one per SYNC).
  std::size_t syncs = 0;
  for (std::size_t i = last_step_sent, rpdos = 0; i < bench.sent.size(); ++i) {
    const CanFrame& f = bench.sent[i];
    const bool sync = f.id == cob::sync, nmt = f.id == 0;
    if ((sync || nmt) && syncs > 0) {
      EXPECT_EQ(rpdos, bench.net.size()) << "frame " << i;
    }
    if (nmt) break;
    if (sync) ++syncs, rpdos = 0;
    if (classify(f.id).function == CobFunction::rpdo1) {
      ++rpdos;
      EXPECT_EQ(get_u16(&f.data[0]), controlword::enable_operation);
    }
  }
  EXPECT_GT(syncs, 0u);
  std::cout << "steps completed at";
  for (const std::int64_t t : completed_ns) std::cout << " " << t / ms << " ms";
  std::cout << "; max following error " << bench.controller.stats().max_following_error << " counts\n";
}

TEST(ControllerCsp, OnlineWaypointsArePassedHaltedResumedAndFinished) {
  const Plan& plan = plan5();
  ControllerConfig c = continuous_config();
  c.online = true;
  Bench bench(plan, c, csp_drives(plan));
  Controller& ctl = bench.controller;
  ASSERT_TRUE(bench.run_until([&] { return ctl.streaming(); })) << bench.fault_text();
  EXPECT_EQ(bench.recorder.steps, std::vector<int>{0});
  EXPECT_EQ(ctl.waypoints(), 1);
  const int axes = ctl.axes();
  Eigen::VectorXd w(axes);
  const auto row = [&](int k) {
    for (int a = 0; a < axes; ++a) w[a] = static_cast<double>(plan.target(k, a));
    return w;
  };
  EXPECT_EQ(ctl.push_waypoint(row(1)), StreamStatus::ok);
  EXPECT_EQ(ctl.push_waypoint(row(1)), StreamStatus::duplicate);
  EXPECT_EQ(ctl.push_waypoint(row(2)), StreamStatus::ok);
  EXPECT_EQ(ctl.waypoints(), 3);
  EXPECT_EQ(ctl.push_waypoint(Eigen::VectorXd::Zero(axes - 1)), StreamStatus::wrong_size);
  Eigen::VectorXd far = row(2);
  far[0] = static_cast<double>(plan.limits.max_position[0]) + 1;
  EXPECT_EQ(ctl.push_waypoint(far), StreamStatus::out_of_limits);
  // Waypoint 1 is passed (its path is final: waypoint 2 follows); the stream stops at waypoint 1
  // only if told to: it plans to stop at the last final waypoint, 1, so step 1 ends at rest.
  ASSERT_TRUE(bench.run_until([&] { return bench.recorder.steps.size() == 2; }, 10'000))
      << bench.fault_text() << " phase " << phase_name(ctl.phase()) << " steps "
      << bench.recorder.steps.size() << " sp0 " << ctl.set_point(0) << " pos0 " << ctl.position(0) << " t "
      << ctl.stream_time();
  // Halt on the way to waypoint 3: the axes stop short of it, within the limits, and no step passes.
  EXPECT_EQ(ctl.push_waypoint(row(3)), StreamStatus::ok);
  EXPECT_EQ(ctl.push_waypoint(row(4)), StreamStatus::ok);
  ctl.halt_motion();
  for (int i = 0; i < 2000; ++i) bench.cycle();
  std::vector<std::int32_t> halted_at;
  for (std::size_t a = 0; a < bench.net.size(); ++a) halted_at.push_back(bench.net[a].position_actual());
  for (int i = 0; i < 100; ++i) bench.cycle();
  for (std::size_t a = 0; a < bench.net.size(); ++a)
    EXPECT_EQ(bench.net[a].position_actual(), halted_at[a]) << "axis " << a << " still moves after the halt";
  const std::size_t steps_halted = bench.recorder.steps.size();
  ctl.resume_motion();
  ctl.end_waypoints();
  ASSERT_TRUE(bench.run_until([&] { return bench.recorder.steps.size() == 5; }, 10'000))
      << bench.fault_text();
  EXPECT_EQ(steps_halted, 2u);  // halted on waypoint 1: none passed while halted
  EXPECT_EQ(bench.recorder.steps, (std::vector<int>{0, 1, 2, 3, 4}));
  ctl.finish(bench.now);
  EXPECT_EQ(ctl.push_waypoint(row(3)), StreamStatus::not_streaming);
  ASSERT_EQ(bench.run(10'000), ControllerStatus::completed) << bench.fault_text();
  for (std::size_t a = 0; a < bench.net.size(); ++a)
    EXPECT_EQ(bench.net[a].position_actual(), plan.target(4, static_cast<int>(a))) << "axis " << a;
}

// The controller pushes the rows as its window has room, as time_parametrise does: the steps
// complete a SYNC or two after the offline trajectory passes them, so a plan file's times are
// the controller's.
TEST(ControllerCsp, StepsCompleteWhenTimeParametrisePassesThem) {
  const Plan& plan = plan30();
  const ControllerConfig config = continuous_config();
  Bench bench(plan, config, csp_drives(plan));
  std::vector<std::int64_t> completed_ns;
  bench.recorder.on_step = [&](int) { completed_ns.push_back(bench.now); };
  ASSERT_EQ(bench.run(), ControllerStatus::completed) << bench.fault_text();
  ASSERT_EQ(completed_ns.size(), static_cast<std::size_t>(plan.steps()));
  const SetPointTable table = set_point_table(plan);
  StreamOptions options = config.stream;
  options.period = config.sync_period_ns * 1e-9;
  const Trajectory offline =
      time_parametrise(table.limits.max_velocity, table.limits.max_acceleration,
                       Eigen::MatrixXd(table.target.transpose().cast<double>()), options);
  ASSERT_EQ(offline.pass_time.size(), completed_ns.size());
  const double period = options.period;
  for (int k = 2; k < plan.steps(); ++k) {
    const double online = (completed_ns[k] - completed_ns[1]) * 1e-9;
    const double expected = offline.pass_time[k] - offline.pass_time[1];
    EXPECT_NEAR(online, expected, 2 * period) << "step " << k;
  }
  std::cout << "plan of " << plan.steps() << " steps: " << (completed_ns.back() - completed_ns[0]) * 1e-6
            << " ms from step 0 to the last (time_parametrise " << offline.duration * 1e3 << " ms)\n";
}

// hold_after_step: the stream is never given a step past the last recorded + lookahead; a stall
// in the history brings the arm to rest at the last step whose path is final (one before the
// last given), and it goes on when the rows are durable.
TEST(ControllerCsp, HoldAfterStepGatesTheStreamByRecordedStepsAndLookahead) {
  const Plan& plan = plan30();
  ControllerConfig config = continuous_config();
  config.hold_after_step = true;
  config.lookahead = 3;
  Bench bench(plan, config, csp_drives(plan));
  int recorded = -1;
  bool stall = true;
  bench.recorder.on_step = [&](int step) {
    EXPECT_LE(step, recorded + config.lookahead) << "a step beyond recorded + lookahead was streamed";
    if (!(stall && step >= 10)) bench.controller.step_recorded(recorded = step);
  };
  ASSERT_TRUE(bench.run_until([&] { return bench.controller.completed_step() == 8 + config.lookahead; }))
      << bench.fault_text();
  for (int i = 0; i < 1000; ++i) bench.cycle();  // the history stalls for a second
  EXPECT_EQ(bench.controller.completed_step(), 8 + config.lookahead);
  std::vector<std::int32_t> at;
  for (std::size_t a = 0; a < bench.net.size(); ++a) at.push_back(bench.net[a].position_actual());
  for (int i = 0; i < 100; ++i) bench.cycle();
  for (std::size_t a = 0; a < bench.net.size(); ++a) {
    EXPECT_EQ(bench.net[a].position_actual(), at[a]) << "axis " << a << ": at rest during the stall";
    EXPECT_EQ(at[a], plan.target(8 + config.lookahead, static_cast<int>(a)));
  }
  stall = false;
  for (int k = recorded + 1; k <= bench.controller.completed_step(); ++k)
    bench.controller.step_recorded(recorded = k);
  ASSERT_EQ(bench.run(), ControllerStatus::completed) << bench.fault_text();
  EXPECT_EQ(bench.controller.completed_step(), plan.steps() - 1);
}

// The arm moves through the plan: between the first and the last step no SYNC period where the
// stream stands still, and (on this plan, whose axes all run monotonically) no axis stops.
TEST(ControllerCsp, NoAxisStopsMidPath) {
  const Plan& plan = plan30();
  Bench bench(plan, continuous_config(), csp_drives(plan));
  Controller& ctl = bench.controller;
  int stops = 0, samples = 0;
  std::int64_t last_sync = -1;
  bench.every_cycle = [&] {
    if (ctl.phase() != ControllerPhase::streaming || ctl.completed_step() < 1 ||
        ctl.completed_step() >= plan.steps() - 2)
      return;
    if (static_cast<std::int64_t>(ctl.stats().syncs_sent) == last_sync) return;
    last_sync = static_cast<std::int64_t>(ctl.stats().syncs_sent);
    ++samples;
    for (int a = 0; a < ctl.axes(); ++a)
      if (ctl.set_point_velocity(a) == 0.0) ++stops;
  };
  ASSERT_EQ(bench.run(), ControllerStatus::completed) << bench.fault_text();
  EXPECT_GT(samples, 50);
  EXPECT_EQ(stops, 0);
}
