find_package(GTest REQUIRED)
include(GoogleTest)

# One gtest binary per concept keeps rebuilds small; every test_*.cpp here is picked up.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(source ${test_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE serpentine::serpentine GTest::gtest_main)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Werror=return-type)
  target_compile_definitions(${name} PRIVATE SERPENTINE_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endforeach()
