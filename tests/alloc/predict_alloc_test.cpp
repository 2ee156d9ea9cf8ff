// SPDX-License-Identifier: MIT
//
// Checks that the shipped predictors (constant velocity, social force, Helbing-Molnar,
// learned) allocate nothing per call after construction: 1000 calls each on a moving crowd
// whose tracks are born, end and reach different history lengths, at dt = 0.2 s and 0.4 s,
// with the robot and static obstacles set for the social-force and Helbing-Molnar predictors.
// malloc/calloc/realloc/free are replaced (not only operator new) so that Eigen's own
// aligned_malloc is counted too. Exit code 1 on any allocation. Links no Ceres.

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "coconav/core/track_history.hpp"
#include "coconav/predict/constant_velocity.hpp"
#include "coconav/predict/helbing_molnar.hpp"
#include "coconav/predict/learned.hpp"
#include "coconav/predict/social_force.hpp"

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
}

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
void count() {
  if (g_counting.load(std::memory_order_relaxed))
    g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void* malloc(std::size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(std::size_t a, std::size_t b) {
  count();
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) {
  count();
  return __libc_realloc(p, n);
}
void* aligned_alloc(std::size_t align, std::size_t n) {
  count();
  return __libc_memalign(align, n);
}
int posix_memalign(void** out, std::size_t align, std::size_t n) {
  count();
  *out = __libc_memalign(align, n);
  return *out ? 0 : 12;
}
void free(void* p) { __libc_free(p); }
}

namespace {

constexpr int kHorizon = 12;
constexpr int kCapacity = 64;

/// Runs `predictor` over 1050 steps of a crowd of up to 40 pedestrians with births and deaths;
/// counts allocations over the last 1000. Returns the count (and -1 when a call failed).
template <class P>
long measure(P& predictor, double dt, int history_length) {
  coconav::TrackHistory tracks(coconav::TrackHistoryConfig{history_length, kCapacity});
  coconav::Forecast out(kHorizon, kCapacity);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<coconav::PedestrianObservation> frame;
  frame.reserve(64);
  std::vector<coconav::Vec2> vel(1000);
  for (auto& v : vel) v = coconav::Vec2(u(rng), u(rng));
  g_allocations = 0;
  bool ok = true;
  for (int k = 0; k < 1050; ++k) {
    if (k == 50) g_counting = true;
    frame.clear();
    for (int i = 0; i < 40; ++i) {
      const int id = i + 40 * (((k + 7 * i) / 60) % 20);  // each id lives 60 steps
      if ((k + 3 * i) % 97 == 0) continue;                // occasional missed detection
      coconav::PedestrianObservation o;
      o.id = id;
      o.position =
          coconav::Vec2(std::fmod(0.1 * i + dt * k * vel[static_cast<std::size_t>(id)].x(), 10.0),
                        0.3 * i + dt * k * vel[static_cast<std::size_t>(id)].y());
      frame.push_back(o);
    }
    tracks.update(k, frame);
    out.clear();
    ok = predictor(tracks, out) && ok;
    for (int j = 0; j < out.size(); ++j)
      for (int tau = 1; tau <= kHorizon; ++tau) ok = ok && out.at(j, tau).allFinite();
  }
  g_counting = false;
  return ok ? g_allocations.load() : -1;
}

}  // namespace

int main() {
  std::string weights = __FILE__;
  weights = weights.substr(0, weights.find_last_of('/')) + "/../../data/predictors/learned_mlp.txt";
  int failures = 0;
  const auto report = [&](const char* name, long n) {
    std::printf("%-40s %s (%ld allocations)\n", name, n == 0 ? "ok" : "FAILED", n);
    failures += n == 0 ? 0 : 1;
  };
  coconav::StaticObstacles obstacles;
  obstacles.discs.push_back(coconav::DiscObstacle{coconav::Vec2(2.0, 3.0), 0.5});
  obstacles.segments.push_back(
      coconav::SegmentObstacle{coconav::Vec2(-5, -1), coconav::Vec2(5, -1)});
  coconav::Rollout rollout;
  rollout.resize(kHorizon, 5, 2);
  for (int t = 0; t <= kHorizon; ++t)
    rollout.positions[static_cast<std::size_t>(t)] = coconav::Vec2(0.1 * t, 2.0);
  for (double dt : {0.2, 0.4}) {
    const int L = dt < 0.3 ? 16 : 8;
    coconav::ConstantVelocityPredictor cv(coconav::ConstantVelocityConfig{L, kHorizon});
    report(dt < 0.3 ? "constant velocity, dt 0.2" : "constant velocity, dt 0.4",
           measure(cv, dt, L));

    coconav::SocialForceConfig sc;
    sc.history_length = L;
    sc.dt_s = dt;
    sc.max_pedestrians = kCapacity;
    sc.ped_strength_mps2 = 1.0;
    coconav::SocialForcePredictor sf(sc);
    sf.set_obstacles(&obstacles);
    sf.set_robot_state(coconav::Vec2(0.0, 1.0), coconav::Vec2(0.4, 0.0));
    report(dt < 0.3 ? "social force (robot state), dt 0.2" : "social force (robot state), dt 0.4",
           measure(sf, dt, L));
    sf.set_robot_rollout(rollout, 1);
    report(dt < 0.3 ? "social force (roll-out), dt 0.2" : "social force (roll-out), dt 0.4",
           measure(sf, dt, L));

    coconav::HelbingMolnarConfig hc;
    hc.dt_s = dt;
    hc.max_pedestrians = kCapacity;
    hc.robot_v0_m2ps2 = 2.1;
    coconav::HelbingMolnarPredictor hm(hc);
    hm.set_obstacles(&obstacles);
    hm.set_robot_state(coconav::Vec2(0.0, 1.0), coconav::Vec2(0.4, 0.0));
    hm.set_robot_state(coconav::Vec2(0.1, 1.0), coconav::Vec2(0.4, 0.0));
    hm.set_robot_state(coconav::Vec2(0.2, 1.0), coconav::Vec2(0.4, 0.0));
    report(dt < 0.3 ? "Helbing-Molnar (robot), dt 0.2" : "Helbing-Molnar (robot), dt 0.4",
           measure(hm, dt, L));

    coconav::LearnedPredictorConfig lc;
    lc.dt_s = dt;
    lc.max_pedestrians = kCapacity;
    lc.online_blend = false;  // the network alone
    coconav::LearnedPredictor learned(lc, weights);
    report(dt < 0.3 ? "learned, dt 0.2" : "learned, dt 0.4", measure(learned, dt, L));
    lc.online_blend = true;
    coconav::LearnedPredictor online(lc, weights);
    report(dt < 0.3 ? "learned, online blend, dt 0.2" : "learned, online blend, dt 0.4",
           measure(online, dt, L));
  }
  // The counter itself must work: a vector growth while counting is seen.
  g_allocations = 0;
  g_counting = true;
  std::vector<double>* grown = new std::vector<double>(100, 1.0);
  g_counting = false;
  const long probe = g_allocations.load();
  delete grown;
  // So must an Eigen dynamic matrix (Eigen allocates through malloc, not operator new).
  g_allocations = 0;
  g_counting = true;
  {
    Eigen::MatrixXd m(40, 40);
    m.setZero();
  }
  g_counting = false;
  const long eigen_probe = g_allocations.load();
  if (eigen_probe == 0) {
    std::printf("allocation counter misses Eigen's allocations\n");
    ++failures;
  }
  if (probe == 0) {
    std::printf("allocation counter does not count\n");
    ++failures;
  }
  return failures == 0 ? 0 : 1;
}
