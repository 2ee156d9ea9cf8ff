#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Builds the libFuzzer targets with clang++-14 (ASan + UBSan + libFuzzer) in their own build
# directory and runs each for a bounded time on a copy of its seed corpus (fuzz/corpus/<t>/);
# fails on any crash, sanitizer report, leak or timeout. Crash inputs are kept in
# $build/artifacts/<target>/ (turn each one into a regression test in tests/).
# Usage: scripts/ci_fuzz.sh [target ...]     (default: every target)
# Env:   COCONAV_FUZZ_SECONDS   seconds per target (default 45; 30 for the file readers
#                               fuzz_scene, fuzz_score_csv, fuzz_results_merge,
#                               fuzz_calibration_state)
#        COCONAV_FUZZ_SEED      libFuzzer -seed (default 0: a random seed, printed in the log);
#                               .ci/run fixes it so that a CI failure can be replayed
#        COCONAV_FUZZ_BUILD_DIR build directory (default build/fuzz)
#        COCONAV_JOBS           parallel build jobs (default 2)
set -euo pipefail
cd "$(dirname "$0")/.."

seconds_of() { # target: the file readers are small parsers, half a minute covers them in CI
  case "$1" in
    fuzz_scene | fuzz_score_csv | fuzz_results_merge | fuzz_calibration_state)
      echo "${COCONAV_FUZZ_SECONDS:-30}" ;;
    *) echo "${COCONAV_FUZZ_SECONDS:-45}" ;;
  esac
}
build="${COCONAV_FUZZ_BUILD_DIR:-build/fuzz}"
jobs="${COCONAV_JOBS:-2}"
all=(fuzz_calibrator fuzz_archive fuzz_certifier fuzz_cycle fuzz_scene fuzz_score_csv
  fuzz_results_merge fuzz_calibration_state)
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=("${all[@]}")

command -v clang++-14 >/dev/null || { echo "clang++-14 not found" >&2; exit 2; }
CXX=clang++-14 cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCOCONAV_BUILD_FUZZERS=ON -DCOCONAV_BUILD_TESTS=OFF -DCOCONAV_BUILD_EXAMPLES=OFF \
  -DCOCONAV_BUILD_BENCHMARKS=OFF -DCOCONAV_INSTALL=OFF >/dev/null
cmake --build "$build" -j "$jobs" --target "${targets[@]}"

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
status=0
for t in "${targets[@]}"; do
  work="$build/corpus/$t"
  artifacts="$build/artifacts/$t"
  rm -rf "$work" && mkdir -p "$work" "$artifacts"
  cp fuzz/corpus/"$t"/* "$work"/
  seconds="$(seconds_of "$t")"
  echo "== $t: ${seconds}s"
  if ! "$build/fuzz/$t" -seed="${COCONAV_FUZZ_SEED:-0}" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=4096 \
      -print_final_stats=1 -artifact_prefix="$artifacts/" "$work" > "$build/$t.log" 2>&1; then
    echo "FAILED: $t (log: $build/$t.log, inputs: $artifacts/)" >&2
    tail -n 40 "$build/$t.log" >&2
    status=1
  else
    grep -E "^stat::number_of_executed_units|^#[0-9]+.*DONE" "$build/$t.log" | tail -n 2 || true
  fi
done
exit $status
