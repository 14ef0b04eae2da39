// The online executor of manual navigation: scripted input logs flown through it, every planner
// invariant on every step, the drives' limits on every waypoint, and no allocation per period.
#undef NDEBUG
#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "heap_counter.hpp"
#include "planner_checks.hpp"
#include "serpentine/teleop/replay.hpp"

using namespace serpentine;
using namespace serpentine::teleop;

namespace {

const Manipulator arm = Manipulator::prototype();
const DriveLimits limits = drive_limits(arm, 20.0, 100.0, 50.0, 200.0);

/// An input log built phase by phase, one sample per period at t = k * period exactly.
struct Script {
  double period = 0.05;
  std::vector<Command> log;
  Script& hold(double seconds, double yaw, double pitch, double feed, bool enable = true, bool aim = false) {
    const long n = std::lround(seconds / period);
    for (long k = 0; k < n; ++k) {
      Command c;
      c.t = static_cast<double>(log.size()) * period;
      c.yaw = yaw, c.pitch = pitch, c.feed = feed, c.enable = enable, c.aim = aim;
      log.push_back(c);
    }
    return *this;
  }
};

/// What a flight did, period by period.
struct Flight {
  std::vector<PeriodResult> periods;
  std::vector<Counts> waypoints;
  int moved_while_disabled = 0;
  int invariant_checks = 0;
};

/// Flies `log`, checking after every period: the invariants, the targets against the drives'
/// limits, and that nothing moved unless enable was held.
Flight fly(Executor& ex, const std::vector<Command>& log) {
  Flight f;
  Counts last = ex.targets();
  int history = ex.planner().history_size();
  replay(ex, log, [&](const Command& c, const PeriodResult& r) {
    f.periods.push_back(r);
    const bool changed = ex.planner().history_size() != history || ex.targets() != last;
    if (!c.enable && changed) ++f.moved_while_disabled;
    EXPECT_EQ(r.waypoint, changed) << r.time;
    if (changed) {
      test::expect_invariants(ex.planner());
      ++f.invariant_checks;
      for (Eigen::Index a = 0; a < last.size(); ++a) {
        EXPECT_LE(std::abs(ex.targets()[a] - last[a]),
                  static_cast<double>(ex.limits().max_velocity[a]) * ex.rates().period)
            << "axis " << a << " at " << r.time;
        EXPECT_GE(ex.targets()[a], ex.limits().min_position[a]);
        EXPECT_LE(ex.targets()[a], ex.limits().max_position[a]);
      }
      f.waypoints.push_back(ex.targets());
    }
    last = ex.targets();
    history = ex.planner().history_size();
  });
  return f;
}

int count(const Flight& f, Event e) {
  int n = 0;
  for (const PeriodResult& r : f.periods) n += r.event == e;
  return n;
}

}  // namespace

TEST(TeleopExecutor, AdvancesAtTheFeedRate) {
  Executor ex(Planner(arm), limits, Rates{});
  const Flight f = fly(ex, Script{}.hold(2.0, 0, 0, 1.0).hold(1.0, 0, 0, 0.5).log);
  // The last sample acts until it goes stale: two periods after its t.
  ASSERT_EQ(f.periods.size(), 62u);
  EXPECT_EQ(f.waypoints.size(), 62u);
  EXPECT_EQ(ex.planner().history_size(), 63);
  // 40 periods of 1 mm, then 22 of 0.5 mm, straight along +Y.
  EXPECT_NEAR(ex.planner().tip().y(), arm.arm_length() + 51.0, 1e-9);
  EXPECT_NEAR(ex.planner().base(), 51.0, 1e-9);
  for (const PeriodResult& r : f.periods) EXPECT_EQ(r.motion, Motion::advance);
}

