// SPDX-License-Identifier: MIT
// Entry point of coconav_bench: every benchmarks/*.cpp registers its benchmarks; run with
// --benchmark_filter=... to select, --benchmark_repetitions=N for medians (docs/performance.md).
#include <benchmark/benchmark.h>

BENCHMARK_MAIN();
