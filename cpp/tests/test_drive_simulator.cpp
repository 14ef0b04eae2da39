// The CiA 402 drive simulator against the host-side pieces (SdoClient, HeartbeatConsumer, the
// FSA helpers, the PDO1 codec): boot, the object dictionary and its aborts, the state machine,
// a full bring-up and profile-position moves to target reached, and every injected fault
// detected the way the host will detect it. Time is simulated, in 1 ms steps unless stated.

#include "drive_bench.hpp"

using namespace drive_test;

// ---------------------------------------------------------------------------------------------
// The motion profile on its own.

namespace {
struct ProfileCase {
  double position, velocity, target, v_max, accel, decel;
};

// Samples the whole profile: continuous position and velocity, bounded speed and acceleration,
// and exactly on target at the end.
void check_profile(const ProfileCase& c) {
  serpentine::TrapezoidProfile profile;
  const std::int64_t start = 7 * s;
  profile.plan_move(start, c.position, c.velocity, c.target, c.v_max, c.accel, c.decel);
  const std::int64_t dt = 100'000;  // 0.1 ms
  const double speed_bound = std::max(c.v_max, std::abs(c.velocity)) * (1 + 1e-9);
  const double accel_bound = std::max(c.accel, c.decel) * (1 + 1e-9);
  auto previous = profile.at(start);
  EXPECT_DOUBLE_EQ(previous.position, c.position);
  EXPECT_DOUBLE_EQ(previous.velocity, c.velocity);
  for (std::int64_t t = start + dt; t <= profile.end_ns() + dt; t += dt) {
    const auto now = profile.at(t);
    const double seconds = dt * 1e-9;
    ASSERT_LE(std::abs(now.position - previous.position), speed_bound * seconds + 1e-6) << t - start;
    ASSERT_LE(std::abs(now.velocity - previous.velocity), accel_bound * seconds + 1e-6) << t - start;
    ASSERT_LE(std::abs(now.velocity), speed_bound);
    previous = now;
  }
  EXPECT_TRUE(profile.at(profile.end_ns()).done);
  EXPECT_FALSE(profile.at(profile.end_ns() - 1).done);
  EXPECT_EQ(profile.at(profile.end_ns()).position, c.target);
  EXPECT_NEAR(profile.at(profile.end_ns() - 1).position, c.target, 1e-3);
}
}  // namespace

