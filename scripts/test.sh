#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# test.sh — installs what is missing, builds everything (Release, Ninja, build/) and runs the
# whole test suite with CTest. Extra arguments go to ctest (e.g. -R Fk).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh test
BUILD=${BUILD_DIR:-build}
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DKIN_BUILD_TESTS=ON \
      -DKIN_BUILD_BENCH=ON -DKIN_BUILD_SERVICE=ON ${CMAKE_ARGS:-} >/dev/null
ninja -C "$BUILD" -j"$(nproc)"
cd "$BUILD"
ctest --output-on-failure -j"$(nproc)" --timeout 600 "$@"
