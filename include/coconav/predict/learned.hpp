// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// A learned predictor: a small multilayer perceptron on each pedestrian's relative
/// displacements, trained offline on ETH/UCY (scripts/train_learned_predictor.py) and evaluated
/// here with Eigen only. The weights are read from a text file at construction.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <istream>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "coconav/core/error.hpp"
#include "coconav/core/track_history.hpp"
#include "coconav/core/types.hpp"
#include "coconav/predict/predictor.hpp"

namespace coconav {

/// Parameters of LearnedPredictor that belong to the planner, not to the network.
struct LearnedPredictorConfig {
  int horizon = 12;          ///< H: forecast steps, >= 1
  double dt_s = 0.4;         ///< planning step, s, > 0 (the planner's dynamics dt)
  int max_pedestrians = 64;  ///< tracks forecast per call (scratch size), >= 1
  /// Online blend (docs/prediction.md, "Online blend"): the forecast is constant velocity plus
  /// s times the network's residual, s in {0, 0.1, ..., 1} the level with the smallest summed
  /// displacement error on this predictor's own earlier forecasts whose targets have been
  /// observed since (causal: a forecast issued at step k - l for tau = l is scored at step k,
  /// for tracks observed throughout, from a full network input). Ties, and no evidence yet,
  /// give the larger s. Where the network does not help, s falls towards 0 and the forecast
  /// towards constant velocity. true (default): on a scene unlike its training scenes the
  /// predictor is not worse than constant velocity by more than the cost of finding out.
  /// false: s = 1, the network as trained.
  bool online_blend = true;
  /// Factor on the accumulated errors per call, in (0, 1]: 0.999 (default) forgets with a
  /// time constant of 1000 calls (400 s at 0.4 s, 200 s at 0.2 s), so that s follows a robot
  /// into another environment; 1: every scored forecast counts the same.
  double blend_forgetting = 0.999;

