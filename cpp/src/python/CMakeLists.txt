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
target_link_libraries(_core PRIVATE serpentine::serpentine)
# nlohmann/json (the teleop input log): the system's (nlohmann-json3-dev) when present, else the
# headers of the nlohmann-json wheel (a build requirement of the Python package).
find_package(nlohmann_json 3 QUIET)
if(nlohmann_json_FOUND)
  target_link_libraries(_core PRIVATE nlohmann_json::nlohmann_json)
else()
  execute_process(COMMAND ${Python_EXECUTABLE} -c
    "import nlohmann_json, os; print(os.path.join(os.path.dirname(nlohmann_json.__file__), 'include'))"
    OUTPUT_VARIABLE nlohmann_include OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE nlohmann_missing)
  if(nlohmann_missing)
    message(FATAL_ERROR "nlohmann/json not found: install nlohmann-json3-dev or pip install nlohmann-json")
  endif()
  target_include_directories(_core SYSTEM PRIVATE ${nlohmann_include})
endif()
target_compile_options(_core PRIVATE -Wall -Wextra)
install(TARGETS _core DESTINATION serpentine)
