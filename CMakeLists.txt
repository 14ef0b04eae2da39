cmake_minimum_required(VERSION 3.18)
project(serpentine VERSION 0.1.0 LANGUAGES CXX)

# The library is header-only; everything else is optional and switched by these options.
option(SERPENTINE_BUILD_TESTS "Build the gtest suite" OFF)
option(SERPENTINE_BUILD_PYTHON "Build the Python module serpentine._core" OFF)
option(SERPENTINE_BUILD_EXECUTABLES "Build the command-line executables" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

# System Eigen (libeigen3-dev) when present, else the copy the cmeel-eigen wheel installs
# (a build requirement of the Python package); never downloaded at configure time.
find_package(Eigen3 3.3 QUIET NO_MODULE)
if(NOT Eigen3_FOUND)
  find_package(Python 3.9 COMPONENTS Interpreter)
  if(Python_Interpreter_FOUND)
    execute_process(COMMAND ${Python_EXECUTABLE} -m cmeel cmake
      OUTPUT_VARIABLE cmeel_prefix OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    list(APPEND CMAKE_PREFIX_PATH ${cmeel_prefix})
  endif()
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()

# toml++ (Debian libtomlplusplus-dev, header-only) reads the manipulator description files.
find_package(tomlplusplus 3 QUIET CONFIG)
if(NOT tomlplusplus_FOUND)
  message(FATAL_ERROR "toml++ 3 not found: install libtomlplusplus-dev (Debian, header-only), which "
    "serpentine uses to read manipulator description files (arm.toml)")
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

add_library(serpentine INTERFACE)
add_library(serpentine::serpentine ALIAS serpentine)
target_include_directories(serpentine INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(serpentine INTERFACE Eigen3::Eigen tomlplusplus::tomlplusplus)
target_compile_features(serpentine INTERFACE cxx_std_17)

if(SERPENTINE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(cpp/tests)
endif()

if(SERPENTINE_BUILD_PYTHON)
  add_subdirectory(cpp/src/python)
endif()
add_subdirectory(bench)  # benchmarks: off unless SERPENTINE_BUILD_BENCH (bench/CMakeLists.txt)

if(SERPENTINE_BUILD_EXECUTABLES AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/can/CMakeLists.txt)
  add_subdirectory(cpp/src/can)
endif()

# Installing the C++ library is for find_package(serpentine) users; a wheel build skips it.
if(NOT SKBUILD)
  install(TARGETS serpentine EXPORT serpentineTargets)
  install(DIRECTORY cpp/include/serpentine DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  set(config_dir ${CMAKE_INSTALL_LIBDIR}/cmake/serpentine)
  install(EXPORT serpentineTargets NAMESPACE serpentine:: DESTINATION ${config_dir})
  configure_package_config_file(cmake/serpentineConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/serpentineConfig.cmake INSTALL_DESTINATION ${config_dir})
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/serpentineConfigVersion.cmake
    COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/serpentineConfig.cmake
    ${CMAKE_CURRENT_BINARY_DIR}/serpentineConfigVersion.cmake DESTINATION ${config_dir})
endif()
