// Bounds on what a description or a plan file may ask for, and counts no drive can hold: a
// typo or a damaged file is refused at once, by name, instead of running for minutes,
// reserving gigabytes or wrapping a count around.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "plan_file_fixture.hpp"
#include "serpentine/motion.hpp"
#include "serpentine/plan_file.hpp"

using namespace serpentine;

namespace {

std::string fixture() { return test::plan_v1_text(); }

// The fixture with the line starting with `prefix` replaced; `line` is set to its number.
std::string with_line(const std::string& text, const std::string& prefix, const std::string& replacement,
                      int& line) {
  std::istringstream in(text);
  std::string out, current;
  line = 0;
  for (int number = 1; std::getline(in, current); ++number) {
    if (line == 0 && current.rfind(prefix, 0) == 0) {
      line = number;
      current = replacement;
    }
    out += current + "\n";
  }
  EXPECT_GT(line, 0) << "no line starts with " << prefix;
  return out;
}

PlanError read(const std::string& text, Plan& plan) {
  std::istringstream in(text);
  return read_plan(in, plan);
}

}  // namespace

TEST(PlanBounds, SectionsBeyondTheBoundAreRefusedOnTheirLine) {
  int line = 0;
  const std::string text =
      with_line(fixture(), "manipulator.arm.sections", "manipulator.arm.sections = 30000", line);
  Plan plan;
  const PlanError error = read(text, plan);
  EXPECT_EQ(error.line, line);
  EXPECT_EQ(error.field, "manipulator.arm.sections");
  EXPECT_NE(error.message.find("<= 10000"), std::string::npos) << error.what();
}

TEST(PlanBounds, NodeIdsAreCanopenIds) {
  int line = 0;
  const std::string text =
      with_line(fixture(), "manipulator.drives.feed_node_id", "manipulator.drives.feed_node_id = 300", line);
  Plan plan;
  const PlanError error = read(text, plan);
  EXPECT_EQ(error.line, line);
  EXPECT_EQ(error.field, "manipulator.drives.feed_node_id");
  EXPECT_NE(error.message.find("<= 127"), std::string::npos) << error.what();
}

TEST(PlanBounds, StepsBeyondTheBoundAreRefusedAndStorageFollowsTheLinesRead) {
  int line = 0;
  Plan plan;
  PlanError error = read(with_line(fixture(), "steps = ", "steps = 100000000", line), plan);
  EXPECT_EQ(error.line, line);
  EXPECT_EQ(error.field, "steps");
  EXPECT_NE(error.message.find("1 .. 1000000"), std::string::npos) << error.what();
  // Within the bound, a file that claims more steps than it holds costs what it holds.
  error = read(with_line(fixture(), "steps = ", "steps = 1000000", line), plan);
  EXPECT_EQ(error.field, "steps");
  EXPECT_NE(error.message.find("but the file has 8 step lines"), std::string::npos) << error.what();
  EXPECT_LE(plan.target.rows(), 64);
  EXPECT_LE(plan.angles.rows(), 64);
}

TEST(PlanBounds, RawBytesOfADamagedFileAreShownEscapedAndCut) {
  std::string binary =
      "\x7f"
      "ELF\x02\x01\x01";
  binary += std::string(5000, '\xff');
  Plan plan;
  PlanError error = read(binary + "\n", plan);
  EXPECT_EQ(error.field, "format");
  EXPECT_NE(error.message.find("\\x7fELF\\x02\\x01\\x01\\xff"), std::string::npos) << error.message;
  EXPECT_LT(error.message.size(), 160u) << error.message;
  for (const char c : error.what()) EXPECT_TRUE(c >= 0x20 && c < 0x7f) << error.what();
  EXPECT_EQ(excerpt("a\\b\tc"), "a\\\\b\\x09c");
  EXPECT_EQ(excerpt(std::string(100, 'x'), 10), std::string(10, 'x') + "...");
}

