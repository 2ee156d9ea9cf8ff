#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Builds CoCoNav (Release, C++17 unless COCONAV_CXX_STANDARD is set) and runs every unit test.
# Usage: scripts/test.sh            (build dir: build/test-cxx17)
#        COCONAV_CXX_STANDARD=20 scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh
std="${COCONAV_CXX_STANDARD:-17}"
build="${COCONAV_BUILD_DIR:-build/test-cxx${std}}"
jobs="${COCONAV_JOBS:-$(nproc)}"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DCOCONAV_CXX_STANDARD="$std" ${COCONAV_CMAKE_ARGS:-}
cmake --build "$build" -j "$jobs"
ctest --test-dir "$build" --output-on-failure -j "$jobs"
