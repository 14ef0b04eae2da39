// The plan file's motion (format version 2): how the arm moves through the steps, and when it
// passes each. Version 1 files still read (as stop and go) and write back unchanged; version 2
// files carry the continuous motion's parameters and times, which the reader computes again
// and refuses when they disagree by more than a period, naming the line and column.

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "plan_file_fixture.hpp"
#include "serpentine/canopen/plan_set_points.hpp"
#include "serpentine/plan_file.hpp"
#include "serpentine/trajectory.hpp"

using namespace serpentine;

namespace {

PlanError read(const std::string& text, Plan& plan) {
  std::istringstream in(text);
  return read_plan(in, plan);
}

PlanError read(const std::string& text) {
  Plan plan;
  return read(text, plan);
}

std::string written(const Plan& plan) {
  std::ostringstream out;
  write_plan(out, plan);
  return out.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

int line_of(const std::string& text, const std::string& prefix) {
  const std::vector<std::string> lines = lines_of(text);
  for (size_t i = 0; i < lines.size(); ++i)
    if (lines[i].rfind(prefix, 0) == 0) return static_cast<int>(i + 1);
  ADD_FAILURE() << "no line starts with " << prefix;
  return 0;
}

std::string replace_line(const std::string& text, int number, const std::string& line) {
  std::vector<std::string> lines = lines_of(text);
  lines[static_cast<std::size_t>(number - 1)] = line;
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

// Step line `step` with its time_s (the third word) replaced.
std::string with_time(const std::string& text, int step, const std::string& time) {
  const int number = line_of(text, "columns = ") + 1 + step;
  std::vector<std::string> words =
      detail::plan_text::split(lines_of(text)[static_cast<std::size_t>(number - 1)]);
  words[2] = time;
  std::string line;
  for (const std::string& w : words) line += (line.empty() ? "" : " ") + w;
  return replace_line(text, number, line);
}

StreamOptions options(double period = 0.01, int capacity = 64) {
  StreamOptions o;
  o.period = period, o.capacity = capacity;
  return o;
}

// The v1 fixture's plan, moving continuously.
Plan continuous_plan(const StreamOptions& stream = options()) {
  Plan plan;
  EXPECT_TRUE(read(test::plan_v1_text(), plan).ok());
  plan.version = plan_format_version;
  const PlanError e = set_plan_motion(plan, PlanMotion::continuous, stream);
  EXPECT_TRUE(e.ok()) << e.what();
  return plan;
}

}  // namespace

TEST(PlanMotion, AVersion1FileReadsAsStopAndGoAndWritesBackUnchanged) {
  const std::string text = test::plan_v1_text();
  Plan plan;
  ASSERT_TRUE(read(text, plan).ok()) << read(text).what();
  EXPECT_EQ(plan.version, 1);
  EXPECT_EQ(plan.motion, PlanMotion::stop_and_go);
  double t = 0;
  for (int s = 0; s < plan.steps(); ++s) EXPECT_DOUBLE_EQ(plan.time[s], t += plan.duration[s]) << s;
  EXPECT_DOUBLE_EQ(plan.motion_duration, plan.duration.sum());
  EXPECT_EQ(written(plan), text);
}

TEST(PlanMotion, AVersion1PlanWrittenAsVersion2ReadsBackTheSame) {
  Plan plan;
  ASSERT_TRUE(read(test::plan_v1_text(), plan).ok());
  plan.version = 2;
  const std::string text = written(plan);
  EXPECT_EQ(lines_of(text)[0], "serpentine-plan 2");
  EXPECT_NE(text.find("\nmotion = stop_and_go\n"), std::string::npos);
  EXPECT_EQ(text.find("\nsync_period_s"), std::string::npos);  // stop and go has no stream
  Plan back;
  ASSERT_TRUE(read(text, back).ok()) << read(text).what();
  EXPECT_EQ(back.target, plan.target);
  EXPECT_EQ(back.time, plan.time);
  EXPECT_EQ(written(back), text);
}

TEST(PlanMotion, TheCommittedVersion2FixtureReadsAndWritesBackUnchanged) {
  const std::string text = test::plan_v2_text();
  Plan plan, v1;
  ASSERT_TRUE(read(text, plan).ok()) << read(text).what();
  ASSERT_TRUE(read(test::plan_v1_text(), v1).ok());
  EXPECT_EQ(plan.version, 2);
  EXPECT_EQ(plan.motion, PlanMotion::continuous);
  EXPECT_EQ(plan.stream.period, 0.01);
  EXPECT_EQ(plan.stream.margin, 0.97);
  EXPECT_EQ(plan.target, v1.target);  // the same arm and arrangements as the v1 fixture
  EXPECT_EQ(plan.duration, v1.duration);
  EXPECT_EQ(written(plan), text);
}

TEST(PlanMotion, ContinuousTimesAreTheWholePlanTrajectoryWhenTheWindowHoldsIt) {
  const Plan plan = continuous_plan(options(0.001, 64));
  Eigen::MatrixXd setpoints = plan.target.transpose().cast<double>();
  const Trajectory whole =
      time_parametrise(plan.limits.max_velocity, plan.limits.max_acceleration, setpoints, options(0.001));
  EXPECT_NEAR(plan.motion_duration, whole.duration, 1e-9);
  EXPECT_EQ(plan.time[0], 0.0);
  for (int s = 1; s < plan.steps(); ++s) {
    EXPECT_GE(plan.time[s], plan.time[s - 1]) << s;
    if (plan.target.row(s) == plan.target.row(s - 1)) {
      EXPECT_EQ(plan.time[s], plan.time[s - 1]) << "a repeated step is passed with the one it repeats";
    }
  }
  EXPECT_LE(plan.time[plan.steps() - 1], plan.motion_duration + 0.001);
}

TEST(PlanMotion, TheTimeOfEveryStepIsWhereTheStreamPassesItsTargets) {
  // Sampled every period, the set-points are between step k's targets and the next different
  // ones at step k's time (every axis moves monotonically between two set-points).
  const Plan plan = continuous_plan(options(0.001));
  const Eigen::MatrixXd setpoints = plan.target.transpose().cast<double>();
  const Trajectory t =
      time_parametrise(plan.limits.max_velocity, plan.limits.max_acceleration, setpoints, options(0.001));
  int checked = 0;
  for (int s = 1; s + 1 < plan.steps(); ++s) {
    int next = s + 1, previous = s - 1;
    while (next + 1 < plan.steps() && plan.target.row(next) == plan.target.row(s)) ++next;
    while (previous > 0 && plan.target.row(previous) == plan.target.row(s)) --previous;
    const auto n = static_cast<Eigen::Index>(std::llround(plan.time[s] / 0.001));
    ASSERT_LT(n, t.positions.cols());
    for (int a = 0; a < plan.manipulator.axes(); ++a) {
      const double lo = std::min(plan.target(s, a), plan.target(next, a)) - 1e-6;
      const double hi = std::max(plan.target(s, a), plan.target(next, a)) + 1e-6;
      EXPECT_GE(t.positions(a, n), lo) << "step " << s << " axis " << a;
      EXPECT_LE(t.positions(a, n), hi) << "step " << s << " axis " << a;
      // ... and a period before, not yet past step s: between step s-1's targets and step s's.
      const double before = t.positions(a, n - 1);
      EXPECT_GE(before, std::min(plan.target(previous, a), plan.target(s, a)) - 1e-6) << s << " " << a;
      EXPECT_LE(before, std::max(plan.target(previous, a), plan.target(s, a)) + 1e-6) << s << " " << a;
    }
    ++checked;
  }
  EXPECT_EQ(checked, plan.steps() - 2);
}

TEST(PlanMotion, AWindowOfThreeWaypointsIsTheLeastThatMoves) {
  // The path to a waypoint is final once the one after it is held: a window of 2 would hold one
  // waypoint ahead and never move. The writer and the reader refuse it.
  Plan plan;
  ASSERT_TRUE(read(test::plan_v1_text(), plan).ok());
  PlanError e = set_plan_motion(plan, PlanMotion::continuous, options(0.01, 2));
  EXPECT_EQ(e.field, "stream_capacity") << e.what();
  e = set_plan_motion(plan, PlanMotion::continuous, options(0.01, 3));
  EXPECT_TRUE(e.ok()) << e.what();
  // Braking for the end of a short window (three waypoints: at most two steps ahead) is never
  // faster than seeing the whole plan.
  const double narrow = plan.motion_duration;
  EXPECT_GE(narrow, continuous_plan(options(0.01, 64)).motion_duration - 0.01);
}

TEST(PlanMotion, AContinuousPlanRoundTripsThroughTheFile) {
  const Plan plan = continuous_plan();
  const std::string text = written(plan);
  EXPECT_NE(text.find("\nmotion = continuous\nsync_period_s = 0.010000\nstream_grid = 16\n"
                      "stream_margin = 0.97\nstream_capacity = 64\nmotion_duration_s = "),
            std::string::npos)
      << text;
  Plan back;
  ASSERT_TRUE(read(text, back).ok()) << read(text).what();
  EXPECT_EQ(back.motion, PlanMotion::continuous);
  EXPECT_EQ(back.stream.capacity, 64);
  for (int s = 0; s < plan.steps(); ++s) EXPECT_NEAR(back.time[s], plan.time[s], 1e-6);
  EXPECT_EQ(written(back), text);
}

TEST(PlanMotion, TimesOffByMoreThanAPeriodAreRefusedNamingLineAndColumn) {
  const Plan plan = continuous_plan();
  const std::string text = written(plan);
  const int step3 = line_of(text, "columns = ") + 4;
  const std::string late = detail::plan_text::format_fixed6(plan.time[3] + 0.0101);
  PlanError e = read(with_time(text, 3, late));
  EXPECT_EQ(e.line, step3) << e.what();
  EXPECT_EQ(e.field, "time_s");
  EXPECT_NE(e.message.find("passes step 3 at"), std::string::npos) << e.message;
  // Within a period is the same motion.
  EXPECT_TRUE(read(with_time(text, 3, detail::plan_text::format_fixed6(plan.time[3] + 0.009))).ok());
  const int d = line_of(text, "motion_duration_s");
  e = read(replace_line(
      text, d, "motion_duration_s = " + detail::plan_text::format_fixed6(plan.motion_duration - 0.02)));
  EXPECT_EQ(e.line, d) << e.what();
  EXPECT_EQ(e.field, "motion_duration_s");
  // A changed parameter changes the motion: the times no longer agree.
  const int g = line_of(text, "stream_margin");
  e = read(replace_line(text, g, "stream_margin = 0.5"));
  EXPECT_EQ(e.field, "time_s") << e.what();
}

TEST(PlanMotion, StopAndGoTimesAreTheDurationsSummed) {
  Plan plan;
  ASSERT_TRUE(read(test::plan_v1_text(), plan).ok());
  plan.version = 2;
  const std::string text = written(plan);
  const PlanError e = read(with_time(text, 2, detail::plan_text::format_fixed6(plan.time[2] + 0.00001)));
  EXPECT_EQ(e.line, line_of(text, "columns = ") + 3) << e.what();
  EXPECT_EQ(e.field, "time_s");
}

TEST(PlanMotion, BadMotionLinesNameTheirLineAndField) {
  const std::string text = written(continuous_plan());
  struct Case {
    const char* prefix;
    std::string line;
    const char* field;
  };
  const std::vector<Case> cases = {
      {"motion =", "motion = smooth", "motion"},
      {"motion =", "movement = continuous", "motion"},
      {"sync_period_s", "sync_period_s = 0.0100005", "sync_period_s"},
      {"sync_period_s", "sync_period_s = 0", "sync_period_s"},
      {"sync_period_s", "sync_period_s = 0.256", "sync_period_s"},
      {"sync_period_s", "sync_period_s = 0.0105", "sync_period_s"},
      {"sync_period_s", "sync_period_s = nan", "sync_period_s"},
      {"stream_grid", "stream_grid = 0", "stream_grid"},
      {"stream_grid", "stream_grid = 1.5", "stream_grid"},
      {"stream_margin", "stream_margin = 1.01", "stream_margin"},
      {"stream_margin", "stream_margin = 0", "stream_margin"},
      {"stream_capacity", "stream_capacity = 2", "stream_capacity"},
      {"stream_capacity", "stream_capacity = 4097", "stream_capacity"},
      {"stream_capacity", "stream_capacity = 4096.0", "stream_capacity"},
      {"motion_duration_s", "motion_duration_s = -1", "motion_duration_s"},
      {"motion_duration_s", "steps = 8", "motion_duration_s"},
  };
  for (const Case& c : cases) {
    const int number = line_of(text, c.prefix);
    const PlanError e = read(replace_line(text, number, c.line));
    EXPECT_EQ(e.line, number) << c.line << ": " << e.what();
    EXPECT_EQ(e.field, c.field) << c.line << ": " << e.what();
    EXPECT_EQ(e.what().rfind("line " + std::to_string(number) + ": " + c.field + ": ", 0), 0u) << e.what();
  }
  // 64 waypoints of 4096 grid points each is more than the window may hold.
  const int capacity = line_of(text, "stream_capacity");
  PlanError big = read(replace_line(text, line_of(text, "stream_grid"), "stream_grid = 4096"));
  EXPECT_EQ(big.line, capacity) << big.what();
  EXPECT_EQ(big.field, "stream_capacity");
  const PlanError e = read(replace_line(text, 1, "serpentine-plan 3"));
  EXPECT_EQ(e.field, "version");
  EXPECT_NE(e.message.find("1 .. 2"), std::string::npos) << e.message;
}

TEST(PlanMotion, ARefusedMotionLeavesThePlanAsItWas) {
  Plan plan;
  ASSERT_TRUE(read(test::plan_v1_text(), plan).ok());
  const Plan before = plan;
  StreamOptions bad = options();
  bad.margin = 1.5;
  const PlanError e = set_plan_motion(plan, PlanMotion::continuous, bad);
  EXPECT_EQ(e.field, "stream_margin");
  EXPECT_EQ(plan.motion, PlanMotion::stop_and_go);
  EXPECT_EQ(plan.time, before.time);
  EXPECT_EQ(written(plan), written(before));
}

TEST(PlanMotion, TheSetPointTableCarriesTheMotion) {
  const Plan plan = continuous_plan(options(0.008, 32));
  const canopen::SetPointTable table = canopen::set_point_table(plan);
  EXPECT_TRUE(table.continuous);
  EXPECT_EQ(table.stream.period, 0.008);
  EXPECT_EQ(table.stream.capacity, 32);
  EXPECT_EQ(table.time, plan.time);
  Plan stop;
  ASSERT_TRUE(read(test::plan_v1_text(), stop).ok());
  EXPECT_FALSE(canopen::set_point_table(stop).continuous);
}
