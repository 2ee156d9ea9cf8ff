// SPDX-License-Identifier: MIT
/// @file
/// Per-horizon coverage of the conformal calibrators on a recorded ETH/UCY scene, with the
/// constant-velocity predictor (L = 8, H = 12), run causally over the whole scene.
/// --predictor {cv,social-force,helbing-molnar,learned,learned-network} replays another predictor's
/// errors instead (cv is then constant velocity from the newest displacement, as in
/// coconav_predict_eval; the learned weights come from --weights, default
/// data/predictors/learned_mlp.txt).
///
///   coconav_replay_calibration SCENE_FILE [--method {cpi,pcontrol,aci}] [--alpha A]
///       [--score {stacked,max}] [--json FILE] [--frame-step N]
///       [--lr X] [--csat X] [--ki X] [--window N] [--composition] [--new-track-scale S]
///       [--predictor NAME]
///       [--weights FILE]
///
/// --new-track-scale S scales the set of a track observed once (PlannerConfig::new_track_scale);
/// the last column, score_quantile, is the hindsight (1 - alpha) quantile of the matured scores.
///
/// See docs/eth_ucy_calibration.md for the measured tables.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <iostream>
#include <string>

#include "coconav/eval/eth_ucy.hpp"
#include "coconav/eval/eth_ucy_replay.hpp"
#include "predictor_replay.hpp"

namespace {

constexpr const char* kUsage =
    "usage: coconav_replay_calibration SCENE_FILE [--method {cpi,pcontrol,aci}] [--alpha A] "
    "[--score {stacked,max}] [--json FILE] [--frame-step N] [--lr X] [--csat X] [--ki X] "
    "[--window N] [--composition] [--new-track-scale S] [--predictor "
    "{cv,social-force,helbing-molnar,learned,learned-network}] "
    "[--weights "
    "FILE]";

constexpr const char* kExitStatus =
    "exit status: 0 done; 2 bad arguments, a bad SCENE_FILE or a --json FILE that cannot be\n"
    "written: one line on stderr naming the file (for SCENE_FILE also the line) and what is wrong";

[[noreturn]] void fail(const std::string& why) {
  std::cerr << "coconav_replay_calibration: " << why << "\n";
  std::exit(2);
}

double to_double(const std::string& flag, const std::string& v) {
  try {
    std::size_t used = 0;
    const double x = std::stod(v, &used);
    if (used != v.size() || !std::isfinite(x)) throw std::invalid_argument(v);
    return x;
  } catch (const std::exception&) {
    fail(flag + " expects a number, got '" + v + "'");
  }
}

std::string json_number(double x) {
  if (std::isnan(x)) return "null";
  if (std::isinf(x)) return x > 0 ? "\"inf\"" : "\"-inf\"";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace

int main(int argc, char** argv) {
  using coconav::CalibratorMethod;
  std::string scene_path, json_path, method = "cpi", score = "stacked";
  std::string predictor_name, weights = coconav::cli::default_learned_weights();
  double alpha = 0.1, frame_step = 0.0;
  double lr = std::nan(""), csat = std::nan(""), ki = std::nan(""), window = std::nan("");
  double new_track_scale = 1.0;
  bool composition = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) fail(a + " needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << kUsage << "\n" << kExitStatus << "\n";
      return 0;
    } else if (a == "--method") {
      method = value();
    } else if (a == "--alpha") {
      alpha = to_double(a, value());
    } else if (a == "--score") {
      score = value();
    } else if (a == "--json") {
      json_path = value();
    } else if (a == "--frame-step") {
      frame_step = to_double(a, value());
      if (!(frame_step > 0.0)) fail("--frame-step must be positive");
    } else if (a == "--lr") {
      lr = to_double(a, value());
    } else if (a == "--csat") {
      csat = to_double(a, value());
    } else if (a == "--ki") {
      ki = to_double(a, value());
    } else if (a == "--composition") {
      composition = true;
    } else if (a == "--new-track-scale") {
      new_track_scale = to_double(a, value());
      if (!(std::isfinite(new_track_scale) && new_track_scale >= 1.0))
        fail("--new-track-scale must be finite and >= 1");
    } else if (a == "--window") {
      window = to_double(a, value());
      if (window < 1 || window != std::floor(window)) fail("--window must be an integer >= 1");
    } else if (a == "--predictor") {
      predictor_name = value();
      if (!coconav::cli::known_predictor(predictor_name))
        fail(
            "--predictor must be cv, social-force, helbing-molnar, learned or learned-network, got "
            "'" +
            predictor_name + "'");
    } else if (a == "--weights") {
      weights = value();
    } else if (!a.empty() && a[0] == '-') {
      fail("unknown option '" + a + "' (" + kUsage + ")");
    } else if (scene_path.empty()) {
      scene_path = a;
    } else {
      fail("more than one SCENE_FILE given");
    }
  }
  if (scene_path.empty()) fail(std::string("missing SCENE_FILE (") + kUsage + ")");