TEST(TeleopExecutor, Fig22BendUpThenDownWhileAdvancingThenRetreat) {
  // The paper's Fig. 22: advance, bend up then down while advancing, then retreat to the start.
  Executor ex(Planner(arm), limits, Rates{});
  Script s;
  s.hold(1.0, 0, 0, 1.0).hold(8.0, 0, 1.0, 1.0).hold(16.0, 0, -1.0, 1.0).hold(2.0, 0, 0, 1.0);
  Flight f = fly(ex, s.log);
  double highest = 0, most_up = 0, most_down = 0;
  const Planner& p = ex.planner();
  Points joints(arm.sections() + 1, 3);
  for (int i = 0; i < p.history_size(); ++i) {
    p.history_joints(i, joints);
    const int n = arm.sections();
    highest = std::max(highest, joints(n, 2));
    const double up = (joints(n, 2) - joints(n - 1, 2)) / arm.lengths[n - 1];
    most_up = std::max(most_up, up);
    most_down = std::min(most_down, up);
  }
  EXPECT_GT(highest, 20.0);                // the tip went up ...
  EXPECT_LT(p.tip().z(), highest - 20.0);  // ... and down again
  EXPECT_GT(most_up, 0.2);                 // the distal section pointed up, then down
  EXPECT_LT(most_down, -0.2);
  EXPECT_EQ(f.moved_while_disabled, 0);
  const int steps = p.history_size() - 1;
  EXPECT_EQ(steps, static_cast<int>(s.log.size()) + 2 - count(f, Event::refused));
  // Retreat at full rate: every step is taken back, then the start refuses further retreat.
  Script back;
  back.log.push_back(s.log.back());
  back.hold(30.0, 0, 0, -1.0);
  for (std::size_t k = 0; k < back.log.size(); ++k)
    back.log[k].t = s.log.back().t + 0.05 * static_cast<double>(k);
  back.log.front().feed = -1.0;
  f = fly(ex, back.log);
  EXPECT_EQ(p.history_size(), 1);
  Planner fresh(arm);
  EXPECT_LT((p.joints() - fresh.joints()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(p.base(), 0.0);
  EXPECT_GT(count(f, Event::refused), 0);
  EXPECT_EQ(f.periods.back().step.status, Status::history);
}

TEST(TeleopExecutor, IntoAJointLimitAndOutAgain) {
  Rates sharp;
  sharp.turn_rate = pi / 18.0;  // 10 deg/s: an arc of 115 mm, far tighter than the joints allow
  Executor ex(Planner(arm), limits, sharp);
  Script s;
  s.hold(1.0, 0, 0, 1.0).hold(30.0, 1.0, 0, 1.0);  // full left turn for long enough to hit the limit
  const Flight into = fly(ex, s.log);
  int first = -1;
  for (std::size_t k = 0; k < into.periods.size(); ++k)
    if (into.periods[k].event == Event::refused && first < 0) first = static_cast<int>(k);
  ASSERT_GE(first, 0) << "never reached a limit";
  const PeriodResult& refused = into.periods[static_cast<std::size_t>(first)];
  EXPECT_EQ(refused.why, Refusal::planner);
  EXPECT_EQ(refused.step.status, Status::angle_limit);
  EXPECT_FALSE(refused.waypoint);
  EXPECT_NE(describe(refused).find("beyond its limit"), std::string::npos) << describe(refused);
  // Held: a refused period leaves the planner exactly as it was.
  const test::Snapshot held(ex.planner());
  Script more;
  more.log.push_back(s.log.back());
  more.log.front().t = 100.0;
  const PeriodResult again = ex.period(more.log.front(), 100.0);
  EXPECT_EQ(again.event, Event::refused);
  held.expect_same(ex.planner());
  // Out: turning the other way moves again.
  Command out = more.log.front();
  out.yaw = -1.0;
  int moved = 0;
  for (int k = 1; k <= 40; ++k) {
    out.t = 100.0 + 0.05 * k;
    const PeriodResult r = ex.period(out, out.t);
    moved += r.waypoint;
    if (r.waypoint) test::expect_invariants(ex.planner());
  }
  EXPECT_GT(moved, 10);
}

TEST(TeleopExecutor, DeadManReleaseMidMoveHaltsAndNothingMoves) {
  Executor ex(Planner(arm), limits, Rates{});
  Script s;
  s.hold(1.0, 0.3, 0.2, 1.0)
      .hold(1.0, 0.3, 0.2, 1.0, false)
      .hold(0.5, 0, 0, -1.0, false)
      .hold(0.5, 0, 0, 1.0);
  const Flight f = fly(ex, s.log);
  EXPECT_EQ(f.moved_while_disabled, 0);
  const PeriodResult& release = f.periods[20];
  EXPECT_EQ(release.event, Event::released);
  EXPECT_TRUE(release.halt);
  EXPECT_FALSE(release.waypoint);
  EXPECT_EQ(count(f, Event::released), 1);  // told once, not every period
  for (std::size_t k = 21; k < 50; ++k) EXPECT_EQ(f.periods[k].motion, Motion::none);
  EXPECT_TRUE(f.periods[50].waypoint);  // enable again: it moves on
  EXPECT_EQ(f.waypoints.size(), 32u);
}

TEST(TeleopExecutor, NeverMovesWhileEnableIsFalse) {
  Executor ex(Planner(arm), limits, Rates{});
  fly(ex, Script{}.hold(1.0, 0, 0, 1.0).log);
  const test::Snapshot before(ex.planner());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 500; ++k) {
    Command c;
    c.t = 10.0 + 0.05 * k;
    c.yaw = u(rng), c.pitch = u(rng), c.feed = k % 3 == 0 ? 0.0 : u(rng), c.aim = k % 2 == 0;
    const PeriodResult r = ex.period(c, c.t);
    EXPECT_FALSE(r.waypoint);
    EXPECT_EQ(r.motion, Motion::none);
  }
  before.expect_same(ex.planner());
}

TEST(TeleopExecutor, StaleInputHaltsUntilFreshInput) {
  Executor ex(Planner(arm), limits, Rates{});
  Script s;
  s.hold(0.5, 0, 0, 1.0);
  const double gap_start = s.log.back().t;
  Command late = s.log.back();
  late.t = gap_start + 0.3;  // 6 periods without a sample
  s.log.push_back(late);
  const Flight f = fly(ex, s.log);
  // Periods at gap_start + 0.05 and + 0.1 still use the last sample (not yet 2 periods old).
  ASSERT_EQ(f.periods.size(), 18u);
  EXPECT_TRUE(f.periods[10].waypoint);  // 0.05 s old
  EXPECT_TRUE(f.periods[11].waypoint);  // 0.1 s: two periods, not more
  EXPECT_EQ(f.periods[12].event, Event::stale);
  EXPECT_TRUE(f.periods[12].halt);
  for (std::size_t k = 12; k < 15; ++k) EXPECT_FALSE(f.periods[k].waypoint) << k;
  EXPECT_EQ(count(f, Event::stale), 1);
  EXPECT_TRUE(f.periods[15].waypoint);  // fresh again
  EXPECT_TRUE(f.periods[17].waypoint);  // and fresh until two periods after it
}

TEST(TeleopExecutor, ClosedInputEndsTheSession) {
  Executor ex(Planner(arm), limits, Rates{});
  fly(ex, Script{}.hold(0.5, 0, 0, 1.0).log);
  const PeriodResult gone = ex.lost(0.5);
  EXPECT_EQ(gone.event, Event::input_lost);
  EXPECT_TRUE(gone.halt);
  EXPECT_TRUE(ex.ended());
  const test::Snapshot after(ex.planner());
  Command c;
  c.t = 0.55, c.feed = 1.0, c.enable = true;
  const PeriodResult r = ex.period(c, 0.55);
  EXPECT_FALSE(r.waypoint);
  EXPECT_TRUE(r.halt);
  after.expect_same(ex.planner());
}

TEST(TeleopExecutor, QuickStopLatches) {
  Executor ex(Planner(arm), limits, Rates{});
  Script s;
  s.hold(0.5, 0, 0, 1.0).hold(0.05, 0, 0, 1.0).hold(0.5, 0, 0, 1.0);
  s.log[10].quick_stop = true;
  const Flight f = fly(ex, s.log);
  EXPECT_EQ(f.periods[10].event, Event::quick_stop);
  EXPECT_EQ(f.waypoints.size(), 10u);
  EXPECT_TRUE(ex.ended());
}

TEST(TeleopExecutor, AimTurnsOnlyTheDistalJoint) {
  Executor ex(Planner(arm), limits, Rates{});
  fly(ex, Script{}.hold(1.0, 0, 0, 1.0).log);
  const Angles before = ex.planner().angles();
  Script s;
  s.hold(1.0, 0, 1.0, 0, true, true);
  for (Command& c : s.log) c.t += 1.0;
  const Flight f = fly(ex, s.log);
  EXPECT_EQ(f.waypoints.size(), 22u);
  const Angles after = ex.planner().angles();
  EXPECT_EQ(after.topRows(arm.sections() - 1), before.topRows(arm.sections() - 1));
  EXPECT_NEAR(after(arm.sections() - 1, 1), 1.1 * pi / 18.0, 1e-9);  // 10 deg/s for 22 periods
  // Aiming on into the limit: refused at 30 deg, held.
  Script more;
  more.hold(4.0, 0, 1.0, 0, true, true);
  for (Command& c : more.log) c.t += 2.0;
  const Flight g = fly(ex, more.log);
  EXPECT_GT(count(g, Event::refused), 0);
  EXPECT_LE(ex.planner().angles()(arm.sections() - 1, 1), pi / 6.0 + 1e-12);
  // Feed 0 without the aim button: nothing.
  const test::Snapshot held(ex.planner());
  Command c;
  c.t = 10, c.pitch = -1, c.enable = true;
  EXPECT_FALSE(ex.period(c, 10).waypoint);
  held.expect_same(ex.planner());
}

TEST(TeleopExecutor, SlowCableDrivesSlowTheStepDown) {
  // Cable drives of 0.3 mm/s cannot follow a bend at 20 mm/s: the step is cut to what they allow.
  const DriveLimits slow = drive_limits(arm, 0.3, 100.0, 50.0, 200.0);
  Executor ex(Planner(arm), slow, Rates{});
  const Flight f = fly(ex, Script{}.hold(1.0, 0, 0, 1.0).hold(4.0, 1.0, 0, 1.0).log);
  EXPECT_GT(f.waypoints.size(), 60u);  // the fly() check: no axis beyond its velocity
  double shortest = 1e9;
  for (int i = 21; i < ex.planner().history_size(); ++i) shortest = std::min(shortest, ex.travel(i));
  EXPECT_LT(shortest, 0.999);  // some steps were cut
}

TEST(TeleopExecutor, RefusesRatesBeyondTheDrives) {
  Rates r;
  r.tip_speed = 60.0;  // the feed drive moves at most 50 mm/s
  EXPECT_THROW(Executor(Planner(arm), limits, r), std::invalid_argument);
  try {
    Executor(Planner(arm), limits, r);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tip_speed = 60 mm/s: expected > 0 and at most the feed drive's 50"),
              std::string::npos)
        << e.what();
  }
  Rates p;
  p.period = 0.0;
  EXPECT_THROW(Executor(Planner(arm), limits, p), std::invalid_argument);
  Rates t;
  t.turn_rate = -1;
  EXPECT_THROW(Executor(Planner(arm), limits, t), std::invalid_argument);
}

