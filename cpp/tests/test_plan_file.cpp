// The plan file: the committed fixture (written by the Python writer, which tests/test_plan.py
// proves it reproduces byte for byte) is read, checked and written again unchanged; every way a
// file can be wrong is refused with its line and field.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "plan_file_fixture.hpp"
#include "serpentine/plan_file.hpp"

using namespace serpentine;

namespace {

const std::string fixture_path = test::plan_v1_path();

std::string fixture() { return test::plan_v1_text(); }

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& line : lines) out += line + "\n";
  return out;
}

// 1-based number of the first line starting with `prefix`.
int line_of(const std::string& text, const std::string& prefix) {
  const std::vector<std::string> lines = lines_of(text);
  for (size_t i = 0; i < lines.size(); ++i)
    if (lines[i].rfind(prefix, 0) == 0) return static_cast<int>(i + 1);
  ADD_FAILURE() << "no line starts with " << prefix;
  return 0;
}

std::string replace_line(const std::string& text, int number, const std::string& line) {
  std::vector<std::string> lines = lines_of(text);
  lines[number - 1] = line;
  return joined(lines);
}

int step_line(const std::string& text, int step) { return line_of(text, "columns = ") + 1 + step; }

int column_index(const std::string& text, const std::string& column) {
  const std::vector<std::string> names =
      detail::plan_text::split(lines_of(text)[line_of(text, "columns = ") - 1]);
  for (size_t c = 2; c < names.size(); ++c)
    if (names[c] == column) return static_cast<int>(c - 2);
  ADD_FAILURE() << "no column " << column;
  return 0;
}

std::string word(const std::string& text, int number, const std::string& column) {
  return detail::plan_text::split(lines_of(text)[number - 1])[column_index(text, column)];
}

std::string edit_word(const std::string& text, int number, const std::string& column,
                      const std::string& value) {
  std::vector<std::string> words = detail::plan_text::split(lines_of(text)[number - 1]);
  words[column_index(text, column)] = value;
  std::string line;
  for (const std::string& w : words) line += (line.empty() ? "" : " ") + w;
  return replace_line(text, number, line);
}

PlanError read(const std::string& text, Plan& plan, const PlanReadOptions& options = {}) {
  std::istringstream in(text);
  return read_plan(in, plan, options);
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

}  // namespace

TEST(PlanFile, TheFixtureReadsAndDescribesItsArm) {
  Plan plan;
  const PlanError error = read_plan_file(fixture_path, plan);
  ASSERT_TRUE(error.ok()) << error.what();
  const Manipulator& m = plan.manipulator;
  EXPECT_EQ(m.sections(), 4);
  EXPECT_EQ(m.axes(), 13);
  EXPECT_EQ(plan.steps(), 8);
  EXPECT_DOUBLE_EQ(m.lengths[3], 120.0);
  EXPECT_DOUBLE_EQ(m.angle_limits(2, 1), 25.0 * (pi / 180.0));
  EXPECT_DOUBLE_EQ(m.total_bend_limit, 40.0 * (pi / 180.0));
  EXPECT_EQ(m.axis_direction[1], -1);
  EXPECT_EQ(m.axis_direction[m.feed_axis()], -1);
  EXPECT_EQ(m.node_id[0], 11);
  EXPECT_EQ(m.node_id[m.feed_axis()], 30);
  EXPECT_DOUBLE_EQ(plan.manipulator.speeds.cable_max_velocity, 20.0);
  EXPECT_EQ(plan.limits.max_velocity[0], 40000);
  EXPECT_EQ(plan.limits.max_velocity[12], 50000);
  EXPECT_EQ(plan.limits.min_position[12], -1500000);  // the feed runs negative
  EXPECT_EQ(plan.limits.max_position[12], 0);
  EXPECT_EQ(plan.limits.end_tolerance, 0.001);
  EXPECT_EQ(plan.manipulator_entries.front().first, "arm.sections");
  EXPECT_EQ(plan.manipulator_entries.size(), 25u);
}

