# serpentine-can (the plan executor on SocketCAN / an fd / in-process drives) and
# serpentine-can-sim (simulated drives on the far end of an fd). Both need the history library
# (SQLite, OpenSSL's libcrypto) and CLI11 for their argv; without them they are skipped, the rest
# of the project builds as before.
include(${CMAKE_CURRENT_SOURCE_DIR}/history.cmake)
find_package(CLI11 CONFIG QUIET)
if(NOT serpentine_history_FOUND OR NOT CLI11_FOUND)
  message(WARNING "serpentine-can and serpentine-can-sim are not built: they need SQLite3, OpenSSL and "
                  "CLI11 (Debian: apt-get install libsqlite3-dev libssl-dev libcli11-dev)")
  return()
endif()
find_package(Threads REQUIRED)

add_library(serpentine_can_core STATIC bus.cpp runner.cpp cli.cpp cli_run.cpp cli_check.cpp probe_cli.cpp
            cli_teleop.cpp teleop_input.cpp teleop_history.cpp teleop_loop.cpp)
target_include_directories(serpentine_can_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(serpentine_can_core PUBLIC serpentine_history CLI11::CLI11 Threads::Threads)
target_compile_options(serpentine_can_core PRIVATE -Wall -Wextra -Werror=return-type)

add_executable(serpentine-can main.cpp)
target_link_libraries(serpentine-can PRIVATE serpentine_can_core)
add_executable(serpentine-can-sim sim_main.cpp)
target_link_libraries(serpentine-can-sim PRIVATE serpentine_can_core)
foreach(target serpentine-can serpentine-can-sim)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror=return-type)
endforeach()

# A wheel puts both on the environment's PATH; a plain install puts them in bin/.
if(SKBUILD)
  install(TARGETS serpentine-can serpentine-can-sim DESTINATION ${SKBUILD_SCRIPTS_DIR})
else()
  install(TARGETS serpentine-can serpentine-can-sim DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# Tests of the executable's parts (history, loop, backends): named test_controller_* and kept
# here, outside the cpp/tests glob, because they link SQLite and these sources.
if(SERPENTINE_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_executable(test_controller_executable tests/test_controller_executable.cpp)
  target_link_libraries(test_controller_executable PRIVATE serpentine_can_core GTest::gtest_main)
  target_include_directories(test_controller_executable PRIVATE ${PROJECT_SOURCE_DIR}/cpp/tests)
  target_compile_options(test_controller_executable PRIVATE -Wall -Wextra -Werror=return-type)
  gtest_discover_tests(test_controller_executable DISCOVERY_TIMEOUT 60)
  add_executable(test_teleop_executable tests/test_teleop_executable.cpp)
  target_link_libraries(test_teleop_executable PRIVATE serpentine_can_core GTest::gtest_main)
  target_include_directories(test_teleop_executable PRIVATE ${PROJECT_SOURCE_DIR}/cpp/tests)
  target_compile_options(test_teleop_executable PRIVATE -Wall -Wextra -Werror=return-type)
  gtest_discover_tests(test_teleop_executable DISCOVERY_TIMEOUT 60)
endif()
