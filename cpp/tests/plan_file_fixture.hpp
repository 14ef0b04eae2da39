#pragma once
// The committed plan files cpp/tests/data/plan_v1.txt (format version 1, stop and go) and
// plan_v2.txt (version 2, continuous; the same arm and arrangements), for the plan-file tests. CMake names
// the data folder (SERPENTINE_TEST_DATA): __FILE__ may be relative (a compiler cache rewrites paths), and
// ctest runs the binaries from another folder.

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace serpentine::test {

inline std::string plan_fixture_path(int version) {
  return (std::filesystem::path(SERPENTINE_TEST_DATA) / ("plan_v" + std::to_string(version) + ".txt"))
      .string();
}

inline std::string plan_fixture_text(int version) {
  std::ifstream in(plan_fixture_path(version), std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  if (buffer.str().empty()) throw std::runtime_error("cannot read the fixture " + plan_fixture_path(version));
  return buffer.str();
}

inline std::string plan_v1_path() { return plan_fixture_path(1); }
inline std::string plan_v1_text() { return plan_fixture_text(1); }
inline std::string plan_v2_text() { return plan_fixture_text(2); }

}  // namespace serpentine::test
