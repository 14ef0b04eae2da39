// The drive simulator's injected faults, its PDOs as a real drive has them, the drive network
// and its allocation-free cyclic exchange. Time is simulated, in 1 ms steps unless stated.

#include "drive_bench.hpp"
#include "heap_counter.hpp"

using namespace drive_test;
using serpentine::test::heap_allocations;

TEST(FaultInjection, DroppedFramesTimeOut) {
  Bench bench({drive_config(5)});
  bench.drive(5).drop_next_frames(2);
  EXPECT_EQ(bench.read(5, 0x6041, 0), SdoStatus::timed_out);
  SdoClient& client = bench.clients.at(5);
  ASSERT_TRUE(client.should_send_abort());
  bench.send(client.abort_frame());  // the second dropped frame
  EXPECT_EQ(bench.read(5, 0x6041, 0), SdoStatus::done);
  EXPECT_EQ(bench.drive(5).counters().frames_dropped, 2u);
}

TEST(FaultInjection, DelayedAnswersTimeOutOrArriveLate) {
  Bench bench({drive_config(5)});  // SDO timeout 20 ms
  SdoClient& client = bench.clients.at(5);
  bench.drive(5).delay_responses(30 * ms);
  const std::int64_t first = bench.now;
  EXPECT_EQ(bench.read(5, 0x6041, 0), SdoStatus::timed_out);
  EXPECT_EQ(bench.now - first, 20 * ms);
  // A shorter delay: the answer comes late, but in time.
  bench.drive(5).delay_responses(15 * ms);
  const std::int64_t sent = bench.now;
  std::uint32_t value = 1;
  EXPECT_EQ(bench.read(5, 0x6064, 0, &value), SdoStatus::done);
  EXPECT_EQ(bench.now - sent, 15 * ms);
  EXPECT_EQ(value, 0u);
  // The answer to the timed-out request landed meanwhile and was not taken for this one.
  EXPECT_EQ(client.stale_responses(), 1u);
  bench.drive(5).delay_responses(0);
  const std::int64_t third = bench.now;
  EXPECT_EQ(bench.read(5, 0x6041, 0), SdoStatus::done);
  EXPECT_EQ(bench.now - third, 1 * ms);
}

TEST(FaultInjection, StoppedHeartbeatIsMissedAfterTwoAndAHalfPeriods) {
  Bench bench({drive_config(5)});
  ASSERT_EQ(bench.write(5, 0x1017, 0, 10, 2), SdoStatus::done);
  HeartbeatConsumer consumer(5, 10 * ms);
  consumer.start(bench.now);
  std::int64_t missing_at = -1;
  for (int i = 0; i < 200 && missing_at < 0; ++i) {
    if (i == 100) bench.drive(5).stop_heartbeat();
    for (const CanFrame& f : bench.step()) consumer.receive(f, bench.now);
    if (consumer.tick(bench.now) == HeartbeatEvent::missing) missing_at = bench.now;
  }
  ASSERT_GT(missing_at, 0);
  EXPECT_GE(consumer.heartbeats(), 9u);
  EXPECT_GT(missing_at - consumer.last_heartbeat_ns(), 25 * ms);
  EXPECT_LE(missing_at - consumer.last_heartbeat_ns(), 26 * ms);
  // It comes back.
  bench.drive(5).stop_heartbeat(false);
  HeartbeatEvent event = HeartbeatEvent::none;
  for (int i = 0; i < 20 && event == HeartbeatEvent::none; ++i)
    for (const CanFrame& f : bench.step()) event = consumer.receive(f, bench.now);
  EXPECT_EQ(event, HeartbeatEvent::received);
  EXPECT_FALSE(consumer.missing());
}

