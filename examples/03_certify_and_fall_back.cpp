// SPDX-License-Identifier: MIT
// Example 03: certify a roll-out from any planner, and fall back when it fails.
//
// What it shows: the verification half of CoCoNav used alone, around a planner of your own.
// Your planner proposes a roll-out (here: drive straight through a crowd at 0.8 m/s). The
// Certifier checks it against the forecast inflated by per-horizon radii q_eff; when it fails,
// the ContingencyLibrary offers hold / slow / braking manoeuvres and the SafetyFilter picks the
// best certified one, or the brake with N_k = 1 ("no certified action") if none certifies.
//
// Scene: one frame of ETH/UCY hotel.txt if the data folder exists (env COCONAV_ETH_UCY_DIR,
// default COCONAV_ETH_UCY_DEFAULT_DIR), otherwise a built-in synthetic crowd.
// Check: the selected roll-out re-certifies as reported, and it is certified or N_k = 1.
// Core only: includes no Ceres header.
#include <cstdio>
#include <exception>
#include <fstream>
#include <string>
#include <vector>

#include "coconav/certify/certifier.hpp"
#include "coconav/contingency/library.hpp"
#include "coconav/core/track_history.hpp"
#include "coconav/eval/eth_ucy.hpp"
#include "coconav/models/rollout.hpp"
#include "coconav/models/unicycle.hpp"
#include "coconav/predict/constant_velocity.hpp"
#include "coconav/safety/safety_filter.hpp"

#ifndef COCONAV_ETH_UCY_DEFAULT_DIR
#define COCONAV_ETH_UCY_DEFAULT_DIR ""
#endif

using Frame = std::vector<coconav::PedestrianObservation>;

// Two consecutive frames (k = 0, 1) so that the predictor can estimate velocities.
bool load_hotel(Frame& prev, Frame& now) {
  const std::string path = coconav::eval::eth_ucy_dir(COCONAV_ETH_UCY_DEFAULT_DIR) + "/hotel.txt";
  if (!std::ifstream(path).good()) return false;
  try {
    const coconav::eval::EthUcyScene scene = coconav::eval::load_eth_ucy(path);
    std::size_t best = 0;  // the busiest frame whose predecessor step is also listed
    for (std::size_t i = 1; i < scene.frames.size(); ++i)
      if (scene.frames[i].step == scene.frames[i - 1].step + 1 &&
          scene.frames[i].pedestrians.size() > scene.frames[best].pedestrians.size())
        best = i;
    if (best == 0) return false;
    prev = scene.frames[best - 1].pedestrians;
    now = scene.frames[best].pedestrians;
    std::printf("ETH/UCY %s, frame %.0f: %zu pedestrians\n", path.c_str(),
                scene.frames[best].frame_id, now.size());
    return true;
  } catch (const std::exception& e) {
    std::printf("could not read %s: %s\n", path.c_str(), e.what());
    return false;
  }
}

