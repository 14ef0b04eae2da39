// The plan executor against the drive simulator, in simulated time (1 ms cycles): a whole plan
// runs to the end with every axis at every target when its step is reported; the bring-up
// sends the docs/design.md §9 sequence; every fault class is detected and leads to its reaction with
// all drives standing still; and the loop allocates nothing (every operator new is counted).

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <iostream>
#include <new>
#include <string>
#include <vector>

#include "heap_counter.hpp"
#include "plan_fixture.hpp"
#include "serpentine/canopen/controller.hpp"
#include "serpentine/canopen/drive_network.hpp"
#include "serpentine/canopen/plan_set_points.hpp"
#include "serpentine/plan_file.hpp"

using serpentine::test::heap_allocations;

using namespace serpentine;
using namespace serpentine::canopen;

namespace {

constexpr std::int64_t ms = 1'000'000;

using test::make_plan;

const Plan& plan5() {
  static const Plan plan = make_plan(5);
  return plan;
}

std::vector<DriveConfig> drive_configs(const Plan& plan, int at_step = 0, std::int64_t offset = 0) {
  std::vector<DriveConfig> configs;
  for (int a = 0; a < plan.manipulator.axes(); ++a) {
    DriveConfig c;
    c.node_id = static_cast<std::uint8_t>(plan.manipulator.node_id[a]);
    c.initial_position = static_cast<std::int32_t>(plan.target(at_step, a) + offset);
    configs.push_back(c);
  }
  return configs;
}

class Recorder : public ControllerObserver {
 public:
  std::function<void(int)> on_step;
  std::vector<int> steps;
  int faults = 0;
  std::vector<DriveNote> notes;
  Recorder() {
    steps.reserve(1024);
    notes.reserve(1024);
  }
  void note(const DriveNote& n) noexcept override {
    if (notes.size() < notes.capacity()) notes.push_back(n);
  }
  std::string notes_text() const {
    std::string all;
    for (const DriveNote& n : notes) {
      char text[256];
      describe_note(n, text, sizeof text);
      all += text;
      all += '\n';
    }
    return all;
  }
  void step_completed(int step, std::int64_t) noexcept override {
    steps.push_back(step);
    if (on_step) on_step(step);
  }
  void fault_raised(const Fault&) noexcept override { ++faults; }
};

// The host loop of the executable, with the bus replaced by the network: receive, tick, flush.
class Bench {
 public:
  Bench(const Plan& plan, ControllerConfig config = {}, std::vector<DriveConfig> drives = {})
      : Bench(set_point_table(plan), drives.empty() ? drive_configs(plan) : drives, config) {}
  Bench(SetPointTable table, const std::vector<DriveConfig>& drives, ControllerConfig config = {})
      : net(drives), controller(std::move(table), config, &recorder) {
    sent.reserve(200000);
  }

  // One 1 ms cycle.
  void cycle() {
    const std::size_t n = net.collect(now, inbox);
    for (std::size_t i = 0; i < n; ++i) {
      if (drop_emcy_from && classify(inbox[i].id).function == CobFunction::emcy &&
          classify(inbox[i].id).node == drop_emcy_from)
        continue;
      controller.receive(inbox[i], now);
      if (after_receive) after_receive(inbox[i]);
    }
    status = controller.tick(now);
    while (controller.tx_pending()) {
      const CanFrame& frame = controller.tx_front();
      if (before_send && !before_send(frame)) {  // lost on the way, as the test wants
        controller.tx_pop(now);
        continue;
      }
      if (net.send(frame, now) == TxStatus::queue_full) {
        controller.tx_blocked(now);
        break;
      }
      if (log) sent.push_back(frame);
      controller.tx_pop(now);
    }
    net.tick(now);
    if (every_cycle) every_cycle();
    now += ms;
  }

  void start() { controller.start(now); }
  // Cycles until the controller is done (or `limit_ms` passes); then lets the drives settle.
  ControllerStatus run(std::int64_t limit_ms = 60'000) {
    if (controller.phase() == ControllerPhase::idle) start();
    for (std::int64_t i = 0; i < limit_ms && status == ControllerStatus::running; ++i) cycle();
    return status;
  }
  bool run_until(const std::function<bool()>& done, std::int64_t limit_ms = 60'000) {
    if (controller.phase() == ControllerPhase::idle) start();
    for (std::int64_t i = 0; i < limit_ms && status == ControllerStatus::running; ++i) {
      if (done()) return true;
      cycle();
    }
    return done();
  }
  // Lets the drives run on without the host (they finish ramps, time out heartbeats).
  void idle_drives(std::int64_t duration_ms) {
    for (std::int64_t i = 0; i < duration_ms; ++i) {
      net.tick(now);
      net.collect(now, inbox);
      now += ms;
    }
  }

  bool all_still() {
    for (std::size_t i = 0; i < net.size(); ++i)
      if (net[i].moving()) return false;
    return true;
  }
  std::vector<std::uint16_t> controlwords_to(std::uint8_t node) const {
    std::vector<std::uint16_t> words;
    for (const CanFrame& f : sent)
      if (f.id == cob::rpdo(1, node)) words.push_back(get_u16(&f.data[0]));
    return words;
  }
  std::string fault_text() const {
    char text[512];
    describe_fault(controller.fault(), text, sizeof text);
    return text;
  }

  Recorder recorder;
  DriveNetwork net;
  Controller controller;
  std::int64_t now = 0;
  ControllerStatus status = ControllerStatus::running;
  std::array<CanFrame, 256> inbox{};
  std::vector<CanFrame> sent;
  bool log = true;
  std::uint8_t drop_emcy_from = 0;
  std::function<bool(const CanFrame&)> before_send;
  std::function<void(const CanFrame&)> after_receive;
  std::function<void()> every_cycle;
};

}  // namespace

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

namespace {

std::string sent_sdo_objects(const Bench& bench, std::uint8_t node) {
  std::string out;
  for (const CanFrame& f : bench.sent)
    if (f.id == cob::sdo_rx(node)) {
      char text[16];
      std::snprintf(text, sizeof text, "%04X:%02X ", get_u16(&f.data[1]), f.data[3]);
      out += text;
    }
  return out;
}

}  // namespace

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
