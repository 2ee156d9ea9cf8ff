// SPDX-License-Identifier: MIT
#include "coconav/predict/learned.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace coconav {
namespace predict_learned_test {
namespace {

const std::string kWeights =
    std::string(COCONAV_TEST_DATA_DIR) + "/../../data/predictors/learned_mlp.txt";
const std::string kReference = std::string(COCONAV_TEST_DATA_DIR) + "/learned/reference.txt";

std::string read_all(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Feeds `points` (oldest first) to a fresh history as consecutive steps of track 7.
TrackHistory history_of(const std::vector<Vec2>& points, int length) {
  TrackHistory h(TrackHistoryConfig{length, 4});
  for (std::size_t k = 0; k < points.size(); ++k) {
    PedestrianObservation o;
    o.id = 7;
    o.position = points[k];
    h.update(static_cast<std::int64_t>(k), {o});
  }
  return h;
}

// The C++ inference reproduces the training framework's (torch, float32) forecasts on the
// synthetic histories the training script stored, within float32 rounding of the network.
TEST(LearnedPredictor, MatchesTrainingFrameworkOnReferenceInputs) {
  LearnedPredictorConfig c;
  c.horizon = 12;
  c.dt_s = 0.4;
  c.online_blend = false;  // the network as trained
  LearnedPredictor p(c, kWeights);
  std::ifstream in(kReference);
  ASSERT_TRUE(in) << kReference;
  std::string line, word;
  int cases = 0;
  while (std::getline(in, line) && line.rfind("cases", 0) != 0) {
  }
  std::istringstream(line) >> word >> cases;
  ASSERT_GT(cases, 20);
  int short_cases = 0;
  for (int k = 0; k < cases; ++k) {
    int n = 0;
    in >> word >> n;
    ASSERT_EQ(word, "case");
    std::vector<Vec2> obs(static_cast<std::size_t>(n));
    for (auto& v : obs) in >> v.x() >> v.y();
    std::vector<Vec2> expected(12);
    for (auto& v : expected) in >> v.x() >> v.y();
    ASSERT_TRUE(in);
    short_cases += n < 8 ? 1 : 0;
    const TrackHistory h = history_of(obs, 8);
    Forecast out(12, 4);
    ASSERT_TRUE(p(h, out));
    ASSERT_EQ(out.size(), 1);
    for (int tau = 1; tau <= 12; ++tau)
      EXPECT_LT((out.at(0, tau) - expected[static_cast<std::size_t>(tau - 1)]).norm(), 1e-4)
          << "case " << k << " tau " << tau;
  }
  EXPECT_GT(short_cases, 0);  // the masked (short-history) path is covered too
}

// At dt = 0.2 s the history is resampled to the 0.4 s grid: a history at 0.2 s that contains
// the 0.4 s points gives the same network input, so the forecast at tau = 2k (0.2 s) equals the
// one at k (0.4 s), and the odd steps lie halfway in between.
TEST(LearnedPredictor, ResamplesAPlannerAtAnotherStep) {
  std::vector<Vec2> fine;
  for (int k = 0; k < 15; ++k) {
    const double t = 0.2 * k;
    fine.emplace_back(1.2 * t + 0.05 * t * t, 0.3 * t - 0.08 * t * t);
  }
  std::vector<Vec2> coarse;
  for (int k = 0; k < 15; k += 2) coarse.push_back(fine[static_cast<std::size_t>(k)]);
  LearnedPredictorConfig c04;
  c04.horizon = 6;
  c04.dt_s = 0.4;
  LearnedPredictorConfig c02 = c04;
  c02.horizon = 12;
  c02.dt_s = 0.2;
  LearnedPredictor p04(c04, kWeights), p02(c02, kWeights);
  Forecast f04(6, 4), f02(12, 4);
  ASSERT_TRUE(p04(history_of(coarse, 8), f04));
  ASSERT_TRUE(p02(history_of(fine, 16), f02));
  for (int k = 1; k <= 6; ++k) {
    EXPECT_LT((f02.at(0, 2 * k) - f04.at(0, k)).norm(), 1e-12) << k;
    const Vec2 before = k == 1 ? fine.back() : f04.at(0, k - 1);
    EXPECT_LT((f02.at(0, 2 * k - 1) - 0.5 * (before + f04.at(0, k))).norm(), 1e-12) << k;
  }
}

TEST(LearnedPredictor, ShortAndSingleHistories) {
  LearnedPredictorConfig c;
  c.dt_s = 0.2;
  LearnedPredictor p(c, kWeights);
  // The planner's default L = 8 at 0.2 s: 4 points on the network grid, all finite.
  std::vector<Vec2> pts;
  for (int k = 0; k < 8; ++k) pts.emplace_back(0.25 * k, 0.0);
  Forecast out(12, 4);
  ASSERT_TRUE(p(history_of(pts, 8), out));
  for (int tau = 1; tau <= 12; ++tau) EXPECT_TRUE(out.at(0, tau).allFinite());
  // Walking along +x at 1.25 m/s: the forecast keeps going roughly that way (2.4 s -> ~3 m).
  EXPECT_GT(out.at(0, 12).x() - pts.back().x(), 1.5);
  EXPECT_LT(out.at(0, 12).x() - pts.back().x(), 4.5);
  // One point: no velocity known, the pedestrian stands.
  out.clear();
  ASSERT_TRUE(p(history_of({Vec2(3.0, -1.0)}, 8), out));
  for (int tau = 1; tau <= 12; ++tau) EXPECT_EQ(out.at(0, tau), Vec2(3.0, -1.0));
}

TEST(LearnedPredictor, ContractFailures) {
  LearnedPredictor p(LearnedPredictorConfig{}, kWeights);
  const TrackHistory h = history_of({Vec2(0, 0), Vec2(0.4, 0)}, 8);
  Forecast wrong(11, 4);
  EXPECT_FALSE(p(h, wrong));
  EXPECT_TRUE(wrong.empty());
  Forecast full(12, 0);
  EXPECT_FALSE(p(h, full));
}

std::string shipped() { return read_all(kWeights); }

void expect_config_error(const std::string& text, const std::string& needle) {
  std::istringstream in(text);
  try {
    detail::parse_learned_weights(in, "test.txt");
    ADD_FAILURE() << "no error for a file expecting '" << needle << "'";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "LearnedPredictor::weights");
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("test.txt"), std::string::npos) << e.what();
  }
}

TEST(LearnedPredictor, BadWeightFilesAreConfigErrors) {
  const std::string good = shipped();
  ASSERT_FALSE(good.empty());
  {
    std::istringstream in(good);
    EXPECT_NO_THROW(detail::parse_learned_weights(in, "good"));
  }
  expect_config_error("hello world\n", "bad header");
  expect_config_error(good.substr(0, good.size() / 2), "truncated");
  const auto end = good.rfind("end");
  expect_config_error(good.substr(0, end), "missing 'end'");
  // One more observed step than the first layer was trained for.
  std::string wrong_obs = good;
  const auto obs_at = wrong_obs.find("obs_steps ");
  ASSERT_NE(obs_at, std::string::npos);
  const auto obs_end = wrong_obs.find('\n', obs_at);
  const int obs_steps = std::stoi(wrong_obs.substr(obs_at + 10, obs_end - obs_at - 10));
  wrong_obs.replace(obs_at, obs_end - obs_at, "obs_steps " + std::to_string(obs_steps + 1));
  expect_config_error(wrong_obs, "3 * (obs_steps - 1)");
  std::string wrong_pred = good;
  wrong_pred.replace(wrong_pred.find("pred_steps 12"), 13, "pred_steps 10");
  expect_config_error(wrong_pred, "2 * pred_steps");
  std::string nan = good;
  const auto layer = nan.find("\nlayer ");
  const auto row = nan.find('\n', layer + 1) + 1;
  nan.replace(row, 1, "nan ");
  expect_config_error(nan, "finite number");
  // The optional speed normalisation key: a negative floor or an unknown key is an error.
  std::string norm = good;
  const auto layers_at = norm.find("\nlayers ");
  ASSERT_NE(layers_at, std::string::npos);
  const auto sn_at = norm.find("speed_norm_m ");
  if (sn_at != std::string::npos) norm.erase(sn_at, norm.find('\n', sn_at) - sn_at + 1);
  {
    std::istringstream in(norm);  // without the key: no normalisation
    EXPECT_EQ(detail::parse_learned_weights(in, "good").speed_norm_m, 0.0);
  }
  std::string negative = norm;
  negative.insert(negative.find("\nlayers ") + 1, "speed_norm_m -0.1\n");
  expect_config_error(negative, "speed_norm_m must be non-negative");
  std::string unknown = norm;
  unknown.insert(unknown.find("\nlayers ") + 1, "speed_floor 0.1\n");
  expect_config_error(unknown, "expected 'layers'");
  {
    std::istringstream in(good);  // the shipped weights normalise at 0.1 m per step
    EXPECT_EQ(detail::parse_learned_weights(in, "good").speed_norm_m, 0.1);
  }
  try {
    LearnedPredictor missing(LearnedPredictorConfig{}, "/nonexistent/weights.txt");
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
  LearnedPredictorConfig bad;
  bad.dt_s = 0.0;
  EXPECT_THROW(LearnedPredictor(bad, kWeights), ConfigError);
}

// A network (O = 3, P = 12, step 0.4 s) whose residual is a constant speed-up along the
// newest displacement: r_t = (t * gain, 0) in the canonical frame, whatever the input.
LearnedWeights speed_up_network(double gain) {
  LearnedWeights w;
  w.obs_steps = 3;
  w.pred_steps = 12;
  w.step_s = 0.4;
  w.feature_scale = 2.0;
  w.min_heading_m = 1e-4;
  LearnedWeights::Layer layer;
  layer.weight = Eigen::MatrixXd::Zero(24, 6);
  layer.bias = Eigen::VectorXd::Zero(24);
  for (int t = 1; t <= 12; ++t) layer.bias(2 * (t - 1)) = t * gain;
  w.layers.push_back(layer);
  return w;
}

// Speed normalisation: with speed_norm_m = V the network reads displacements divided by
// sc = max(|d_1|, V) and its residual is multiplied by sc. A network whose output is a constant
// residual b therefore moves a walker twice as fast twice as far off constant velocity, and a
// walker slower than V by V b; its input is the same for both speeds (scale invariance).
TEST(LearnedPredictor, SpeedNormalisationScalesTheResidualWithTheSpeed) {
  LearnedWeights w = speed_up_network(0.05);
  w.speed_norm_m = 0.1;
  // The input must not matter for this check, but must be scale-free: a first layer that reads
  // the newest displacement's length would see 1 for both walkers.
  w.layers.front().weight(0, 0) = 0.3;
  LearnedPredictorConfig c;
  c.horizon = 12;
  c.dt_s = 0.4;
  c.online_blend = false;
  LearnedPredictor p(c, w);
  const auto residual_at_12 = [&](double step_m) {
    std::vector<Vec2> pts;
    for (int k = 0; k < 4; ++k) pts.emplace_back(step_m * k, 0.0);
    Forecast out(12, 4);
    EXPECT_TRUE(p(history_of(pts, 8), out));
    return out.at(0, 12).x() - (pts.back().x() + 12 * step_m);  // minus constant velocity
  };
  const double slow = residual_at_12(0.4), fast = residual_at_12(0.8), still = residual_at_12(0.02);
  EXPECT_GT(slow, 0.0);
  EXPECT_NEAR(fast, 2.0 * slow, 1e-12);
  EXPECT_NEAR(still, 0.1 / 0.4 * slow, 1e-12);  // below the floor: sc = 0.1 m
  // Without normalisation the residual does not depend on the speed (the bias is in metres).
  w.speed_norm_m = 0.0;
  w.layers.front().weight(0, 0) = 0.0;
  LearnedPredictor q(c, w);
  std::vector<Vec2> a, b;
  for (int k = 0; k < 4; ++k) {
    a.emplace_back(0.4 * k, 0.0);
    b.emplace_back(0.8 * k, 0.0);
  }
  Forecast fa(12, 4), fb(12, 4);
  ASSERT_TRUE(q(history_of(a, 8), fa));
  ASSERT_TRUE(q(history_of(b, 8), fb));
  EXPECT_NEAR(fa.at(0, 12).x() - 1.2 - 4.8, fb.at(0, 12).x() - 2.4 - 9.6, 1e-12);
}

// The configuration of the online-blend tests: the network's own 0.4 s step.
LearnedPredictorConfig online_config(int horizon, int max_pedestrians) {
  LearnedPredictorConfig c;
  c.horizon = horizon;
  c.dt_s = 0.4;
  c.max_pedestrians = max_pedestrians;
  c.online_blend = true;
  return c;
}

// Walks `walkers` pedestrians for `steps` steps of dt with per-step displacement
// v_k = v0 + k accel (along x, rows 1 m apart), feeding each frame to the predictor, and
// returns the blend after the last call.
double blend_after(LearnedPredictor& p, int steps, double dt, double v0, double accel) {
  TrackHistory h(TrackHistoryConfig{8, 8});
  Forecast out(p.config().horizon, 8);
  std::vector<PedestrianObservation> frame(4);
  std::vector<double> x(4, 0.0);
  for (int k = 0; k < steps; ++k) {
    for (std::size_t i = 0; i < frame.size(); ++i) {
      frame[i].id = static_cast<TrackId>(i + 1);
      frame[i].position = Vec2(x[i], static_cast<double>(i));
      x[i] += (v0 + accel * k) * dt;
    }
    h.update(k, frame);
    out.clear();
    EXPECT_TRUE(p(h, out));
  }
  return p.blend();
}

// Without evidence the blend is 1: the forecast is the network's, exactly as without it.
TEST(LearnedPredictor, OnlineBlendStartsFromTheNetwork) {
  LearnedPredictorConfig c;
  EXPECT_TRUE(c.online_blend);  // on by default
  c.horizon = 12;
  c.dt_s = 0.4;
  c.online_blend = false;
  LearnedPredictor plain(c, kWeights);
  c.online_blend = true;
  LearnedPredictor online(c, kWeights);
  EXPECT_EQ(online.blend(), 1.0);
  const TrackHistory h = history_of({{0.0, 0.0}, {0.4, 0.1}, {0.9, 0.1}, {1.3, 0.3}}, 8);
  Forecast a(12, 4), b(12, 4);
  ASSERT_TRUE(plain(h, a));
  ASSERT_TRUE(online(h, b));
  for (int tau = 1; tau <= 12; ++tau) EXPECT_EQ(a.at(0, tau), b.at(0, tau)) << tau;
  EXPECT_EQ(online.blend_scored(), 0);
}

// Walkers at constant speed: the network's speed-up is pure error, the blend falls to 0 and
// the forecast becomes constant velocity. Accelerating walkers: the speed-up is right (it
// even falls short), and the blend stays 1.
TEST(LearnedPredictor, OnlineBlendFollowsTheNetworksMatureErrors) {
  const LearnedPredictorConfig c = online_config(12, 8);
  {
    LearnedPredictor p(c, speed_up_network(0.05));
    EXPECT_EQ(blend_after(p, 40, c.dt_s, 0.5, 0.0), 0.0);
    EXPECT_GT(p.blend_scored(), 0);
    // Now the forecast is constant velocity.
    const TrackHistory h = history_of({{0.0, 0.0}, {0.2, 0.0}, {0.4, 0.0}}, 8);
    Forecast out(12, 4);
    ASSERT_TRUE(p(h, out));
    for (int tau = 1; tau <= 12; ++tau)
      EXPECT_NEAR((out.at(0, tau) - Vec2(0.4 + 0.2 * tau, 0.0)).norm(), 0.0, 1e-12) << tau;
    p.reset_blend();
    EXPECT_EQ(p.blend(), 1.0);
    EXPECT_EQ(p.blend_scored(), 0);
  }
  {
    LearnedPredictor p(c, speed_up_network(0.02));
    EXPECT_EQ(blend_after(p, 40, c.dt_s, 0.2, 0.02), 1.0);
    EXPECT_GT(p.blend_scored(), 0);
  }
  // In between: walkers whose speed grows by 0.025 m/s per step are t (t + 1) / 2 cm ahead of
  // constant velocity after t steps, the network says 10 t cm; over t = 1..12 the summed
  // error is smallest at s = 0.5 (0.94 m per forecast, against 1.08 m at 0.4 and 1.16 m at
  // 0.6).
  {
    LearnedPredictor p(c, speed_up_network(0.1));
    EXPECT_DOUBLE_EQ(blend_after(p, 60, c.dt_s, 0.2, 0.025), 0.5);
  }
}

// The blend scores a forecast only when its target has been observed: a track that vanishes
// and comes back is a new segment, and nothing issued before the gap is scored against it.
TEST(LearnedPredictor, OnlineBlendScoresOnlyTracksObservedThroughout) {
  const LearnedPredictorConfig c = online_config(4, 4);
  LearnedPredictor p(c, speed_up_network(0.05));
  TrackHistory h(TrackHistoryConfig{8, 4});
  Forecast out(4, 4);
  PedestrianObservation o;
  o.id = 3;
  for (int k = 0; k < 3; ++k) {  // three points: the first full network input at k = 2
    o.position = Vec2(0.5 * k, 0.0);
    h.update(k, {o});
    out.clear();
    ASSERT_TRUE(p(h, out));
  }
  EXPECT_EQ(p.blend_scored(), 0);  // nothing issued from a full input has matured yet
  h.update(3, {});                 // the track is lost ...
  out.clear();
  p(h, out);
  for (int k = 4; k < 7; ++k) {  // ... and comes back as a new segment with two points
    o.position = Vec2(0.5 * k, 0.0);
    h.update(k, {o});
    out.clear();
    ASSERT_TRUE(p(h, out));
  }
  EXPECT_EQ(p.blend_scored(), 0);  // the forecast of k = 2 never meets its target
  o.position = Vec2(3.5, 0.0);
  h.update(7, {o});
  out.clear();
  ASSERT_TRUE(p(h, out));
  EXPECT_EQ(p.blend_scored(), 1);  // the forecast of k = 6 (a full input) for tau = 1
}

// A history whose time base restarts (a new episode: a fresh TrackHistory from step 0, the same
// ids) is not scored against the forecasts of the old one, even where the new episode skips
// calls and the old forecasts' steps come round again; the evidence gathered so far stays.
TEST(LearnedPredictor, OnlineBlendForgetsForecastsOfAnEarlierTimeBase) {
  const LearnedPredictorConfig c = online_config(4, 4);
  LearnedPredictor p(c, speed_up_network(0.05));
  const auto walk = [&](double y, int steps, int skip_from, int skip_to) {
    TrackHistory h(TrackHistoryConfig{8, 4});
    Forecast out(4, 4);
    PedestrianObservation o;
    o.id = 3;
    for (int k = 0; k < steps; ++k) {
      o.position = Vec2(0.5 * k, y);
      h.update(k, {o});
      if (k >= skip_from && k < skip_to) continue;  // no forecast asked for at these steps
      out.clear();
      EXPECT_TRUE(p(h, out));
    }
  };
  walk(0.0, 10, 10, 10);  // steps 0..9: the stored forecasts are those of steps 5..9
  const long long first = p.blend_scored();
  EXPECT_GT(first, 0);
  EXPECT_EQ(p.blend(), 0.0);  // constant speed: the speed-up is pure error
  // Episode 2 (track 3 again, 50 m away) is asked at steps 0, 1 and 9 only. At step 9 the
  // stored forecasts of steps 7 and 8 would be the first episode's (its own are of steps 0
  // and 1, and none of them from a full input).
  walk(50.0, 10, 2, 9);
  EXPECT_EQ(p.blend_scored(), first);
  EXPECT_EQ(p.blend(), 0.0);
}

TEST(LearnedPredictor, OnlineBlendForgettingIsValidated) {
  LearnedPredictorConfig c;
  c.blend_forgetting = 0.0;
  EXPECT_THROW(c.validate(), ConfigError);
  c.blend_forgetting = 1.5;
  EXPECT_THROW(c.validate(), ConfigError);
  c.blend_forgetting = std::nan("");
  EXPECT_THROW(c.validate(), ConfigError);
  c.blend_forgetting = 1.0;
  EXPECT_NO_THROW(c.validate());
}

}  // namespace
}  // namespace predict_learned_test
}  // namespace coconav
