# serpentine-can (the plan executor on SocketCAN / an fd / in-process drives) and
# serpentine-can-sim (simulated drives on the far end of an fd). Both need SQLite for the
# history; without it they are skipped, the rest of the project builds as before.
find_package(SQLite3 QUIET)
if(NOT SQLite3_FOUND)
  message(WARNING "SQLite3 not found (Debian: apt-get install libsqlite3-dev): "
                  "serpentine-can and serpentine-can-sim are not built")
  return()
endif()
find_package(Threads REQUIRED)
# CMake 4 names the target SQLite3::SQLite3; older versions only SQLite::SQLite3.
if(TARGET SQLite3::SQLite3)
  set(sqlite_target SQLite3::SQLite3)
else()
  set(sqlite_target SQLite::SQLite3)
endif()

add_library(serpentine_can_core STATIC bus.cpp history.cpp runner.cpp cli.cpp probe_cli.cpp)
target_include_directories(serpentine_can_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(serpentine_can_core PUBLIC serpentine::serpentine ${sqlite_target} Threads::Threads)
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
endif()
