# serpentine_history: the run history (history.cpp over SQLite, the plan's SHA-256 from OpenSSL's
# libcrypto), one library for both faces: serpentine-can links it, and so does the Python module
# (serpentine._core.history), so the schema and its writes exist once. Included by
# cpp/src/can/CMakeLists.txt and cpp/src/python/CMakeLists.txt; sets serpentine_history_FOUND.
if(TARGET serpentine_history)
  set(serpentine_history_FOUND TRUE)
  return()
endif()
set(serpentine_history_FOUND FALSE)
find_package(SQLite3 QUIET)
find_package(OpenSSL QUIET COMPONENTS Crypto)
if(NOT SQLite3_FOUND OR NOT OPENSSL_CRYPTO_LIBRARY)
  message(WARNING "the run history needs SQLite3 and OpenSSL's libcrypto "
                  "(Debian: apt-get install libsqlite3-dev libssl-dev)")
  return()
endif()
find_package(Threads REQUIRED)
# CMake 4 names the target SQLite3::SQLite3; older versions only SQLite::SQLite3.
if(TARGET SQLite3::SQLite3)
  set(sqlite_target SQLite3::SQLite3)
else()
  set(sqlite_target SQLite::SQLite3)
endif()
add_library(serpentine_history STATIC ${CMAKE_CURRENT_LIST_DIR}/history.cpp)
set_target_properties(serpentine_history PROPERTIES POSITION_INDEPENDENT_CODE ON)  # into _core too
target_include_directories(serpentine_history PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_link_libraries(serpentine_history PUBLIC serpentine::serpentine ${sqlite_target} OpenSSL::Crypto)
target_compile_options(serpentine_history PRIVATE -Wall -Wextra -Werror=return-type)
set(serpentine_history_FOUND TRUE)
