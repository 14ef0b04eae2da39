// The manipulator description in C++: the one set of rules (manipulator_description.hpp) and the
// TOML loader and writer (manipulator_toml.hpp) that executables use to read arm.toml themselves.

#include <gtest/gtest.h>

#include <string>

#include "serpentine/manipulator_toml.hpp"

namespace serpentine {
namespace {

DescriptionError read(const std::string& text, Manipulator& m) {
  return read_manipulator_toml(text, "arm.toml", m);
}

TEST(PythonFloatText, IsPythonsRepr) {
  EXPECT_EQ(python_float_text(185.0), "185.0");
  EXPECT_EQ(python_float_text(0.05), "0.05");
  EXPECT_EQ(python_float_text(1e-05), "1e-05");
  EXPECT_EQ(python_float_text(0.0001), "0.0001");
  EXPECT_EQ(python_float_text(1e16), "1e+16");
  EXPECT_EQ(python_float_text(1234567890123456.0), "1234567890123456.0");
  EXPECT_EQ(python_float_text(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(python_float_text(1e22), "1e+22");
  EXPECT_EQ(python_float_text(-0.0), "-0.0");
  EXPECT_EQ(python_float_text(1000000.0), "1000000.0");
  EXPECT_EQ(python_float_text(-2.5e-7), "-2.5e-07");
}

TEST(ManipulatorToml, ThePrototypesFileReadsBackToThePrototype) {
  const Manipulator p = Manipulator::prototype();
  const std::string text = write_manipulator_toml(p);
  EXPECT_EQ(text.rfind("# serpentine manipulator description", 0), 0u);
  EXPECT_NE(text.find("\n# total_bend_limit_deg = 40.0"), std::string::npos);
  Manipulator m;
  ASSERT_TRUE(read(text, m).ok()) << read(text, m).message();
  EXPECT_EQ(m.sections(), 6);
  EXPECT_TRUE(m.lengths.isApprox(p.lengths));
  EXPECT_NEAR(m.angle_limits(3, 1), pi / 6, 1e-12);
  EXPECT_TRUE(m.cable_phase.isApprox(p.cable_phase, 1e-12));
  EXPECT_EQ(m.node_id, p.node_id);
  EXPECT_EQ(m.encoders.joint, p.encoders.joint);
  EXPECT_EQ(write_manipulator_toml(m), text);
}

TEST(ManipulatorToml, DrivesAndEncodersAreRead) {
  Manipulator m;
  const DescriptionError e = read(
      "[arm]\nsections = 2\n[drives]\ncable_max_velocity_mm_s = 30\nfeed_max_acceleration_mm_s2 = 250.5\n"
      "[encoders]\norder = [\"2.pitch\", \"2.yaw\", \"1.pitch\", \"1.yaw\"]\nzero_offset_counts = [1, 2, 3, "
      "4]\n"
      "period_s = 0.01\nspi_hz = 2e6\n",
      m);
  ASSERT_TRUE(e.ok()) << e.message();
  EXPECT_EQ(m.speeds.cable_max_velocity, 30.0);
  EXPECT_EQ(m.speeds.feed_max_acceleration, 250.5);
  EXPECT_EQ(m.speeds.feed_max_velocity, 50.0);  // the prototype's
  EXPECT_EQ(m.encoders.joint[0], 2);
  EXPECT_EQ(m.encoders.axis[0], 1);
  EXPECT_EQ(m.encoders.zero[3], 4);
  EXPECT_EQ(m.encoders.period, 0.01);
  EXPECT_EQ(m.encoders.spi_frequency, 2e6);
}

TEST(ManipulatorToml, BadValuesNameTheKeyTheValueAndWhatIsAllowed) {
  struct Case {
    const char* text;
    const char* message;
  };
  const std::string huge(400, '9');
  const Case cases[] = {
      {"[arm]\nsections = 0\n", "arm.toml: [arm] sections = 0: expected a whole number, 1 <= value <= 10000"},
      {"[joints]\nyaw_limit_deg = 95\n",
       "arm.toml: [joints] yaw_limit_deg = 95: expected 0 < value < 90 deg"},
      {"[arm]\nsections = 2\nlength_mm = [1.0, 2.0, 3.0]\n",
       "arm.toml: [arm] length_mm = [1.0, 2.0, 3.0]: expected 2 values (one per section), got 3"},
      {"[drives]\nfeed_node_id = 5\n",
       "arm.toml: [drives] cable_node_ids/feed_node_id = 5: expected every node id used once"},
      {"[drives]\ncable_direction = [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, -2]\n",
       "arm.toml: [drives] cable_direction[17] = -2: expected +1 or -1"},
      {"[encoders]\norder = [\"1.yaw\"]\n",
       "arm.toml: [encoders] order = ['1.yaw']: expected a list of 12 entries (two per joint), got 1"},
      {"[arm]\nsection = 3\n", "arm.toml: [arm] section = 3: expected one of the keys length_mm, sections"},
      {"[wheels]\nn = 3\n",
       "arm.toml: [wheels] = '...': expected one of the tables [arm], [cables], [drives], [encoders], "
       "[joints], "
       "[rail]"},
      {"[cables]\nradius_mm = 60\n",
       "arm.toml: [joints] yaw_limit_deg[0], [joints] pitch_limit_deg[0] = (30.0, 30.0): expected a largest "
       "bend "
       "acos(cos(yaw) cos(pitch)) = 41.41 deg below the disc contact 2 atan(disc_offset / cable_radius) = "
       "18.92 "
       "deg"},
  };
  for (const Case& c : cases) {
    Manipulator m;
    EXPECT_EQ(read(c.text, m).message(), c.message) << c.text;
  }
  // numbers beyond an int64 or a double are refused by name, not as a syntax error
  Manipulator m;
  DescriptionError e = read("[arm]\nsections = " + huge + "\n", m);
  EXPECT_EQ(e.field, "arm.toml: [arm] sections");
  EXPECT_EQ(e.value, std::string(57, '9') + "...");
  EXPECT_EQ(e.allowed, "a whole number, 1 <= value <= 10000");
  e = read("[joints]\npitch_limit_deg = [30, 30, 30, 30, 30, -" + huge + "]\n", m);
  EXPECT_EQ(e.field, "arm.toml: [joints] pitch_limit_deg[5]");
  EXPECT_EQ(e.allowed, "a finite number");
  e = read("[arm]\nlength_mm = 1e400\n", m);
  EXPECT_EQ(e.message(), "arm.toml: [arm] length_mm = 1e400: expected a finite number");
  e = read("[arm\n", m);
  EXPECT_EQ(e.field, "arm.toml");
  EXPECT_NE(e.allowed.find("valid TOML ("), std::string::npos);
}

TEST(ManipulatorDescription, ApiUnitsAreNamedByKeyword) {
  DescriptionValue yaw;
  yaw.kind = DescriptionValue::real;
  yaw.number = 2.0;
  DescriptionValues values{};
  values[key_yaw_limit] = &yaw;
  Manipulator m;
  EXPECT_EQ(build_manipulator(values, DescriptionUnits::api, m).message(),
            "yaw_limit = 2.0: expected 0.0 < value < 1.5707963267948966 rad");
  yaw.number = 0.4;
  EXPECT_TRUE(build_manipulator(values, DescriptionUnits::api, m).ok());
  EXPECT_EQ(m.angle_limits(5, 0), 0.4);
  EXPECT_EQ(m.angle_limits(5, 1), pi / 6);
}

TEST(ManipulatorDescription, ValidationCoversDrivesAndEncoders) {
  Manipulator m = Manipulator::prototype();
  EXPECT_EQ(validation_error(m), "");
  m.speeds.feed_max_velocity = 0;
  EXPECT_NE(validation_error(m).find("feed_max_velocity"), std::string::npos);
  m = Manipulator::prototype();
  m.encoders.joint[1] = 1;
  m.encoders.axis[1] = 0;  // 1.yaw twice
  EXPECT_NE(validation_error(m).find("measured once"), std::string::npos);
}

}  // namespace
}  // namespace serpentine