TEST(TeleopExecutor, InvalidCommandHalts) {
  Executor ex(Planner(arm), limits, Rates{});
  Command c;
  c.feed = 2.0, c.enable = true;
  const PeriodResult r = ex.period(c, 0.0);
  EXPECT_EQ(r.event, Event::invalid_command);
  EXPECT_FALSE(r.waypoint);
}

TEST(TeleopExecutor, ReplayIsDeterministic) {
  Script s;
  s.hold(1.0, 0, 0, 1.0).hold(2.0, 0.5, -0.7, 0.8).hold(1.0, 0, 0, -0.6).hold(1, 0.2, 0.2, 0, true, true);
  Executor a(Planner(arm), limits, Rates{}), b(Planner(arm), limits, Rates{});
  const Flight fa = fly(a, s.log), fb = fly(b, s.log);
  ASSERT_EQ(fa.waypoints.size(), fb.waypoints.size());
  for (std::size_t k = 0; k < fa.waypoints.size(); ++k) EXPECT_EQ(fa.waypoints[k], fb.waypoints[k]);
  EXPECT_EQ(a.planner().joints(), b.planner().joints());
}

TEST(TeleopExecutor, PeriodsRunWithoutTheHeap) {
  Rates sharp;
  sharp.turn_rate = pi / 18.0;
  Executor ex(Planner(arm), limits, sharp, 4096);
  Command c;
  c.enable = true;
  int waypoints = 0, refused = 0;
  const auto run = [&](double seconds, double yaw, double pitch, double feed, bool aim) {
    for (int k = 0; k < static_cast<int>(seconds / 0.05); ++k) {
      c.t += 0.05;
      c.yaw = yaw, c.pitch = pitch, c.feed = feed, c.aim = aim;
      const PeriodResult r = ex.period(c, c.t);
      waypoints += r.waypoint;
      refused += r.event == Event::refused;
    }
  };
  const std::uint64_t before = test::heap_allocations.load();
  Eigen::internal::set_is_malloc_allowed(false);
  run(2, 0, 0, 1, false);
  run(20, 1, 0.3, 1, false);  // into a limit: refusals
  run(2, -1, 0, 1, false);
  run(2, 0, 1, 0, true);    // aim
  run(3, 0, 0, -1, false);  // retract
  c.enable = false;
  run(1, 0, 0, 1, false);  // released
  c.enable = true;
  c.t += 1;
  run(0.1, 0, 0, 1, false);  // stale, then fresh
  ex.lost(c.t + 1);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(test::heap_allocations.load() - before, 0u);
  EXPECT_GT(waypoints, 100);
  EXPECT_GT(refused, 0);
}

