find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

file(GLOB binding_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
pybind11_add_module(_core ${binding_sources})
# The run history is the executable's own code (serpentine._core.history): SQLite and libcrypto.
include(${PROJECT_SOURCE_DIR}/cpp/src/can/history.cmake)
if(NOT serpentine_history_FOUND)
  message(FATAL_ERROR "serpentine._core needs SQLite3 and OpenSSL's libcrypto for the run history "
                      "(Debian: apt-get install libsqlite3-dev libssl-dev)")
endif()
target_link_libraries(_core PRIVATE serpentine::serpentine serpentine_history)
target_compile_options(_core PRIVATE -Wall -Wextra)
install(TARGETS _core DESTINATION serpentine)
