#pragma once
// The committed plan file cpp/tests/data/plan_v1.txt, for the plan-file tests. CMake names the
// data folder (SERPENTINE_TEST_DATA): __FILE__ may be relative (a compiler cache rewrites
// paths), and ctest runs the binaries from another folder.

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace serpentine::test {

inline std::string plan_v1_path() {
  return (std::filesystem::path(SERPENTINE_TEST_DATA) / "plan_v1.txt").string();
}

inline std::string plan_v1_text() {
  std::ifstream in(plan_v1_path(), std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  if (buffer.str().empty()) throw std::runtime_error("cannot read the fixture " + plan_v1_path());
  return buffer.str();
}

}  // namespace serpentine::test
