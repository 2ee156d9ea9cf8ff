// SPDX-License-Identifier: MIT
/// @file
/// ADE and FDE of a predictor on ETH/UCY scenes, with the standard protocol: every window of
/// OBS + PRED consecutive annotations (0.4 s apart) of one pedestrian, stride 1; the predictor
/// sees the OBS observed points of that pedestrian and the tracks of everybody else present at
/// the last observed frame (as a tracker would), and forecasts PRED steps.
///
///   coconav_predict_eval SCENE... --predictor
///   {cv,social-force,helbing-molnar,learned,learned-network}
///       [--obs 8] [--pred 12] [--json FILE] [--weights FILE] [--sf NAME=VALUE]...
///
/// --sf sets a SocialForceConfig field by its member name (for example
/// --sf relaxation_time_s=4), for the social-force predictor.
///
/// ADE: mean over windows and predicted steps of the Euclidean error (m); FDE: mean over
/// windows of the error at the last step (m). See docs/prediction.md.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "coconav/eval/eth_ucy.hpp"
#include "predictor_cli.hpp"

namespace {

constexpr const char* kUsage =
    "usage: coconav_predict_eval SCENE... --predictor "
    "{cv,social-force,helbing-molnar,learned,learned-network} "
    "[--obs N] [--pred N] [--json FILE] [--weights FILE] [--sf NAME=VALUE]...";

[[noreturn]] void fail(const std::string& why) {
  std::cerr << "coconav_predict_eval: " << why << "\n";
  std::exit(2);
}

int to_int(const std::string& flag, const std::string& v, int lo) {
  try {
    std::size_t used = 0;
    const long x = std::stol(v, &used);
    if (used != v.size() || x < lo || x > 1000) throw std::invalid_argument(v);
    return static_cast<int>(x);
  } catch (const std::exception&) {
    fail(flag + " expects an integer in [" + std::to_string(lo) + ", 1000], got '" + v + "'");
  }
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

/// A metre figure with 6 decimals; null when there was no window (NaN).
std::string json_number(double x) {
  if (!std::isfinite(x)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", x);
  return buf;
}

struct SceneResult {
  std::string scene;
  long long windows = 0;
  double ade_m = std::nan("");
  double fde_m = std::nan("");
};

SceneResult evaluate(const std::string& path, const coconav::eval::EthUcyScene& scene,
                     coconav::cli::AnyPredictor& predictor, int obs, int pred, int max_tracks) {
  using coconav::Vec2;
  // Ground truth: every annotated position by (id, step).
  std::map<coconav::TrackId, std::map<std::int64_t, Vec2>> truth;
  for (const auto& f : scene.frames)
    for (const auto& p : f.pedestrians) truth[p.id][f.step] = p.position;

  coconav::TrackHistory tracks(coconav::TrackHistoryConfig{obs, max_tracks});
  coconav::Forecast forecast(pred, max_tracks);
  const std::vector<coconav::PedestrianObservation> empty;
  double sum_all = 0.0, sum_final = 0.0;
  long long windows = 0;
  std::size_t next = 0;
  for (std::int64_t k = 0; k <= scene.last_step(); ++k) {
    const bool listed = next < scene.frames.size() && scene.frames[next].step == k;
    const auto& observed = listed ? scene.frames[next++].pedestrians : empty;
    tracks.update(k, observed);
    if (tracks.empty()) continue;
    forecast.clear();
    if (!predictor.predict(tracks, forecast))
      fail(path + ": the predictor failed at step " + std::to_string(k));
    for (int i = 0; i < tracks.size(); ++i) {
      if (tracks.length(i) < obs) continue;  // fewer than OBS consecutive points so far
      const auto& future = truth[tracks.id(i)];
      bool complete = true;
      for (int tau = 1; tau <= pred && complete; ++tau) complete = future.count(k + tau) > 0;
      if (!complete) continue;
      const int j = forecast.find(tracks.id(i));
      if (j < 0) fail(path + ": no forecast for pedestrian " + std::to_string(tracks.id(i)));
      double err = 0.0;
      for (int tau = 1; tau <= pred; ++tau) {
        err = (forecast.at(j, tau) - future.at(k + tau)).norm();
        sum_all += err;
      }
      sum_final += err;
      ++windows;
    }
  }
  SceneResult r;
  r.scene = path;
  r.windows = windows;
  if (windows > 0) {
    r.ade_m = sum_all / (static_cast<double>(windows) * pred);
    r.fde_m = sum_final / static_cast<double>(windows);
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> scenes;
  std::string predictor_name, json_path, weights = coconav::cli::default_learned_weights();
  int obs = 8, pred = 12;
  coconav::SocialForceConfig social_force;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) fail(a + " needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << kUsage << "\n";
      return 0;
    } else if (a == "--predictor") {
      predictor_name = value();
    } else if (a == "--obs") {
      obs = to_int(a, value(), 2);
    } else if (a == "--pred") {
      pred = to_int(a, value(), 1);
    } else if (a == "--json") {
      json_path = value();
    } else if (a == "--weights") {
      weights = value();
    } else if (a == "--sf") {
      const std::string kv = value();
      const auto eq = kv.find('=');
      double v = std::nan("");
      try {
        std::size_t used = 0;
        if (eq != std::string::npos) v = std::stod(kv.substr(eq + 1), &used);
        if (eq == std::string::npos || used != kv.size() - eq - 1) v = std::nan("");
      } catch (const std::exception&) {
        v = std::nan("");
      }
      if (!std::isfinite(v) ||
          !coconav::cli::set_social_force_param(social_force, kv.substr(0, eq), v))
        fail("--sf expects NAME=NUMBER with NAME a SocialForceConfig field, got '" + kv + "'");
    } else if (!a.empty() && a[0] == '-') {
      fail("unknown option '" + a + "' (" + kUsage + ")");
    } else {
      scenes.push_back(a);
    }
  }
  if (scenes.empty()) fail(std::string("missing SCENE (") + kUsage + ")");
  if (predictor_name.empty())
    fail("missing --predictor {cv,social-force,helbing-molnar,learned,learned-network}");
  if (!coconav::cli::known_predictor(predictor_name))
    fail("--predictor must be cv, social-force, helbing-molnar, learned or learned-network, got '" +
         predictor_name + "'");

  constexpr int kMaxTracks = 128;
  constexpr double kStepS = 0.4;  // the benchmark's annotation step
  // One predictor per scene: each scene is a deployment of its own (the online blend of
  // `learned` starts afresh; the other predictors keep no state between calls).
  const auto make = [&]() {
    std::unique_ptr<coconav::cli::AnyPredictor> p;
    try {
      p = coconav::cli::make_predictor(predictor_name, obs, pred, kStepS, kMaxTracks, weights,
                                       social_force);
    } catch (const std::exception& e) {
      fail(e.what());
    }
    return p;
  };
  make();  // a bad weight file fails before any scene is read

  std::vector<SceneResult> results;
  for (const std::string& path : scenes) {
    coconav::eval::EthUcyScene scene;
    try {
      scene = coconav::eval::load_eth_ucy(path);
    } catch (const std::exception& e) {
      fail(e.what());
    }
    if (scene.frames.empty()) fail(path + ": no observations");
    const std::unique_ptr<coconav::cli::AnyPredictor> predictor = make();
    results.push_back(evaluate(path, scene, *predictor, obs, pred, kMaxTracks));
  }

  std::printf("predictor %s, %d observed + %d predicted steps of %.1f s\n", predictor_name.c_str(),
              obs, pred, kStepS);
  std::printf("%-40s %8s %8s %8s\n", "scene", "windows", "ADE_m", "FDE_m");
  for (const auto& r : results)
    std::printf("%-40s %8lld %8.4f %8.4f\n", r.scene.c_str(), r.windows, r.ade_m, r.fde_m);

  if (!json_path.empty()) {
    std::ofstream out(json_path);
    if (!out) fail(json_path + ": cannot write");
    out << "{\"predictor\":" << json_string(predictor_name) << ",\"obs\":" << obs
        << ",\"pred\":" << pred << ",\"scenes\":[";
    for (std::size_t i = 0; i < results.size(); ++i) {
      const auto& r = results[i];
      out << (i ? "," : "") << "{\"scene\":" << json_string(r.scene) << ",\"windows\":" << r.windows
          << ",\"ade_m\":" << json_number(r.ade_m) << ",\"fde_m\":" << json_number(r.fde_m) << "}";
    }
    out << "]}\n";
    if (!out) fail(json_path + ": write failed");
  }
  return 0;
}
