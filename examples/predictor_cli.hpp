// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Shared by the command-line apps: the shipped predictors selected by name, and a predictor
/// wrapper with one signature so that the evaluation loops are written once. Offline code:
/// allocates freely. Needs neither Ceres nor anything beyond Eigen and the standard library.

#include <memory>
#include <string>

#include "coconav/core/track_history.hpp"
#include "coconav/core/types.hpp"
#include "coconav/predict/constant_velocity.hpp"
#include "coconav/predict/helbing_molnar.hpp"
#include "coconav/predict/learned.hpp"
#include "coconav/predict/social_force.hpp"

namespace coconav {
namespace cli {

/// The weights shipped in the repository (data/predictors/), for apps built from the tree.
inline std::string default_learned_weights() {
  // This header sits in examples/, the weights in data/predictors/ of the same tree.
  std::string here = __FILE__;
  const auto slash = here.find_last_of('/');
  here = slash == std::string::npos ? std::string(".") : here.substr(0, slash);
  return here + "/../data/predictors/learned_mlp.txt";
}

/// Sets the SocialForceConfig field called `name` (its member name) to `value`. Returns false
/// for an unknown name.
inline bool set_social_force_param(SocialForceConfig& c, const std::string& name, double value) {
  if (name == "relaxation_time_s") {
    c.relaxation_time_s = value;
  } else if (name == "standing_speed_mps") {
    c.standing_speed_mps = value;
  } else if (name == "ped_strength_mps2") {
    c.ped_strength_mps2 = value;
  } else if (name == "ped_range_m") {
    c.ped_range_m = value;
  } else if (name == "obstacle_strength_mps2") {
    c.obstacle_strength_mps2 = value;
  } else if (name == "field_of_view_weight") {
    c.field_of_view_weight = value;
  } else if (name == "interaction_range_m") {
    c.interaction_range_m = value;
  } else if (name == "speed_limit_factor") {
    c.speed_limit_factor = value;
  } else if (name == "max_substep_s") {
    c.max_substep_s = value;
  } else if (name == "closing_speed_scale_mps") {
    c.closing_speed_scale_mps = value;
  } else if (name == "robot_strength_mps2") {
    c.robot_strength_mps2 = value;
  } else if (name == "velocity_points") {
    c.velocity_points = static_cast<int>(value);
  } else {
    return false;
  }
  return true;
}

/// A shipped predictor behind one virtual call (the apps evaluate one at a time).
class AnyPredictor {
 public:
  virtual ~AnyPredictor() = default;
  virtual bool predict(const TrackHistory& tracks, Forecast& out) = 0;
};

template <class P>
class PredictorModel final : public AnyPredictor {
 public:
  explicit PredictorModel(P p) : p_(std::move(p)) {}
  bool predict(const TrackHistory& tracks, Forecast& out) override { return p_(tracks, out); }

 private:
  P p_;
};

/// True when `name` is one of cv, social-force, helbing-molnar, learned, learned-network.
inline bool known_predictor(const std::string& name) {
  return name == "cv" || name == "social-force" || name == "helbing-molnar" || name == "learned" ||
         name == "learned-network";
}

/// Builds the predictor `name` for histories of `history_length` points at step `dt_s`,
/// forecasting `horizon` steps. `cv` is constant velocity from the newest displacement (the
/// ETH/UCY benchmark's baseline; ConstantVelocityPredictor with history_length 2).
/// @throws ConfigError (for example a bad weight file) or std::invalid_argument (unknown name).
inline std::unique_ptr<AnyPredictor> make_predictor(const std::string& name, int history_length,
                                                    int horizon, double dt_s, int max_tracks,
                                                    const std::string& weights_path,
                                                    const SocialForceConfig& social_force = {}) {
  if (name == "cv") {
    ConstantVelocityConfig c;
    c.history_length = history_length < 2 ? history_length : 2;
    c.horizon = horizon;
    return std::make_unique<PredictorModel<ConstantVelocityPredictor>>(
        ConstantVelocityPredictor(c));
  }
  if (name == "social-force") {
    SocialForceConfig c = social_force;
    c.history_length = history_length < 2 ? 2 : history_length;
    c.horizon = horizon;
    c.dt_s = dt_s;
    c.max_pedestrians = max_tracks;
    return std::make_unique<PredictorModel<SocialForcePredictor>>(SocialForcePredictor(c));
  }
  if (name == "helbing-molnar") {  // the model's published parameters, no obstacles, no robot
    HelbingMolnarConfig c;
    c.horizon = horizon;
    c.dt_s = dt_s;
    c.max_pedestrians = max_tracks;
    return std::make_unique<PredictorModel<HelbingMolnarPredictor>>(HelbingMolnarPredictor(c));
  }
  if (name == "learned" || name == "learned-network") {
    LearnedPredictorConfig c;            // `learned`: the defaults, online blend on
    c.online_blend = name == "learned";  // `learned-network`: the trained network alone
    c.horizon = horizon;
    c.dt_s = dt_s;
    c.max_pedestrians = max_tracks;
    return std::make_unique<PredictorModel<LearnedPredictor>>(LearnedPredictor(c, weights_path));
  }
  throw std::invalid_argument("unknown predictor '" + name + "'");
}

}  // namespace cli
}  // namespace coconav