  /// @throws ConfigError naming the field.
  void validate() const {
    detail::require(horizon >= 1, "LearnedPredictorConfig::horizon", "must be at least 1");
    detail::require(std::isfinite(dt_s) && dt_s > 0.0, "LearnedPredictorConfig::dt_s",
                    "must be finite and positive");
    detail::require(max_pedestrians >= 1, "LearnedPredictorConfig::max_pedestrians",
                    "must be at least 1");
    detail::require(blend_forgetting > 0.0 && blend_forgetting <= 1.0,
                    "LearnedPredictorConfig::blend_forgetting", "must be in (0, 1]");
  }
};

/// The network and its input conventions, as read from a weight file.
struct LearnedWeights {
  int obs_steps = 0;           ///< O: observed points on the network's grid (3 shipped)
  int pred_steps = 0;          ///< P: predicted points (12 shipped)
  double step_s = 0.0;         ///< the network's grid, s (0.4 for ETH/UCY)
  double feature_scale = 1.0;  ///< displacements (m) are multiplied by this on input
  double min_heading_m = 0.0;  ///< newest displacement below this: no canonical rotation
  /// > 0: speed normalisation. The input displacements are divided by
  /// sc = max(|d_1|, speed_norm_m) (instead of multiplied by feature_scale) and the residuals
  /// multiplied by sc, so the network sees the shape of a track, not its speed. 0 (a file
  /// without the key): no normalisation. Metres per network step (0.1 shipped: 0.25 m/s).
  double speed_norm_m = 0.0;
  enum class Activation { kLinear, kRelu, kTanh };
  struct Layer {
    Eigen::MatrixXd weight;  ///< out x in
    Eigen::VectorXd bias;    ///< out
    Activation activation = Activation::kLinear;
  };
  std::vector<Layer> layers;  ///< input to output; the last one linear
};

namespace detail {

/// Parses the text format written by scripts/train_learned_predictor.py:
///   coconav-learned-predictor 1
///   # comment lines (anywhere)
///   obs_steps O / pred_steps P / step_s S / feature_scale F / min_heading_m M
///   [speed_norm_m V]  (optional; absent means 0)
///   layers N, then N times: `layer IN OUT ACT` (ACT relu, tanh or linear), OUT rows of IN
///   weights, one row of OUT biases
///   end
/// @throws ConfigError(`"LearnedPredictor::weights"`, `"<source>: <problem>"`).
inline LearnedWeights parse_learned_weights(std::istream& in, const std::string& source) {
  std::string text;
  {
    std::ostringstream all;
    std::string line;
    while (std::getline(in, line)) {
      const auto first = line.find_first_not_of(" \t\r");
      if (first != std::string::npos && line[first] == '#') continue;
      all << line << '\n';
    }
    text = all.str();
  }
  std::istringstream tokens(text);
  const auto fail = [&](const std::string& why) {
    throw ConfigError("LearnedPredictor::weights", source + ": " + why);
  };
  const auto word = [&](const char* what) {
    std::string w;
    if (!(tokens >> w)) fail(std::string("truncated: expected ") + what);
    return w;
  };
  const auto number = [&](const char* what) {
    const std::string w = word(what);
    char* end = nullptr;
    const double v = std::strtod(w.c_str(), &end);
    if (end == w.c_str() || *end != '\0' || !std::isfinite(v))
      fail(std::string("expected a finite number for ") + what + ", got '" + w + "'");
    return v;
  };
  const auto integer = [&](const char* what, int lo, int hi) {
    const double v = number(what);
    if (v != std::floor(v) || v < lo || v > hi) {
      fail(std::string(what) + " must be an integer in [" + std::to_string(lo) + ", " +
           std::to_string(hi) + "]");
    }
    return static_cast<int>(v);
  };
  const auto key = [&](const char* expected) {
    const std::string w = word(expected);
    if (w != expected) fail(std::string("expected '") + expected + "', got '" + w + "'");
  };

  if (word("the header") != "coconav-learned-predictor")
    fail("not a coconav learned-predictor weight file (bad header)");
  if (integer("the format version", 0, 1000000) != 1) fail("unsupported format version");
  LearnedWeights w;
  key("obs_steps");
  w.obs_steps = integer("obs_steps", 2, 1000);
  key("pred_steps");
  w.pred_steps = integer("pred_steps", 1, 1000);
  key("step_s");
  w.step_s = number("step_s");
  if (!(w.step_s > 0.0)) fail("step_s must be positive");
  key("feature_scale");
  w.feature_scale = number("feature_scale");
  key("min_heading_m");
  w.min_heading_m = number("min_heading_m");
  if (w.min_heading_m < 0.0) fail("min_heading_m must be non-negative");
  std::string next = word("'layers'");
  if (next == "speed_norm_m") {
    w.speed_norm_m = number("speed_norm_m");
    if (w.speed_norm_m < 0.0) fail("speed_norm_m must be non-negative");
    next = word("'layers'");
  }
  if (next != "layers") fail("expected 'layers', got '" + next + "'");
  const int count = integer("layers", 1, 64);
  int expected_in = 3 * (w.obs_steps - 1);
  for (int l = 0; l < count; ++l) {
    key("layer");
    const int n_in = integer("a layer's input size", 1, 100000);
    const int n_out = integer("a layer's output size", 1, 100000);
    const std::string act = word("an activation");
    if (n_in != expected_in) {
      fail("layer " + std::to_string(l) + " takes " + std::to_string(n_in) + " inputs, expected " +
           std::to_string(expected_in) +
           (l == 0 ? " (3 * (obs_steps - 1))" : " (the previous layer's outputs)"));
    }
    LearnedWeights::Layer layer;
    if (act == "relu") {
      layer.activation = LearnedWeights::Activation::kRelu;
    } else if (act == "tanh") {
      layer.activation = LearnedWeights::Activation::kTanh;
    } else if (act == "linear") {
      layer.activation = LearnedWeights::Activation::kLinear;
    } else {
      fail("unknown activation '" + act + "'");
    }
    layer.weight.resize(n_out, n_in);
    layer.bias.resize(n_out);
    for (int r = 0; r < n_out; ++r)
      for (int c = 0; c < n_in; ++c) layer.weight(r, c) = number("a weight");
    for (int r = 0; r < n_out; ++r) layer.bias(r) = number("a bias");
    w.layers.push_back(std::move(layer));
    expected_in = n_out;
  }
  if (expected_in != 2 * w.pred_steps) {
    fail("the last layer gives " + std::to_string(expected_in) + " outputs, expected " +
         std::to_string(2 * w.pred_steps) + " (2 * pred_steps)");
  }
  if (w.layers.back().activation != LearnedWeights::Activation::kLinear)
    fail("the last layer must be linear");
  std::string tail;
  if (!(tokens >> tail)) fail("truncated: missing 'end'");
  if (tail != "end")
    fail("expected 'end' after the last layer, got '" + tail + "' (mismatched sizes?)");
  if (tokens >> tail) fail("unexpected content after 'end'");
  return w;
}

}  // namespace detail

/// Reads a weight file. @throws ConfigError naming the file and the problem.
inline LearnedWeights load_learned_weights(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError("LearnedPredictor::weights", path + ": cannot open");
  return detail::parse_learned_weights(in, path);
}

/// Learned point forecast for every tracked pedestrian.
///
/// The network lives on its own time grid (step_s = 0.4 s, O = obs_steps observed points,
/// P = pred_steps predicted ones; the shipped weights use O = 3, P = 12); the planner's step dt
/// may differ. Per track, with m stored points y_0 (newest) .. y_{m-1} at dt spacing:
/// 1. Resampling: n = min(O, 1 + floor((m - 1) dt / step_s)) points p_{-j} = y(j step_s),
///    j = 0..n-1, linearly interpolated between the stored points (exact copies when dt equals
///    step_s). A history shorter than O points is allowed: the network was trained with a
///    mask of the missing displacements (the planner's default L = 8 at dt = 0.2 s spans
///    1.4 s, enough for O = 3).
/// 2. Features: displacements d_k = p_{-k+1} - p_{-k}, k = 1..O-1, the missing ones
///    (k >= n) repeating the oldest available; rotation R that maps d_1 onto +x (identity when
///    |d_1| < min_heading_m); input [R d_1 .. R d_{O-1}] * feature_scale, then O-1 mask bits
///    (with speed_norm_m > 0: [R d_1 .. R d_{O-1}] / sc, sc = max(|d_1|, speed_norm_m)).
/// 3. Output: residuals r_t over constant velocity, p_t = p_0 + t d_1 + sc R^T r_t, t = 1..P
///    (sc = 1 without speed normalisation).
///    n == 1 (no velocity known): the pedestrian stands still (no network call).
/// 4. The forecast at tau dt is interpolated linearly in time between p_t (p_0 = y_0);
///    beyond P step_s it is extrapolated with the last predicted step p_P - p_{P-1}.
///
/// Returns false like ConstantVelocityPredictor: `out.horizon() != H` (out untouched), or more
/// tracks than `out.capacity()` or max_pedestrians (the first ones in history order are
/// forecast). No allocation after construction. Every forecast is finite for finite input.
class LearnedPredictor {
 public:
  /// @throws ConfigError when `config` is invalid or the weight file is unusable.
  LearnedPredictor(const LearnedPredictorConfig& config, const std::string& weights_path)
      : LearnedPredictor(config, load_learned_weights(weights_path)) {}