TEST(EncoderOrder, OneRuleForEveryEntry) {
  int joint = 0, axis = 0;
  EXPECT_TRUE(parse_encoder_entry("2.pitch", 6, joint, axis));
  EXPECT_EQ(joint, 2);
  EXPECT_EQ(axis, 1);
  EXPECT_TRUE(parse_encoder_entry("06.yaw", 6, joint, axis));
  EXPECT_EQ(joint, 6);
  EXPECT_EQ(axis, 0);
  for (const char* bad : {"2 .pitch", "+1.pitch", "-1.yaw", " 1.yaw", "1.yaw ", "1. yaw", "0.yaw", "7.yaw",
                          "1.Yaw", "1.roll", ".yaw", "1yaw", "1..yaw", "99999999999999999999999.yaw", ""})
    EXPECT_FALSE(parse_encoder_entry(bad, 6, joint, axis)) << bad;
}

TEST(ManipulatorBounds, SectionsAndNodeIds) {
  EXPECT_THROW(Manipulator::uniform(max_sections + 1, 1.0), std::invalid_argument);
  Manipulator m = Manipulator::prototype();
  m.node_id[18] = 128;
  EXPECT_NE(validation_error(m).find("node_id[18] = 128: expected 1 .. 127"), std::string::npos)
      << validation_error(m);
  m.node_id[18] = 7;
  EXPECT_EQ(validation_error(m), "node_id[18] = 7: already used by axis 6");
  // An arm too long for one bus keeps its numbering 1..3N+1 (planning and analysis only).
  Manipulator longest = Manipulator::uniform(max_sections, 1.0);
  EXPECT_EQ(validation_error(longest), "");
  longest.node_id[0] = longest.axes();
  EXPECT_NE(validation_error(longest).find("already used by axis 0"), std::string::npos);
  m = Manipulator::prototype();
  m.counts_per_rev = 1e10;
  EXPECT_NE(validation_error(m).find("counts_per_rev"), std::string::npos);
}

TEST(DriveRange, ACountNoDriveCanHoldIsRefusedWithItsAxis) {
  const Manipulator m = Manipulator::prototype();
  const CableMatrix zero = CableMatrix::Zero(m.sections(), 3);
  Counts counts(m.axes());
  EXPECT_EQ(axis_counts(m, zero, 1e30, counts), m.feed_axis());
  EXPECT_EQ(counts[m.feed_axis()], drive_position_max);  // saturated, never wrapped
  EXPECT_EQ(axis_counts(m, zero, std::nan(""), counts), m.feed_axis());
  CableMatrix cables = zero;
  cables(2, 1) = -1e12;
  EXPECT_EQ(axis_counts(m, cables, 0.0, counts), 7);
  EXPECT_EQ(counts[7], drive_position_min);
  // The last count a drive holds is still one.
  EXPECT_EQ(axis_counts(m, zero, 2147483647.0 / 1000.0, counts), -1);
  EXPECT_EQ(counts[m.feed_axis()], 2147483647);
  EXPECT_NE(drive_position_error(m, m.feed_axis(), 1e30).find("axis 18 (the feed)"), std::string::npos);

  const DriveLimits limits = drive_limits(m, 20.0, 100.0, 50.0, 200.0);
  MotionWorkspace ws(m);
  const Angles straight = Angles::Zero(m.sections(), 2);
  const MotionResult r = arrangement_targets(m, limits, ws, straight, 1e30, counts);
  EXPECT_EQ(r.status, MotionStatus::above_position_limit);
  EXPECT_EQ(r.axis, m.feed_axis());
}

TEST(DriveRange, SoftwareLimitsBeyondTheDriveAreRefusedNotCastBlindly) {
  Manipulator m = Manipulator::prototype();
  m.cable_lead = 1e-300;  // counts per mm beyond any integer
  ASSERT_EQ(validation_error(m), "");
  Counts lo(m.axes()), hi(m.axes());
  software_position_limits(m, lo, hi);
  EXPECT_LT(lo[0], drive_position_min);
  EXPECT_GT(hi[0], drive_position_max);
  EXPECT_THROW(drive_limits(m, 20.0, 100.0, 50.0, 200.0), std::invalid_argument);
}
