// The continuous mode's faults (controller_stream.hpp, docs/design.md §9.5, §15) against simulated
// CSP drives: a fault quick-stops every axis and no set-point follows it; an operator stop or a
// history failure brakes along the path through the stream within the limits, then standstill;
// the following error by the drive (bit 13, EMCY 0x8611) and by the controller's own check; the
// last step's deadline; determinism and a loop that allocates nothing.

#include "controller_bench.hpp"
#include "heap_counter.hpp"

using serpentine::test::heap_allocations;
using namespace controller_test;

namespace {

// Runs to mid-path (step 10 completed), then `inject`, then to the end of the run; `mark` is
// where the frames sent after the injection begin.
struct MidPath {
  explicit MidPath(std::vector<DriveConfig> drives = csp_drives(plan30()),
                   ControllerConfig c = continuous_config())
      : bench(plan30(), c, std::move(drives)) {}
  void run(const std::function<void()>& inject) {
    ASSERT_TRUE(bench.run_until([&] { return bench.controller.completed_step() >= 10; }))
        << bench.fault_text();
    ASSERT_EQ(bench.controller.phase(), ControllerPhase::streaming);
    mark = bench.sent.size();
    inject();
    while (!bench.controller.fault() && bench.status == ControllerStatus::running) {
      mark = bench.sent.size();  // what the cycle that detects the fault sends comes after it
      bench.cycle();
    }
    bench.run(10'000);
    bench.idle_drives(10);
  }
  // The controlwords and targets sent to every axis by RPDO1 after the mark.
  std::vector<std::vector<std::pair<std::uint16_t, std::int32_t>>> rpdos_after() const {
    std::vector<std::vector<std::pair<std::uint16_t, std::int32_t>>> out(bench.net.size());
    for (std::size_t i = mark; i < bench.sent.size(); ++i)
      for (std::size_t a = 0; a < bench.net.size(); ++a)
        if (bench.sent[i].id == cob::rpdo(1, bench.controller.node(static_cast<int>(a))))
          out[a].emplace_back(get_u16(&bench.sent[i].data[0]),
                              static_cast<std::int32_t>(get_u32(&bench.sent[i].data[2])));
    return out;
  }
  Bench bench;
  std::size_t mark = 0;
};

// After a fault: every axis got exactly the quick stop and not one set-point more.
void expect_quick_stop_only(const MidPath& run) {
  const auto rpdos = run.rpdos_after();
  for (std::size_t a = 0; a < rpdos.size(); ++a) {
    ASSERT_FALSE(rpdos[a].empty()) << "axis " << a << " got no reaction";
    for (const auto& [word, target] : rpdos[a]) EXPECT_EQ(word, controlword::quick_stop) << "axis " << a;
  }
}

}  // namespace

TEST(ControllerCspFaults, AFollowingErrorOfTheDriveQuickStopsAndNoSetPointFollows) {
  MidPath run;
  run.run([&] { run.bench.net[4].raise_following_error(20'000); });
  EXPECT_EQ(run.bench.status, ControllerStatus::stopped);
  EXPECT_EQ(run.bench.controller.fault().kind, FaultClass::following_error) << run.bench.fault_text();
  EXPECT_EQ(run.bench.controller.fault().axis, 4);
  EXPECT_EQ(run.bench.controller.fault().reaction, Reaction::quick_stop);
  expect_quick_stop_only(run);
}

TEST(ControllerCspFaults, TheControllersOwnCheckCatchesALagTheDriveDoesNotReport) {
  std::vector<DriveConfig> drives = csp_drives(plan30());
  drives[2].absent_objects[0] = 0x6065;  // keeps its own window (10000): it would not tell
  MidPath run(drives);
  run.run([&] { run.bench.net[2].raise_following_error(7'000); });
  EXPECT_EQ(run.bench.controller.fault().kind, FaultClass::following_error) << run.bench.fault_text();
  EXPECT_EQ(run.bench.controller.fault().axis, 2);
  EXPECT_NE(run.bench.fault_text().find("from the set-point"), std::string::npos) << run.bench.fault_text();
  EXPECT_NE(run.bench.fault_text().find("(following_error_window 5000 counts; the controller's own check)"),
            std::string::npos)
      << run.bench.fault_text();
  EXPECT_FALSE(run.bench.net[2].statusword() & statusword::following_error);
  expect_quick_stop_only(run);
}

TEST(ControllerCspFaults, ADriveFaultAndALostHeartbeatQuickStop) {
  {
    MidPath run;
    run.run([&] { run.bench.net[7].raise_fault(run.bench.now); });
    EXPECT_TRUE(run.bench.controller.fault().kind == FaultClass::emcy ||
                run.bench.controller.fault().kind == FaultClass::drive_fault)
        << run.bench.fault_text();
    EXPECT_EQ(run.bench.controller.fault().axis, 7);
    expect_quick_stop_only(run);
  }
  {
    MidPath run;
    run.run([&] { run.bench.net[0].stop_heartbeat(); });
    EXPECT_EQ(run.bench.controller.fault().kind, FaultClass::heartbeat_missing) << run.bench.fault_text();
    expect_quick_stop_only(run);
  }
  {
    MidPath run;
    run.run([&] { run.bench.controller.request_quick_stop(run.bench.now, "quick stop button"); });
    EXPECT_EQ(run.bench.controller.fault().kind, FaultClass::operator_stop);
    EXPECT_EQ(run.bench.controller.fault().reaction, Reaction::quick_stop);
    expect_quick_stop_only(run);
  }
}

// An operator stop (and a history failure) brakes along the path: the set-points go on, slowing
// within every axis' velocity and acceleration limits, to rest; then standstill is confirmed and
// the drives are disarmed. No quick stop.
TEST(ControllerCspFaults, AHaltBrakesAlongThePathWithinTheLimits) {
  for (const bool operator_stop : {true, false}) {
    MidPath run;
    run.run([&] {
      if (operator_stop)
        run.bench.controller.request_stop(run.bench.now, "SIGINT");
      else
        run.bench.controller.history_failed(run.bench.now, "disk full");
    });
    const Controller& ctl = run.bench.controller;
    EXPECT_EQ(ctl.fault().kind, operator_stop ? FaultClass::operator_stop : FaultClass::history);
    EXPECT_EQ(ctl.fault().reaction, Reaction::halt);
    EXPECT_TRUE(ctl.standstill_confirmed());
    EXPECT_EQ(run.bench.status, ControllerStatus::stopped);
    const SetPointTable& table = ctl.set_points();
    const double period = ctl.config().sync_period_ns * 1e-9;
    const auto rpdos = run.rpdos_after();
    bool moved = false;
    for (std::size_t a = 0; a < rpdos.size(); ++a) {
      const double v_max = static_cast<double>(table.limits.max_velocity[a]);
      const double a_max = static_cast<double>(table.limits.max_acceleration[a]);
      ASSERT_GT(rpdos[a].size(), 3u) << "axis " << a;
      double v_before = 0.0;
      for (std::size_t i = 1; i < rpdos[a].size(); ++i) {
        EXPECT_EQ(rpdos[a][i].first, controlword::enable_operation) << "axis " << a << ": no quick stop";
        const double v = (rpdos[a][i].second - rpdos[a][i - 1].second) / period;
        EXPECT_LE(std::abs(v), v_max + 1.0 / period) << "axis " << a << " period " << i;
        if (i >= 2) {
          EXPECT_LE(std::abs(v - v_before), a_max * period + 2.0 / period) << "axis " << a << " period " << i;
        }
        moved = moved || v != 0.0;
        v_before = v;
      }
      EXPECT_EQ(rpdos[a].back().second, rpdos[a][rpdos[a].size() - 2].second) << "axis " << a << " at rest";
      EXPECT_EQ(run.bench.net[a].position_actual(), rpdos[a].back().second) << "axis " << a;
    }
    EXPECT_TRUE(moved) << "the halt came mid-path: the axes were moving";
    EXPECT_LT(ctl.completed_step(), 29);
  }
}

TEST(ControllerCspFaults, AFaultWhileAHaltBrakesBecomesAQuickStop) {
  MidPath run;
  run.run([&] {
    run.bench.controller.request_stop(run.bench.now, "SIGINT");
    run.bench.cycle();
    run.bench.cycle();
    ASSERT_TRUE(run.bench.controller.braking());
    run.bench.net[5].raise_fault(run.bench.now);
  });
  EXPECT_EQ(run.bench.controller.fault().kind, FaultClass::operator_stop);  // the first fault wins
  EXPECT_EQ(run.bench.controller.fault().reaction, Reaction::quick_stop);   // ... the reaction escalates
  const auto rpdos = run.rpdos_after();
  for (std::size_t a = 0; a < rpdos.size(); ++a) {
    ASSERT_FALSE(rpdos[a].empty());
    EXPECT_EQ(rpdos[a].back().first, controlword::quick_stop) << "axis " << a;
  }
}

TEST(ControllerCspFaults, AQuickStopRequestedWhileAHaltBrakesIsTaken) {
  MidPath run;
  run.run([&] {
    run.bench.controller.request_stop(run.bench.now, "SIGINT");
    run.bench.cycle();
    ASSERT_TRUE(run.bench.controller.braking());
    run.bench.controller.request_quick_stop(run.bench.now, "quick stop button");
  });
  EXPECT_EQ(run.bench.controller.fault().reaction, Reaction::quick_stop);
  const auto rpdos = run.rpdos_after();
  for (std::size_t a = 0; a < rpdos.size(); ++a) {
    ASSERT_FALSE(rpdos[a].empty());
    EXPECT_EQ(rpdos[a].back().first, controlword::quick_stop) << "axis " << a;
  }
}

// The last step must be within target_window by the stream's rest time + end tolerance + margin.
TEST(ControllerCspFaults, TheLastStepOverrunsWhenAnAxisDoesNotArrive) {
  Bench bench(plan30(), continuous_config(), csp_drives(plan30()));
  ASSERT_TRUE(bench.run_until([&] { return bench.controller.completed_step() >= 28; })) << bench.fault_text();
  bench.net[3].raise_following_error(50);  // beyond target_window (10), within the windows
  EXPECT_EQ(bench.run(), ControllerStatus::stopped);
  EXPECT_EQ(bench.controller.fault().kind, FaultClass::step_overrun) << bench.fault_text();
  EXPECT_EQ(bench.controller.fault().axis, 3);
  EXPECT_EQ(bench.controller.fault().step, 29);
  EXPECT_LE(bench.controller.fault().elapsed_ns,
            static_cast<std::int64_t>(plan30().limits.end_tolerance * 1e9) +
                bench.controller.config().step_margin_ns + 3 * bench.controller.config().sync_period_ns);
}

TEST(ControllerCspFaults, TheSameRunSendsTheSameFrames) {
  std::vector<std::vector<CanFrame>> runs;
  for (int k = 0; k < 2; ++k) {
    Bench bench(plan30(), continuous_config(), csp_drives(plan30()));
    ASSERT_EQ(bench.run(), ControllerStatus::completed) << bench.fault_text();
    runs.push_back(bench.sent);
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  for (std::size_t i = 0; i < runs[0].size(); ++i) {
    ASSERT_EQ(runs[0][i].id, runs[1][i].id) << "frame " << i;
    ASSERT_EQ(runs[0][i].data, runs[1][i].data) << "frame " << i;
  }
}

TEST(ControllerCspFaults, TheStreamingLoopAllocatesNothing) {
  for (const bool with_halt : {false, true}) {
    Bench bench(plan30(), continuous_config(), csp_drives(plan30()));
    bench.log = false;
    const std::uint64_t before = heap_allocations.load();
    bench.start();
    bool halted = false;
    for (int i = 0; i < 60'000 && bench.status == ControllerStatus::running; ++i) {
      bench.cycle();
      if (with_halt && !halted && bench.controller.completed_step() == 10) {
        bench.controller.request_stop(bench.now, "SIGINT");  // brakes through the stream
        halted = true;
      }
    }
    const std::uint64_t during = heap_allocations.load() - before;
    EXPECT_EQ(bench.status, with_halt ? ControllerStatus::stopped : ControllerStatus::completed)
        << bench.fault_text();
    EXPECT_EQ(during, 0u) << (with_halt ? "with a halt" : "a whole plan");
  }
}
