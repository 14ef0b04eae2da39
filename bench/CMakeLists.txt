# The benchmarks (issues 3 and 4): `python bench/run.py` configures this into build/bench with
# -DSERPENTINE_BUILD_BENCH=ON and runs them; see bench/README.md.
option(SERPENTINE_BUILD_BENCH "Build the benchmark executables in bench/ (python bench/run.py)" OFF)
if(NOT SERPENTINE_BUILD_BENCH)
  return()
endif()

if(NOT CMAKE_BUILD_TYPE STREQUAL "Release" AND NOT CMAKE_CONFIGURATION_TYPES)
  message(WARNING "bench: CMAKE_BUILD_TYPE is '${CMAKE_BUILD_TYPE}'; timings mean something only in Release")
endif()

add_executable(planner_bench planner_bench.cpp)
target_link_libraries(planner_bench PRIVATE serpentine::serpentine)
target_compile_options(planner_bench PRIVATE -Wall -Wextra)

# The CANopen plan executor against simulated drives (issue 4); header-only, no SQLite needed.
add_executable(can_bench can_bench.cpp)
target_link_libraries(can_bench PRIVATE serpentine::serpentine)
target_include_directories(can_bench PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src/can)
target_compile_options(can_bench PRIVATE -Wall -Wextra)

# The teleop executor's period and the set-point stream (issue 12).
add_executable(teleop_bench teleop_bench.cpp)
target_link_libraries(teleop_bench PRIVATE serpentine::serpentine)
target_compile_options(teleop_bench PRIVATE -Wall -Wextra)
