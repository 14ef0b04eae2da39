// Every bound of every field of a plan's step lines and header, from both sides: a value at
// the bound is not refused by that bound, a value one unit beyond it is refused naming the
// field (the malformed-file table of test_plan_file.cpp has one case per field; this walks
// every axis and both ends).

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "plan_file_fixture.hpp"
#include "serpentine/plan_file.hpp"

using namespace serpentine;
using detail::plan_text::format_fixed6;
using detail::plan_text::split;

namespace {

std::vector<std::string> fixture_lines() {
  std::istringstream in(test::plan_v1_text());
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

/// The fixture with one word of one line replaced; lines and words are 0-based.
struct PlanText {
  std::vector<std::string> lines = fixture_lines();
  int columns_line = -1;  // the line "columns = ..."
  std::vector<std::string> columns;

  PlanText() {
    for (std::size_t i = 0; i < lines.size(); ++i)
      if (lines[i].rfind("columns = ", 0) == 0) columns_line = static_cast<int>(i);
    columns = split(lines[columns_line]);
    columns.erase(columns.begin(), columns.begin() + 2);  // "columns", "="
  }
  int step_line(int step) const { return columns_line + 1 + step; }
  int column(const std::string& name) const {
    for (std::size_t c = 0; c < columns.size(); ++c)
      if (columns[c] == name) return static_cast<int>(c);
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  std::string word(int step, const std::string& name) const {
    return split(lines[step_line(step)])[column(name)];
  }
  std::string with_word(int step, const std::string& name, const std::string& value) const {
    std::vector<std::string> words = split(lines[step_line(step)]);
    words[column(name)] = value;
    std::string line;
    for (const std::string& w : words) line += (line.empty() ? "" : " ") + w;
    return with_line(step_line(step), line);
  }
  std::string with_header(const std::string& key, const std::string& value) const {
    for (std::size_t i = 0; i < lines.size(); ++i)
      if (lines[i].rfind(key + " = ", 0) == 0) return with_line(static_cast<int>(i), key + " = " + value);
    ADD_FAILURE() << "no header " << key;
    return {};
  }
  std::string with_line(int index, const std::string& line) const {
    std::string out;
    for (std::size_t i = 0; i < lines.size(); ++i)
      out += (static_cast<int>(i) == index ? line : lines[i]) + "\n";
    return out;
  }
};

PlanError read(const std::string& text, bool verify = false) {
  std::istringstream in(text);
  Plan plan;
  PlanReadOptions options;
  options.verify_arrangements = verify;  // targets, base and angles may then be edited alone
  return read_plan(in, plan, options);
}

const Plan& fixture_plan() {
  static const Plan plan = [] {
    Plan p;
    std::ostringstream text;
    for (const std::string& line : fixture_lines()) text << line << "\n";
    std::istringstream in(text.str());
    const PlanError error = read_plan(in, p);
    if (!error.ok()) throw std::runtime_error(error.what());
    return p;
  }();
  return plan;
}

/// `at` is not refused by the bound whose message contains `bound_says` (another check may
/// still refuse it); `beyond` is refused by it, naming `field`.
void expect_bound(const PlanText& t, int step, const std::string& field, std::int64_t at, std::int64_t beyond,
                  const std::string& bound_says) {
  const PlanError at_bound = read(t.with_word(step, field, std::to_string(at)));
  EXPECT_FALSE(at_bound.field == field && at_bound.message.find(bound_says) != std::string::npos)
      << "step " << step << " " << field << " = " << at << " (at the bound) refused: " << at_bound.what();
  const PlanError past = read(t.with_word(step, field, std::to_string(beyond)));
  EXPECT_EQ(past.field, field) << "step " << step << " " << field << " = " << beyond << ": " << past.what();
  EXPECT_NE(past.message.find(bound_says), std::string::npos) << past.what();
  EXPECT_EQ(past.line, t.step_line(step) + 1) << past.what();
}

}  // namespace

TEST(PlanBounds, TheFixtureIsValid) {
  const PlanText t;
  ASSERT_TRUE(read(t.with_line(0, t.lines[0]), true).ok());
  EXPECT_EQ(fixture_plan().steps(), 8);
}

TEST(PlanBounds, TargetsFromBothEndsOfTheSoftwareLimitsOfEveryAxis) {
  const PlanText t;
  const Plan& plan = fixture_plan();
  for (int step : {0, 3, 7})
    for (int a = 0; a < plan.manipulator.axes(); ++a) {
      const std::string field = "target[" + std::to_string(a) + "]";
      const std::int64_t lo = plan.limits.min_position[a], hi = plan.limits.max_position[a];
      expect_bound(t, step, field, lo, lo - 1, "outside the software position limits");
      expect_bound(t, step, field, hi, hi + 1, "outside the software position limits");
    }
}

TEST(PlanBounds, VelocityAndAccelerationFromZeroToTheDriveLimitOfEveryAxis) {
  const PlanText t;
  const Plan& plan = fixture_plan();
  for (int step : {1, 4})
    for (int a = 0; a < plan.manipulator.axes(); ++a) {
      const std::string v = "velocity[" + std::to_string(a) + "]",
                        acc = "acceleration[" + std::to_string(a) + "]";
      expect_bound(t, step, v, plan.limits.max_velocity[a], plan.limits.max_velocity[a] + 1,
                   "(the drive limit)");
      expect_bound(t, step, v, 0, -1, "(the drive limit)");
      expect_bound(t, step, acc, plan.limits.max_acceleration[a], plan.limits.max_acceleration[a] + 1,
                   "(the drive limit)");
      expect_bound(t, step, acc, 0, -1, "(the drive limit)");
    }
}

TEST(PlanBounds, TheBaseFromBothEndsOfTheRail) {
  const PlanText t;
  const double stroke = fixture_plan().manipulator.rail_stroke;
  for (int step = 0; step < fixture_plan().steps(); ++step) {
    for (const double at : {0.0, stroke}) {
      const PlanError e = read(t.with_word(step, "base_mm", format_fixed6(at)));
      EXPECT_TRUE(e.ok()) << "step " << step << " base_mm = " << at << ": " << e.what();
    }
    for (const double beyond : {-1e-6, stroke + 1e-6, 2 * stroke}) {
      const PlanError e = read(t.with_word(step, "base_mm", format_fixed6(beyond)));
      EXPECT_EQ(e.field, "base_mm") << "step " << step << " base_mm = " << beyond << ": " << e.what();
    }
  }
}

TEST(PlanBounds, TheEndToleranceFromBothEnds) {
  const PlanText t;
  EXPECT_TRUE(read(t.with_header("end_tolerance_s", "0.1")).ok());
  for (const char* beyond : {"0.100001", "1", "0", "-0.001"})
    EXPECT_EQ(read(t.with_header("end_tolerance_s", beyond)).field, "end_tolerance_s") << beyond;
}

TEST(PlanBounds, ADurationIsNeverNegativeAndStepsAreAtLeastOne) {
  const PlanText t;
  EXPECT_EQ(read(t.with_word(0, "duration_s", "-0.000001")).field, "duration_s");
  EXPECT_EQ(read(t.with_word(3, "duration_s", "-0.000001")).field, "duration_s");
  EXPECT_EQ(read(t.with_header("steps", "0")).field, "steps");
}

// The end of every moving axis against the step's duration, from both sides: up to the
// tolerance late is accepted, beyond it refused (naming an axis that ends too late).
TEST(PlanBounds, AProfileMayEndUpToTheToleranceAfterTheStepAndNoLater) {
  const PlanText t;
  const Plan& plan = fixture_plan();
  const double tolerance = plan.limits.end_tolerance;
  for (int s = 1; s < plan.steps(); ++s) {
    double last = 0.0;
    int last_axis = -1;
    for (int a = 0; a < plan.manipulator.axes(); ++a) {
      const std::int64_t d = plan.target(s, a) - plan.target(s - 1, a);
      const double end = profile_duration(d, plan.velocity(s, a), plan.acceleration(s, a));
      if (d != 0 && end > last) last = end, last_axis = a;
    }
    if (last_axis < 0) continue;  // a step that moves nothing has no end to check
    const PlanError ok = read(t.with_word(s, "duration_s", format_fixed6(last - 0.5 * tolerance)));
    EXPECT_EQ(ok.message.find("after the step's"), std::string::npos) << "step " << s << ": " << ok.what();
    for (const double late : {2.0, 20.0}) {
      const PlanError e = read(t.with_word(s, "duration_s", format_fixed6(last - late * tolerance)));
      EXPECT_EQ(e.field.rfind("velocity[", 0), 0u) << "step " << s << ": " << e.what();
      EXPECT_NE(e.message.find("after the step's"), std::string::npos) << e.what();
    }
  }
}
