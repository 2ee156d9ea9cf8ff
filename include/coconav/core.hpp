// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Every part of CoCoNav that needs only Eigen, in one include (target `CoCoNav::core`):
/// tracking, scoring and the forecast archive, the conformal calibrators (CPI, quantile
/// tracker, ACI) and their bounds, prediction, robot models and roll-outs, the certifier, the
/// contingency library, the safety filter and the ledger. No Ceres header is reached from here.
/// The soft MPC and the reference planner are added by "coconav/coconav.hpp". The evaluation
/// harness (`coconav/eval/`: simulator, baselines, result files) is not part of either umbrella.
/// scripts/ci_copy_in.sh fails when a header of those folders is missing from this list.

#include "coconav/certify/certifier.hpp"
#include "coconav/conformal/aci.hpp"
#include "coconav/conformal/bounds.hpp"
#include "coconav/conformal/calibration_state.hpp"
#include "coconav/conformal/calibrator.hpp"
#include "coconav/conformal/cpi.hpp"
#include "coconav/conformal/defaults.hpp"
#include "coconav/conformal/horizon_calibrator.hpp"
#include "coconav/conformal/quantile_tracker.hpp"
#include "coconav/conformal/status.hpp"
#include "coconav/contingency/library.hpp"
#include "coconav/core/error.hpp"
#include "coconav/core/track_history.hpp"
#include "coconav/core/types.hpp"
#include "coconav/guidance/route_guidance.hpp"
#include "coconav/models/double_integrator.hpp"
#include "coconav/models/dynamics.hpp"
#include "coconav/models/rollout.hpp"
#include "coconav/models/unicycle.hpp"
#include "coconav/predict/constant_velocity.hpp"
#include "coconav/predict/helbing_molnar.hpp"
#include "coconav/predict/learned.hpp"
#include "coconav/predict/predictor.hpp"
#include "coconav/predict/social_force.hpp"
#include "coconav/safety/ledger.hpp"
#include "coconav/safety/safety_filter.hpp"
#include "coconav/safety/violation.hpp"
#include "coconav/scoring/forecast_archive.hpp"
#include "coconav/scoring/score.hpp"
#include "coconav/version.hpp"
