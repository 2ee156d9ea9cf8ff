// SPDX-License-Identifier: MIT
//
// Checks that CoCoNavPlanner<Unicycle>::step() performs no heap allocation in steady state:
// after 50 warm-up cycles, 1000 cycles through a schedule that visits every path of Algorithm 1
// (certified nominal, contingency, braking with and without a certified action), with a moving
// crowd whose tracks are born, end and have their ids reused, a rejected (NaN) observation, a
// non-increasing time stamp and an unusable solver. The global operator new/delete are replaced
// by counting versions. Exit code 1 on any allocation or when a path was not visited.
//
// To find an allocation: COCONAV_ALLOC_BACKTRACE=1 prints a backtrace for each one counted
// (or break on counted_alloc in gdb).

#include <execinfo.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <random>
#include <vector>

#include "coconav/models/unicycle.hpp"
#include "coconav/planner.hpp"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
bool g_backtrace = false;
thread_local bool t_in_backtrace = false;

void* counted_alloc(std::size_t size, std::size_t align) {
  if (g_counting.load(std::memory_order_relaxed) && !t_in_backtrace) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
    if (g_backtrace) {
      t_in_backtrace = true;
      void* frames[32];
      const int n = backtrace(frames, 32);
      std::fprintf(stderr, "allocation of %zu bytes:\n", size);
      backtrace_symbols_fd(frames, n, STDERR_FILENO);
      t_in_backtrace = false;
    }
  }
  if (size == 0) size = 1;
  void* p = nullptr;
  if (align <= alignof(std::max_align_t)) {
    p = std::malloc(size);
  } else if (posix_memalign(&p, align, size) != 0) {
    p = nullptr;
  }
  return p;
}

