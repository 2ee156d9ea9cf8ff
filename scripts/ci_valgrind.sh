#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Valgrind memcheck of the quickstart example (the full reference composition, Ceres included):
# builds it in its own directory (RelWithDebInfo) and fails on any memory error or leak.
# Usage: scripts/ci_valgrind.sh
# Env:   COCONAV_VALGRIND_BUILD_DIR  build directory (default build/valgrind)
#        COCONAV_VALGRIND_EXE        an already built quickstart to check instead of building one
#                                    (.ci/run passes the one scripts/test.sh built)
#        COCONAV_JOBS                parallel build jobs (default 2)
set -euo pipefail
cd "$(dirname "$0")/.."

build="${COCONAV_VALGRIND_BUILD_DIR:-build/valgrind}"
jobs="${COCONAV_JOBS:-2}"
command -v valgrind >/dev/null || { echo "valgrind not found" >&2; exit 2; }
exe="${COCONAV_VALGRIND_EXE:-}"
if [ -z "$exe" ]; then
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCOCONAV_BUILD_TESTS=OFF \
    -DCOCONAV_BUILD_BENCHMARKS=OFF -DCOCONAV_BUILD_EXAMPLES=ON -DCOCONAV_INSTALL=OFF >/dev/null
  cmake --build "$build" -j "$jobs" --target quickstart
  exe="$build/examples/quickstart"
else
  [ -x "$exe" ] || { echo "COCONAV_VALGRIND_EXE=$exe is not an executable" >&2; exit 2; }
  mkdir -p "$build"
fi
log="$build/valgrind_quickstart.log"
# --error-exitcode=1 makes a memory error exit 1, which is also the quickstart's own exit code
# when it misses its goal (it runs ~50x slower under valgrind, so the solver's wall-clock budget
# yields rougher iterates). The log decides: memory errors or definite/indirect leaks fail.
set +e
valgrind --tool=memcheck --error-exitcode=1 --leak-check=full \
  --show-leak-kinds=definite,indirect --errors-for-leak-kinds=definite,indirect \
  --track-origins=yes --log-file="$log" "$exe" > "$build/quickstart.out"
rc=$?
set -e
grep -E "ERROR SUMMARY|definitely lost|indirectly lost" "$log" || true
if grep -q "ERROR SUMMARY: 0 errors" "$log"; then
  [ "$rc" -eq 0 ] || echo "note: quickstart exited $rc under valgrind ($(tail -n 1 "$build/quickstart.out")); no memory error"
  echo "valgrind: quickstart clean"
else
  echo "valgrind: quickstart FAILED (log: $log)" >&2
  tail -n 60 "$log" >&2
  exit 1
fi