TEST(FaultInjection, RaisedFaultSendsEmcyAndNeedsAReset) {
  Bench bench({drive_config(5)});
  ASSERT_NO_FATAL_FAILURE(bring_up(bench, 5));
  send_set_point(bench, 5, 100'000);
  bench.run_for(500 * ms);
  bench.received.clear();
  bench.drive(5).raise_fault(bench.now, emcy_code::continuous_over_current);
  const auto reaction = bench.sync_feedback(5);
  ASSERT_TRUE(reaction);
  // The EMCY went out first, byte-exact.
  ASSERT_FALSE(bench.received.empty());
  EXPECT_EQ(bench.received.front(), make_frame(0x085, {0x10, 0x23, 0x03, 0, 0, 0, 0, 0}));
  const auto emcys = bench.emcys(5);
  ASSERT_EQ(emcys.size(), 1u);
  EXPECT_EQ(std::string(emcys[0].message()), "continuous over-current");
  EXPECT_EQ(reaction->state(), DriveState::fault_reaction_active);

  bench.run_for(5 * ms);
  const auto fault = bench.sync_feedback(5);
  ASSERT_TRUE(fault);
  EXPECT_EQ(fault->state(), DriveState::fault);
  bench.run_for(100 * ms);
  EXPECT_EQ(bench.drive(5).position_actual(), fault->position_actual);  // the motor stopped
  std::uint32_t reg = 0;
  EXPECT_EQ(bench.read(5, 0x1001, 0, &reg), SdoStatus::done);
  EXPECT_EQ(reg, 0x03u);

  // Enable operation alone does nothing in fault; 0x00 then 0x80 resets it.
  bench.send(rpdo1_frame(5, 0x0F, 0));
  bench.step();
  EXPECT_EQ(bench.drive(5).drive_state(), DriveState::fault);
  std::uint16_t previous = 0x0F;
  for (int i = 0; i < 2; ++i) {
    const auto word = controlword_towards_operation_enabled(bench.drive(5).drive_state(), previous);
    ASSERT_TRUE(word);
    bench.send(rpdo1_frame(5, *word, 0));
    bench.step();
    previous = *word;
  }
  EXPECT_EQ(previous, controlword::fault_reset);
  EXPECT_EQ(bench.drive(5).drive_state(), DriveState::switch_on_disabled);
  EXPECT_TRUE(bench.emcys(5).back().is_error_reset());
  EXPECT_EQ(bench.read(5, 0x1001, 0, &reg), SdoStatus::done);
  EXPECT_EQ(reg, 0u);

  // The reset is an edge: holding bit 7 high does not clear the next fault.
  bench.drive(5).raise_fault(bench.now, emcy_code::dc_link_over_voltage);
  bench.run_for(5 * ms);
  bench.send(rpdo1_frame(5, controlword::fault_reset, 0));
  bench.step();
  EXPECT_EQ(bench.drive(5).drive_state(), DriveState::fault);
  EXPECT_EQ(bench.emcys(5).back().error_code, emcy_code::dc_link_over_voltage);
  EXPECT_EQ(bench.emcys(5).back().error_register, 0x05);
}

TEST(FaultInjection, FollowingErrorSetsBit13AndSendsEmcy) {
  Bench bench({drive_config(5)});
  ASSERT_NO_FATAL_FAILURE(bring_up(bench, 5));  // window 1000
  bench.drive(5).raise_following_error(800);    // within the window
  auto feedback = bench.sync_feedback(5);
  ASSERT_TRUE(feedback);
  EXPECT_FALSE(following_error(feedback->statusword));
  bench.received.clear();
  bench.drive(5).raise_following_error(5000);
  feedback = bench.sync_feedback(5);
  ASSERT_TRUE(feedback);
  EXPECT_TRUE(following_error(feedback->statusword));
  EXPECT_EQ(feedback->position_actual, -5000);
  auto emcys = bench.emcys(5);
  ASSERT_EQ(emcys.size(), 1u);
  EXPECT_EQ(emcys[0].error_code, emcy_code::following_error);
  EXPECT_EQ(emcys[0].error_register, 0x21);
  bench.drive(5).raise_following_error(0);
  feedback = bench.sync_feedback(5);
  ASSERT_TRUE(feedback);
  EXPECT_FALSE(following_error(feedback->statusword));
  emcys = bench.emcys(5);
  ASSERT_EQ(emcys.size(), 2u);
  EXPECT_TRUE(emcys[1].is_error_reset());
}

TEST(FaultInjection, InjectedSdoAbort) {
  Bench bench({drive_config(5)});
  bench.drive(5).abort_next_sdo(sdo_abort::device_state);
  EXPECT_EQ(bench.write(5, 0x6060, 0, 1, 1), SdoStatus::aborted);
  EXPECT_EQ(bench.abort_code(5), sdo_abort::device_state);
  EXPECT_EQ(std::string(bench.clients.at(5).error_message()),
            "data cannot be transferred or stored to the application because of the present device state");
  std::uint32_t mode = 99;
  EXPECT_EQ(bench.read(5, 0x6060, 0, &mode), SdoStatus::done);  // only the next one
  EXPECT_EQ(mode, 0u);                                          // and it was not executed
}

TEST(FaultInjection, RebootIsAnUnexpectedBootUp) {
  Bench bench({drive_config(5)});
  ASSERT_NO_FATAL_FAILURE(bring_up(bench, 5));
  send_set_point(bench, 5, 20'000);
  ASSERT_GE(wait_target_reached(bench, 5, 2 * s), 0);
  HeartbeatConsumer consumer(5, 10 * ms);
  consumer.start(bench.now);
  bench.run_for(50 * ms);
  bench.received.clear();
  bench.drive(5).reboot(bench.now);
  HeartbeatEvent event = HeartbeatEvent::none;
  for (const CanFrame& f : bench.step()) {
    const HeartbeatEvent e = consumer.receive(f, bench.now);
    if (e != HeartbeatEvent::none) event = e;
  }
  EXPECT_EQ(event, HeartbeatEvent::unexpected_boot_up);
  DriveSimulator& drive = bench.drive(5);
  EXPECT_EQ(drive.nmt_state(), NmtState::pre_operational);
  EXPECT_EQ(drive.drive_state(), DriveState::switch_on_disabled);
  EXPECT_EQ(drive.position_actual(), 20'000);  // absolute encoder
  std::uint32_t mode = 99;
  EXPECT_EQ(bench.read(5, 0x6060, 0, &mode), SdoStatus::done);
  EXPECT_EQ(mode, 0u);  // configuration lost: the host must bring it up again
  // Its heartbeat is off again (0x1017 back to 0), so the host would next see it missing.
  bench.received.clear();
  bench.run_for(100 * ms);
  EXPECT_TRUE(bench.frames_with_id(0x705).empty());
  ASSERT_NO_FATAL_FAILURE(bring_up(bench, 5));
}

TEST(FaultInjection, PushBackMakesTheHostRetry) {
  Bench bench({drive_config(5), drive_config(6)});
  bench.drive(5).push_back_next_frames(3);
  SdoClient& client = bench.clients.at(5);
  CanFrame request;
  ASSERT_EQ(client.upload(0x6041, 0, bench.now, request), SdoStartError::none);
  int attempts = 1;
  while (bench.send(request) == TxStatus::queue_full) {
    ++attempts;
    bench.step();  // poll and retry, as the executable does on ENOBUFS
  }
  EXPECT_EQ(attempts, 4);
  while (client.busy()) {
    for (const CanFrame& f : bench.step()) client.receive(f, bench.now);
    client.tick(bench.now);
  }
  EXPECT_EQ(client.status(), SdoStatus::done);
  EXPECT_EQ(bench.drive(5).counters().frames_pushed_back, 3u);
  // Broadcasts are not pushed back by a drive, and the other drive is unaffected.
  bench.drive(5).push_back_next_frames(1);
  EXPECT_EQ(bench.send(make_frame(cob::sync, {})), TxStatus::sent);
  EXPECT_EQ(bench.read(6, 0x6041, 0), SdoStatus::done);
  EXPECT_EQ(bench.send(sdo_upload_request(5, 0x6041, 0)), TxStatus::queue_full);

  // Push back at the bus refuses everything, and nothing is delivered.
  bench.net.push_back_next_sends(2);
  EXPECT_EQ(bench.send(nmt_frame(NmtCommand::start, 0)), TxStatus::queue_full);
  EXPECT_EQ(bench.send(nmt_frame(NmtCommand::start, 0)), TxStatus::queue_full);
  bench.step();
  EXPECT_EQ(bench.drive(5).nmt_state(), NmtState::pre_operational);
  EXPECT_EQ(bench.send(nmt_frame(NmtCommand::start, 0)), TxStatus::sent);
  bench.step();
  EXPECT_EQ(bench.drive(5).nmt_state(), NmtState::operational);
  EXPECT_EQ(bench.drive(6).nmt_state(), NmtState::operational);
}

TEST(FaultInjection, DriveNoticesTheHostHeartbeatStopping) {
  // The drive watches the host (node 0x7F) with 0x1016:1 and faults when it falls silent.
  Bench bench({drive_config(5)});
  ASSERT_NO_FATAL_FAILURE(bring_up(bench, 5));
  ASSERT_EQ(bench.write(5, 0x1016, 1, consumer_heartbeat_entry(0x7F, 50), 4), SdoStatus::done);
  for (int i = 0; i < 10; ++i) {
    bench.send(heartbeat_frame(0x7F, NmtState::operational));
    bench.run_for(20 * ms);
  }
  EXPECT_EQ(bench.drive(5).drive_state(), DriveState::operation_enabled);
  bench.received.clear();
  bench.run_for(60 * ms);
  EXPECT_NE(bench.drive(5).drive_state(), DriveState::operation_enabled);
  const auto emcys = bench.emcys(5);
  ASSERT_EQ(emcys.size(), 1u);
  EXPECT_EQ(emcys[0].error_code, emcy_code::heartbeat_error);
  bench.run_for(5 * ms);
  EXPECT_EQ(bench.drive(5).drive_state(), DriveState::fault);
}

TEST(FaultInjection, TheAbortConnectionOptionSaysWhatTheDriveDoesWhenTheHostFallsSilent) {
  // 0x6007 = 3: a quick stop (ramp with 0x6085, then switch on disabled) instead of a fault.
  DriveConfig config = drive_config(5);
  config.quick_stop_deceleration = 100'000;  // a ramp long enough to be seen
  Bench bench({config});
  ASSERT_NO_FATAL_FAILURE(bring_up(bench, 5));
  std::uint32_t option = 0;
  ASSERT_EQ(bench.read(5, 0x6007, 0, &option), SdoStatus::done);
  EXPECT_EQ(option, 1u);                                           // as shipped: a fault
  EXPECT_EQ(bench.write(5, 0x6007, 0, 4, 2), SdoStatus::aborted);  // manufacturer / reserved
  ASSERT_EQ(bench.write(5, 0x6007, 0, 3, 2), SdoStatus::done);
  ASSERT_EQ(bench.read(5, 0x6007, 0, &option), SdoStatus::done);
  EXPECT_EQ(option, 3u);
  ASSERT_EQ(bench.write(5, 0x1016, 1, consumer_heartbeat_entry(0x7F, 50), 4), SdoStatus::done);
  send_set_point(bench, 5, 150'000);
  for (int i = 0; i < 10; ++i) {
    bench.send(heartbeat_frame(0x7F, NmtState::operational));
    bench.run_for(20 * ms);
  }
  ASSERT_EQ(bench.drive(5).drive_state(), DriveState::operation_enabled);
  ASSERT_TRUE(bench.drive(5).moving());
  bench.received.clear();
  bench.run_for(51 * ms);
  EXPECT_EQ(bench.drive(5).drive_state(), DriveState::quick_stop_active);
  const auto emcys = bench.emcys(5);
  ASSERT_EQ(emcys.size(), 1u);
  EXPECT_EQ(emcys[0].error_code, emcy_code::heartbeat_error);
  bench.run_for(500 * ms);
  EXPECT_EQ(bench.drive(5).drive_state(), DriveState::switch_on_disabled);
  EXPECT_FALSE(bench.drive(5).moving());
}

TEST(DriveSimulator, ThePositionWindowSaysWhenTheTargetIsReached) {
  DriveConfig config = drive_config(5);
  Bench bench({config});
  ASSERT_NO_FATAL_FAILURE(bring_up(bench, 5));
  std::uint32_t window = 1;
  ASSERT_EQ(bench.read(5, 0x6067, 0, &window), SdoStatus::done);
  EXPECT_EQ(window, 0u);
  ASSERT_EQ(bench.write(5, 0x6067, 0, 25, 4), SdoStatus::done);
  bench.drive(5).raise_following_error(20);  // 20 counts short, under the following error window
  send_set_point(bench, 5, 1'000);
  bench.run_for(500 * ms);
  ASSERT_FALSE(bench.drive(5).moving());
  EXPECT_TRUE(bench.drive(5).statusword() & statusword::target_reached);  // 20 counts off, window 25
  ASSERT_EQ(bench.write(5, 0x6067, 0, 10, 4), SdoStatus::done);
  EXPECT_FALSE(bench.drive(5).statusword() & statusword::target_reached);
}

// ---------------------------------------------------------------------------------------------

// --- PDOs as a real drive has them (drive_pdos.hpp) ------------------------------------------

DriveConfig factory_drive(std::uint8_t node) {
  DriveConfig config;
  config.node_id = node;  // pdo_map = factory: as shipped, not the controller's map
  return config;
}

TEST(PdoConfiguration, AFactoryDriveStartsWithAMapUnlikeTheControllers) {
  Bench bench({factory_drive(3)});
  std::uint32_t v = 0;
  ASSERT_EQ(bench.read(3, 0x1600, 0, &v), SdoStatus::done);
  EXPECT_EQ(v, 1u);  // RPDO1: controlword only
  ASSERT_EQ(bench.read(3, 0x1A00, 0, &v), SdoStatus::done);
  EXPECT_EQ(v, 1u);  // TPDO1: statusword only
  ASSERT_EQ(bench.read(3, 0x1800, 2, &v), SdoStatus::done);
  EXPECT_EQ(v, 255u);  // on change, not on SYNC
  bench.send(nmt_frame(NmtCommand::start, 0));
  bench.step();
  // Our RPDO1 (controlword + target) is longer than its mapping: taken; SYNC gets no TPDO1 with
  // a position.
  bench.send(make_frame(cob::sync, {}));
  for (const CanFrame& f : bench.step()) EXPECT_FALSE(f.id == cob::tpdo(1, 3) && f.dlc >= 6);
}

TEST(PdoConfiguration, TheMappingChangesOnlyInTheOrderCiA301Prescribes) {
  Bench bench({factory_drive(3)});
  // A valid PDO keeps its mapping.
  EXPECT_EQ(bench.write(3, 0x1600, 0, 0, 1), SdoStatus::aborted);
  EXPECT_EQ(bench.abort_code(3), sdo_abort::parameter_incompatibility);
  ASSERT_EQ(bench.write(3, 0x1400, 1, 0x80000203, 4), SdoStatus::done);
  // Entries only while sub 0 is 0.
  EXPECT_EQ(bench.write(3, 0x1600, 1, 0x60400010, 4), SdoStatus::aborted);
  ASSERT_EQ(bench.write(3, 0x1600, 0, 0, 1), SdoStatus::done);
  ASSERT_EQ(bench.write(3, 0x1600, 1, 0x60400010, 4), SdoStatus::done);
  // Not mappable, and the wrong length.
  EXPECT_EQ(bench.write(3, 0x1600, 2, 0x60FF0020, 4), SdoStatus::aborted);
  EXPECT_EQ(bench.abort_code(3), sdo_abort::cannot_map);
  EXPECT_EQ(bench.write(3, 0x1600, 2, 0x607A0010, 4), SdoStatus::aborted);
  ASSERT_EQ(bench.write(3, 0x1600, 2, 0x607A0020, 4), SdoStatus::done);
  ASSERT_EQ(bench.write(3, 0x1600, 0, 2, 1), SdoStatus::done);
  // A valid PDO keeps its CAN-ID; sub 0 of the communication parameter is read-only.
  ASSERT_EQ(bench.write(3, 0x1400, 1, 0x203, 4), SdoStatus::done);
  EXPECT_EQ(bench.write(3, 0x1400, 1, 0x303, 4), SdoStatus::aborted);
  EXPECT_EQ(bench.abort_code(3), sdo_abort::value_range);
  EXPECT_EQ(bench.write(3, 0x1400, 0, 5, 1), SdoStatus::aborted);
  EXPECT_EQ(bench.abort_code(3), sdo_abort::read_only);
  // A TPDO's transmission type 241..251 is reserved.
  EXPECT_EQ(bench.write(3, 0x1800, 2, 245, 1), SdoStatus::aborted);
}

TEST(PdoConfiguration, AnRpdoShorterThanItsMappingIsRefusedWithAnEmcy) {
  Bench bench({factory_drive(3)});
  // RPDO3 as shipped: controlword + target position, 6 bytes.
  bench.send(nmt_frame(NmtCommand::start, 0));
  bench.step();
  bench.send(make_frame(cob::rpdo(3, 3), {0x06, 0x00}));
  bench.step();
  const std::vector<Emcy> emcys = bench.emcys(3);
  ASSERT_EQ(emcys.size(), 1u);
  EXPECT_EQ(emcys[0].error_code, emcy_code::pdo_length_error);
  EXPECT_EQ(bench.drive(3).controlword(), 0);  // not processed
  bench.send(make_frame(cob::rpdo(3, 3), {0x06, 0x00, 0x10, 0x00, 0x00, 0x00}));
  bench.step();
  EXPECT_EQ(bench.drive(3).controlword(), 0x06);
  EXPECT_EQ(bench.drive(3).target_position_object(), 16);
}

TEST(PdoConfiguration, ATpdoGoesOutOnEveryNthSyncOrWhenItsDataChange) {
  Bench bench({factory_drive(3)});
  ASSERT_EQ(bench.write(3, 0x1802, 2, 2, 1), SdoStatus::done);  // TPDO3: every 2nd SYNC
  ASSERT_EQ(bench.write(3, 0x1802, 1, 0x383, 4), SdoStatus::done);
  ASSERT_EQ(bench.write(3, 0x1801, 1, 0x80000283, 4), SdoStatus::done);
  bench.send(nmt_frame(NmtCommand::start, 0));
  bench.step();
  bench.received.clear();
  for (int k = 0; k < 4; ++k) {
    bench.send(make_frame(cob::sync, {}));
    bench.step();
  }
  EXPECT_EQ(bench.frames_with_id(0x383).size(), 2u);
  EXPECT_EQ(bench.frames_with_id(0x383)[0].dlc, 6);
  // TPDO1 (statusword, type 255): once after NMT start, then on each change only.
  EXPECT_EQ(bench.frames_with_id(0x183).size(), 0u);  // sent at start, before clear()
  bench.send(make_frame(cob::rpdo(1, 3), {0x06, 0x00}));
  bench.step();
  ASSERT_EQ(bench.frames_with_id(0x183).size(), 1u);
  EXPECT_EQ(decode_statusword(get_u16(bench.frames_with_id(0x183)[0].data.data())),
            DriveState::ready_to_switch_on);
  EXPECT_TRUE(bench.frames_with_id(0x283).empty());  // disabled
}

TEST(PdoConfiguration, TheHeartbeatConsumerHasTwoEntriesThatMustWatchDifferentNodes) {
  DriveConfig config = factory_drive(3);
  config.other_consumer = 0x00200064;  // node 0x20 watched, as shipped
  Bench bench({config});
  std::uint32_t v = 0;
  ASSERT_EQ(bench.read(3, 0x1016, 0, &v), SdoStatus::done);
  EXPECT_EQ(v, 2u);
  EXPECT_EQ(bench.read(3, 0x1016, 3, &v), SdoStatus::aborted);
  EXPECT_EQ(bench.abort_code(3), sdo_abort::no_sub_index);
  EXPECT_EQ(bench.write(3, 0x1016, 1, 0x00200064, 4), SdoStatus::aborted);
  EXPECT_EQ(bench.abort_code(3), sdo_abort::parameter_incompatibility);
  EXPECT_EQ(bench.write(3, 0x1016, 1, 0x007F00FA, 4), SdoStatus::done);
}

TEST(DriveNetwork, RejectsBadNodeIds) {
  const auto make = [](std::vector<DriveConfig> configs) { return DriveNetwork(configs); };
  EXPECT_THROW(make({drive_config(0)}), std::invalid_argument);
  EXPECT_THROW(make({drive_config(128)}), std::invalid_argument);
  EXPECT_THROW(make({drive_config(3), drive_config(3)}), std::invalid_argument);
  DriveNetwork net = DriveNetwork::consecutive(1, 19);
  EXPECT_EQ(net.size(), 19u);
  EXPECT_EQ(net[18].node_id(), 19);
  EXPECT_EQ(net.find(20), nullptr);
}

TEST(DriveNetwork, SmallCollectBuffersLoseNothing) {
  DriveNetwork net = DriveNetwork::consecutive(1, 19);
  net.tick(0);
  std::array<CanFrame, 4> out{};
  std::vector<CanFrame> all;
  std::size_t n;
  while ((n = net.collect(0, out)) > 0) all.insert(all.end(), out.begin(), out.begin() + n);
  ASSERT_EQ(all.size(), 19u);
  for (std::uint8_t node = 1; node <= 19; ++node)
    EXPECT_EQ(all[node - 1], heartbeat_frame(node, NmtState::boot_up));
}

TEST(NoAllocation, CyclicExchangeRunsWithoutTheHeap) {
  DriveNetwork net = DriveNetwork::consecutive(1, 19, drive_config(1));
  std::array<CanFrame, 64> out{};
  std::int64_t now = 0;
  net.tick(now);
  net.collect(now, out);
  for (std::uint8_t node = 1; node <= 19; ++node) {
    net.send(sdo_download_request(node, 0x6060, 0, 1, 1), now);
    net.send(sdo_download_request(node, 0x1017, 0, 10, 2), now);
  }
  net.send(nmt_frame(NmtCommand::start, 0), now);
  SdoClient client(3);
  HeartbeatConsumer consumer(3, 10 * ms);
  consumer.start(now);

  // shutdown, switch on, then enable operation with bit 4 toggling every 100 ms.
  const auto control = [](int cycle) -> std::uint16_t {
    if (cycle == 0) return controlword::shutdown;
    if (cycle == 1) return controlword::switch_on;
    return cycle % 200 < 100 ? controlword::enable_operation | controlword::new_set_point
                             : controlword::enable_operation;
  };
  const std::uint64_t before = heap_allocations.load();
  std::size_t frames = 0;
  for (int cycle = 0; cycle < 1000; ++cycle) {
    now += ms;
    net.send(make_frame(cob::sync, {}), now);
    for (std::uint8_t node = 1; node <= 19; ++node)
      net.send(rpdo1_frame(node, control(cycle), cycle * 10), now);
    if (cycle % 50 == 0) {
      CanFrame request;
      client.upload(0x6064, 0, now, request);
      net.send(request, now);
    }
    net.tick(now);
    std::size_t n;
    while ((n = net.collect(now, out)) > 0) {
      frames += n;
      for (std::size_t i = 0; i < n; ++i) {
        client.receive(out[i], now);
        consumer.receive(out[i], now);
        DriveFeedback feedback;
        decode_tpdo1(out[i], feedback);
        (void)format_candump_log(out[i], now);
      }
    }
    client.tick(now);
    consumer.tick(now);
  }
  const std::uint64_t after = heap_allocations.load();
  EXPECT_EQ(after - before, 0u);
  EXPECT_GT(frames, 19'000u);
  EXPECT_FALSE(consumer.missing());
  EXPECT_EQ(net[0].drive_state(), DriveState::operation_enabled);
  EXPECT_GT(net[0].counters().rpdos, 999u);
  EXPECT_NE(net[0].position_actual(), 0);  // it really ran moves
}

TEST(NoAllocation, TheCounterCounts) {
  const std::uint64_t before = heap_allocations.load();
  std::vector<int> v(10);
  EXPECT_GT(heap_allocations.load(), before);
}