TEST(TrapezoidProfile, DurationsOfTheClassicShapes) {
  serpentine::TrapezoidProfile profile;
  profile.plan_move(0, 0, 0, 100'000, 50'000, 100'000, 100'000);  // trapezoid
  EXPECT_EQ(profile.end_ns(), 2500 * ms);
  profile.plan_move(0, 0, 0, 100'000, 50'000, 100'000, 50'000);  // slower braking
  EXPECT_EQ(profile.end_ns(), 2750 * ms);
  profile.plan_move(0, 0, 0, -20'000, 50'000, 100'000, 100'000);  // triangle
  EXPECT_NEAR(static_cast<double>(profile.end_ns()) / s, 2 * std::sqrt(0.2), 1e-9);
  EXPECT_NEAR(std::abs(profile.at(profile.end_ns() / 2).velocity), 100'000 * std::sqrt(0.2), 1);
  profile.plan_stop(0, 500, -50'000, 100'000);
  EXPECT_EQ(profile.end_ns(), 500 * ms);
  EXPECT_DOUBLE_EQ(profile.end_position(), 500 - 12'500);
  profile.plan_move(0, 42, 0, 42, 50'000, 100'000, 100'000);  // already there
  EXPECT_TRUE(profile.at(0).done);
  EXPECT_EQ(profile.at(0).position, 42);
}

TEST(TrapezoidProfile, EveryStartStateLandsOnTheTarget) {
  const ProfileCase cases[] = {
      {0, 0, 100'000, 50'000, 100'000, 100'000},
      {0, 0, 100'000, 50'000, 100'000, 50'000},
      {0, 0, -20'000, 50'000, 100'000, 100'000},
      {0, 50'000, -10'000, 50'000, 100'000, 100'000},    // moving away: stop, then back
      {0, 50'000, 5'000, 50'000, 100'000, 100'000},      // too fast to stop: overshoot, then back
      {0, 80'000, 1'000'000, 50'000, 100'000, 100'000},  // faster than v_max: slow down first
      {1000, -3'000, 1000, 50'000, 100'000, 100'000},    // on target but moving
      {0, 20'000, 100'000, 50'000, 100'000, 100'000},    // moving toward: keeps going
      {-7, 0, 3, 50'000, 100'000, 100'000},              // a few counts
  };
  for (const ProfileCase& c : cases) {
    SCOPED_TRACE(testing::Message() << "from " << c.position << " at " << c.velocity << " to " << c.target);
    ASSERT_NO_FATAL_FAILURE(check_profile(c));
  }
  std::uint32_t seed = 99;
  const auto uniform = [&](double lo, double hi) {
    seed = seed * 1664525u + 1013904223u;
    return lo + (hi - lo) * (seed >> 8) / double(1u << 24);
  };
  for (int i = 0; i < 200; ++i) {
    const ProfileCase c{uniform(-1e5, 1e5), uniform(-6e4, 6e4), std::round(uniform(-1e5, 1e5)),
                        uniform(1e3, 5e4),  uniform(1e4, 1e6),  uniform(1e4, 1e6)};
    SCOPED_TRACE(testing::Message() << "random case " << i);
    ASSERT_NO_FATAL_FAILURE(check_profile(c));
  }
}

// ---------------------------------------------------------------------------------------------
// Boot, NMT and heartbeat.

TEST(DriveSimulator, BootsIntoPreOperationalWithABootUpMessage) {
  DriveSimulator drive(drive_config(5));
  EXPECT_FALSE(drive.booted());
  // Before power-on nothing is heard.
  std::array<CanFrame, 8> out{};
  EXPECT_EQ(drive.collect(0, out), 0u);
  drive.tick(0);
  ASSERT_EQ(drive.collect(0, out), 1u);
  EXPECT_EQ(out[0], make_frame(0x705, {0x00}));
  EXPECT_EQ(drive.nmt_state(), NmtState::pre_operational);
  EXPECT_EQ(drive.drive_state(), DriveState::switch_on_disabled);
  EXPECT_EQ(decode_statusword(drive.statusword()), DriveState::switch_on_disabled);
  // Heartbeat producer off by default: silence.
  drive.tick(5 * s);
  EXPECT_EQ(drive.collect(5 * s, out), 0u);
}

TEST(DriveSimulator, HeartbeatFollowsNmtState) {
  Bench bench({drive_config(5)});
  ASSERT_EQ(bench.write(5, 0x1017, 0, 100, 2), SdoStatus::done);
  bench.received.clear();
  bench.run_for(1000 * ms);
  std::vector<CanFrame> beats = bench.frames_with_id(0x705);
  ASSERT_GE(beats.size(), 9u);
  ASSERT_LE(beats.size(), 10u);
  for (const CanFrame& f : beats) EXPECT_EQ(f, make_frame(0x705, {0x7F}));

  bench.send(nmt_frame(NmtCommand::start, 5));
  bench.received.clear();
  bench.run_for(300 * ms);
  beats = bench.frames_with_id(0x705);
  ASSERT_EQ(beats.size(), 3u);
  EXPECT_EQ(beats.back(), make_frame(0x705, {0x05}));

  bench.send(nmt_frame(NmtCommand::stop, 0));  // to all nodes
  bench.received.clear();
  bench.run_for(200 * ms);
  EXPECT_EQ(bench.frames_with_id(0x705).back(), make_frame(0x705, {0x04}));
  // Stopped: SDO is not served.
  EXPECT_EQ(bench.read(5, 0x6041, 0), SdoStatus::timed_out);

  bench.send(nmt_frame(NmtCommand::enter_pre_operational, 5));
  EXPECT_EQ(bench.read(5, 0x6041, 0), SdoStatus::done);
  // An NMT command for another node changes nothing.
  bench.send(nmt_frame(NmtCommand::start, 6));
  bench.step();
  EXPECT_EQ(bench.drive(5).nmt_state(), NmtState::pre_operational);
}

TEST(DriveSimulator, HostHeartbeatConsumerFollowsTheDrive) {
  Bench bench({drive_config(5)});
  ASSERT_EQ(bench.write(5, 0x1017, 0, 10, 2), SdoStatus::done);
  HeartbeatConsumer consumer(5, 10 * ms);
  consumer.start(bench.now);
  for (int i = 0; i < 200; ++i) {
    for (const CanFrame& f : bench.step()) consumer.receive(f, bench.now);
    ASSERT_EQ(consumer.tick(bench.now), HeartbeatEvent::none) << "at " << bench.now / ms << " ms";
  }
  EXPECT_GE(consumer.heartbeats(), 19u);
}

TEST(DriveSimulator, NmtResetNodeRestoresTheDefaults) {
  Bench bench({drive_config(5)});
  ASSERT_EQ(bench.write(5, 0x6060, 0, 1, 1), SdoStatus::done);
  ASSERT_EQ(bench.write(5, 0x1017, 0, 50, 2), SdoStatus::done);
  bench.received.clear();
  bench.send(nmt_frame(NmtCommand::reset_node, 5));
  bench.step();
  ASSERT_FALSE(bench.received.empty());
  EXPECT_EQ(bench.received.front(), make_frame(0x705, {0x00}));
  std::uint32_t value = 99;
  EXPECT_EQ(bench.read(5, 0x6060, 0, &value), SdoStatus::done);
  EXPECT_EQ(value, 0u);
  EXPECT_EQ(bench.read(5, 0x1017, 0, &value), SdoStatus::done);
  EXPECT_EQ(value, 0u);

  // Reset communication keeps the application objects but resets 0x1017.
  ASSERT_EQ(bench.write(5, 0x6060, 0, 1, 1), SdoStatus::done);
  ASSERT_EQ(bench.write(5, 0x1017, 0, 50, 2), SdoStatus::done);
  bench.send(nmt_frame(NmtCommand::reset_communication, 5));
  bench.step();
  EXPECT_EQ(bench.read(5, 0x6060, 0, &value), SdoStatus::done);
  EXPECT_EQ(value, 1u);
  EXPECT_EQ(bench.read(5, 0x1017, 0, &value), SdoStatus::done);
  EXPECT_EQ(value, 0u);
  EXPECT_EQ(bench.drive(5).counters().boot_ups, 3u);
}

// ---------------------------------------------------------------------------------------------
// Object dictionary.

TEST(DriveSimulator, SdoWriteAndReadBackByteExact) {
  DriveSimulator drive(drive_config(5));
  drive.tick(0);
  std::array<CanFrame, 8> out{};
  drive.collect(0, out);
  ASSERT_EQ(drive.receive(make_frame(0x605, {0x2F, 0x60, 0x60, 0x00, 0x01, 0x00, 0x00, 0x00}), 1 * ms),
            ReceiveStatus::accepted);
  ASSERT_EQ(drive.collect(1 * ms, out), 1u);
  EXPECT_EQ(out[0], make_frame(0x585, {0x60, 0x60, 0x60, 0x00, 0x00, 0x00, 0x00, 0x00}));
  drive.receive(make_frame(0x605, {0x40, 0x61, 0x60, 0x00, 0, 0, 0, 0}), 2 * ms);
  ASSERT_EQ(drive.collect(2 * ms, out), 1u);
  EXPECT_EQ(out[0], make_frame(0x585, {0x4F, 0x61, 0x60, 0x00, 0x01, 0x00, 0x00, 0x00}));
  drive.receive(make_frame(0x605, {0x23, 0x7A, 0x60, 0x00, 0xA0, 0x86, 0x01, 0x00}), 3 * ms);
  ASSERT_EQ(drive.collect(3 * ms, out), 1u);
  EXPECT_EQ(out[0], make_frame(0x585, {0x60, 0x7A, 0x60, 0x00, 0, 0, 0, 0}));
  EXPECT_EQ(drive.target_position_object(), 100000);
  drive.receive(make_frame(0x605, {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}), 4 * ms);
  ASSERT_EQ(drive.collect(4 * ms, out), 1u);
  EXPECT_EQ(out[0], make_frame(0x585, {0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}));  // 0x00020192
  // Another node's SDO is not for us.
  EXPECT_EQ(drive.receive(make_frame(0x606, {0x40, 0x00, 0x10, 0x00, 0, 0, 0, 0}), 5 * ms),
            ReceiveStatus::ignored);
}

TEST(DriveSimulator, SdoReadsEveryObject) {
  Bench bench({drive_config(5)});
  const std::pair<std::uint16_t, std::uint8_t> objects[] = {
      {0x1000, 0}, {0x1001, 0}, {0x1016, 0}, {0x1016, 1}, {0x1017, 0}, {0x6040, 0}, {0x6041, 0}, {0x6060, 0},
      {0x6061, 0}, {0x6064, 0}, {0x6065, 0}, {0x607A, 0}, {0x607D, 0}, {0x607D, 1}, {0x607D, 2}, {0x607F, 0},
      {0x6081, 0}, {0x6083, 0}, {0x6084, 0}, {0x603F, 0}, {0x605A, 0}, {0x6085, 0}, {0x6007, 0}, {0x6067, 0},
      {0x6502, 0}, {0x1016, 2}, {0x1400, 1}, {0x1603, 8}, {0x1A00, 0}, {0x1803, 2}};
  for (const auto& [index, sub] : objects)
    EXPECT_EQ(bench.read(5, index, sub), SdoStatus::done) << std::hex << index << ":" << int(sub);
  std::uint32_t value = 0;
  EXPECT_EQ(bench.read(5, 0x607D, 0, &value), SdoStatus::done);
  EXPECT_EQ(value, 2u);
  EXPECT_EQ(bench.read(5, 0x1016, 0, &value), SdoStatus::done);
  EXPECT_EQ(value, 2u);
  EXPECT_EQ(bench.read(5, 0x607D, 1, &value), SdoStatus::done);
  EXPECT_EQ(static_cast<std::int32_t>(value), std::numeric_limits<std::int32_t>::min());
}

TEST(DriveSimulator, SdoAbortsSayWhy) {
  Bench bench({drive_config(5)});
  struct Case {
    bool write;
    std::uint16_t index;
    std::uint8_t sub;
    std::uint32_t value;
    std::size_t size;
    std::uint32_t abort;
  };
  const Case cases[] = {
      {false, 0x2000, 0, 0, 0, sdo_abort::no_object},
      {true, 0x2000, 0, 1, 4, sdo_abort::no_object},
      {false, 0x6040, 1, 0, 0, sdo_abort::no_sub_index},
      {true, 0x607D, 3, 0, 4, sdo_abort::no_sub_index},
      {true, 0x6041, 0, 0x0F, 2, sdo_abort::read_only},
      {true, 0x6064, 0, 0, 4, sdo_abort::read_only},
      {true, 0x1000, 0, 0, 4, sdo_abort::read_only},
      {true, 0x607D, 0, 2, 1, sdo_abort::read_only},
      {true, 0x607A, 0, 100, 2, sdo_abort::length_mismatch},
      {true, 0x6040, 0, 6, 4, sdo_abort::length_mismatch},
      {true, 0x6060, 0, 3, 1, sdo_abort::value_range},     // only profile position
      {true, 0x6060, 0, 0xFF, 1, sdo_abort::value_range},  // -1, homing... not supported
      {true, 0x6081, 0, 0, 4, sdo_abort::value_too_low},
      {true, 0x6083, 0, 0, 4, sdo_abort::value_too_low},
      {true, 0x1016, 1, 0x01000000, 4, sdo_abort::value_range},
  };
  for (const Case& c : cases) {
    const SdoStatus status =
        c.write ? bench.write(5, c.index, c.sub, c.value, c.size) : bench.read(5, c.index, c.sub);
    EXPECT_EQ(status, SdoStatus::aborted) << std::hex << c.index << ":" << int(c.sub);
    EXPECT_EQ(bench.abort_code(5), c.abort)
        << std::hex << c.index << ":" << int(c.sub) << " " << bench.clients.at(5).error_message();
  }
  // Targets outside the software limits are refused with the direction.
  ASSERT_EQ(bench.write(5, 0x607D, 1, static_cast<std::uint32_t>(-1000), 4), SdoStatus::done);
  ASSERT_EQ(bench.write(5, 0x607D, 2, 1000, 4), SdoStatus::done);
  EXPECT_EQ(bench.write(5, 0x607A, 0, 1001, 4), SdoStatus::aborted);
  EXPECT_EQ(bench.abort_code(5), sdo_abort::value_too_high);
  EXPECT_EQ(std::string(bench.clients.at(5).error_message()), "value of parameter written too high");
  EXPECT_EQ(bench.write(5, 0x607A, 0, static_cast<std::uint32_t>(-1001), 4), SdoStatus::aborted);
  EXPECT_EQ(bench.abort_code(5), sdo_abort::value_too_low);
  EXPECT_EQ(bench.write(5, 0x607A, 0, 1000, 4), SdoStatus::done);

  // A segmented download is answered with "command specifier".
  bench.received.clear();
  bench.send(make_frame(0x605, {0x21, 0x7A, 0x60, 0x00, 0x04, 0, 0, 0}));
  bench.step();
  ASSERT_EQ(bench.received.size(), 1u);
  EXPECT_EQ(bench.received[0], make_frame(0x585, {0x80, 0x7A, 0x60, 0x00, 0x01, 0x00, 0x04, 0x05}));
  // A client abort is taken silently.
  bench.received.clear();
  bench.send(sdo_abort_frame(0x605, 0x607A, 0, sdo_abort::timeout));
  bench.step();
  EXPECT_TRUE(bench.received.empty());
  // Size not indicated: the object decides.
  bench.send(make_frame(0x605, {0x22, 0x81, 0x60, 0x00, 0x10, 0x27, 0x00, 0x00}));
  bench.step();
  std::uint32_t value = 0;
  EXPECT_EQ(bench.read(5, 0x6081, 0, &value), SdoStatus::done);
  EXPECT_EQ(value, 10000u);
}

// ---------------------------------------------------------------------------------------------
// State machine.

TEST(DriveSimulator, StateMachineOverSdo) {
  Bench bench({drive_config(5)});
  const auto command = [&](std::uint16_t word) {
    EXPECT_EQ(bench.write(5, 0x6040, 0, word, 2), SdoStatus::done);
    return bench.state_over_sdo(5);
  };
  EXPECT_EQ(bench.state_over_sdo(5), DriveState::switch_on_disabled);
  EXPECT_EQ(command(0x0F), DriveState::switch_on_disabled);  // needs shutdown first
  EXPECT_EQ(command(0x06), DriveState::ready_to_switch_on);
  EXPECT_EQ(command(0x07), DriveState::switched_on);
  EXPECT_EQ(command(0x06), DriveState::ready_to_switch_on);  // 6
  EXPECT_EQ(command(0x07), DriveState::switched_on);
  EXPECT_EQ(command(0x0F), DriveState::operation_enabled);
  EXPECT_EQ(command(0x07), DriveState::switched_on);  // 5
  EXPECT_EQ(command(0x0F), DriveState::operation_enabled);
  EXPECT_EQ(command(0x06), DriveState::ready_to_switch_on);  // 8
  EXPECT_EQ(command(0x0F), DriveState::operation_enabled);   // 3 + 4 in one go
  EXPECT_EQ(command(0x00), DriveState::switch_on_disabled);  // 9
  EXPECT_EQ(command(0x06), DriveState::ready_to_switch_on);
  EXPECT_EQ(command(0x02), DriveState::switch_on_disabled);  // 7
  std::uint32_t word = 0;
  ASSERT_EQ(bench.read(5, 0x6041, 0, &word), SdoStatus::done);
  EXPECT_TRUE(word & statusword::remote);
}

TEST(DriveSimulator, QuickStopRampsDownThenDisables) {
  DriveConfig config = drive_config(5);
  config.quick_stop_deceleration = 500'000;
  Bench bench({config});
  ASSERT_NO_FATAL_FAILURE(bring_up(bench, 5));
  send_set_point(bench, 5, 150'000);
  bench.run_for(1000 * ms);  // cruising at 50000 counts/s
  DriveSimulator& drive = bench.drive(5);
  ASSERT_NEAR(drive.demand_velocity(), 50'000, 1);
  ASSERT_EQ(bench.send(rpdo1_frame(5, controlword::quick_stop, 150'000)), TxStatus::sent);
  bench.step();
  EXPECT_EQ(drive.drive_state(), DriveState::quick_stop_active);
  EXPECT_EQ(decode_statusword(drive.statusword()), DriveState::quick_stop_active);
  const double at_quick_stop = drive.demand_position();
  bench.run_for(200 * ms);  // 50000 / 500000 = 0.1 s to stop
  EXPECT_EQ(drive.drive_state(), DriveState::switch_on_disabled);
  EXPECT_NEAR(drive.demand_position() - at_quick_stop, 2500, 60);  // v^2 / 2a, less the first ms
  EXPECT_FALSE(drive.moving());
}

// ---------------------------------------------------------------------------------------------
// Bring-up and profile position moves.

TEST(DriveSimulator, FullBringUpAndProfilePositionMoves) {
  Bench bench({drive_config(1), drive_config(2), drive_config(3)});
  for (std::uint8_t node = 1; node <= 3; ++node) ASSERT_NO_FATAL_FAILURE(bring_up(bench, node));

  // v = 50000, a = d = 100000: a trapezoid takes D / v + v / a, a triangle 2 sqrt(D / a).
  struct Move {
    std::uint8_t node;
    std::int32_t target;
    double seconds;
  };
  const Move moves[] = {{1, 100'000, 100'000 / 50'000.0 + 0.5},
                        {2, -60'000, 60'000 / 50'000.0 + 0.5},
                        {3, 20'000, 2 * std::sqrt(20'000 / 100'000.0)}};
  for (const Move& move : moves) {
    const std::int64_t start = bench.now;
    send_set_point(bench, move.node, move.target);
    EXPECT_TRUE(bench.drive(move.node).moving());
    std::vector<DriveFeedback> trace;
    const std::int64_t reached = wait_target_reached(bench, move.node, 5 * s, &trace);
    ASSERT_GT(reached, 0) << "node " << int(move.node);
    const double elapsed = static_cast<double>(reached - start) / s;
    // Seen on the first SYNC after the end of the move: at most one SYNC period late.
    EXPECT_GE(elapsed, move.seconds) << "node " << int(move.node);
    EXPECT_LE(elapsed, move.seconds + 0.015) << "node " << int(move.node);
    EXPECT_EQ(trace.back().position_actual, move.target);
    EXPECT_EQ(trace.back().state(), DriveState::operation_enabled);
    // Monotonic, within the profile velocity between SYNCs (10 ms).
    for (std::size_t i = 1; i < trace.size(); ++i) {
      const std::int64_t step = trace[i].position_actual - trace[i - 1].position_actual;
      EXPECT_LE(std::abs(step), 50'000 / 100 + 1);
      EXPECT_GE(step * (move.target > 0 ? 1 : -1), 0);
    }
    std::uint32_t actual = 0;
    EXPECT_EQ(bench.read(move.node, 0x6064, 0, &actual), SdoStatus::done);
    EXPECT_EQ(static_cast<std::int32_t>(actual), move.target);
  }
  // The others did not move.
  EXPECT_EQ(bench.drive(1).position_actual(), 100'000);
  EXPECT_EQ(bench.drive(2).position_actual(), -60'000);
}

TEST(DriveSimulator, TheWholeArmBringsUp) {
  std::vector<DriveConfig> configs;
  for (std::uint8_t node = 1; node <= 19; ++node) configs.push_back(drive_config(node));
  Bench bench(configs);
  EXPECT_EQ(bench.frames_with_id(0x713).size(), 1u);  // every drive said boot-up
  for (std::uint8_t node = 1; node <= 19; ++node) ASSERT_NO_FATAL_FAILURE(bring_up(bench, node));
  const auto frames = [&] {
    bench.send(make_frame(cob::sync, {}));
    return bench.step();
  }();
  int tpdos = 0;
  for (const CanFrame& f : frames) {
    DriveFeedback feedback;
    if (decode_tpdo1(f, feedback)) {
      ++tpdos;
      EXPECT_EQ(feedback.state(), DriveState::operation_enabled);
    }
  }
  EXPECT_EQ(tpdos, 19);
}

TEST(DriveSimulator, MidCruiseMatchesTheClosedForm) {
  Bench bench({drive_config(5)});
  ASSERT_NO_FATAL_FAILURE(bring_up(bench, 5));
  const std::int64_t start = bench.now;
  ASSERT_EQ(bench.send(rpdo1_frame(5, 0x1F, 100'000)), TxStatus::sent);
  DriveSimulator& drive = bench.drive(5);
  drive.tick(start + 250 * ms);  // accelerating: a t^2 / 2
  EXPECT_NEAR(drive.demand_position(), 0.5 * 100'000 * 0.25 * 0.25, 1e-6);
  drive.tick(start + 1250 * ms);  // cruising: 12500 + v (t - 0.5)
  EXPECT_NEAR(drive.demand_position(), 12'500 + 50'000 * 0.75, 1e-6);
  EXPECT_NEAR(drive.demand_velocity(), 50'000, 1e-6);
  EXPECT_EQ(drive.move_end_ns(), start + 2500 * ms);
  drive.tick(start + 2500 * ms - 1);
  EXPECT_TRUE(drive.moving());
  drive.tick(start + 2500 * ms);
  EXPECT_FALSE(drive.moving());
  EXPECT_EQ(drive.position_actual(), 100'000);
  EXPECT_TRUE(target_reached(drive.statusword()));
}

TEST(DriveSimulator, MaxProfileVelocityCapsTheMove) {
  Bench bench({drive_config(5)});
  ASSERT_NO_FATAL_FAILURE(bring_up(bench, 5));
  ASSERT_EQ(bench.write(5, 0x6081, 0, 200'000, 4), SdoStatus::done);  // above 0x607F = 80000
  send_set_point(bench, 5, 190'000);
  bench.run_for(1500 * ms);
  EXPECT_NEAR(bench.drive(5).demand_velocity(), 80'000, 1e-6);
}

TEST(DriveSimulator, SoftwareLimitsRefuseTheSetPoint) {
  Bench bench({drive_config(5)});
  ASSERT_NO_FATAL_FAILURE(bring_up(bench, 5));  // limits +-200000
  ASSERT_EQ(bench.send(rpdo1_frame(5, 0x1F, 250'000)), TxStatus::sent);
  const auto feedback = bench.sync_feedback(5);
  ASSERT_TRUE(feedback);
  EXPECT_FALSE(set_point_acknowledged(feedback->statusword));
  EXPECT_TRUE(internal_limit_active(feedback->statusword));
  EXPECT_FALSE(bench.drive(5).moving());
  bench.run_for(100 * ms);
  EXPECT_EQ(bench.drive(5).position_actual(), 0);
  // A valid one afterwards is taken and clears bit 11.
  bench.send(rpdo1_frame(5, 0x0F, 0));
  bench.step();
  send_set_point(bench, 5, 1'000);
  const auto after = bench.sync_feedback(5);
  ASSERT_TRUE(after);
  EXPECT_FALSE(internal_limit_active(after->statusword));
  EXPECT_GE(wait_target_reached(bench, 5, 1 * s), 0);
  // Relative moves are limited too: 1000 + 199500 > 200000.
  bench.send(rpdo1_frame(5, 0x0F | controlword::relative, 199'500));
  bench.step();
  bench.send(rpdo1_frame(5, 0x1F | controlword::relative, 199'500));
  const auto relative = bench.sync_feedback(5);
  ASSERT_TRUE(relative);
  EXPECT_TRUE(internal_limit_active(relative->statusword));
  EXPECT_FALSE(set_point_acknowledged(relative->statusword));
}

TEST(DriveSimulator, NewSetPointNeedsARisingEdge) {
  Bench bench({drive_config(5)});
  ASSERT_NO_FATAL_FAILURE(bring_up(bench, 5));
  send_set_point(bench, 5, 10'000);
  ASSERT_GE(wait_target_reached(bench, 5, 2 * s), 0);
  // The same RPDO1 again with bit 4 still low: nothing moves (absolute targets are idempotent).
  bench.send(rpdo1_frame(5, 0x0F, 10'000));
  bench.step();
  EXPECT_FALSE(bench.drive(5).moving());
  // A new target with bit 4 held high from before: no edge, no move.
  bench.send(rpdo1_frame(5, 0x1F, 10'000));
  bench.step();
  bench.run_for(300 * ms);
  bench.send(rpdo1_frame(5, 0x1F, 30'000));
  bench.step();
  EXPECT_FALSE(bench.drive(5).moving());
  EXPECT_EQ(bench.drive(5).active_target(), 10'000);
}

TEST(DriveSimulator, RelativeMove) {
  Bench bench({drive_config(5)});
  ASSERT_NO_FATAL_FAILURE(bring_up(bench, 5));
  send_set_point(bench, 5, 10'000);
  ASSERT_GE(wait_target_reached(bench, 5, 2 * s), 0);
  send_set_point(bench, 5, -4'000, controlword::relative);
  ASSERT_GE(wait_target_reached(bench, 5, 2 * s), 0);
  EXPECT_EQ(bench.drive(5).position_actual(), 6'000);
}

TEST(DriveSimulator, ChangeSetImmediatelyReplacesTheMove) {
  Bench bench({drive_config(5)});
  ASSERT_NO_FATAL_FAILURE(bring_up(bench, 5));
  send_set_point(bench, 5, 100'000);
  bench.run_for(800 * ms);
  ASSERT_TRUE(bench.drive(5).moving());
  const double before = bench.drive(5).demand_position();
  ASSERT_GT(before, 20'000);
  send_set_point(bench, 5, 0, controlword::change_set_immediately);
  // It turns round (no jump in position) and lands on the new target.
  EXPECT_NEAR(bench.drive(5).demand_position(), before, 50'000 * 0.05);
  ASSERT_GE(wait_target_reached(bench, 5, 5 * s), 0);
  EXPECT_EQ(bench.drive(5).position_actual(), 0);
}

TEST(DriveSimulator, BufferedSetPointRunsAfterTheCurrentMove) {
  Bench bench({drive_config(5)});
  ASSERT_NO_FATAL_FAILURE(bring_up(bench, 5));
  send_set_point(bench, 5, 30'000);
  const std::int64_t first_end = bench.drive(5).move_end_ns();
  bench.run_for(100 * ms);
  send_set_point(bench, 5, 50'000);  // bit 5 = 0: buffered
  EXPECT_EQ(bench.drive(5).active_target(), 30'000);
  // A third while one is buffered is not acknowledged.
  bench.send(rpdo1_frame(5, 0x1F, 90'000));
  const auto third = bench.sync_feedback(5);
  ASSERT_TRUE(third);
  EXPECT_FALSE(set_point_acknowledged(third->statusword));
  bench.send(rpdo1_frame(5, 0x0F, 90'000));
  while (bench.now <= first_end) bench.step();
  EXPECT_EQ(bench.drive(5).active_target(), 50'000);
  EXPECT_TRUE(bench.drive(5).moving());
  ASSERT_GE(wait_target_reached(bench, 5, 3 * s), 0);
  EXPECT_EQ(bench.drive(5).position_actual(), 50'000);
}

TEST(DriveSimulator, HaltStopsAndResumes) {
  Bench bench({drive_config(5)});
  ASSERT_NO_FATAL_FAILURE(bring_up(bench, 5));
  send_set_point(bench, 5, 100'000);
  bench.run_for(1000 * ms);
  bench.send(rpdo1_frame(5, 0x0F | controlword::halt, 100'000));
  bench.run_for(600 * ms);  // 0.5 s to stop at 100000 counts/s^2
  DriveSimulator& drive = bench.drive(5);
  EXPECT_FALSE(drive.moving());
  const std::int32_t halted_at = drive.position_actual();
  EXPECT_LT(halted_at, 100'000);
  EXPECT_TRUE(target_reached(drive.statusword()));  // halted: bit 10 means "standing still"
  bench.run_for(200 * ms);
  EXPECT_EQ(drive.position_actual(), halted_at);
  bench.send(rpdo1_frame(5, 0x0F, 100'000));
  bench.step();
  EXPECT_TRUE(drive.moving());
  EXPECT_FALSE(target_reached(drive.statusword()));
  ASSERT_GE(wait_target_reached(bench, 5, 3 * s), 0);
  EXPECT_EQ(drive.position_actual(), 100'000);
}

TEST(DriveSimulator, PdosOnlyInOperational) {
  Bench bench({drive_config(5)});
  bench.received.clear();
  EXPECT_FALSE(bench.sync_feedback(5).has_value());  // pre-operational: no TPDO
  bench.send(rpdo1_frame(5, 0x06, 0));               // nor RPDO
  bench.step();
  EXPECT_EQ(bench.drive(5).drive_state(), DriveState::switch_on_disabled);
  bench.send(nmt_frame(NmtCommand::start, 5));
  bench.step();
  bench.send(rpdo1_frame(5, 0x06, 0));
  const auto feedback = bench.sync_feedback(5);
  ASSERT_TRUE(feedback);
  EXPECT_EQ(feedback->state(), DriveState::ready_to_switch_on);
}

TEST(DriveSimulator, ShortRpdoIsAPdoLengthError) {
  Bench bench({drive_config(5)});
  bench.send(nmt_frame(NmtCommand::start, 5));
  bench.step();
  bench.received.clear();
  bench.send(make_frame(0x205, {0x06, 0x00, 0x10}));
  bench.step();
  const auto emcys = bench.emcys(5);
  ASSERT_EQ(emcys.size(), 1u);
  EXPECT_EQ(emcys[0].error_code, emcy_code::pdo_length_error);
  EXPECT_EQ(std::string(emcys[0].message()), "PDO not processed due to length error");
  EXPECT_EQ(bench.drive(5).drive_state(), DriveState::switch_on_disabled);
}

// ---------------------------------------------------------------------------------------------
// Fault injection: each failure, and how the host notices it.
