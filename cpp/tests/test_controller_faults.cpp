// The controller's fault matrix and its fault cases against the drive simulator, in simulated
// time: every fault class is detected, named, and leads to its reaction with all drives
// standing still; refusals happen before anything moves.

#include "controller_bench.hpp"

using namespace controller_test;

// ---------------------------------------------------------------------------------------------
// The fault matrix: injected in step 2, after its set-points went out (or, for SDO faults,
// on its profile writes); the controller names the class, stops every axis, and has reported
// exactly steps 0 and 1.

struct FaultCase {
  const char* name;
  FaultClass expected;
  Reaction reaction;
};

class FaultMatrix : public ::testing::TestWithParam<FaultCase> {};

TEST_P(FaultMatrix, IsDetectedNamedAndStopsEveryAxis) {
  const FaultCase& c = GetParam();
  const std::string name = c.name;
  const Plan& plan = plan5();
  Bench bench(plan);
  const int axis = 4;
  DriveSimulator& drive = bench.net[axis];
  const std::uint8_t node = drive.node_id();
  const bool sdo_fault = name == "sdo_abort" || name == "sdo_timeout";
  ASSERT_TRUE(bench.run_until([&] {
    return bench.controller.step() == 2 &&
           bench.controller.phase() == (sdo_fault ? ControllerPhase::profiles : ControllerPhase::moving);
  })) << bench.fault_text();
  if (!sdo_fault)
    for (int i = 0; i < 30; ++i) bench.cycle();  // into the move
  ASSERT_TRUE(drive.moving() || sdo_fault);
  bool dropped = false;
  if (name == "heartbeat") {
    drive.stop_heartbeat();
  } else if (name == "emcy") {
    bench.controller.receive(emcy_frame(node, 0x4210, error_register::generic | error_register::temperature),
                             bench.now);
  } else if (name == "drive_fault") {
    bench.drop_emcy_from = node;  // only the statusword tells
    drive.raise_fault(bench.now, emcy_code::continuous_over_current);
  } else if (name == "following_error") {
    drive.raise_following_error(20'000);
  } else if (name == "sdo_abort") {
    drive.abort_next_sdo(sdo_abort::value_too_high);
  } else if (name == "sdo_timeout") {
    bench.before_send = [&, node](const CanFrame& f) {
      if (dropped || f.id != cob::sdo_rx(node)) return true;
      return !(dropped = true);
    };
  } else if (name == "bus_off") {
    bench.controller.bus_event(BusEvent::bus_off, bench.now);
  } else if (name == "reboot") {
    drive.reboot(bench.now);
  } else if (name == "overrun") {
    // The drive turns slow: a quarter of the planned velocity for the move it runs.
    drive.receive(sdo_download_request(node, object::profile_velocity, 0,
                                       static_cast<std::uint32_t>(plan.velocity(2, axis) / 4), 4),
                  bench.now);
    drive.receive(rpdo1_frame(node, 0x000F, static_cast<std::int32_t>(plan.target(2, axis))), bench.now);
    drive.receive(rpdo1_frame(node, 0x001F | controlword::change_set_immediately,
                              static_cast<std::int32_t>(plan.target(2, axis))),
                  bench.now);
    drive.receive(rpdo1_frame(node, 0x000F, static_cast<std::int32_t>(plan.target(2, axis))), bench.now);
    std::array<CanFrame, 8> scratch{};
    drive.collect(bench.now, scratch);  // the answers went to the test, not the host
  } else if (name == "tpdo_silence") {
    drive.delay_responses(2000 * ms);  // its TPDO1s now come 2 s after their SYNC
  } else if (name == "operator_stop") {
    bench.controller.request_stop(bench.now, "SIGTERM");
  }
  ASSERT_EQ(bench.run(), ControllerStatus::stopped);
  const Fault& f = bench.controller.fault();
  EXPECT_EQ(f.kind, c.expected) << bench.fault_text();
  EXPECT_EQ(f.reaction, c.reaction);
  if (c.expected != FaultClass::operator_stop && c.expected != FaultClass::bus_error) {
    EXPECT_EQ(f.axis, axis) << bench.fault_text();
  }
  EXPECT_NE(bench.fault_text().find(fault_class_name(c.expected)), std::string::npos) << bench.fault_text();
  EXPECT_EQ(bench.recorder.steps, (std::vector<int>{0, 1})) << bench.fault_text();
  if (name != "tpdo_silence")  // that drive cannot confirm it in time; the others do
    EXPECT_TRUE(bench.controller.standstill_confirmed()) << bench.fault_text();
  else
    EXPECT_EQ(bench.controller.axes_standing_still(), bench.controller.axes() - 1);
  bench.idle_drives(100);
  EXPECT_TRUE(bench.all_still());
  for (std::size_t a = 0; a < bench.net.size(); ++a) {
    const DriveSimulator& d = bench.net[a];
    const std::uint16_t word = d.controlword();
    if (c.reaction == Reaction::halt) {
      EXPECT_TRUE(word & controlword::halt) << "axis " << a;
      EXPECT_EQ(d.drive_state(), DriveState::operation_enabled) << "axis " << a;
    } else if (d.nmt_state() == NmtState::operational && d.drive_state() != DriveState::fault) {
      EXPECT_EQ(word, controlword::quick_stop) << "axis " << a;
      EXPECT_EQ(d.drive_state(), DriveState::switch_on_disabled) << "axis " << a;  // quick stop option 2
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Faults, FaultMatrix,
    ::testing::Values(FaultCase{"heartbeat", FaultClass::heartbeat_missing, Reaction::quick_stop},
                      FaultCase{"emcy", FaultClass::emcy, Reaction::quick_stop},
                      FaultCase{"drive_fault", FaultClass::drive_fault, Reaction::quick_stop},
                      FaultCase{"following_error", FaultClass::following_error, Reaction::quick_stop},
                      FaultCase{"sdo_abort", FaultClass::sdo_abort, Reaction::quick_stop},
                      FaultCase{"sdo_timeout", FaultClass::sdo_timeout, Reaction::quick_stop},
                      FaultCase{"bus_off", FaultClass::bus_error, Reaction::quick_stop},
                      FaultCase{"reboot", FaultClass::unexpected_boot_up, Reaction::quick_stop},
                      FaultCase{"overrun", FaultClass::step_overrun, Reaction::quick_stop},
                      FaultCase{"tpdo_silence", FaultClass::pdo_timeout, Reaction::quick_stop},
                      FaultCase{"operator_stop", FaultClass::operator_stop, Reaction::halt}),
    [](const ::testing::TestParamInfo<FaultCase>& info) { return std::string(info.param.name); });

TEST(Controller, ASetPointOutsideTheDrivesLimitsIsRefused) {
  const Plan& plan = plan5();
  Bench bench(plan);
  const int axis = 2;
  ASSERT_TRUE(bench.run_until([&] { return bench.controller.completed_step() == 1; }));
  // Someone narrowed the drive's software limits behind the host's back.
  DriveSimulator& drive = bench.net[axis];
  const auto target = static_cast<std::int32_t>(plan.target(1, axis));
  drive.receive(sdo_download_request(drive.node_id(), object::software_position_limit, 1,
                                     static_cast<std::uint32_t>(target - 1), 4),
                bench.now);
  drive.receive(sdo_download_request(drive.node_id(), object::software_position_limit, 2,
                                     static_cast<std::uint32_t>(target + 1), 4),
                bench.now);
  std::array<CanFrame, 8> scratch{};
  drive.collect(bench.now, scratch);
  ASSERT_NE(plan.target(2, axis), plan.target(1, axis));
  ASSERT_EQ(bench.run(), ControllerStatus::stopped);
  EXPECT_EQ(bench.controller.fault().kind, FaultClass::set_point_refused) << bench.fault_text();
  EXPECT_NE(bench.fault_text().find("internal limit"), std::string::npos) << bench.fault_text();
  EXPECT_TRUE(bench.all_still());
}

TEST(Controller, ADriveThatIsNotCia402IsRefusedBeforeAnythingMoves) {
  const Plan& plan = plan5();
  std::vector<DriveConfig> drives = drive_configs(plan);
  drives[6].device_type = 0x00000191;  // CiA 401 I/O, not a drive
  Bench bench(plan, {}, drives);
  ASSERT_EQ(bench.run(), ControllerStatus::stopped);
  EXPECT_EQ(bench.controller.fault().kind, FaultClass::bring_up);
  EXPECT_EQ(bench.controller.fault().reaction, Reaction::none);  // before NMT start: nothing was started
  EXPECT_NE(bench.fault_text().find("not a CiA 402 drive (0x1000 is 0x191"), std::string::npos)
      << bench.fault_text();
  EXPECT_TRUE(std::none_of(bench.sent.begin(), bench.sent.end(), [](const CanFrame& f) {
    return f.id == cob::nmt && f.data[0] == static_cast<std::uint8_t>(NmtCommand::start);
  }));
}

TEST(Controller, AnAbortedSdoAfterATimeoutIsStillSentToTheDrive) {
  const Plan& plan = plan5();
  Bench bench(plan);
  bool dropped = false;
  bench.before_send = [&](const CanFrame& f) {
    if (dropped || f.id != cob::sdo_rx(2)) return true;
    return !(dropped = true);  // the first request to node 2 is lost
  };
  ASSERT_EQ(bench.run(), ControllerStatus::stopped);
  EXPECT_EQ(bench.controller.fault().kind, FaultClass::sdo_timeout) << bench.fault_text();
  ASSERT_FALSE(bench.sent.empty());
  const CanFrame& last_to_node = *std::find_if(bench.sent.rbegin(), bench.sent.rend(),
                                               [](const CanFrame& f) { return f.id == cob::sdo_rx(2); });
  EXPECT_EQ(last_to_node, sdo_abort_frame(cob::sdo_rx(2), object::device_type, 0, sdo_abort::timeout));
}

TEST(Controller, ABootUpBeforeTheDriveIsConfiguredIsNoFault) {
  const Plan& plan = plan5();
  ControllerConfig config;
  config.last_step = 1;
  Bench bench(plan, config);
  // The drives boot during the first cycle of the session: boot-ups arrive while configuring.
  ASSERT_EQ(bench.run(), ControllerStatus::completed) << bench.fault_text();
}

// A drive sent to pre-operational (by another tool, or its 0x1029 error behaviour) ignores RPDO1
// but keeps running its move: the reaction goes to it by SDO, and its standstill is read by SDO.
TEST(Controller, ADriveLeavingOperationalMidStepIsStoppedBySdo) {
  for (const NmtCommand nmt : {NmtCommand::enter_pre_operational, NmtCommand::stop}) {
    const Plan& plan = plan5();
    Bench bench(plan);
    const int axis = 18;
    DriveSimulator& drive = bench.net[axis];
    const std::uint8_t node = drive.node_id();
    ASSERT_TRUE(bench.run_until([&] {
      return bench.controller.step() == 2 && bench.controller.phase() == ControllerPhase::moving;
    })) << bench.fault_text();
    for (int i = 0; i < 30; ++i) bench.cycle();
    ASSERT_TRUE(drive.moving());
    drive.receive(nmt_frame(nmt, node), bench.now);
    ASSERT_EQ(bench.run(), ControllerStatus::stopped);
    const Fault& f = bench.controller.fault();
    EXPECT_EQ(f.kind, FaultClass::unexpected_boot_up) << bench.fault_text();
    EXPECT_EQ(f.axis, axis) << bench.fault_text();
    EXPECT_NE(bench.fault_text().find(nmt == NmtCommand::stop ? "stopped" : "pre-operational"),
              std::string::npos)
        << bench.fault_text();
    EXPECT_TRUE(bench.controller.standstill_confirmed()) << bench.fault_text();
    // Stopped, not merely counted as still: quick stop by SDO took it out of operation enabled.
    EXPECT_FALSE(drive.moving());
    EXPECT_EQ(drive.drive_state(), DriveState::switch_on_disabled);
    EXPECT_EQ(drive.controlword(), controlword::quick_stop);
    const CanFrame by_sdo = sdo_download_request(node, object::controlword, 0, controlword::quick_stop, 2);
    EXPECT_NE(std::find(bench.sent.begin(), bench.sent.end(), by_sdo), bench.sent.end());
    if (nmt == NmtCommand::stop) {  // SDO needs pre-operational: the drive is put there first
      EXPECT_NE(
          std::find(bench.sent.begin(), bench.sent.end(), nmt_frame(NmtCommand::enter_pre_operational, node)),
          bench.sent.end());
    }
    bench.idle_drives(100);
    EXPECT_TRUE(bench.all_still());
  }
}

// The drive trips every time its power stage comes on (its EMCY is lost): one fault reset, then
// a bring-up fault, instead of re-enabling it forever.
TEST(Controller, ADriveThatFaultsWheneverEnabledFailsTheBringUp) {
  const Plan& plan = plan5();
  Bench bench(plan);
  const int axis = 3;
  DriveSimulator& drive = bench.net[axis];
  bench.drop_emcy_from = drive.node_id();
  int enables = 0;
  bench.every_cycle = [&] {
    if (drive.drive_state() == DriveState::operation_enabled) {
      ++enables;
      drive.raise_fault(bench.now, emcy_code::continuous_over_current);
    }
  };
  ASSERT_EQ(bench.run(5'000), ControllerStatus::stopped) << bench.fault_text();
  const Fault& f = bench.controller.fault();
  EXPECT_EQ(f.kind, FaultClass::bring_up) << bench.fault_text();
  EXPECT_EQ(f.axis, axis) << bench.fault_text();
  EXPECT_NE(bench.fault_text().find("after its one fault reset"), std::string::npos) << bench.fault_text();
  EXPECT_EQ(enables, 2);
  const std::vector<std::uint16_t> words = bench.controlwords_to(drive.node_id());
  EXPECT_EQ(std::count(words.begin(), words.end(), controlword::fault_reset), 1) << "one reset only";
  EXPECT_LT(bench.now, 2'000 * ms);
  EXPECT_TRUE(bench.recorder.steps.empty());
  EXPECT_TRUE(bench.all_still());
}

// The cause of a fault persists: right after its reset the drive faults again.
TEST(Controller, APersistentFaultFailsTheBringUp) {
  const Plan& plan = plan5();
  Bench bench(plan);
  const int axis = 3;
  DriveSimulator& drive = bench.net[axis];
  bench.idle_drives(5);
  drive.raise_fault(bench.now);
  bench.idle_drives(5);  // its EMCY went by before this session
  bench.every_cycle = [&] {
    const DriveState state = drive.drive_state();
    if (state != DriveState::fault && state != DriveState::fault_reaction_active)
      drive.raise_fault(bench.now);
  };
  bench.drop_emcy_from = drive.node_id();
  ASSERT_EQ(bench.run(5'000), ControllerStatus::stopped) << bench.fault_text();
  const Fault& f = bench.controller.fault();
  EXPECT_EQ(f.kind, FaultClass::bring_up) << bench.fault_text();
  EXPECT_EQ(f.axis, axis) << bench.fault_text();
  EXPECT_NE(bench.fault_text().find("0x0080"), std::string::npos) << bench.fault_text();
  const std::vector<std::uint16_t> words = bench.controlwords_to(drive.node_id());
  EXPECT_EQ(std::count(words.begin(), words.end(), controlword::fault_reset), 1) << "one reset only";
  EXPECT_LT(bench.now, 2'000 * ms);
}

TEST(Controller, TheWholeBringUpHasADeadline) {
  const Plan& plan = plan5();
  ControllerConfig config;
  config.bring_up_timeout_ns = 150 * ms;  // less than the FSA of every drive takes here
  config.state_timeout_ns = 10'000 * ms;
  Bench bench(plan, config);
  const int axis = 7;
  bench.net[axis].delay_responses(40 * ms);  // slow, but within every per-transition timeout
  ASSERT_EQ(bench.run(5'000), ControllerStatus::stopped) << bench.fault_text();
  EXPECT_EQ(bench.controller.fault().kind, FaultClass::bring_up) << bench.fault_text();
  EXPECT_EQ(bench.controller.fault().axis, axis) << bench.fault_text();
  EXPECT_NE(bench.fault_text().find("bring-up deadline"), std::string::npos) << bench.fault_text();
  EXPECT_LT(bench.now, 1'000 * ms);
  config.bring_up_timeout_ns = 0;
  EXPECT_THROW(Controller(set_point_table(plan), config), std::invalid_argument);
}

TEST(Controller, ABootUpWhileConfiguringIsAFault) {
  const Plan& plan = plan5();
  Bench bench(plan);
  const int axis = 5;
  DriveSimulator& drive = bench.net[axis];
  bool rebooted = false;
  // Reboot the drive right after its 0x607D:2 write was confirmed: it lost that configuration.
  bench.after_receive = [&](const CanFrame& f) {
    if (!rebooted && f.id == cob::sdo_tx(drive.node_id()) && f.data[0] == 0x60 &&
        get_u16(&f.data[1]) == object::software_position_limit && f.data[3] == 2) {
      rebooted = true;
      drive.reboot(bench.now);
    }
  };
  ASSERT_EQ(bench.run(), ControllerStatus::stopped);
  ASSERT_TRUE(rebooted);
  const Fault& f = bench.controller.fault();
  EXPECT_EQ(f.kind, FaultClass::unexpected_boot_up) << bench.fault_text();
  EXPECT_EQ(f.axis, axis) << bench.fault_text();
  EXPECT_EQ(f.phase, ControllerPhase::configuring);
  EXPECT_EQ(f.reaction, Reaction::none);
  EXPECT_NE(bench.fault_text().find("rebooted"), std::string::npos) << bench.fault_text();
  EXPECT_TRUE(std::none_of(bench.sent.begin(), bench.sent.end(), [](const CanFrame& frame) {
    return frame.id == cob::nmt && frame.data[0] == static_cast<std::uint8_t>(NmtCommand::start);
  }));
}

// The heartbeat producer of a drive dies shortly before the last step ends: the end of the run
// still waits for a heartbeat of every drive, so the loss is reported, not disarmed away.
TEST(Controller, AHeartbeatLostDuringTheLastStepIsReported) {
  const Plan& plan = plan5();
  Bench bench(plan);
  const int axis = 4;
  DriveSimulator& drive = bench.net[axis];
  bool lost = false;
  bench.every_cycle = [&] {
    if (!lost && bench.controller.step() == bench.controller.last_step() &&
        bench.controller.phase() == ControllerPhase::moving && drive.moving() &&
        drive.move_end_ns() - bench.now < 30 * ms) {
      lost = true;
      drive.stop_heartbeat();
    }
  };
  ASSERT_EQ(bench.run(), ControllerStatus::stopped) << bench.fault_text();
  ASSERT_TRUE(lost);
  const Fault& f = bench.controller.fault();
  EXPECT_EQ(f.kind, FaultClass::heartbeat_missing) << bench.fault_text();
  EXPECT_EQ(f.axis, axis) << bench.fault_text();
  EXPECT_EQ(bench.recorder.steps, (std::vector<int>{0, 1, 2, 3, 4}));  // the targets were reached
}

TEST(Controller, RefusesAPlanWhoseEndToleranceWouldBlindTheOverrunCheck) {
  for (const double tolerance : {0.2, 1e5, 1e12}) {
    Plan plan = make_plan(3);
    plan.limits.end_tolerance = tolerance;
    EXPECT_THROW(Controller(set_point_table(plan), ControllerConfig{}), std::invalid_argument) << tolerance;
  }
}

TEST(Controller, FaultsAreDescribedInWords) {
  char text[512];
  for (int k = 0; k <= static_cast<int>(FaultClass::operator_stop); ++k) {
    Fault f;
    f.kind = static_cast<FaultClass>(k);
    f.axis = 3;
    f.node = 4;
    f.code = 0x2310;
    const std::size_t n = describe_fault(f, text, sizeof text);
    EXPECT_GT(n, 5u);
    EXPECT_EQ(std::strlen(text), n);
  }
  Fault f;
  f.kind = FaultClass::sdo_abort;
  f.axis = 0;
  f.node = 1;
  f.index = 0x6081;
  f.code = sdo_abort::value_too_high;
  describe_fault(f, text, sizeof text);
  EXPECT_STREQ(
      text, "SDO abort: node 1 (axis 0) aborted 0x6081:00: value of parameter written too high (0x06090031)");
  EXPECT_EQ(describe_fault(f, text, 8), 7u);  // cut, terminated
  EXPECT_STREQ(text, "SDO abo");
}

TEST(Controller, RefusesAConfigurationItCannotRun) {
  const Plan& plan = plan5();
  ControllerConfig config;
  config.host_node_id = 3;  // a drive's id
  EXPECT_THROW(Controller(set_point_table(plan), config), std::invalid_argument);
  config = {};
  config.drive_consumer_ms = 100;  // not two host periods
  EXPECT_THROW(Controller(set_point_table(plan), config), std::invalid_argument);
}