  coconav::eval::ReplayConfig config;
  config.new_track_scale = new_track_scale;
  if (score == "stacked") {
    config.score = coconav::JointScore::kStacked;
  } else if (score == "max") {
    config.score = coconav::JointScore::kMax;
  } else {
    fail("--score must be stacked or max, got '" + score + "'");
  }
  coconav::CalibratorConfig& cal = config.calibrator;
  if (composition) {
    // The `coconav` composition's calibration: its CPI (scale-relative integrator gain),
    // feedback against q^eff and motion scales; the options below override single parameters.
    if (method != "cpi") fail("--composition calibrates with --method cpi");
    config = coconav::eval::composition_replay_config(config);
  }
  if (method == "cpi") {
    cal.method = CalibratorMethod::kCpi;
    cal.cpi.alpha = alpha;
    if (!std::isnan(lr)) cal.cpi.learning_rate = lr;
    if (!std::isnan(csat)) cal.cpi.c_sat = csat;
    if (!std::isnan(ki)) cal.cpi.k_i = ki;
    if (!std::isnan(window)) cal.cpi.lr_window = static_cast<int>(window);
  } else if (method == "pcontrol") {
    cal.method = CalibratorMethod::kQuantileTracker;
    cal.quantile_tracker.alpha = alpha;
    if (!std::isnan(lr)) cal.quantile_tracker.learning_rate = lr;
    if (!std::isnan(window)) cal.quantile_tracker.lr_window = static_cast<int>(window);
    if (!std::isnan(csat) || !std::isnan(ki)) fail("--csat/--ki apply to --method cpi only");
  } else if (method == "aci") {
    cal.method = CalibratorMethod::kAci;
    cal.aci.alpha = alpha;
    if (!std::isnan(lr)) cal.aci.learning_rate = lr;
    if (!std::isnan(window)) cal.aci.window_length = static_cast<std::int64_t>(window);
    if (!std::isnan(csat) || !std::isnan(ki)) fail("--csat/--ki apply to --method cpi only");
  } else {
    fail("--method must be cpi, pcontrol or aci, got '" + method + "'");
  }
  try {
    cal.validate();
  } catch (const coconav::ConfigError& e) {
    fail(e.what());
  }

  coconav::eval::EthUcyScene scene;
  try {
    scene = coconav::eval::load_eth_ucy(scene_path, frame_step);
  } catch (const std::exception& e) {
    fail(e.what());
  }
  if (scene.frames.empty()) fail(scene_path + ": no observations");
  coconav::eval::ReplayResult r;
  if (predictor_name.empty()) {
    r = coconav::eval::replay_calibration(scene, config);
  } else {
    constexpr double kStepS = 0.4;  // one annotation step of the benchmark files
    std::unique_ptr<coconav::cli::AnyPredictor> predictor;
    try {
      predictor = coconav::cli::make_predictor(predictor_name, config.history_length,
                                               config.horizon, kStepS, config.max_tracks, weights);
    } catch (const std::exception& e) {
      fail(e.what());
    }
    r = coconav::cli::replay_with_predictor(scene, config, *predictor);
  }
  const std::string predictor_label = predictor_name.empty() ? "cv-L8" : predictor_name;

  std::printf(
      "scene %s: %lld rows, frame step %g, %lld steps, method %s, alpha %g, score %s, "
      "predictor %s\n",
      scene_path.c_str(), static_cast<long long>(scene.rows), scene.frame_step,
      static_cast<long long>(r.steps), method.c_str(), alpha, score.c_str(),
      predictor_label.c_str());
  std::printf("%4s %9s %11s %13s %12s %7s %14s\n", "tau", "coverage", "mean_q_eff", "median_q_eff",
              "inf_fraction", "n", "score_quantile");
  for (const auto& h : r.horizons)
    std::printf("%4d %9.4f %11.4f %13.4f %12.4f %7lld %14.4f\n", h.tau, h.coverage, h.mean_q_eff,
                h.median_q_eff, h.inf_fraction, static_cast<long long>(h.n), h.score_quantile);

  if (!json_path.empty()) {
    std::ofstream out(json_path);
    if (!out) fail(json_path + ": cannot write");
    out << "{\"scene\":" << json_string(scene_path) << ",\"method\":" << json_string(method)
        << ",\"alpha\":" << json_number(alpha) << ",\"score\":" << json_string(score)
        << ",\"predictor\":" << json_string(predictor_label) << ",\"horizons\":[";
    for (std::size_t i = 0; i < r.horizons.size(); ++i) {
      const auto& h = r.horizons[i];
      out << (i ? "," : "") << "{\"tau\":" << h.tau << ",\"coverage\":" << json_number(h.coverage)
          << ",\"mean_q_eff\":" << json_number(h.mean_q_eff)
          << ",\"median_q_eff\":" << json_number(h.median_q_eff)
          << ",\"inf_fraction\":" << json_number(h.inf_fraction) << ",\"n\":" << h.n
          << ",\"score_quantile\":" << json_number(h.score_quantile) << "}";
    }
    out << "]}\n";
  }
  return 0;
}