int main() {
  Frame prev, now;
  if (!load_hotel(prev, now)) {
    std::printf("ETH/UCY hotel.txt not found (set COCONAV_ETH_UCY_DIR): using a synthetic scene\n");
    for (int j = 0; j < 5; ++j) {  // five walkers crossing x = 0..4 southwards, 0.5 m apart
      const coconav::Vec2 y(0.8 * j, 1.0 - 0.5 * j);
      prev.push_back({j, y + coconav::Vec2(0.0, 0.4), 0.25});
      now.push_back({j, y, 0.25});  // 0.4 m per 0.4 s step: 1 m/s
    }
  }

  // Robot and horizon. ETH/UCY frames are 0.4 s apart, so the planning step is 0.4 s too: the
  // forecast, the calibration and the robot model must share one step.
  constexpr int kH = 12;
  coconav::UnicycleConfig ucfg;
  ucfg.dt_s = 0.4;
  const coconav::Unicycle robot(ucfg);

  // Tracks and forecast (Yhat_k): constant velocity over the two frames.
  coconav::TrackHistory tracks(coconav::TrackHistoryConfig{});
  tracks.update(0, prev);
  tracks.update(1, now);
  coconav::Forecast forecast(kH, 64);
  coconav::ConstantVelocityPredictor predictor;  // H = 12
  if (!predictor(tracks, forecast)) std::printf("predictor: partial forecast\n");

  // Start 3 m west of the crowd's centre, heading east at 0.8 m/s.
  coconav::Vec2 centre = coconav::Vec2::Zero();
  for (const auto& o : now) centre += o.position / static_cast<double>(now.size());
  Eigen::Matrix<double, 5, 1> x0;
  x0 << centre.x() - 3.0, centre.y(), 0.0, 0.8, 0.0;  // x, y, theta, v, omega

  // "Your planner": a straight line at constant speed toward a goal 3 m east of the centre.
  coconav::Rollout nominal;
  nominal.resize(kH, coconav::Unicycle::kStateSize, coconav::Unicycle::kControlSize);
  Eigen::MatrixXd controls(2, kH);
  controls.row(0).setConstant(0.8);  // v_cmd, m/s
  controls.row(1).setZero();         // omega_cmd, rad/s
  coconav::rollout(robot, x0.data(), controls, nominal);

  // Radii q_eff per horizon: in a deployment, HorizonCalibrator (example 01) issues them. Here a
  // stand-in growing by 0.1 m per step of look-ahead.
  double q_eff[kH];
  for (int tau = 1; tau <= kH; ++tau) q_eff[tau - 1] = 0.1 * tau;

  const coconav::Certifier certifier(coconav::CertifierConfig{});
  const coconav::StaticObstacles obstacles;  // none
  const coconav::Certificate c = certifier.certify(nominal, forecast, q_eff, obstacles);
  std::printf("nominal: certified=%d margin=%.3f m, binding %s at tau=%d (pedestrian id %d)\n",
              c.certified, c.margin, coconav::to_string(c.binding), c.tau,
              static_cast<int>(c.track_id));

  // The fallback: contingency roll-outs from x0 (u_prev = the command we were executing), then
  // the filter: nominal if certified, else the best certified contingency, else the brake.
  coconav::ContingencyLibrary<coconav::Unicycle> library(robot, coconav::ContingencyConfig{}, kH);
  const Eigen::Vector2d u_prev(0.8, 0.0);
  library.generate(x0.data(), u_prev.data());
  coconav::SafetyFilter<coconav::Unicycle> filter;
  const coconav::FilterDecision& d =
      filter.select(&nominal, library, certifier, forecast, q_eff, obstacles);
  for (int i = 0; d.library_evaluated && i < library.size(); ++i) {
    const coconav::Certificate ci =
        certifier.certify(library.candidate(i), forecast, q_eff, obstacles);
    std::printf("  candidate %-16s scale=%.2f certified=%d margin=%6.3f\n",
                coconav::to_string(library.kind(i)), library.request(i).scale, ci.certified,
                ci.margin);
  }
  std::printf("selected: %s (%s), certified=%d margin=%.3f; %d candidates certified; N_k=%d\n",
              coconav::to_string(d.mode), coconav::to_string(d.kind), d.selected.certified,
              d.selected.margin, d.candidates_certified, d.no_certified_action);
  std::printf("why: %s\n", d.mode == coconav::Mode::kNominal ? "the nominal roll-out certified"
                           : d.mode == coconav::Mode::kContingency
                               ? "nominal failed; best certified contingency by J_sec"
                               : "nothing certified: brake, counted as N_k = 1");

  // Check: an independent re-certification agrees, and the choice is certified or N_k = 1.
  const bool recert = certifier.certify(filter.selected(), forecast, q_eff, obstacles).certified;
  const bool ok = recert == d.selected.certified && (recert || d.no_certified_action);
  std::printf("%s\n", ok ? "check passed" : "check FAILED");
  return ok ? 0 : 1;
}
