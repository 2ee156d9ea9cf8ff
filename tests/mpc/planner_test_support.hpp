// SPDX-License-Identifier: MIT
#pragma once

// Test-only helpers for the reliability tests of the reference composition: a predictor and a
// dynamics model that misbehave on demand, a small crowd, and the per-step invariants every
// cycle must satisfy whatever the input.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <vector>

#include "coconav/models/unicycle.hpp"
#include "coconav/planner.hpp"

namespace coconav {
namespace testing {

/// How HostilePredictor misbehaves on its next calls.
enum class PredictorFault {
  kNone,          ///< constant velocity, correct
  kReturnFalse,   ///< reports failure
  kThrow,         ///< throws std::runtime_error
  kWrongHorizon,  ///< replaces `out` by a forecast of horizon H - 1 (H >= 2) or H + 1
  kMissingTrack,  ///< leaves out the first track of the history
  kNanPoint,      ///< one forecast point is NaN
  kInfPoint,      ///< one forecast point is +inf
  kShrunkRadius,  ///< every radius set to 0 (the planner must use the observed radius)
  kExtraTracks,   ///< adds entries for ids that are not tracked (must be ignored)
};

/// A predictor whose behaviour the test switches through a shared control block (predictors
/// are copied into the planner).
struct HostilePredictor {
  struct Control {
    PredictorFault fault = PredictorFault::kNone;
    std::int64_t calls = 0;
  };
  std::shared_ptr<Control> control = std::make_shared<Control>();
  ConstantVelocityPredictor cv;

  explicit HostilePredictor(int horizon = 12) : cv(ConstantVelocityConfig{8, horizon}) {}

  bool operator()(const TrackHistory& tracks, Forecast& out) {
    ++control->calls;
    switch (control->fault) {
      case PredictorFault::kNone:
        return cv(tracks, out);
      case PredictorFault::kReturnFalse:
        cv(tracks, out);
        return false;
      case PredictorFault::kThrow:
        cv(tracks, out);
        throw std::runtime_error("predictor failure");
      case PredictorFault::kWrongHorizon: {
        const int h = out.horizon() >= 2 ? out.horizon() - 1 : out.horizon() + 1;
        out = Forecast(h, out.capacity());
        ConstantVelocityPredictor other(ConstantVelocityConfig{8, h});
        return other(tracks, out);
      }
      case PredictorFault::kMissingTrack: {
        if (!cv(tracks, out)) return false;
        // Rebuild without the first track (same storage: clear and re-add).
        Forecast copy = out;  // test code: allocation is fine here
        out.clear();
        for (int j = 1; j < copy.size(); ++j) {
          const int d = out.add(copy.id(j), copy.radius(j));
          for (int tau = 1; tau <= copy.horizon(); ++tau) out.at(d, tau) = copy.at(j, tau);
        }
        return true;
      }
      case PredictorFault::kNanPoint:
      case PredictorFault::kInfPoint: {
        if (!cv(tracks, out)) return false;
        if (out.size() > 0) {
          const double bad = control->fault == PredictorFault::kNanPoint
                                 ? std::numeric_limits<double>::quiet_NaN()
                                 : std::numeric_limits<double>::infinity();
          out.at(out.size() - 1, out.horizon()).x() = bad;
        }
        return true;
      }
      case PredictorFault::kShrunkRadius: {
        if (!cv(tracks, out)) return false;
        Forecast copy = out;
        out.clear();
        for (int j = 0; j < copy.size(); ++j) {
          const int d = out.add(copy.id(j), 0.0);
          for (int tau = 1; tau <= copy.horizon(); ++tau) out.at(d, tau) = copy.at(j, tau);
        }
        return true;
      }
      case PredictorFault::kExtraTracks: {
        if (!cv(tracks, out)) return false;
        for (int e = 0; e < 2; ++e) {
          const int d = out.add(1000000 + e, 0.25);
          if (d < 0) break;
          for (int tau = 1; tau <= out.horizon(); ++tau)
            out.at(d, tau) = Vec2(std::numeric_limits<double>::quiet_NaN(), 0.0);
        }
        return true;
      }
    }
    return false;
  }
};

/// The unicycle with a switch that makes step() return NaN (for doubles and Jets alike) on
/// every `period`-th call while enabled: a user model with a numerical glitch.
class GlitchyUnicycle {
 public:
  static constexpr int kStateSize = Unicycle::kStateSize;
  static constexpr int kControlSize = Unicycle::kControlSize;
  static constexpr int kVCmd = Unicycle::kVCmd;
  static constexpr int kOmegaCmd = Unicycle::kOmegaCmd;

