// SPDX-License-Identifier: MIT
//
// Checks that repeated SoftMpc solves with the kTiny backend perform no heap allocation after
// warm-up, and prints the median solve time and iterations at 4/12/48 pedestrians (H = 12) for
// both backends (reported, not asserted: timings belong to benchmarks). Exit code 1 on failure.

#include <time.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <vector>

#include "coconav/models/unicycle.hpp"
#include "coconav/mpc/soft_mpc.hpp"
#include "mpc/mpc_test_scenarios.hpp"

namespace {
std::atomic<long> g_allocations{0};

void* counted_alloc(std::size_t size, std::size_t align) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (size == 0) size = 1;
  void* p = nullptr;
  if (align <= alignof(std::max_align_t)) {
    p = std::malloc(size);
  } else if (posix_memalign(&p, align, size) != 0) {
    p = nullptr;
  }
  return p;
}
}  // namespace

void* operator new(std::size_t n) {
  if (void* p = counted_alloc(n, alignof(std::max_align_t))) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  if (void* p = counted_alloc(n, static_cast<std::size_t>(a))) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) { return operator new(n, a); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  return counted_alloc(n, alignof(std::max_align_t));
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  return counted_alloc(n, alignof(std::max_align_t));
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace coconav {
namespace {

double thread_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

struct Stats {
  long allocations = 0;  // during the warm solves
  int solves = 0;
  int unusable = 0;
  double median_wall_us = 0, median_cpu_us = 0, p90_wall_us = 0, median_iterations = 0;
};

/// Closed loop: episodes of 50 steps (the first, cold, solve of an episode is warm-up and not
/// counted), the robot executing u_0 of each solution among `n` pedestrians walking through
/// the scene; forecast and q storage reused (no allocation outside the MPC).
Stats run(MpcBackend backend, int n, int episodes) {
  constexpr int kH = 12;
  SoftMpcConfig cfg;
  cfg.horizon = kH;
  cfg.max_pedestrians = 48;
  cfg.backend = backend;
  cfg.time_budget_s = std::numeric_limits<double>::infinity();  // measure the full solve
  const Unicycle uni;
  SoftMpc<Unicycle> mpc(uni, cfg);
  const Forecast base = testing::crowd_forecast(kH + 60, n, 42u);
  Forecast f(kH, n);
  std::vector<double> q(kH);
  StaticObstacles obs;
  obs.discs.reserve(1);
  obs.segments.reserve(1);
  obs.discs.push_back({Vec2(3.0, 2.5), 0.3});
  obs.segments.push_back({Vec2(-1.0, -2.0), Vec2(7.0, -2.0)});
  std::vector<double> wall, cpu, iters;
  wall.reserve(static_cast<std::size_t>(episodes) * 50);
  cpu.reserve(wall.capacity());
  iters.reserve(wall.capacity());
  Stats st;
  for (int e = 0; e < episodes; ++e) {
    mpc.reset();
    double x[5] = {0.0, 0.1 * (e % 3), 0.0, 0.5, 0.0};
    for (int k = 0; k < 50; ++k) {
      f.clear();
      for (int j = 0; j < n; ++j) {
        const int id = f.add(j, 0.25);
        for (int tau = 1; tau <= kH; ++tau) f.at(id, tau) = base.at(j, tau + k);
      }
      for (int tau = 1; tau <= kH; ++tau) q[tau - 1] = 0.05 + 0.02 * tau;
      const bool counted = k > 0;
      const long a0 = g_allocations.load();
      const double c0 = thread_cpu_s();
      const MpcReport& r = mpc.solve(x, MpcReference{Vec2(6.0, 0.0), 0.8}, f, q.data(), obs);
      const double c1 = thread_cpu_s();
      const long a1 = g_allocations.load();
      if (counted) {
        st.allocations += a1 - a0;
        ++st.solves;
        if (!r.usable) ++st.unusable;
        wall.push_back(r.solve_time_s * 1e6);
        cpu.push_back((c1 - c0) * 1e6);
        iters.push_back(r.iterations);
      }
      double xn[5];
      uni.step(x, mpc.rollout().controls.col(0).data(), xn);
      std::copy(xn, xn + 5, x);
    }
  }
  st.median_wall_us = median(wall);
  st.median_cpu_us = median(cpu);
  std::sort(wall.begin(), wall.end());
  st.p90_wall_us = wall.empty() ? 0 : wall[wall.size() * 9 / 10];
  st.median_iterations = median(iters);
  return st;
}

}  // namespace
}  // namespace coconav

int main() {
  using coconav::MpcBackend;
  int failures = 0;
  for (const MpcBackend backend : {MpcBackend::kTiny, MpcBackend::kProblem}) {
    for (const int n : {4, 12, 48}) {
      const coconav::Stats s = coconav::run(backend, n, backend == MpcBackend::kTiny ? 21 : 5);
      const bool tiny = backend == MpcBackend::kTiny;
      std::printf(
          "%-8s peds %2d  solves %4d  median %7.1f us (cpu %7.1f, p90 %7.1f)  median it %4.1f  "
          "allocations %ld  unusable %d\n",
          tiny ? "kTiny" : "kProblem", n, s.solves, s.median_wall_us, s.median_cpu_us,
          s.p90_wall_us, s.median_iterations, s.allocations, s.unusable);
      if (tiny && s.allocations != 0) {
        std::printf("FAIL: kTiny allocated %ld times in %d warm solves\n", s.allocations, s.solves);
        ++failures;
      }
      if (s.unusable != 0) ++failures;
    }
  }
  std::printf(failures == 0 ? "PASS\n" : "FAIL\n");
  return failures == 0 ? 0 : 1;
}
