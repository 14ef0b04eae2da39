// The controller's bring-up of drives that are not as the controller would have them: optional
// objects missing, a required one missing, no profile position, the mode display slow to show
// the mode, heartbeat entries taken, other PDO numbers, an EDS, a PDO the drive refuses, and
// the error register read after an EMCY.

#include "controller_bench.hpp"

using namespace controller_test;

TEST(BringUp, ADriveLackingOptionalObjectsRunsAndTheSkipsAreNoted) {
  const Plan& plan = plan5();
  std::vector<DriveConfig> drives = drive_configs(plan);
  drives[2].absent_objects = {0x607F, 0x605A, 0x6084, 0x1016, 0x6085, 0x6007, 0x6067};
  ControllerConfig config;
  config.last_step = 2;
  Bench bench(plan, config, drives);
  ASSERT_EQ(bench.run(), ControllerStatus::completed) << bench.fault_text();
  const std::string notes = bench.recorder.notes_text();
  EXPECT_NE(notes.find("node 3 (axis 2) has no 0x607F:00 (max profile velocity) (object does not exist"),
            std::string::npos)
      << notes;
  EXPECT_NE(notes.find("0x605A:00 (quick stop option code)"), std::string::npos) << notes;
  EXPECT_NE(notes.find("node 3 (axis 2) has no 0x1016:00"), std::string::npos) << notes;
  EXPECT_NE(notes.find("node 3 (axis 2) has no 0x6007:00 (abort connection option code)"), std::string::npos)
      << notes;
  EXPECT_NE(notes.find("node 3 (axis 2) has no 0x6067:00 (position window)"), std::string::npos) << notes;
  // No 0x6084 in the steps for that drive, and no consumer entry to switch off at the end.
  const std::string objects = sent_sdo_objects(bench, 3);
  EXPECT_EQ(objects.find("6084:00", objects.rfind("1017:00 ")), std::string::npos) << objects;
  EXPECT_EQ(bench.controller.consumer_sub(2), 0);
  EXPECT_EQ(bench.controller.consumer_sub(1), 1);
}

TEST(BringUp, ADriveLackingARequiredObjectIsRefusedNamingNodeAndObject) {
  const Plan& plan = plan5();
  std::vector<DriveConfig> drives = drive_configs(plan);
  drives[1].absent_objects = {0x607A};
  Bench bench(plan, {}, drives);
  ASSERT_EQ(bench.run(), ControllerStatus::stopped);
  EXPECT_EQ(bench.controller.fault().kind, FaultClass::bring_up);
  EXPECT_NE(bench.fault_text().find("node 2 (axis 1): the drive lacks an object serpentine needs (0x607A:00 "
                                    "target position: object does not exist"),
            std::string::npos)
      << bench.fault_text();
  EXPECT_EQ(bench.controller.fault().reaction, Reaction::none);
}

TEST(BringUp, ADriveWithoutProfilePositionIsRefused) {
  const Plan& plan = plan5();
  std::vector<DriveConfig> drives = drive_configs(plan);
  drives[4].supported_modes = 0x0C;  // profile velocity and torque only
  Bench bench(plan, {}, drives);
  ASSERT_EQ(bench.run(), ControllerStatus::stopped);
  EXPECT_NE(bench.fault_text().find("node 5 (axis 4): the drive does not support profile position mode"),
            std::string::npos)
      << bench.fault_text();
}

TEST(BringUp, TheModeDisplayIsPolledUntilItShowsTheModeWithinItsTimeout) {
  const Plan& plan = plan5();
  std::vector<DriveConfig> drives = drive_configs(plan);
  drives[0].mode_switch_ns = 80 * ms;
  ControllerConfig config;
  config.last_step = 0;
  {
    Bench bench(plan, config, drives);
    ASSERT_EQ(bench.run(), ControllerStatus::completed) << bench.fault_text();
    const std::string objects = sent_sdo_objects(bench, 1);
    std::size_t polls = 0;
    for (std::size_t at = objects.find("6061:00"); at != std::string::npos;
         at = objects.find("6061:00", at + 1))
      ++polls;
    EXPECT_GE(polls, 3u) << objects;
  }
  config.mode_timeout_ns = 30 * ms;
  Bench bench(plan, config, drives);
  ASSERT_EQ(bench.run(), ControllerStatus::stopped);
  EXPECT_NE(bench.fault_text().find("did not take profile position mode"), std::string::npos)
      << bench.fault_text();
}

TEST(BringUp, OurHeartbeatEntryGoesToAFreeSubIndexNotOverAnotherNodes) {
  const Plan& plan = plan5();
  std::vector<DriveConfig> drives = drive_configs(plan);
  drives[0].consumer_heartbeat = 0x00200064;  // sub 1 watches node 0x20, as configured by others
  drives[1].consumer_heartbeat = 0x00200064;
  drives[1].other_consumer = 0x00210064;  // both taken
  Bench bench(plan, {}, drives);
  ASSERT_EQ(bench.run(), ControllerStatus::completed) << bench.fault_text();
  EXPECT_EQ(bench.controller.consumer_sub(0), 2);
  EXPECT_EQ(bench.controller.consumer_sub(1), 0);
  EXPECT_EQ(bench.net[0].config().consumer_heartbeat, 0x00200064u);
  const std::string notes = bench.recorder.notes_text();
  EXPECT_NE(notes.find("node 1 (axis 0) watches our heartbeat in 0x1016:02"), std::string::npos) << notes;
  EXPECT_NE(notes.find("node 2 (axis 1): every 0x1016 sub-index (2) watches another node"), std::string::npos)
      << notes;
  // At the end, only our entry is switched off.
  const std::string objects = sent_sdo_objects(bench, 1);
  EXPECT_EQ(objects.find("1016:01", objects.rfind("1017:00 ")), std::string::npos) << objects;
  EXPECT_NE(objects.find("1016:02", objects.rfind("1017:00 ")), std::string::npos) << objects;
}