TEST(PlanFile, StepsAreTheArrangementsThroughTheMotionModel) {
  Plan plan;
  ASSERT_TRUE(read_plan_file(fixture_path, plan).ok());
  const Manipulator& m = plan.manipulator;
  MotionWorkspace ws(m);
  Counts targets(m.axes());
  for (int s = 0; s < plan.steps(); ++s) {
    ASSERT_TRUE(arrangement_targets(m, plan.limits, ws, plan.angles_of(s), plan.base[s], targets).ok());
    EXPECT_EQ(targets, plan.target.row(s).transpose()) << "step " << s;
    if (s == 0) continue;
    for (int a = 0; a < m.axes(); ++a) {
      const std::int64_t d = plan.target(s, a) - plan.target(s - 1, a);
      const double end = profile_duration(d, plan.velocity(s, a), plan.acceleration(s, a));
      if (d != 0) {
        EXPECT_NEAR(end, plan.duration[s], plan.limits.end_tolerance) << "step " << s << " axis " << a;
      }
    }
  }
  // Step 5 repeats step 4: nothing moves.
  EXPECT_EQ(plan.target.row(5), plan.target.row(4));
  EXPECT_EQ(plan.velocity.row(5).cwiseAbs().sum(), 0);
  EXPECT_EQ(plan.duration[5], 0.0);
  EXPECT_EQ(plan.duration[0], 0.0);
}

TEST(PlanFile, WritingWhatWasReadGivesTheSameBytes) {
  const std::string text = fixture();
  Plan plan;
  ASSERT_TRUE(read(text, plan).ok());
  EXPECT_EQ(written(plan), text);
}

TEST(PlanFile, TheCppMotionModelComputesTheSameSteps) {
  const std::string text = fixture();
  Plan plan;
  ASSERT_TRUE(read(text, plan).ok());
  const Plan original = plan;
  const PlanError error = set_arrangements(plan, original.angles, original.base);
  ASSERT_TRUE(error.ok()) << error.what();
  EXPECT_EQ(plan.target, original.target);
  EXPECT_EQ(plan.velocity, original.velocity);
  EXPECT_EQ(plan.acceleration, original.acceleration);
  EXPECT_EQ(plan.duration, original.duration);
  EXPECT_EQ(written(plan), text);
}

TEST(PlanFile, CrlfCommentsAndBlankLinesAreAccepted) {
  std::vector<std::string> lines = lines_of(fixture());
  lines.insert(lines.begin() + 3, "");
  lines.insert(lines.begin() + 40, "  # a comment among the header lines");
  std::string text;
  for (const std::string& line : lines) text += line + "\r\n";
  Plan plan, original;
  ASSERT_TRUE(read(text, plan).ok()) << read(text).what();
  ASSERT_TRUE(read(fixture(), original).ok());
  EXPECT_EQ(plan.target, original.target);
}

TEST(PlanFile, SetArrangementsRefusesArrangementsBeyondTheLimits) {
  Plan plan;
  ASSERT_TRUE(read(fixture(), plan).ok());
  StepAngles angles = plan.angles;
  angles(2, 3) = 0.7;  // theta_2 beyond 30 deg
  const PlanError error = set_arrangements(plan, angles, plan.base);
  EXPECT_EQ(error.line, 2);
  EXPECT_EQ(error.field, "theta_2");
}

struct Case {
  std::string name, text;
  int line;
  std::string field;
};