  /// @throws ConfigError when `config` is invalid.
  LearnedPredictor(const LearnedPredictorConfig& config, LearnedWeights weights)
      : config_(config), weights_(std::move(weights)) {
    config_.validate();
    detail::require(!weights_.layers.empty(), "LearnedPredictor::weights", "no layers");
    const int n = config_.max_pedestrians;
    int widest = static_cast<int>(weights_.layers.front().weight.cols());
    for (const auto& l : weights_.layers) {
      widest =
          static_cast<int>(l.weight.rows()) > widest ? static_cast<int>(l.weight.rows()) : widest;
    }
    a_.setZero(widest, n);
    b_.setZero(widest, n);
    const int O = weights_.obs_steps;
    const int P = weights_.pred_steps;
    points_.assign(static_cast<std::size_t>(n) * static_cast<std::size_t>(O), Vec2::Zero());
    valid_.assign(static_cast<std::size_t>(n), 0);
    rot_.assign(static_cast<std::size_t>(n), Eigen::Matrix2d::Identity());
    out_scale_.assign(static_cast<std::size_t>(n), 1.0);
    path_.assign(static_cast<std::size_t>(P) + 1, Vec2::Zero());
    cv_path_.assign(static_cast<std::size_t>(P) + 1, Vec2::Zero());
    if (config_.online_blend) {
      const std::size_t slots = us(config_.horizon) + 1;
      issued_.assign(slots, Issued{});
      issued_ids_.assign(slots * us(n), 0);
      issued_cv_.assign(slots * us(n) * us(config_.horizon), Vec2::Zero());
      issued_res_.assign(slots * us(n) * us(config_.horizon), Vec2::Zero());
    }
  }