// Out of line so that GCC does not pair an inlined malloc with an inlined free across the
// replaced operators (-Wmismatched-new-delete false positive).
__attribute__((noinline)) void counted_free(void* p) noexcept { std::free(p); }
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
void operator delete(void* p) noexcept { counted_free(p); }
void operator delete[](void* p) noexcept { counted_free(p); }
void operator delete(void* p, std::size_t) noexcept { counted_free(p); }
void operator delete[](void* p, std::size_t) noexcept { counted_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { counted_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { counted_free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { counted_free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { counted_free(p); }

namespace coconav {
namespace {

/// Pedestrians walking straight lines around the robot; a pedestrian farther than 7 m from the
/// robot is replaced by one entering on the far side with a new id (death + birth). Every
/// 97th replacement reuses the id of the pedestrian it replaces (id reuse after a gap is
/// exercised by the absent frames of the schedule as well). No allocation after construction.
class Crowd {
 public:
  explicit Crowd(int capacity) : gen_(7u) {
    walkers_.resize(static_cast<std::size_t>(capacity));
    for (Walker& w : walkers_) spawn(w, Vec2::Zero(), /*inside=*/true);
  }

  void advance(const Vec2& robot, double dt) {
    for (Walker& w : walkers_) {
      w.p += w.v * dt;
      if ((w.p - robot).norm() > 7.0) spawn(w, robot, false);
    }
  }

  /// Writes the first `n` pedestrians into `out` (resized within its reserved capacity).
  void observe(int n, std::vector<PedestrianObservation>& out) const {
    out.resize(static_cast<std::size_t>(n));
    for (int j = 0; j < n; ++j) {
      const Walker& w = walkers_[static_cast<std::size_t>(j)];
      out[static_cast<std::size_t>(j)] = PedestrianObservation{w.id, w.p, 0.25};
    }
  }

 private:
  struct Walker {
    Vec2 p = Vec2::Zero(), v = Vec2::Zero();
    TrackId id = 0;
  };
  void spawn(Walker& w, const Vec2& robot, bool inside) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double a = 2.0 * M_PI * u(gen_);
    const double r = inside ? 1.5 + 5.0 * u(gen_) : 6.9;
    w.p = robot + r * Vec2(std::cos(a), std::sin(a));
    const double b = 2.0 * M_PI * u(gen_);
    const Vec2 aim = robot + 2.0 * u(gen_) * Vec2(std::cos(b), std::sin(b));
    w.v = (0.6 + 0.8 * u(gen_)) * (aim - w.p).normalized();
    if (w.id == 0 || ++births_ % 97 != 0) w.id = next_id_++;
  }

  std::mt19937 gen_;
  std::vector<Walker> walkers_;
  TrackId next_id_ = 1;
  long births_ = 0;
};

// `evasive`: the measured option SafetyFilterConfig::evasive_continuations on top of the
// defaults (its continuations reuse the filter's scratch roll-out). `unscaled`: the defaults
// without per-pedestrian scales (PlannerConfig::acceleration_scale_s2pm = 0, the paper's).
// `lattice`: the MPC's lattice of initial guesses (SoftMpcConfig::lattice_levels).
int run(bool evasive, bool unscaled = false, bool lattice = false) {
  using Planner = CoCoNavPlanner<Unicycle>;
  g_backtrace = std::getenv("COCONAV_ALLOC_BACKTRACE") != nullptr;
  const Unicycle robot;
  PlannerConfig cfg;  // defaults: H = 12, 64 tracks, 150 us MPC budget, 50 ms deadline
  cfg.filter.evasive_continuations = evasive;
  if (unscaled) cfg.acceleration_scale_s2pm = 0.0;
  if (lattice) {
    cfg.mpc.lattice_levels = 3;
    cfg.mpc.lattice_split_steps = 4;
  }
  std::printf("%s%s%s\n", evasive ? "defaults + evasive continuations" : "defaults",
              unscaled ? " without pedestrian scales" : "",
              lattice ? " + MPC lattice of initial guesses" : "");
  Planner planner(robot, ConstantVelocityPredictor{}, cfg);
  Crowd crowd(40);
  std::vector<PedestrianObservation> seen;
  seen.reserve(64);
  StaticObstacles obstacles;
  obstacles.discs.push_back({Vec2(3.0, 1.2), 0.3});
  obstacles.segments.push_back({Vec2(-2.0, -3.0), Vec2(12.0, -3.0)});

  Planner::Input in;
  in.pedestrians = &seen;
  in.obstacles = &obstacles;
  in.state << 0.0, 0.0, 0.0, 0.0, 0.0;
  in.reference.desired_speed_mps = 0.8;
  Vec2 goal(10.0, 0.0);
  double t = 0.0;
  constexpr int kWarmup = 50, kCounted = 1000;
  int modes[3] = {0, 0, 0};
  int certified = 0, uncertified = 0, no_certified = 0, exceptions = 0, solver_unusable = 0;
  int time_rejected = 0, rejected_obs = 0;
  long allocations_at_start = 0;
  for (int k = 0; k < kWarmup + kCounted; ++k) {
    if (k == kWarmup) {
      allocations_at_start = g_allocations.load();
      g_counting.store(true);
    }
    // Schedule, in blocks of 40 cycles: dense crowd (brakes), empty scene (certified nominal),
    // crowd outside the relevance radius, solver failures without pedestrians (contingency),
    // and a medium crowd with a NaN observation and a repeated time stamp.
    const int block = (k / 40) % 5;
    const int phase = k % 40;
    int n = 0;
    planner.nominal_planner().force_failure_for_testing(false);
    switch (block) {
      case 0:
        n = 24;
        break;
      case 1:
        n = 0;
        break;
      case 2:
        n = 4;
        break;
      case 3:
        n = 0;
        planner.nominal_planner().force_failure_for_testing(phase % 2 == 0);
        break;
      default:
        n = 12;
        break;
    }
    crowd.observe(n, seen);
    if (block == 2) {  // walkers moved beyond the relevance radius, still tracked
      for (PedestrianObservation& o : seen) {
        const Vec2 d = o.position - in.state.head<2>();
        o.position = in.state.head<2>() + (6.0 + 0.1 * static_cast<double>(o.id % 7)) *
                                              (d.norm() > 1e-9 ? Vec2(d.normalized()) : Vec2(1, 0));
      }
    }
    if (block == 4 && phase == 10 && n > 0) seen[0].position.x() = std::nan("");
    t += (block == 4 && phase == 20) ? 0.0 : robot.dt();  // one repeated time stamp
    in.time_s = t;
    in.reference.goal = goal;
    const Planner::Report& r = planner.step(in);
    if (k >= kWarmup) {
      ++modes[static_cast<int>(r.mode)];
      (r.nominal.certified ? certified : uncertified) += 1;
      no_certified += r.no_certified_action ? 1 : 0;
      exceptions += r.perception_exception ? 1 : 0;
      solver_unusable += r.faults.solver_unusable ? 1 : 0;
      time_rejected += r.faults.time_rejected ? 1 : 0;
      rejected_obs += r.faults.observations_rejected > 0 ? 1 : 0;
    }
    Eigen::Matrix<double, 5, 1> next;
    robot.step(in.state.data(), r.command.data(), next.data());
    in.state = next;
    if ((in.state.head<2>() - goal).norm() < 0.5) goal = goal.x() > 5.0 ? Vec2(0, 0) : Vec2(10, 0);
    crowd.advance(in.state.head<2>(), robot.dt());
  }
  g_counting.store(false);
  const long allocations = g_allocations.load() - allocations_at_start;

  std::printf(
      "cycles %d: nominal %d contingency %d braking %d | nominal certified %d uncertified %d | "
      "N_k %d B_k %d solver unusable %d time rejected %d observation rejected %d\n",
      kCounted, modes[0], modes[1], modes[2], certified, uncertified, no_certified, exceptions,
      solver_unusable, time_rejected, rejected_obs);
  std::printf("heap allocations in %d steady-state cycles: %ld\n", kCounted, allocations);
  int failures = 0;
  if (allocations != 0) {
    std::printf("FAIL: step() allocated (rerun with COCONAV_ALLOC_BACKTRACE=1)\n");
    ++failures;
  }
  const bool visited = modes[0] > 0 && modes[1] > 0 && modes[2] > 0 && certified > 0 &&
                       uncertified > 0 && no_certified > 0 && no_certified < kCounted &&
                       exceptions > 0 && solver_unusable > 0 && time_rejected > 0 &&
                       rejected_obs > 0;
  if (!visited) {
    std::printf("FAIL: the schedule did not visit every path\n");
    ++failures;
  }
  std::printf(failures == 0 ? "PASS\n" : "FAIL\n");
  return failures == 0 ? 0 : 1;
}

}  // namespace
}  // namespace coconav

int main() {
  return coconav::run(false) | coconav::run(true) | coconav::run(false, true) |
         coconav::run(false, false, true);
}