  struct Control {
    bool enabled = false;
    std::int64_t period = 1;  ///< NaN on every period-th call (1: every call)
    std::int64_t calls = 0;
    std::int64_t nans = 0;
  };

  explicit GlitchyUnicycle(const UnicycleConfig& c = UnicycleConfig{})
      : base_(c), control_(std::make_shared<Control>()) {}

  template <typename T>
  void step(const T* x, const T* u, T* x_next) const {
    base_.step(x, u, x_next);
    Control& c = *control_;
    ++c.calls;
    if (c.enabled && c.calls % c.period == 0) {
      ++c.nans;
      x_next[Unicycle::kX] = T(std::numeric_limits<double>::quiet_NaN());
    }
  }
  template <typename T>
  Eigen::Matrix<T, 2, 1> position(const T* x) const {
    return base_.position(x);
  }
  double control_lower(int i) const noexcept { return base_.control_lower(i); }
  double control_upper(int i) const noexcept { return base_.control_upper(i); }
  void stop_control(const double* x, double* u) const noexcept { base_.stop_control(x, u); }
  double dt() const noexcept { return base_.dt(); }

  Control& control() const noexcept { return *control_; }
  const Unicycle& base() const noexcept { return base_; }

 private:
  Unicycle base_;
  std::shared_ptr<Control> control_;
};

/// A pedestrian of the test crowds: constant velocity unless the test moves it.
struct Walker {
  TrackId id = 0;
  Vec2 p = Vec2::Zero();
  Vec2 v = Vec2::Zero();  ///< m/s
  double radius_m = 0.25;
};

/// Checks the invariants of one cycle and the pathwise inequality of Theorem 1 as the planner
/// records it (V_k, e_k, B_k with N_{k-1}); `previous_n` carries N_{k-1} between calls.
template <class Report>
void expect_cycle_invariants(const Report& r, bool* previous_n) {
  EXPECT_FALSE(r.mode == Mode::kNominal && !r.selected.certified)
      << "uncertified nominal executed at k=" << r.k;
  EXPECT_TRUE(r.command.allFinite()) << "non-finite command at k=" << r.k;
  EXPECT_EQ(r.no_certified_action, !r.selected.certified) << "k=" << r.k;
  if (r.k > 0) {
    const int rhs =
        (r.miss_one_step ? 1 : 0) + (r.perception_exception ? 1 : 0) + (*previous_n ? 1 : 0);
    EXPECT_LE(r.violation ? 1 : 0, rhs) << "pathwise inequality broken at k=" << r.k;
  }
  *previous_n = r.no_certified_action;
}

/// Deterministic timing: no wall-clock budget or deadline (the solver stops on its iteration
/// limit), so the outcome of every cycle is reproducible on a loaded machine. The calibrator is
/// CPI with a fixed 5 cm step and a small integrator gain, which settles within a few cycles of
/// a restart; with the defaults (proportional rate over 100 scores) one start-up transient
/// keeps the long-horizon radii at metres for ~100 cycles, and the fault tests could not tell
/// a recovered planner from a cautious one.
inline PlannerConfig deterministic_config() {
  PlannerConfig c;
  c.mpc.time_budget_s = std::numeric_limits<double>::infinity();
  c.deadline_s = std::numeric_limits<double>::infinity();
  c.calibrator.cpi.proportional_lr = false;
  c.calibrator.cpi.learning_rate = 0.05;
  c.calibrator.cpi.k_i = 0.5;
  // B within the whole relevance radius (5 m): the walkers of PlannerHarness are 3 m to the
  // side, and the fault tests expect a vanished or reborn walker to be charged.
  c.exception_radius_m = std::numeric_limits<double>::infinity();
  return c;
}

/// The robot drives north from the origin towards (0, 30) at 0.7 m/s between two files of
/// pedestrians walking north at 0.6 m/s, 3 m to each side, observed with 3 cm of seeded
/// tracker noise (so that the scores are not degenerate zeros): every pedestrian is safety
/// relevant (within 5 m) and none is in the way, so clean cycles mostly run the certified
/// nominal.
template <class Dynamics>
class PlannerHarness {
 public:
  using Planner = CoCoNavPlanner<Dynamics, HostilePredictor>;
  using Tamper = std::function<void(typename Planner::Input&, std::vector<PedestrianObservation>&)>;

