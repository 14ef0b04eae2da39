// The plan executor against the drive simulator, in simulated time (1 ms cycles): a whole plan
// runs to the end with every axis at every target when its step is reported; the bring-up
// sends the docs/design.md §9 sequence; the standstill rule; and the loop allocates nothing
// (every operator new is counted). Faults: test_controller_faults.cpp; drives unlike ours:
// test_controller_bring_up.cpp.

#include "controller_bench.hpp"
#include "heap_counter.hpp"

using serpentine::test::heap_allocations;
using namespace controller_test;

// ---------------------------------------------------------------------------------------------

TEST(Controller, RunsAPlanWithEveryAxisAtEveryTargetWhenItsStepIsReported) {
  const Plan& plan = plan5();
  Bench bench(plan);
  bench.recorder.on_step = [&](int step) {
    for (int a = 0; a < plan.manipulator.axes(); ++a) {
      EXPECT_EQ(bench.net[a].position_actual(), plan.target(step, a)) << "step " << step << " axis " << a;
      EXPECT_FALSE(bench.net[a].moving()) << "step " << step << " axis " << a;
    }
  };
  ASSERT_EQ(bench.run(), ControllerStatus::completed) << bench.fault_text();
  EXPECT_EQ(bench.recorder.steps, (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(bench.controller.completed_step(), 4);
  for (std::size_t a = 0; a < bench.net.size(); ++a) {
    EXPECT_EQ(bench.net[a].drive_state(), DriveState::operation_enabled);
    EXPECT_EQ(bench.net[a].nmt_state(), NmtState::pre_operational);  // PDOs off at the end
  }
  // Disarmed: the drives do not fault when the host's heartbeat stops.
  bench.idle_drives(1000);
  for (std::size_t a = 0; a < bench.net.size(); ++a)
    EXPECT_EQ(bench.net[a].drive_state(), DriveState::operation_enabled);

  const ControllerStats& st = bench.controller.stats();
  double planned = 0;
  for (int s = 1; s < plan.steps(); ++s) planned += plan.duration[s];
  const double enabled_s = (bench.controller.enabled_ns() - bench.controller.start_ns()) * 1e-9;
  std::cout << "bring-up " << enabled_s * 1e3 << " ms, run " << bench.now * 1e-6 << " ms (planned motion "
            << planned * 1e3 << " ms), frames sent " << st.frames_sent << " (SYNC " << st.syncs_sent
            << ", RPDO " << st.rpdos_sent << ", SDO " << st.sdo_requests_sent << ", heartbeat "
            << st.heartbeats_sent << "), received " << st.frames_received << ", SDO writes skipped "
            << st.sdo_writes_skipped << "\n";
}

// Two axes on nodes 3 and 9, three steps: the start, then moves of different lengths that end
// together, as a plan would give them; the drive limits are the table's own.
SetPointTable two_axis_table() {
  SetPointTable t;
  t.node_id = (Eigen::VectorXi(2) << 3, 9).finished();
  t.target = CountMatrix(3, 2);
  t.target << 100, -50, 2100, -50, 600, 950;
  t.velocity = CountMatrix(3, 2);
  t.velocity << 0, 0, 5000, 0, 5000, 5000;
  t.acceleration = CountMatrix(3, 2);
  t.acceleration << 0, 0, 25000, 0, 25000, 25000;
  t.duration = Eigen::VectorXd(3);
  t.duration << 0, profile_duration(2000, 5000, 25000), profile_duration(1500, 5000, 25000);
  t.limits.max_velocity = (Counts(2) << 10000, 10000).finished();
  t.limits.max_acceleration = (Counts(2) << 50000, 50000).finished();
  t.limits.min_position = (Counts(2) << -100000, -100000).finished();
  t.limits.max_position = (Counts(2) << 100000, 100000).finished();
  return t;
}

std::vector<DriveConfig> drives_at(const SetPointTable& t, int step) {
  std::vector<DriveConfig> drives(static_cast<std::size_t>(t.axes()));
  for (int a = 0; a < t.axes(); ++a) {
    drives[a].node_id = static_cast<std::uint8_t>(t.node_id[a]);
    drives[a].initial_position = static_cast<std::int32_t>(t.target(step, a));
  }
  return drives;
}

TEST(Controller, RunsAPlainSetPointTableThatNoPlanFileMade) {
  const SetPointTable table = two_axis_table();
  Bench bench(table, drives_at(table, 0));
  ASSERT_EQ(bench.run(), ControllerStatus::completed) << bench.fault_text();
  EXPECT_EQ(bench.recorder.steps, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(bench.controller.set_points().steps(), 3);
  for (int a = 0; a < table.axes(); ++a) {
    EXPECT_EQ(bench.net[a].node_id(), table.node_id[a]);
    EXPECT_NEAR(bench.net[a].position_actual(), table.target(2, a), bench.controller.config().target_window);
  }
  // The bring-up wrote the table's limits: 0x607F of node 9 is its max velocity.
  bool wrote_max_velocity = false;
  for (const CanFrame& f : bench.sent)
    if (f.id == cob::sdo_rx(9) && get_u16(&f.data[1]) == object::max_profile_velocity)
      wrote_max_velocity = get_u32(&f.data[4]) == 10000;
  EXPECT_TRUE(wrote_max_velocity);
}

TEST(Controller, RefusesASetPointTableWhoseSizesDisagree) {
  ControllerConfig config;
  SetPointTable table = two_axis_table();
  EXPECT_NO_THROW(Controller(table, config));
  table.velocity = CountMatrix::Zero(3, 1);  // one axis short
  EXPECT_THROW(Controller(table, config), std::invalid_argument);
  table = two_axis_table();
  table.limits.max_position = Counts::Zero(1);
  EXPECT_THROW(Controller(table, config), std::invalid_argument);
  table = two_axis_table();
  table.node_id = (Eigen::VectorXi(2) << 3, 3).finished();
  EXPECT_THROW(Controller(table, config), std::invalid_argument);
}

TEST(Controller, BringUpSendsTheDesignSequence) {
  const Plan& plan = plan5();
  ControllerConfig config;
  config.last_step = 1;
  Bench bench(plan, config);
  ASSERT_EQ(bench.run(), ControllerStatus::completed) << bench.fault_text();
  const std::uint8_t node = 1;
  std::vector<CanFrame> to_node;
  for (const CanFrame& f : bench.sent)
    if (f.id == cob::sdo_rx(node) || f.id == cob::nmt || f.id == cob::rpdo(1, node)) to_node.push_back(f);
  const auto le = [](std::int64_t v) {
    const auto u = static_cast<std::uint32_t>(v);
    return std::array<std::uint8_t, 4>{static_cast<std::uint8_t>(u), static_cast<std::uint8_t>(u >> 8),
                                       static_cast<std::uint8_t>(u >> 16),
                                       static_cast<std::uint8_t>(u >> 24)};
  };
  const auto sdo4 = [&](std::uint16_t index, std::uint8_t sub, std::int64_t v) {
    const auto b = le(v);
    return make_frame(cob::sdo_rx(node),
                      {0x23, static_cast<std::uint8_t>(index), static_cast<std::uint8_t>(index >> 8), sub,
                       b[0], b[1], b[2], b[3]});
  };
  const auto up = [&](std::uint16_t index, std::uint8_t sub) {
    return make_frame(cob::sdo_rx(node), {0x40, static_cast<std::uint8_t>(index),
                                          static_cast<std::uint8_t>(index >> 8), sub, 0, 0, 0, 0});
  };
  const auto sdo1 = [&](std::uint16_t index, std::uint8_t sub, std::uint8_t v) {
    return make_frame(cob::sdo_rx(node), {0x2F, static_cast<std::uint8_t>(index),
                                          static_cast<std::uint8_t>(index >> 8), sub, v, 0, 0, 0});
  };
  // One PDO in CiA 301 order: disable, sub 0 = 0, the entries, the count, the type, enable; read back.
  const auto pdo = [&](std::uint16_t comm, std::uint16_t map, std::uint32_t cob, std::uint8_t type,
                       std::uint32_t e1, std::uint32_t e2) {
    return std::vector<CanFrame>{sdo4(comm, 1, cob | 0x80000000u),
                                 sdo1(map, 0, 0),
                                 sdo4(map, 1, e1),
                                 sdo4(map, 2, e2),
                                 sdo1(map, 0, 2),
                                 sdo1(comm, 2, type),
                                 sdo4(comm, 1, cob),
                                 up(comm, 1),
                                 up(comm, 2),
                                 up(map, 0),
                                 up(map, 1),
                                 up(map, 2)};
  };
  std::vector<CanFrame> expected = {make_frame(0x000, {0x80, 0x00}), up(0x1000, 0),
                                    // no EDS: the objects serpentine needs must answer
                                    up(0x1017, 0), up(0x6040, 0), up(0x6041, 0), up(0x6060, 0), up(0x6064, 0),
                                    up(0x607A, 0), up(0x6502, 0), up(0x1001, 0), up(0x603F, 0)};
  for (const CanFrame& f : pdo(0x1400, 0x1600, 0x201, 255, 0x60400010, 0x607A0020)) expected.push_back(f);
  for (const CanFrame& f : pdo(0x1800, 0x1A00, 0x181, 1, 0x60410010, 0x60640020)) expected.push_back(f);
  const std::vector<CanFrame> rest = {
      sdo4(0x1801, 1, 0x80000281),
      sdo4(0x1802, 1, 0x80000381),
      sdo4(0x1803, 1, 0x80000481),
      make_frame(0x601, {0x2F, 0x60, 0x60, 0x00, 0x01, 0, 0, 0}),
      make_frame(0x601, {0x40, 0x61, 0x60, 0x00, 0, 0, 0, 0}),
      sdo4(0x607D, 1, plan.limits.min_position[0]),
      sdo4(0x607D, 2, plan.limits.max_position[0]),
      sdo4(0x607F, 0, plan.limits.max_velocity[0]),
      sdo4(0x6081, 0, plan.limits.max_velocity[0]),
      sdo4(0x6083, 0, plan.limits.max_acceleration[0]),
      sdo4(0x6084, 0, plan.limits.max_acceleration[0]),
      make_frame(0x601, {0x2B, 0x5A, 0x60, 0x00, 0x02, 0x00, 0, 0}),  // quick stop option 2
      sdo4(0x6085, 0, 2 * plan.limits.max_acceleration[0]),
      make_frame(0x601, {0x2B, 0x07, 0x60, 0x00, 0x03, 0x00, 0, 0}),  // abort connection: quick stop
      sdo4(0x6067, 0, ControllerConfig{}.target_window),              // position window
      up(0x1016, 0),
      up(0x1016, 1),
      up(0x1016, 2),                                                        // a free consumer entry
      make_frame(0x601, {0x23, 0x16, 0x10, 0x01, 0xFA, 0x00, 0x7F, 0x00}),  // node 0x7F, 250 ms
      make_frame(0x601, {0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0, 0}),        // 100 ms
      make_frame(0x000, {0x01, 0x00}),
  };
  expected.insert(expected.end(), rest.begin(), rest.end());
  ASSERT_GE(to_node.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(to_node[i], expected[i]) << "frame " << i;
  const std::vector<std::uint16_t> words = bench.controlwords_to(node);
  ASSERT_GE(words.size(), 5u);
  EXPECT_EQ(words[0], 0x0006);
  EXPECT_EQ(words[1], 0x0007);
  EXPECT_EQ(words[2], 0x000F);
  EXPECT_EQ(words[3], 0x001F);  // step 0: the start as a set-point
  EXPECT_EQ(words[4], 0x000F);  // bit 4 cleared after the acknowledge
  // The RPDO1 of step 0 carries the start; the ones of step 1 its target.
  std::vector<std::int32_t> set_points;
  for (const CanFrame& f : bench.sent)
    if (f.id == cob::rpdo(1, node) && (get_u16(&f.data[0]) & controlword::new_set_point))
      set_points.push_back(get_i32(&f.data[2]));
  ASSERT_EQ(set_points.size(), 2u);
  EXPECT_EQ(set_points[0], plan.target(0, 0));
  EXPECT_EQ(set_points[1], plan.target(1, 0));
}

TEST(Controller, ResetsAFaultWithZeroThenBit7First) {
  const Plan& plan = plan5();
  ControllerConfig config;
  config.last_step = 1;
  Bench bench(plan, config);
  bench.idle_drives(5);  // boot
  bench.net[3].raise_fault(bench.now, emcy_code::generic);
  bench.idle_drives(5);  // the EMCY goes by before this session
  ASSERT_EQ(bench.net[3].drive_state(), DriveState::fault);
  ASSERT_EQ(bench.run(), ControllerStatus::completed) << bench.fault_text();
  const std::vector<std::uint16_t> words = bench.controlwords_to(bench.net[3].node_id());
  ASSERT_GE(words.size(), 5u);
  EXPECT_EQ(std::vector<std::uint16_t>(words.begin(), words.begin() + 5),
            (std::vector<std::uint16_t>{0x0000, 0x0080, 0x0006, 0x0007, 0x000F}));
  EXPECT_EQ(bench.controller.stats().emcy_resets, 1u);  // the drive's "error reset" EMCY is no fault
}

TEST(Controller, ADriveLeftEnabledBySessionOneIsReEnabledBySessionTwo) {
  const Plan& plan = plan5();
  ControllerConfig config;
  config.last_step = 2;
  Bench first(plan, config);
  ASSERT_EQ(first.run(), ControllerStatus::completed) << first.fault_text();
  // Session two on the same drives, with a plan that starts where session one ended.
  ControllerConfig second_config;
  second_config.approach_start = true;  // plan5 starts at step 0; the drives are at step 2
  Controller second(set_point_table(plan), second_config);
  Recorder recorder;
  Controller& c = second;
  std::int64_t now = first.now;
  c.start(now);
  std::array<CanFrame, 256> inbox{};
  std::vector<std::uint16_t> words;
  ControllerStatus status = ControllerStatus::running;
  for (int i = 0; i < 60'000 && status == ControllerStatus::running; ++i) {
    const std::size_t n = first.net.collect(now, inbox);
    for (std::size_t k = 0; k < n; ++k) c.receive(inbox[k], now);
    status = c.tick(now);
    while (c.tx_pending()) {
      if (c.tx_front().id == cob::rpdo(1, 1)) words.push_back(get_u16(&c.tx_front().data[0]));
      first.net.send(c.tx_front(), now);
      c.tx_pop(now);
    }
    first.net.tick(now);
    now += ms;
  }
  char text[256];
  describe_fault(c.fault(), text, sizeof text);
  ASSERT_EQ(status, ControllerStatus::completed) << text;
  ASSERT_GE(words.size(), 2u);
  EXPECT_EQ(words[0], 0x0007);  // out of operation enabled first: no move of session one resumes
  EXPECT_EQ(words[1], 0x000F);
  for (int a = 0; a < plan.manipulator.axes(); ++a)
    EXPECT_EQ(first.net[a].position_actual(), plan.target(4, a));
}

TEST(Controller, ApproachMovesToTheStartAndWithoutItTheStartIsChecked) {
  const Plan& plan = plan5();
  {
    Bench bench(plan, {}, drive_configs(plan, 0, 3000));
    ASSERT_EQ(bench.run(), ControllerStatus::stopped);
    EXPECT_EQ(bench.controller.fault().kind, FaultClass::start_mismatch);
    EXPECT_EQ(bench.controller.fault().axis, 0);
    EXPECT_NE(bench.fault_text().find("not at the start"), std::string::npos) << bench.fault_text();
    EXPECT_TRUE(bench.recorder.steps.empty());
  }
  {
    ControllerConfig config;
    config.approach_start = true;
    Bench bench(plan, config, drive_configs(plan, 0, 3000));
    ASSERT_EQ(bench.run(), ControllerStatus::completed) << bench.fault_text();
    EXPECT_GT(bench.controller.approach_duration(), 0.0);
    EXPECT_EQ(bench.recorder.steps.front(), 0);
    for (int a = 0; a < plan.manipulator.axes(); ++a)
      EXPECT_EQ(bench.net[a].position_actual(), plan.target(4, a));
  }
}

TEST(Controller, HoldsAfterEachStepUntilItIsRecorded) {
  const Plan& plan = plan5();
  ControllerConfig config;
  config.hold_after_step = true;
  Bench bench(plan, config);
  ASSERT_TRUE(bench.run_until([&] { return bench.controller.completed_step() == 0; }));
  const std::size_t frames = bench.sent.size();
  for (int i = 0; i < 200; ++i) bench.cycle();
  EXPECT_EQ(bench.controller.phase(), ControllerPhase::holding);
  for (std::size_t i = frames; i < bench.sent.size(); ++i)  // nothing but SYNC and heartbeat meanwhile
    EXPECT_TRUE(bench.sent[i].id == cob::sync || bench.sent[i].id == cob::heartbeat(0x7F)) << bench.sent[i];
  int recorded = -1;
  bench.every_cycle = [&] {
    if (bench.controller.completed_step() > recorded) bench.controller.step_recorded(++recorded);
  };
  ASSERT_EQ(bench.run(), ControllerStatus::completed) << bench.fault_text();
  EXPECT_EQ(bench.recorder.steps, (std::vector<int>{0, 1, 2, 3, 4}));
}

TEST(Controller, TransientEnobufsIsRetriedAndPersistentEnobufsIsAFault) {
  const Plan& plan = plan5();
  {
    Bench bench(plan);
    bench.net.push_back_next_sends(20);
    ASSERT_EQ(bench.run(), ControllerStatus::completed) << bench.fault_text();
    EXPECT_EQ(bench.controller.stats().tx_blocked, 20u);
  }
  {
    Bench bench(plan);
    ASSERT_TRUE(bench.run_until([&] { return bench.controller.step() == 2; }));
    bench.net.push_back_next_sends(1'000'000);
    ASSERT_EQ(bench.run(), ControllerStatus::stopped);
    EXPECT_EQ(bench.controller.fault().kind, FaultClass::tx_queue_full) << bench.fault_text();
    EXPECT_NE(bench.fault_text().find("ENOBUFS"), std::string::npos);
    // Nothing reaches the drives any more: their heartbeat consumers stop them, by the quick
    // stop the bring-up wrote to 0x6007.
    bench.idle_drives(1000);
    for (std::size_t a = 0; a < bench.net.size(); ++a)
      EXPECT_EQ(bench.net[a].drive_state(), DriveState::switch_on_disabled);
    EXPECT_TRUE(bench.all_still());
  }
}

// ---------------------------------------------------------------------------------------------

TEST(Controller, TheLoopAllocatesNothing) {
  const Plan& plan = plan5();
  for (const bool with_fault : {false, true}) {
    Bench bench(plan);
    bench.log = false;
    const std::uint64_t before = heap_allocations.load();
    bench.start();
    for (int i = 0; i < 60'000 && bench.status == ControllerStatus::running; ++i) {
      bench.cycle();
      if (with_fault && bench.controller.step() == 3 && bench.controller.phase() == ControllerPhase::moving)
        bench.net[7].raise_following_error(50'000);
    }
    const std::uint64_t during = heap_allocations.load() - before;
    EXPECT_EQ(bench.status, with_fault ? ControllerStatus::stopped : ControllerStatus::completed);
    EXPECT_EQ(during, 0u) << (with_fault ? "with a fault" : "a whole plan");
  }
}

// --- bring-up on drives as they ship (pdo_config.hpp, object_dictionary.hpp, bring_up.hpp) -------

TEST(FaultReaction, AnAxisStillMovingAfterItsDriveIsDisabledIsNotStandingStill) {
  // The quick stop takes every drive to switch on disabled; one axis keeps moving (a cable arm
  // sagging with its power stage off), 2000 counts/s for 400 ms. The state says standstill; the
  // position between TPDOs says otherwise until the axis comes to rest.
  const Plan& plan = plan5();
  Bench bench(plan);
  std::int64_t stopped_ns = -1, still_ns = -1;
  bool all_still_while_coasting = false;
  bench.every_cycle = [&] {
    if (stopped_ns < 0 && bench.controller.step() == 1 &&
        bench.controller.phase() == ControllerPhase::moving) {
      stopped_ns = bench.now;
      bench.net[2].receive(rpdo1_frame(bench.net[2].node_id(), controlword::quick_stop,
                                       static_cast<std::int32_t>(plan.target(1, 2))),
                           bench.now);  // its drive stops first, then the controller sees a fault
    }
    if (stopped_ns < 0) return;
    const std::int64_t coasting = std::min<std::int64_t>(bench.now - stopped_ns, 400 * ms);
    bench.net[2].raise_following_error(static_cast<std::int32_t>(-2000 * coasting / 1'000'000'000));
    if (bench.controller.standstill_confirmed() && still_ns < 0) still_ns = bench.now;
    if (bench.now - stopped_ns < 400 * ms && bench.controller.phase() == ControllerPhase::stopping &&
        bench.controller.axes_standing_still() == bench.controller.axes())
      all_still_while_coasting = true;
  };
  ASSERT_EQ(bench.run(), ControllerStatus::stopped);
  ASSERT_GE(stopped_ns, 0);
  EXPECT_FALSE(all_still_while_coasting);
  EXPECT_TRUE(bench.controller.standstill_confirmed()) << bench.fault_text();
  EXPECT_GE(still_ns - stopped_ns, 400 * ms);
  EXPECT_LE(still_ns - stopped_ns, 450 * ms);  // two TPDOs after it came to rest
}

TEST(ControllerConfig, AStandstillVelocityMustBeFiniteAndNotNegative) {
  ControllerConfig config;
  config.standstill_velocity = -1;
  EXPECT_NE(config.validation_error().find("standstill_velocity"), std::string::npos);
  config.standstill_velocity = 0;
  EXPECT_EQ(config.validation_error(), "");
  config.abort_connection_option = 4;
  EXPECT_NE(config.validation_error().find("abort_connection_option: expected 0 (no action)"),
            std::string::npos);
}