#include "serpentine/teleop/stream.hpp"

namespace {

/// Flies `log` into a set-point stream of `sync` s per set-point (period / sync set-points per
/// executor period): the feed axis' velocity at every set-point, and whether it ended at rest on
/// the last waypoint.
struct Streamed {
  std::vector<double> feed_velocity;
  double rest_after_release = -1.0;  // s from the release to rest
  bool at_last_waypoint = false;
};

Streamed stream_flight(Executor& ex, const std::vector<Command>& log, double sync) {
  const int per_period = static_cast<int>(std::lround(ex.rates().period / sync));
  StreamOptions options;
  options.period = sync;
  SetpointStream stream(ex.limits().max_velocity, ex.limits().max_acceleration, ex.targets().cast<double>(),
                        options);
  const int axes = static_cast<int>(ex.targets().size()), feed = axes - 1;
  Eigen::VectorXd scratch(axes), position(axes), velocity(axes);
  Streamed out;
  double released = -1.0, t = 0.0;
  const auto run = [&] {
    for (int k = 0; k < per_period; ++k) {
      stream.next(position, velocity);
      t += sync;
      out.feed_velocity.push_back(velocity[feed]);
      if (released >= 0 && out.rest_after_release < 0 && !stream.moving())
        out.rest_after_release = t - released;
      for (int a = 0; a < axes; ++a) {
        EXPECT_LE(std::abs(velocity[a]), static_cast<double>(ex.limits().max_velocity[a]) * (1 + 1e-9));
      }
    }
  };
  replay(ex, log, [&](const Command&, const PeriodResult& r) {
    if (r.event == Event::released) released = t;
    EXPECT_EQ(to_stream(r, ex, stream, scratch), StreamStatus::ok);
    run();
  });
  for (int k = 0; k < 40; ++k) run();
  out.at_last_waypoint = (position - ex.targets().cast<double>()).cwiseAbs().maxCoeff() < 1e-6;
  return out;
}

}  // namespace