  explicit PlannerHarness(const PlannerConfig& config = deterministic_config(),
                          const Dynamics& model = Dynamics{})
      : model_(model), planner_(model_, HostilePredictor(config.horizon), config) {
    x_ << 0.0, 0.0, 1.5707963267948966, 0.0, 0.0;
    for (int j = 0; j < 4; ++j) {
      const double side = j % 2 == 0 ? -3.0 : 3.0;
      walkers_.push_back({j, Vec2(side, -1.0 + 2.0 * (j / 2)), Vec2(0.0, 0.6), 0.25});
    }
    in_.reference.goal = Vec2(0.0, 30.0);
    in_.reference.desired_speed_mps = 0.7;
  }

  /// One cycle; `tamper` may corrupt the input after the clean frame is built.
  const typename Planner::Report& cycle(const Tamper& tamper = {}) {
    observations_.clear();
    for (const Walker& w : walkers_) {
      const Vec2 noise(noise_(rng_), noise_(rng_));
      observations_.push_back({w.id, w.p + noise, w.radius_m});
    }
    in_.time_s = t_;
    in_.state = x_;
    in_.pedestrians = &observations_;
    if (tamper) tamper(in_, observations_);
    const typename Planner::Report& r = planner_.step(in_);
    expect_cycle_invariants(r, &previous_n_);
    // The robot follows its model with the returned command; pedestrians walk on.
    Eigen::Matrix<double, 5, 1> next;
    truth().step(x_.data(), r.command.data(), next.data());
    x_ = next;
    for (Walker& w : walkers_) w.p += w.v * truth().dt();
    t_ += truth().dt();
    return r;
  }

  /// Runs `n` clean cycles and returns how many were nominal.
  int clean(int n) {
    int nominal = 0;
    for (int i = 0; i < n; ++i) nominal += cycle().mode == Mode::kNominal ? 1 : 0;
    return nominal;
  }

  Planner& planner() { return planner_; }
  const Dynamics& model() const { return model_; }
  HostilePredictor::Control& predictor() { return *planner_.predictor().control; }
  std::vector<Walker>& walkers() { return walkers_; }
  double& time() { return t_; }
  Eigen::Matrix<double, 5, 1>& state() { return x_; }
  LedgerReport ledger() const { return planner_.ledger().report(); }

 private:
  /// The model the robot really follows: the planner's own, minus any injected glitch.
  const Unicycle& truth() const { return true_model(model_); }
  static const Unicycle& true_model(const Unicycle& u) { return u; }
  static const Unicycle& true_model(const GlitchyUnicycle& g) { return g.base(); }

  Dynamics model_;
  Planner planner_;
  typename Planner::Input in_;
  Eigen::Matrix<double, 5, 1> x_;
  std::vector<Walker> walkers_;
  std::vector<PedestrianObservation> observations_;
  double t_ = 0.0;
  bool previous_n_ = false;
  std::mt19937 rng_{4242u};
  std::normal_distribution<double> noise_{0.0, 0.03};
};

}  // namespace testing
}  // namespace coconav
