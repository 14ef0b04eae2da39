#!/usr/bin/env bash
# The one test command (README "Tests"; .ci/run calls it): installs what is missing, builds and
# runs the gtest suite, proves find_package(serpentine) works from an install, installs the
# Python package into .venv and runs pytest, then checks formatting and lint.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
build=${SERPENTINE_BUILD_DIR:-$root/build}
jobs=${SERPENTINE_JOBS:-2}

step() { printf '\n== %s\n' "$*"; }

step "system packages (Eigen, GoogleTest, SQLite, OpenSSL, toml++, CLI11, nlohmann/json, clang-format, Chromium)"
need=()
[ -f /usr/include/eigen3/Eigen/Core ] || need+=(libeigen3-dev)
[ -f /usr/include/gtest/gtest.h ] || need+=(libgtest-dev)
[ -f /usr/include/sqlite3.h ] || need+=(libsqlite3-dev)  # the history of serpentine-can
[ -f /usr/include/openssl/evp.h ] || need+=(libssl-dev)  # the history's SHA-256 of the plan (libcrypto)
[ -f /usr/include/CLI/CLI.hpp ] || need+=(libcli11-dev)  # the argv of serpentine-can and serpentine-can-sim
[ -f /usr/include/nlohmann/json.hpp ] || need+=(nlohmann-json3-dev)  # the teleop input log
[ -f /usr/include/toml++/toml.h ] || need+=(libtomlplusplus-dev)  # manipulator description files
command -v clang-format >/dev/null || need+=(clang-format)
command -v cmake >/dev/null || need+=(cmake)
command -v chromium >/dev/null || need+=(chromium)  # headless, for the browser test of serpentine view
if [ ${#need[@]} -gt 0 ]; then
  sudo=""; [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${need[@]}" >/dev/null
fi
echo "ok"

step "Python environment (.venv)"
[ -x .venv/bin/python ] || python3 -m venv .venv
py=$root/.venv/bin/python
"$py" -m pip install -q --upgrade pip
"$py" -m pip install -q ninja ruff
export PATH="$root/.venv/bin:$PATH"

step "C++: build and run the gtest suite"
cmake -S . -B "$build/cpp" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSERPENTINE_BUILD_TESTS=ON \
  -DCMAKE_INSTALL_PREFIX="$build/install" >/dev/null
cmake --build "$build/cpp" -j "$jobs"
ctest --test-dir "$build/cpp" --output-on-failure -j "$jobs"

step "C++: a consumer project finds the installed library with find_package(serpentine)"
cmake --install "$build/cpp" >/dev/null
cmake -S examples/consumer -B "$build/consumer" -G Ninja -DCMAKE_PREFIX_PATH="$build/install" >/dev/null
cmake --build "$build/consumer"
"$build/consumer/serpentine_consumer"

step "Python: pip install . and pytest"
"$py" -m pip install -q ".[test]"
"$py" -m pytest -q tests

step "format and lint"
ruff check .
ruff format --check .
git ls-files '*.hpp' '*.cpp' | xargs clang-format --dry-run -Werror
echo "ok"