std::vector<Case> malformed(const std::string& text) {
  std::vector<Case> cases;
  const std::vector<std::string> lines = lines_of(text);
  const auto add = [&](const std::string& name, const std::string& edited, int line,
                       const std::string& field) {
    cases.push_back({name, edited, line, field});
  };
  add("unknown version", replace_line(text, 1, "serpentine-plan 3"), 1, "version");
  add("version 0", replace_line(text, 1, "serpentine-plan 0"), 1, "version");
  add("not a version", replace_line(text, 1, "serpentine-plan 1 extra"), 1, "version");
  add("wrong format", replace_line(text, 1, "serpentine plan 1"), 1, "format");
  add("empty file", "", 1, "format");
  int n = line_of(text, "manipulator.arm.length_mm");
  add("bad manipulator value", replace_line(text, n, "manipulator.arm.length_mm = 0"), n,
      "manipulator.arm.length_mm");
  add("wrong list length", replace_line(text, n, "manipulator.arm.length_mm = [1.0, 2.0, 3.0]"), n,
      "manipulator.arm.length_mm");
  add("bool for a number", replace_line(text, n, "manipulator.arm.length_mm = true"), n,
      "manipulator.arm.length_mm");
  n = line_of(text, "manipulator.joints.yaw_limit_deg");
  add("limit out of range", replace_line(text, n, "manipulator.joints.yaw_limit_deg = 90.0"), n,
      "manipulator.joints.yaw_limit_deg");
  n = line_of(text, "manipulator.drives.counts_per_rev");
  add("not whole", replace_line(text, n, "manipulator.drives.counts_per_rev = 10000.5"), n,
      "manipulator.drives.counts_per_rev");
  n = line_of(text, "manipulator.drives.cable_direction");
  add("direction not +-1", replace_line(text, n, "manipulator.drives.cable_direction = 2"), n,
      "manipulator.drives.cable_direction");
  n = line_of(text, "manipulator.encoders.order");
  add("encoder order entry",
      replace_line(text, n,
                   std::string("manipulator.encoders.order = [\"1.yaw\", \"1.pitch\", ") +
                       "\"2.yaw\", \"2.pitch\", \"3.yaw\", \"3.pitch\", \"4.yaw\", \"9.yaw\"]"),
      n, "manipulator.encoders.order");
  n = line_of(text, "manipulator.rail.stroke_mm");
  add("syntax", replace_line(text, n, "manipulator.rail.stroke_mm = 1500.0 mm"), n,
      "manipulator.rail.stroke_mm");
  add("unknown key", replace_line(text, n, "manipulator.rail.length_mm = 1"), n,
      "manipulator.rail.length_mm");
  {
    std::vector<std::string> twice = lines;
    twice.insert(twice.begin() + n, lines[n - 1]);
    add("given twice", joined(twice), n + 1, "manipulator.rail.stroke_mm");
    std::vector<std::string> missing = lines;
    missing.erase(missing.begin() + n - 1);
    add("missing", joined(missing), line_of(text, "axes = ") - 1, "manipulator.rail.stroke_mm");
  }
  n = line_of(text, "manipulator.drives.feed_node_id");
  add("node id twice", replace_line(text, n, "manipulator.drives.feed_node_id = 11"), n,
      "manipulator.drives.feed_node_id");
  n = line_of(text, "manipulator.drives.feed_max_acceleration_mm_s2");
  add("acceleration below a count",
      replace_line(text, n, "manipulator.drives.feed_max_acceleration_mm_s2 = 0.0001"), n,
      "manipulator.drives.feed_max_acceleration_mm_s2");
  n = line_of(text, "axes = ");
  add("axes", replace_line(text, n, "axes = 12"), n, "axes");
  n = line_of(text, "node_ids = ");
  add("node id mismatch", replace_line(text, n, "node_ids = 11 12 13 14 15 16 17 18 19 20 21 22 31"), n,
      "node_ids[12]");
  add("node ids count", replace_line(text, n, "node_ids = 11 12"), n, "node_ids");
  add("node ids not whole", replace_line(text, n, "node_ids = 11 12 13 14 15 16 17 18 19 x 21 22 30"), n,
      "node_ids[9]");
  n = line_of(text, "units = ");
  add("units", replace_line(text, n, "units = counts"), n, "units");
  add("header order", replace_line(text, n, "min_position = 0"), n, "units");
  for (const std::string key : {"min_position", "max_position", "max_velocity", "max_acceleration"}) {
    n = line_of(text, key + " = ");
    std::vector<std::string> words = detail::plan_text::split(lines[n - 1]);
    words[2 + 7] = std::to_string(std::stoll(words[2 + 7]) - 1);
    std::string line;
    for (const std::string& w : words) line += (line.empty() ? "" : " ") + w;
    add(key + " tampered", replace_line(text, n, line), n, key + "[7]");
  }
  n = line_of(text, "end_tolerance_s = ");
  add("tolerance", replace_line(text, n, "end_tolerance_s = -0.001"), n, "end_tolerance_s");
  // Above 0.1 s: 1e5 s would switch the executor's overrun detection off, 1e12 s overflow its budget.
  add("tolerance above the cap", replace_line(text, n, "end_tolerance_s = 0.100001"), n, "end_tolerance_s");
  add("tolerance disabling overruns", replace_line(text, n, "end_tolerance_s = 100000.000000"), n,
      "end_tolerance_s");
  add("tolerance overflowing", replace_line(text, n, "end_tolerance_s = 1e12"), n, "end_tolerance_s");
  n = line_of(text, "steps = ");
  add("fewer steps", replace_line(text, n, "steps = 10"), n, "steps");
  add("more steps", replace_line(text, n, "steps = 6"), step_line(text, 6), "step");
  add("steps zero", replace_line(text, n, "steps = 0"), n, "steps");
  n = line_of(text, "columns = ");
  add("columns", replace_line(text, n, "columns = step duration_s"), n, "columns");
  add("ends in the header", joined(std::vector<std::string>(lines.begin(), lines.begin() + n - 1)), n,
      "columns");

  const int s2 = step_line(text, 2);
  add("too few values", replace_line(text, s2, "2 0.5"), s2, "columns");
  add("step index", edit_word(text, s2, "step", "1"), s2, "step");
  add("duration nan", edit_word(text, s2, "duration_s", "NaN"), s2, "duration_s");
  add("duration text", edit_word(text, s2, "duration_s", "1,5"), s2, "duration_s");
  add("target not whole", edit_word(text, s2, "target[2]", "1e3"), s2, "target[2]");
  add("target beyond the limits", edit_word(text, s2, "target[12]", "1"), s2, "target[12]");
  add("velocity beyond the drive", edit_word(text, s2, "velocity[12]", "50001"), s2, "velocity[12]");
  add("acceleration beyond the drive", edit_word(text, s2, "acceleration[0]", "200001"), s2,
      "acceleration[0]");
  add("base off the rail", edit_word(text, s2, "base_mm", "-1"), s2, "base_mm");
  add("angle beyond the limit", edit_word(text, s2, "theta_3", "-0.5"), s2, "theta_3");
  add("angle text", edit_word(text, s2, "alpha_4", "0.1.2"), s2, "alpha_4");
  add("target inconsistent",
      edit_word(text, s2, "target[9]", std::to_string(std::stoll(word(text, s2, "target[9]")) - 1)), s2,
      "target[9]");
  add("late", edit_word(text, s2, "acceleration[3]", "1000"), s2, "velocity[3]");
  add("early",
      edit_word(text, s2, "duration_s",
                detail::plan_text::format_fixed6(3 * std::stod(word(text, s2, "duration_s")))),
      s2, "velocity[0]");
  add("no velocity on a moving axis", edit_word(text, s2, "velocity[5]", "0"), s2, "velocity[5]");
  const int s5 = step_line(text, 5);
  add("acceleration on a still axis", edit_word(text, s5, "acceleration[11]", "7"), s5, "acceleration[11]");
  add("duration without motion", edit_word(text, s5, "duration_s", "0.000001"), s5, "duration_s");
  const int s0 = step_line(text, 0);
  add("the start has a duration", edit_word(text, s0, "duration_s", "0.1"), s0, "duration_s");
  add("the start moves", edit_word(text, s0, "velocity[4]", "3"), s0, "velocity[4]");
  return cases;
}