  const LearnedPredictorConfig& config() const noexcept { return config_; }
  const LearnedWeights& weights() const noexcept { return weights_; }

  /// The residual weight s of the next forecast: 1 without LearnedPredictorConfig::online_blend.
  double blend() const noexcept {
    if (!config_.online_blend) return 1.0;
    int best = kBlendLevels - 1;
    for (int g = kBlendLevels - 2; g >= 0; --g) {
      if (blend_g_[static_cast<std::size_t>(g)] < blend_g_[static_cast<std::size_t>(best)])
        best = g;
    }
    return static_cast<double>(best) / (kBlendLevels - 1);
  }
  /// Forecast points scored by the online blend so far (0 without it).
  long long blend_scored() const noexcept { return blend_scored_; }
  /// Forgets the online blend's evidence and issued forecasts (s = 1 again).
  void reset_blend() noexcept {
    blend_g_.fill(0.0);
    blend_scored_ = 0;
    last_scored_step_ = std::numeric_limits<std::int64_t>::min();
    for (Issued& slot : issued_) slot = Issued{};
  }

  bool operator()(const TrackHistory& tracks, Forecast& out) noexcept {
    if (out.horizon() != config_.horizon) return false;
    if (config_.online_blend) score_issued(tracks);
    bool complete = true;
    const int n = detail::forecastable_tracks(tracks, out, config_.max_pedestrians, complete);
    const int O = weights_.obs_steps;
    const int in = 3 * (O - 1);
    for (int i = 0; i < n; ++i) features(tracks, i, a_.col(i).head(in));

    // The network, all tracks at once: one matrix product per layer.
    Eigen::MatrixXd* x = &a_;
    Eigen::MatrixXd* y = &b_;
    int width = in;
    for (const auto& layer : weights_.layers) {
      const auto rows = layer.weight.rows();
      y->topLeftCorner(rows, n).noalias() = layer.weight * x->topLeftCorner(width, n);
      y->topLeftCorner(rows, n).colwise() += layer.bias;
      if (layer.activation == LearnedWeights::Activation::kRelu) {
        y->topLeftCorner(rows, n) = y->topLeftCorner(rows, n).cwiseMax(0.0);
      } else if (layer.activation == LearnedWeights::Activation::kTanh) {
        y->topLeftCorner(rows, n) = y->topLeftCorner(rows, n).array().tanh().matrix();
      }
      width = static_cast<int>(rows);
      std::swap(x, y);
    }

    const double blend_s = blend();
    Issued* slot = nullptr;
    if (config_.online_blend && tracks.has_step()) {
      slot = &issued_[slot_of(tracks.last_step())];
      slot->step = tracks.last_step();
      slot->count = n;
    }
    for (int i = 0; i < n; ++i) {
      const int j = out.add(tracks.id(i), tracks.radius(i));
      write(i, x->col(i), out, j, blend_s, slot);
    }
    return complete;
  }

 private:
  static std::size_t us(int v) noexcept { return static_cast<std::size_t>(v); }
  /// One call's issued forecasts (online blend): the step, and per track its id, the
  /// constant-velocity part and the residual part at every tau.
  struct Issued {
    std::int64_t step = std::numeric_limits<std::int64_t>::min();
    int count = 0;
  };
  std::size_t slot_of(std::int64_t step) const noexcept {
    const std::int64_t m = config_.horizon + 1;
    return static_cast<std::size_t>(((step % m) + m) % m);
  }
  int slot_index(const Issued& slot) const noexcept {
    return static_cast<int>(&slot - issued_.data());
  }
  std::size_t issued_at(const Issued& slot, int i, int tau) const noexcept {
    return (us(slot_index(slot)) * us(config_.max_pedestrians) + us(i)) * us(config_.horizon) +
           us(tau - 1);
  }

  Vec2& point(int i, int lag) noexcept { return points_[us(i) * us(weights_.obs_steps) + us(lag)]; }