TEST(BringUp, OtherPdoNumbersWorkAndAnEdsLimitsWhatIsWritten) {
  const Plan& plan = plan5();
  ControllerConfig config;
  config.last_step = 2;
  const std::string eds = R"([1000]
ObjectType=0x7
AccessType=ro
[1017]
ObjectType=0x7
AccessType=rw
[6040]
AccessType=rw
[6041]
AccessType=ro
[6060]
AccessType=rw
[6061]
AccessType=ro
[6064]
AccessType=ro
[607A]
AccessType=rw
[6081]
AccessType=rw
[6083]
AccessType=rw
[1402]
ObjectType=0x9
[1402sub0]
AccessType=ro
[1402sub1]
AccessType=rw
[1402sub2]
AccessType=rw
[1602]
ObjectType=0x8
[1602sub0]
AccessType=rw
[1602sub1]
AccessType=rw
[1602sub2]
AccessType=rw
[1801]
ObjectType=0x9
[1801sub1]
AccessType=rw
[1801sub2]
AccessType=rw
[1A01]
ObjectType=0x8
[1A01sub0]
AccessType=rw
[1A01sub1]
AccessType=rw
[1A01sub2]
AccessType=rw
[6502]
ObjectType=0x7
AccessType=const
)";
  DriveSetup setup;
  setup.node = 4;
  setup.pdo.rpdo = 3;
  setup.pdo.tpdo = 2;
  setup.objects = parse_eds(eds, "drive4.eds");
  config.drives.push_back(setup);
  Bench bench(plan, config);
  ASSERT_EQ(bench.run(), ControllerStatus::completed) << bench.fault_text();
  const std::string objects = sent_sdo_objects(bench, 4);
  for (const char* absent : {"607F", "605A", "6085", "6084", "607D", "1016", "1001", "603F", "1800", "1802"})
    EXPECT_EQ(objects.find(absent), std::string::npos) << absent << " in " << objects;
  EXPECT_NE(objects.find("1402:01"), std::string::npos);
  EXPECT_NE(objects.find("1A01:02"), std::string::npos);
  std::size_t rpdo3 = 0;
  for (const CanFrame& f : bench.sent) rpdo3 += f.id == cob::rpdo(3, 4) ? 1 : 0;
  EXPECT_GT(rpdo3, 4u);
  EXPECT_EQ(bench.net[3].position_actual(), plan.target(2, 3));
  EXPECT_NE(bench.recorder.notes_text().find(
                "node 4 (axis 3) has no 0x607F:00 (max profile velocity) (not in its EDS)"),
            std::string::npos);
}

TEST(BringUp, AnEdsWithoutARequiredObjectRefusesBeforeAnythingIsSent) {
  const Plan& plan = plan5();
  ControllerConfig config;
  DriveSetup setup;
  setup.node = 2;
  setup.objects = parse_eds("[1000]\nAccessType=ro\n[6040]\nAccessType=rw\n", "two.eds");
  config.drives.push_back(setup);
  try {
    Controller controller(set_point_table(plan), config);
    FAIL() << "expected a refusal";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(
        std::string(e.what()).find("node 2 (axis 1): two.eds has no 0x1017:00 (producer heartbeat time)"),
        std::string::npos)
        << e.what();
  }
  EXPECT_THROW(parse_eds("[1000]\nAccessType=rx\n", "bad.eds"), std::invalid_argument);
  try {
    parse_eds("[1000]\nAccessType=rx\n", "bad.eds");
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "bad.eds:2: AccessType: expected ro, wo, rw, rwr, rww or const, got 'rx'");
  }
}

TEST(BringUp, APdoTheDriveDoesNotTakeIsRefusedInWords) {
  const Plan& plan = plan5();
  ControllerConfig config;
  Bench bench(plan, config);
  bool injected = false;
  bench.before_send = [&](const CanFrame& f) {
    if (!injected && f.id == cob::sdo_rx(3) && get_u16(&f.data[1]) == 0x1A00 && f.data[3] == 2) {
      injected = true;
      bench.net[2].abort_next_sdo(sdo_abort::cannot_map);
    }
    return true;
  };
  ASSERT_EQ(bench.run(), ControllerStatus::stopped);
  EXPECT_NE(
      bench.fault_text().find("node 3 (axis 2): the drive did not take the PDO configuration (0x1A00:02 "
                              "TPDO1 mapping: object cannot be mapped to the PDO"),
      std::string::npos)
      << bench.fault_text();
}

TEST(BringUp, AfterAnEmcyTheErrorRegisterAndCodeAreReadAndSaidInWords) {
  const Plan& plan = plan5();
  ControllerConfig config;
  Bench bench(plan, config);
  bool injected = false;
  bench.every_cycle = [&] {
    if (!injected && bench.controller.step() == 1 && bench.controller.phase() == ControllerPhase::moving) {
      injected = true;
      bench.net[2].raise_fault(bench.now, 0x2310);
    }
  };
  ASSERT_EQ(bench.run(), ControllerStatus::stopped);
  EXPECT_EQ(bench.controller.fault().kind, FaultClass::emcy);
  const std::string notes = bench.recorder.notes_text();
  EXPECT_NE(notes.find("node 3 (axis 2) error code 0x603F = 0x2310 (continuous over-current)"),
            std::string::npos)
      << notes;
  EXPECT_NE(notes.find("node 3 (axis 2) error register 0x1001 = 0x03 (generic, current)"), std::string::npos)
      << notes;
  EXPECT_TRUE(bench.controller.standstill_confirmed());
}
