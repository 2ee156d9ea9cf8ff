#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# clang-tidy-14 with the repository's .clang-tidy (every finding is an error).
# Default scope: every public header (Eigen-only and Ceres-dependent), analysed through the
# generated translation unit tests/headers' all.cpp, which includes them all (one parse of
# Eigen and Ceres instead of one per header keeps the run to about a minute on 2 cores).
# Diagnostics are reported for headers under include/coconav only (HeaderFilterRegex).
# COCONAV_TIDY_SCOPE=all instead runs on every translation unit of the build (tests, examples;
# slow: several seconds of CPU per file).
# Only configures (no build): compile_commands.json and the generated TUs come from CMake.
# Usage: scripts/ci_tidy.sh      (build dir: build/tidy, COCONAV_TIDY_BUILD_DIR to change)
set -euo pipefail
cd "$(dirname "$0")/.."
tidy="${CLANG_TIDY:-clang-tidy-14}"
command -v "$tidy" >/dev/null || { echo "$tidy not found (apt-get install clang-tidy-14)" >&2; exit 1; }
build="${COCONAV_TIDY_BUILD_DIR:-build/tidy}"
jobs="${COCONAV_JOBS:-$(nproc)}"
scope="${COCONAV_TIDY_SCOPE:-headers}"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_EXPORT_COMPILE_COMMANDS=ON \
  -DCOCONAV_BUILD_TESTS=ON -DCOCONAV_BUILD_EXAMPLES=ON -DCOCONAV_BUILD_BENCHMARKS=OFF \
  ${COCONAV_CMAKE_ARGS:-} >"$build.configure.log" 2>&1 || { cat "$build.configure.log"; exit 1; }
if [ "$scope" = all ]; then
  mapfile -t files < <(sed -nE 's/^ *"file": "(.*)",?$/\1/p' "$build/compile_commands.json" |
    LC_ALL=C sort -u)
else
  files=("$build/tests/headers/tu/all.cpp")
  [ -f "${files[0]}" ] || { echo "missing ${files[0]} (header tests not generated?)" >&2; exit 1; }
  echo "tidy: $(grep -c '^#include' "${files[0]}") public headers through ${files[0]}"
fi
log="$(mktemp /tmp/coconav-tidy.XXXXXX)"
trap 'rm -f "$log"' EXIT
rc=0
printf '%s\n' "${files[@]}" | xargs -P "$jobs" -n 1 "$tidy" -p "$build" --quiet >"$log" 2>&1 || rc=$?
# Each finding once (a header reached from several TUs reports the same line each time).
mapfile -t findings < <(grep -E '^/.*:[0-9]+:[0-9]+: (warning|error): ' "$log" | LC_ALL=C sort -u)
if [ "$rc" -ne 0 ] || [ ${#findings[@]} -gt 0 ]; then
  if [ ${#findings[@]} -gt 0 ]; then
    printf '%s\n' "${findings[@]}"
    echo "tidy: ${#findings[@]} findings in ${#files[@]} translation units" >&2
  else
    cat "$log" >&2
    echo "tidy: clang-tidy failed (exit $rc)" >&2
  fi
  exit 1
fi
echo "tidy: OK (${#files[@]} translation units)"