  /// Resamples track i onto the network grid (points_, newest first) and writes its input.
  template <class Col>
  void features(const TrackHistory& tracks, int i, Col x) noexcept {
    const int O = weights_.obs_steps;
    const double ratio = weights_.step_s / config_.dt_s;  // planning steps per network step
    const int m = tracks.length(i);
    int n = 1 + static_cast<int>(std::floor((m - 1) / ratio + 1e-9));
    n = n < O ? n : O;
    for (int j = 0; j < n; ++j) {
      const double lag = j * ratio;
      int l0 = static_cast<int>(std::floor(lag + 1e-9));
      if (l0 > m - 1) l0 = m - 1;
      const double f = lag - l0;
      point(i, j) = f > 1e-9 && l0 + 1 < m
                        ? Vec2((1.0 - f) * tracks.position(i, l0) + f * tracks.position(i, l0 + 1))
                        : tracks.position(i, l0);
    }
    valid_[us(i)] = n;
    if (n < 2) {
      x.setZero();
      rot_[us(i)].setIdentity();
      out_scale_[us(i)] = 1.0;
      return;
    }
    const Vec2 d1 = point(i, 0) - point(i, 1);
    const double norm = d1.norm();
    Eigen::Matrix2d& R = rot_[us(i)];
    if (norm >= weights_.min_heading_m && norm > 0.0) {
      const double c = d1.x() / norm;
      const double s = d1.y() / norm;
      R << c, s, -s, c;
    } else {
      R.setIdentity();
    }
    const double sn = weights_.speed_norm_m;
    const double sc = sn > 0.0 ? (norm > sn ? norm : sn) : 1.0;
    out_scale_[us(i)] = sc;
    const double scale = sn > 0.0 ? 1.0 / sc : weights_.feature_scale;
    for (int k = 1; k < O; ++k) {
      const int kk = k < n ? k : n - 1;  // missing displacements repeat the oldest one
      const Vec2 d = R * (point(i, kk - 1) - point(i, kk));
      x(2 * (k - 1)) = d.x() * scale;
      x(2 * (k - 1) + 1) = d.y() * scale;
      x(2 * (O - 1) + (k - 1)) = k < n ? 0.0 : 1.0;
    }
  }

  /// Turns the network output of track i into the forecast at the planner's steps: constant
  /// velocity plus `blend_s` times the residual; with `slot`, also stores both parts there.
  template <class Col>
  void write(int i, const Col& r, Forecast& out, int j, double blend_s, Issued* slot) noexcept {
    const int P = weights_.pred_steps;
    const Vec2 p0 = point(i, 0);
    const bool split = config_.online_blend;  // the constant-velocity part is needed too
    path_[0] = p0;
    cv_path_[0] = p0;
    if (valid_[us(i)] < 2) {
      for (int t = 1; t <= P; ++t) path_[us(t)] = p0;
      if (split)
        for (int t = 1; t <= P; ++t) cv_path_[us(t)] = p0;
    } else {
      const Vec2 d1 = p0 - point(i, 1);
      const Eigen::Matrix2d& R = rot_[us(i)];
      const double sc = out_scale_[us(i)];
      for (int t = 1; t <= P; ++t) {
        path_[us(t)] =
            p0 + t * d1 + sc * (R.transpose() * Vec2(r(2 * (t - 1)), r(2 * (t - 1) + 1)));
      }
      if (split)
        for (int t = 1; t <= P; ++t) cv_path_[us(t)] = p0 + t * d1;
    }
    if (slot != nullptr)
      issued_ids_[us(slot_index(*slot)) * us(config_.max_pedestrians) + us(i)] = out.id(j);
    // Only forecasts from a full network input are evidence for the blend: it weighs the
    // network where it saw what it was trained on.
    const bool evidence = valid_[us(i)] >= weights_.obs_steps;
    const double per_step = config_.dt_s / weights_.step_s;  // network steps per planning step
    for (int tau = 1; tau <= config_.horizon; ++tau) {
      const double s = tau * per_step;
      Vec2 y = at_time(path_, s);
      if (split) {
        const Vec2 cv = at_time(cv_path_, s);
        const Vec2 res = y - cv;
        if (blend_s != 1.0) y = cv + blend_s * res;
        if (slot != nullptr) {
          const std::size_t at = issued_at(*slot, i, tau);
          const bool finite = y.allFinite();
          issued_cv_[at] = finite ? cv : p0;
          issued_res_[at] = finite && evidence ? res : Vec2(Vec2::Zero());
        }
      }
      out.at(j, tau) = y.allFinite() ? y : p0;
    }
  }