TEST(PlanFile, EveryMalformedFileNamesItsLineAndField) {
  const std::string text = fixture();
  ASSERT_TRUE(read(text).ok());
  const std::vector<Case> cases = malformed(text);
  EXPECT_GE(cases.size(), 50u);
  for (const Case& c : cases) {
    const PlanError error = read(c.text);
    EXPECT_FALSE(error.ok()) << c.name << ": accepted";
    EXPECT_EQ(error.line, c.line) << c.name << ": " << error.what();
    EXPECT_EQ(error.field, c.field) << c.name << ": " << error.what();
    EXPECT_FALSE(error.message.empty()) << c.name;
    EXPECT_EQ(error.what().rfind("line " + std::to_string(c.line) + ": " + c.field + ": ", 0), 0u)
        << error.what();
  }
}

TEST(PlanFile, APlanForAnotherArmIsRefused) {
  const std::string text = fixture();
  Plan plan;
  ASSERT_TRUE(read(text, plan).ok());
  Manipulator arm = plan.manipulator;
  PlanReadOptions options;
  options.expected = &arm;
  Plan again;
  EXPECT_TRUE(read(text, again, options).ok());
  arm.node_id[4] = 40;
  PlanError error = read(text, again, options);
  EXPECT_EQ(error.line, line_of(text, "node_ids = "));
  EXPECT_EQ(error.field, "node_ids[4]");
  arm = plan.manipulator;
  arm.feed_lead = 5.0;
  error = read(text, again, options);
  EXPECT_EQ(error.line, line_of(text, "manipulator.drives.feed_lead_mm"));
  EXPECT_EQ(error.field, "manipulator.drives.feed_lead_mm");
  arm = plan.manipulator;
  arm.axis_direction[3] = 1;
  arm.axis_direction[1] = 1;
  error = read(text, again, options);
  EXPECT_EQ(error.field, "manipulator.drives.cable_direction");
}

TEST(PlanFile, TargetsFollowTheArrangementUnlessTheCheckIsOff) {
  const std::string text = fixture();
  const int s3 = step_line(text, 3);
  const std::string edited = edit_word(text, s3, "alpha_4", "0.0626");
  EXPECT_EQ(read(edited).field.rfind("target[", 0), 0u);
  Plan plan;
  PlanReadOptions options;
  options.verify_arrangements = false;
  EXPECT_TRUE(read(edited, plan, options).ok());
}

TEST(PlanFile, AFileThatCannotBeOpenedIsAnError) {
  Plan plan;
  const PlanError error = read_plan_file("/nonexistent/plan.txt", plan);
  EXPECT_EQ(error.line, 0);
  EXPECT_EQ(error.field, "file");
  EXPECT_FALSE(error.ok());
}
