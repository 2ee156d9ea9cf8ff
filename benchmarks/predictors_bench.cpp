// SPDX-License-Identifier: MIT
// Cost of one forecast by each shipped predictor: n pedestrians walking through a 10 m x 10 m
// area (random positions and headings, 1.0-1.6 m/s, seeded), histories of L = 8 steps at the
// evaluation's dt = 0.2 s, H = 12. The history is built in setup; the timed loop is one call
// (clear + predict) on the same history.

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "coconav/core/track_history.hpp"
#include "coconav/core/types.hpp"
#include "coconav/predict/constant_velocity.hpp"
#include "coconav/predict/helbing_molnar.hpp"
#include "coconav/predict/learned.hpp"
#include "coconav/predict/social_force.hpp"

namespace {

constexpr double kDt = 0.2;
constexpr int kHistory = 8;
constexpr int kHorizon = 12;
constexpr int kCapacity = 64;

/// n walkers at random positions and headings, 1.0-1.6 m/s (seeded): ids 1..n, the frame of
/// their start positions and their velocities.
struct Walkers {
  std::vector<coconav::PedestrianObservation> frame;
  std::vector<coconav::Vec2> vel;
};
Walkers walkers(int n) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> pos(-5.0, 5.0), angle(-M_PI, M_PI), speed(1.0, 1.6);
  Walkers w{std::vector<coconav::PedestrianObservation>(static_cast<std::size_t>(n)),
            std::vector<coconav::Vec2>(static_cast<std::size_t>(n))};
  for (std::size_t i = 0; i < w.frame.size(); ++i) {
    w.frame[i].id = static_cast<coconav::TrackId>(i + 1);
    w.frame[i].position = coconav::Vec2(pos(rng), pos(rng));
    const double a = angle(rng);
    w.vel[i] = speed(rng) * coconav::Vec2(std::cos(a), std::sin(a));
  }
  return w;
}

coconav::TrackHistory crowd(int n) {
  coconav::TrackHistory h(coconav::TrackHistoryConfig{kHistory, kCapacity});
  Walkers w = walkers(n);
  for (int k = 0; k < kHistory; ++k) {
    for (std::size_t i = 0; i < w.frame.size(); ++i) w.frame[i].position += kDt * w.vel[i];
    h.update(k, w.frame);
  }
  return h;
}

std::string weights_path() {
  std::string here = __FILE__;
  return here.substr(0, here.find_last_of('/')) + "/../data/predictors/learned_mlp.txt";
}

template <class P>
void run(benchmark::State& state, P& predictor) {
  const coconav::TrackHistory tracks = crowd(static_cast<int>(state.range(0)));
  coconav::Forecast out(kHorizon, kCapacity);
  for (auto _ : state) {
    out.clear();
    benchmark::DoNotOptimize(predictor(tracks, out));
    benchmark::ClobberMemory();
  }
  state.counters["pedestrians"] = static_cast<double>(state.range(0));
}

void BM_PredictConstantVelocity(benchmark::State& state) {
  coconav::ConstantVelocityPredictor p(coconav::ConstantVelocityConfig{kHistory, kHorizon});
  run(state, p);
}

void BM_PredictSocialForce(benchmark::State& state) {
  coconav::SocialForceConfig c;
  c.history_length = kHistory;
  c.horizon = kHorizon;
  c.dt_s = kDt;
  c.max_pedestrians = kCapacity;
  coconav::SocialForcePredictor p(c);
  p.set_robot_state(coconav::Vec2(0.0, 0.0), coconav::Vec2(0.5, 0.0));  // robot-aware
  run(state, p);
}

void BM_PredictHelbingMolnar(benchmark::State& state) {
  coconav::HelbingMolnarConfig c;
  c.horizon = kHorizon;
  c.dt_s = kDt;
  c.max_pedestrians = kCapacity;
  c.robot_v0_m2ps2 = c.ped_v0_m2ps2;  // robot-aware: the robot in the inversion and roll-out
  coconav::HelbingMolnarPredictor p(c);
  for (int k = 0; k < 3; ++k)
    p.set_robot_state(coconav::Vec2(0.1 * k, 0.0), coconav::Vec2(0.5, 0.0));
  run(state, p);
}

// The network alone (LearnedPredictorConfig::online_blend off; the default is on, below).
void BM_PredictLearned(benchmark::State& state) {
  coconav::LearnedPredictorConfig c;
  c.horizon = kHorizon;
  c.dt_s = kDt;
  c.max_pedestrians = kCapacity;
  c.online_blend = false;
  coconav::LearnedPredictor p(c, weights_path());
  run(state, p);
}

// The online blend scores the forecasts of the last H calls on every call, so the crowd has
// to move: each iteration observes the next step of the same walkers (that update is not
// timed) and then forecasts.
void BM_PredictLearnedOnline(benchmark::State& state) {
  coconav::LearnedPredictorConfig c;
  c.horizon = kHorizon;
  c.dt_s = kDt;
  c.max_pedestrians = kCapacity;
  c.online_blend = true;
  coconav::LearnedPredictor p(c, weights_path());
  const int n = static_cast<int>(state.range(0));
  coconav::TrackHistory tracks(coconav::TrackHistoryConfig{kHistory, kCapacity});
  coconav::Forecast out(kHorizon, kCapacity);
  Walkers w = walkers(n);
  std::vector<coconav::Vec2> start(w.frame.size());
  for (std::size_t i = 0; i < start.size(); ++i) start[i] = w.frame[i].position;
  std::vector<coconav::PedestrianObservation>& frame = w.frame;
  const std::vector<coconav::Vec2>& vel = w.vel;
  std::int64_t k = 0;
  const auto observe = [&]() {
    // A slow sideways drift, so that constant velocity is not exact and the blend has errors.
    for (std::size_t i = 0; i < start.size(); ++i)
      frame[i].position =
          start[i] + (kDt * static_cast<double>(k)) * vel[i] +
          0.3 * std::sin(0.05 * static_cast<double>(k)) * coconav::Vec2(-vel[i].y(), vel[i].x());
    tracks.update(k++, frame);
  };
  for (int warm = 0; warm <= kHorizon; ++warm) {
    observe();
    out.clear();
    p(tracks, out);
  }
  for (auto _ : state) {
    state.PauseTiming();
    observe();
    out.clear();
    state.ResumeTiming();
    benchmark::DoNotOptimize(p(tracks, out));
    benchmark::ClobberMemory();
  }
  state.counters["pedestrians"] = static_cast<double>(n);
  state.counters["blend"] = p.blend();
}

}  // namespace

BENCHMARK(BM_PredictConstantVelocity)->Arg(12)->Arg(48)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PredictSocialForce)->Arg(12)->Arg(48)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PredictHelbingMolnar)->Arg(12)->Arg(48)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PredictLearned)->Arg(12)->Arg(48)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PredictLearnedOnline)->Arg(12)->Arg(48)->Unit(benchmark::kMicrosecond);