  /// The point of `path` (p_0..p_P on the network grid) at `s` network steps: linear in time
  /// between grid points, the last step extrapolated beyond P.
  Vec2 at_time(const std::vector<Vec2>& path, double s) const noexcept {
    const int P = weights_.pred_steps;
    if (s >= P) {
      const Vec2 last = P >= 2 ? Vec2(path[us(P)] - path[us(P - 1)]) : Vec2(path[1] - path[0]);
      return path[us(P)] + (s - P) * last;
    }
    int k = static_cast<int>(std::floor(s + 1e-9));
    if (k > P - 1) k = P - 1;
    double f = s - k;
    if (f < 0.0) f = 0.0;
    return (1.0 - f) * path[us(k)] + f * path[us(k + 1)];
  }

  /// Online blend: scores every stored forecast whose target step is now, for the tracks
  /// observed continuously since it was issued, and accumulates the evidence.
  void score_issued(const TrackHistory& tracks) noexcept {
    if (!tracks.has_step()) return;
    const std::int64_t k = tracks.last_step();
    if (k == last_scored_step_) return;  // a second call at the same step adds nothing
    // A step before the last one: the history's time base restarted (a new episode, a reset
    // TrackHistory). Forecasts issued on the old time base must not meet tracks of the new one
    // that reuse their ids; the evidence about the network is kept.
    if (last_scored_step_ != std::numeric_limits<std::int64_t>::min() && k < last_scored_step_) {
      for (Issued& slot : issued_) slot = Issued{};
    }
    last_scored_step_ = k;
    for (double& g : blend_g_) g *= config_.blend_forgetting;
    const int maxp = config_.max_pedestrians;
    for (int l = 1; l <= config_.horizon; ++l) {
      const Issued& slot = issued_[slot_of(k - l)];
      if (slot.step != k - l || slot.count <= 0) continue;
      const TrackId* ids = issued_ids_.data() + us(slot_index(slot)) * us(maxp);
      for (int i = 0; i < tracks.size(); ++i) {
        if (tracks.since(i) > k - l) continue;  // not observed throughout since the issue
        const TrackId id = tracks.id(i);
        // Tracks keep their order from step to step: start looking at the same index.
        int e = -1;
        for (int c = 0; c < slot.count; ++c) {
          const int cand = (i + c) % slot.count;
          if (ids[cand] == id) {
            e = cand;
            break;
          }
        }
        if (e < 0) continue;
        const std::size_t at = issued_at(slot, e, l);
        const Vec2 err = tracks.position(i, 0) - issued_cv_[at];
        const Vec2& res = issued_res_[at];
        if (!err.allFinite() || !res.allFinite() || res.squaredNorm() == 0.0) continue;
        for (int g = 0; g < kBlendLevels; ++g) {
          blend_g_[static_cast<std::size_t>(g)] +=
              (err - (static_cast<double>(g) / (kBlendLevels - 1)) * res).norm();
        }
        ++blend_scored_;
      }
    }
  }

  LearnedPredictorConfig config_;
  LearnedWeights weights_;
  Eigen::MatrixXd a_, b_;             ///< layer activations, widest x max_pedestrians
  std::vector<Vec2> points_;          ///< resampled history, max_pedestrians x O, newest first
  std::vector<int> valid_;            ///< resampled points per track
  std::vector<Eigen::Matrix2d> rot_;  ///< canonical rotation per track
  std::vector<double> out_scale_;     ///< residual scale per track (speed normalisation; else 1)
  std::vector<Vec2> path_;            ///< scratch: p_0..p_P of one track
  std::vector<Vec2> cv_path_;         ///< scratch: its constant-velocity part (online blend)
  // Online blend (LearnedPredictorConfig::online_blend): H + 1 slots of issued forecasts.
  std::vector<Issued> issued_;
  std::vector<TrackId> issued_ids_;  ///< slots x max_pedestrians
  std::vector<Vec2> issued_cv_;      ///< slots x max_pedestrians x H
  std::vector<Vec2> issued_res_;     ///< slots x max_pedestrians x H
  static constexpr int kBlendLevels = 11;
  std::array<double, kBlendLevels> blend_g_{};
  long long blend_scored_ = 0;
  std::int64_t last_scored_step_ = std::numeric_limits<std::int64_t>::min();
};

static_assert(is_predictor_v<LearnedPredictor>,
              "LearnedPredictor must satisfy the predictor contract");
#if defined(__cpp_concepts) && __cpp_concepts >= 201907L
static_assert(PredictorFor<LearnedPredictor>,
              "LearnedPredictor must satisfy the predictor contract");
#endif

}  // namespace coconav