TEST(TeleopStream, AxisVelocityDoesNotDropBetweenPeriodsAtConstantInput) {
  Executor ex(Planner(arm), limits, Rates{});
  Script s;
  s.hold(3.0, 0.3, -0.2, 1.0).hold(0.5, 0, 0, 1.0, false);
  const Streamed f = stream_flight(ex, s.log, 0.01);
  // After the start-up (0.5 s), every set-point of the constant input moves the feed at about
  // 20 mm/s (20000 counts/s; measured 17500 .. 21400: the base's share of each steered step
  // varies, and the stream follows it): no stop and restart between the executor's periods.
  double slowest = 1e300, fastest = 0;
  for (std::size_t k = 50; k < 300; ++k) {
    slowest = std::min(slowest, f.feed_velocity[k]);
    fastest = std::max(fastest, f.feed_velocity[k]);
  }
  EXPECT_GT(slowest, 0.8 * 20000.0);
  EXPECT_LT(fastest, 1.2 * 20000.0);
  // Released: at rest on the last committed arrangement, within 0.25 s.
  EXPECT_TRUE(f.at_last_waypoint);
  EXPECT_GE(f.rest_after_release, 0.0);
  EXPECT_LE(f.rest_after_release, 0.25);
  RecordProperty("rest_after_release_s", std::to_string(f.rest_after_release));
  std::printf(
      "teleop stream: feed velocity %.0f .. %.0f counts/s at constant input; at rest %.3f s after "
      "the release\n",
      slowest, fastest, f.rest_after_release);
}

TEST(TeleopStream, ARefusalHoldsTheArmOnTheLastCommittedArrangement) {
  Rates sharp;
  sharp.turn_rate = pi / 18.0;
  Executor ex(Planner(arm), limits, sharp);
  Script s;
  s.hold(1.0, 0, 0, 1.0).hold(15.0, 1.0, 0, 1.0);  // into the limit: refused from some period on
  const Streamed f = stream_flight(ex, s.log, 0.01);
  EXPECT_TRUE(f.at_last_waypoint);
  EXPECT_EQ(f.feed_velocity.back(), 0.0);
}
