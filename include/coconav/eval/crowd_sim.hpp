// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Social-force pedestrians (Helbing & Molnar 1995) for the closed-loop evaluation, plus the
/// small deterministic random-number helpers every evaluation component shares.
///
/// The model, per pedestrian a with position r_a, velocity v_a, desired direction e_a and
/// preferred speed v0_a (paper-independent; parameters as in the public `socialforce` package):
///
///   dv_a/dt = (v0_a e_a - v_a) / tau                                 (driving term)
///           + sum_b w(e_a, f_ab) f_ab,  f_ab = -grad_{r_ab} V0 exp(-b_ab / sigma)
///           + sum_obstacles (U0 / R) exp(-d_aO / R) n_aO                  (obstacle repulsion)
///
/// with the elliptical semi-minor axis 2 b = sqrt((|r_ab| + |r_ab - s_b|)^2 - |s_b|^2), where
/// s_b = v_b * step_time is the other pedestrian's step, w = 1 inside the field of view (200 deg)
/// and 0.5 outside, and |v_a| capped at max_speed_factor * v0_a. Integration is semi-implicit
/// Euler (velocity first, then position) with all forces evaluated on the state at the start of
/// the sub-step, so the result does not depend on the order of the pedestrians.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <utility>
#include <vector>

#include "coconav/core/error.hpp"
#include "coconav/core/types.hpp"
#include "coconav/eval/orca.hpp"

namespace coconav::eval {

/// SplitMix64 finaliser: mixes seeds so that nearby seeds give unrelated streams.
inline std::uint64_t mix_seed(std::uint64_t a, std::uint64_t b = 0) noexcept {
  std::uint64_t z = a + 0x9E3779B97F4A7C15ULL * (b + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// Deterministic random stream (std::mt19937_64) with distribution code of our own, so that a
/// seed gives the same episode with every standard library.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  /// Uniform in [0, 1).
  double uniform() noexcept { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }
  /// Standard normal (Box-Muller, one value per call).
  double normal() noexcept {
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
  }
  double normal(double mean, double stddev) noexcept { return mean + stddev * normal(); }
  std::uint64_t next() noexcept { return engine_(); }

 private:
  std::mt19937_64 engine_;
};

/// Social-force parameters (defaults: Helbing & Molnar 1995 as in the `socialforce` package).
struct SocialForceConfig {
  double relaxation_time_s = 0.5;   ///< tau of the driving term, seconds
  double ped_v0_m2ps2 = 2.1;        ///< pedestrian repulsion strength V0, m^2/s^2
  double ped_sigma_m = 0.3;         ///< pedestrian repulsion range sigma, metres
  double step_time_s = 0.4;         ///< time scale of the other pedestrian's step s_b, seconds
  double obstacle_u0_m2ps2 = 10.0;  ///< obstacle repulsion strength U0, m^2/s^2
  double obstacle_r_m = 0.2;        ///< obstacle repulsion range R, metres
  double fov_deg = 200.0;           ///< full field-of-view angle, degrees
  double out_of_view_factor = 0.5;  ///< weight of pedestrians outside the field of view
  double max_speed_factor = 1.3;    ///< speed cap as a multiple of the preferred speed
  double min_distance_m = 1e-3;     ///< distances are floored here to keep forces finite

  void validate() const {
    coconav::detail::require(relaxation_time_s > 0.0, "SocialForceConfig::relaxation_time_s",
                             "must be positive");
    coconav::detail::require(ped_v0_m2ps2 >= 0.0, "SocialForceConfig::ped_v0_m2ps2",
                             "must be non-negative");
    coconav::detail::require(ped_sigma_m > 0.0, "SocialForceConfig::ped_sigma_m",
                             "must be positive");
    coconav::detail::require(step_time_s >= 0.0, "SocialForceConfig::step_time_s",
                             "must be non-negative");
    coconav::detail::require(obstacle_u0_m2ps2 >= 0.0, "SocialForceConfig::obstacle_u0_m2ps2",
                             "must be non-negative");
    coconav::detail::require(obstacle_r_m > 0.0, "SocialForceConfig::obstacle_r_m",
                             "must be positive");
    coconav::detail::require(fov_deg > 0.0 && fov_deg <= 360.0, "SocialForceConfig::fov_deg",
                             "must be in (0, 360]");
    coconav::detail::require(out_of_view_factor >= 0.0 && out_of_view_factor <= 1.0,
                             "SocialForceConfig::out_of_view_factor", "must be in [0, 1]");
    coconav::detail::require(max_speed_factor >= 1.0, "SocialForceConfig::max_speed_factor",
                             "must be at least 1");
    coconav::detail::require(min_distance_m > 0.0, "SocialForceConfig::min_distance_m",
                             "must be positive");
  }
};

/// One simulated pedestrian.
struct Pedestrian {
  TrackId id = 0;
  Vec2 position = Vec2::Zero();  ///< metres
  Vec2 velocity = Vec2::Zero();  ///< m/s
  Vec2 goal = Vec2::Zero();      ///< metres
  double preferred_speed_mps = 1.2;
  double radius_m = 0.25;
  double heading_offset_rad = 0.0;  ///< rotation of the desired direction (shift heading noise)
  double goal_set_time_s = 0.0;     ///< when the current goal was assigned (stuck detection)
  bool exit_goal = true;            ///< goal lies on the scenario's exit line (flow scenarios)
};

/// An agent the pedestrians react to but do not move (the robot, in the robot-aware mode).
struct ExternalAgent {
  Vec2 position = Vec2::Zero();  ///< metres
  Vec2 velocity = Vec2::Zero();  ///< m/s
};

/// How the pedestrians move (docs/evaluation.md, "Crowd models").
enum class CrowdModel {
  kSocialForce,  ///< Helbing & Molnar's social forces (the default; SocialForceConfig)
  kOrca,         ///< optimal reciprocal collision avoidance (eval/orca.hpp; OrcaConfig)
};

inline const char* to_string(CrowdModel m) noexcept {
  return m == CrowdModel::kOrca ? "orca" : "social-force";
}

/// The crowd integrator over a set of pedestrians: social forces (default) or ORCA. Owns no
/// randomness: scenario code decides spawns, goals and noise. The desired direction (goal and
/// heading offset) and the preferred speed drive both models.
class SocialForceCrowd {
 public:
  explicit SocialForceCrowd(const SocialForceConfig& config,
                            CrowdModel model = CrowdModel::kSocialForce,
                            const OrcaConfig& orca = OrcaConfig{})
      : config_(config), model_(model), orca_(orca) {
    config_.validate();
    orca_.validate();
    cos_half_fov_ = std::cos(0.5 * config_.fov_deg * 3.14159265358979323846 / 180.0);
  }

  const SocialForceConfig& config() const noexcept { return config_; }
  CrowdModel model() const noexcept { return model_; }
  const OrcaConfig& orca() const noexcept { return orca_; }
  std::vector<Pedestrian>& pedestrians() noexcept { return peds_; }
  const std::vector<Pedestrian>& pedestrians() const noexcept { return peds_; }

  /// Desired direction e_a: unit vector to the goal rotated by the heading offset (zero vector
  /// when at the goal).
  Vec2 desired_direction(const Pedestrian& a) const noexcept {
    Vec2 d = a.goal - a.position;
    const double n = d.norm();
    if (n < 1e-9) return Vec2::Zero();
    d /= n;
    if (a.heading_offset_rad != 0.0) {
      const double c = std::cos(a.heading_offset_rad), s = std::sin(a.heading_offset_rad);
      d = Vec2(c * d.x() - s * d.y(), s * d.x() + c * d.y());
    }
    return d;
  }

  /// Repulsive force on a pedestrian at r_a from an agent at r_b moving with v_b, before the
  /// field-of-view weight: f = -grad V0 exp(-b/sigma) (Helbing & Molnar 1995, Eq. 4), m/s^2.
  Vec2 pair_force(const Vec2& r_a, const Vec2& r_b, const Vec2& v_b) const noexcept {
    const Vec2 r = r_a - r_b;
    const Vec2 s = v_b * config_.step_time_s;
    double n1_len = r.norm();
    Vec2 n1 = n1_len > config_.min_distance_m ? Vec2(r / n1_len) : Vec2(1.0, 0.0);
    n1_len = std::max(n1_len, config_.min_distance_m);
    const Vec2 rs = r - s;
    const double n2_len_raw = rs.norm();
    const Vec2 n2 = n2_len_raw > config_.min_distance_m ? Vec2(rs / n2_len_raw) : n1;
    const double n2_len = std::max(n2_len_raw, config_.min_distance_m);
    const double sum = n1_len + n2_len;
    const double b2 = 0.25 * (sum * sum - s.squaredNorm());
    const double b = std::sqrt(std::max(b2, config_.min_distance_m * config_.min_distance_m));
    // db/dr = S (n1 + n2) / (4 b); force = (V0 / sigma) exp(-b / sigma) db/dr.
    const Vec2 db = sum * (n1 + n2) / (4.0 * b);
    return (config_.ped_v0_m2ps2 / config_.ped_sigma_m) * std::exp(-b / config_.ped_sigma_m) * db;
  }

  /// Field-of-view weight: 1 when the source lies within fov/2 of the desired direction e
  /// (judged by -f, which points towards the source), out_of_view_factor otherwise.
  double view_weight(const Vec2& e, const Vec2& f) const noexcept {
    const double fn = f.norm();
    if (fn <= 0.0 || e.squaredNorm() <= 0.0) return 1.0;
    return (-f).dot(e) >= fn * cos_half_fov_ ? 1.0 : config_.out_of_view_factor;
  }

  /// Obstacle repulsion (U0 / R) exp(-d / R) n on a point at r, summed over discs (d measured to
  /// the disc surface) and segments, m/s^2.
  Vec2 obstacle_force(const Vec2& r, const StaticObstacles& obstacles) const noexcept {
    Vec2 f = Vec2::Zero();
    const double k = config_.obstacle_u0_m2ps2 / config_.obstacle_r_m;
    for (const DiscObstacle& o : obstacles.discs) {
      const Vec2 d = r - o.center;
      const double n = d.norm();
      const Vec2 dir = n > 1e-9 ? Vec2(d / n) : Vec2(1.0, 0.0);
      const double dist = std::max(n - o.radius_m, config_.min_distance_m);
      f += k * std::exp(-dist / config_.obstacle_r_m) * dir;
    }
    for (const SegmentObstacle& sgm : obstacles.segments) {
      const Vec2 ab = sgm.b - sgm.a;
      const double len2 = ab.squaredNorm();
      double t = len2 > 0.0 ? (r - sgm.a).dot(ab) / len2 : 0.0;
      t = std::clamp(t, 0.0, 1.0);
      const Vec2 d = r - (sgm.a + t * ab);
      const double n = d.norm();
      const Vec2 dir = n > 1e-9 ? Vec2(d / n) : Vec2(1.0, 0.0);
      const double dist = std::max(n, config_.min_distance_m);
      f += k * std::exp(-dist / config_.obstacle_r_m) * dir;
    }
    return f;
  }

  /// Total acceleration of pedestrian `a` (index) on the current state, m/s^2.
  Vec2 acceleration(std::size_t a, const StaticObstacles& obstacles,
                    const std::optional<ExternalAgent>& robot) const noexcept {
    const Pedestrian& pa = peds_[a];
    const Vec2 e = desired_direction(pa);
    Vec2 acc = (pa.preferred_speed_mps * e - pa.velocity) / config_.relaxation_time_s;
    for (std::size_t b = 0; b < peds_.size(); ++b) {
      if (b == a) continue;
      const Vec2 f = pair_force(pa.position, peds_[b].position, peds_[b].velocity);
      acc += view_weight(e, f) * f;
    }
    if (robot) {
      const Vec2 f = pair_force(pa.position, robot->position, robot->velocity);
      acc += view_weight(e, f) * f;
    }
    acc += obstacle_force(pa.position, obstacles);
    return acc;
  }

  /// Advances all pedestrians by dt_s (semi-implicit Euler, synchronous update, speed cap).
  /// `robot` is the robot when pedestrians are robot-aware, empty when they are robot-blind.
  void step(double dt_s, const StaticObstacles& obstacles,
            const std::optional<ExternalAgent>& robot) {
    if (model_ == CrowdModel::kOrca) {
      step_orca(dt_s, obstacles, robot);
      return;
    }
    acc_.resize(peds_.size());
    for (std::size_t a = 0; a < peds_.size(); ++a) acc_[a] = acceleration(a, obstacles, robot);
    for (std::size_t a = 0; a < peds_.size(); ++a) {
      Pedestrian& p = peds_[a];
      p.velocity += dt_s * acc_[a];
      const double cap = config_.max_speed_factor * p.preferred_speed_mps;
      const double speed = p.velocity.norm();
      if (speed > cap) p.velocity *= cap / speed;
      if (!p.velocity.allFinite()) p.velocity.setZero();
      p.position += dt_s * p.velocity;
    }
  }

 private:
  /// ORCA sub-step: every pedestrian's new velocity from the state at the start of the step
  /// (synchronous, order-independent), then positions.
  void step_orca(double dt_s, const StaticObstacles& obstacles,
                 const std::optional<ExternalAgent>& robot) {
    next_velocity_.resize(peds_.size());
    for (std::size_t a = 0; a < peds_.size(); ++a)
      next_velocity_[a] = orca_velocity(a, dt_s, obstacles, robot);
    for (std::size_t a = 0; a < peds_.size(); ++a) {
      Pedestrian& p = peds_[a];
      p.velocity = next_velocity_[a].allFinite() ? next_velocity_[a] : Vec2::Zero();
      p.position += dt_s * p.velocity;
    }
  }

  Vec2 orca_velocity(std::size_t a, double dt_s, const StaticObstacles& obstacles,
                     const std::optional<ExternalAgent>& robot) {
    const Pedestrian& pa = peds_[a];
    const double ra = pa.radius_m + orca_.radius_margin_m;
    planes_.clear();
    // The nearest max_neighbors pedestrians within the neighbour distance.
    near_.clear();
    const double reach2 = orca_.neighbor_distance_m * orca_.neighbor_distance_m;
    for (std::size_t b = 0; b < peds_.size(); ++b) {
      if (b == a) continue;
      const double d2 = (peds_[b].position - pa.position).squaredNorm();
      if (d2 < reach2) near_.push_back({d2, b});
    }
    const std::size_t keep =
        std::min(near_.size(), static_cast<std::size_t>(std::max(orca_.max_neighbors, 0)));
    std::partial_sort(near_.begin(), near_.begin() + static_cast<std::ptrdiff_t>(keep),
                      near_.end());
    for (std::size_t k = 0; k < keep; ++k) {
      const Pedestrian& pb = peds_[near_[k].second];
      planes_.push_back(orca_half_plane(pa.position, pa.velocity, pb.position, pb.velocity,
                                        ra + pb.radius_m + orca_.radius_margin_m,
                                        orca_.time_horizon_s, dt_s, 0.5));
    }
    if (robot && (robot->position - pa.position).squaredNorm() < reach2) {
      planes_.push_back(orca_half_plane(pa.position, pa.velocity, robot->position, robot->velocity,
                                        ra + orca_.robot_radius_m, orca_.time_horizon_s, dt_s,
                                        orca_.robot_responsibility));
    }
    // Static discs, and the nearest point of each segment, as agents that do not move.
    for (const DiscObstacle& o : obstacles.discs) {
      if ((o.center - pa.position).norm() - o.radius_m > orca_.neighbor_distance_m) continue;
      planes_.push_back(orca_half_plane(pa.position, pa.velocity, o.center, Vec2::Zero(),
                                        ra + o.radius_m, orca_.obstacle_time_horizon_s, dt_s, 1.0));
    }
    for (const SegmentObstacle& sgm : obstacles.segments) {
      const Vec2 ab = sgm.b - sgm.a;
      const double len2 = ab.squaredNorm();
      const double t =
          len2 > 0.0 ? std::clamp((pa.position - sgm.a).dot(ab) / len2, 0.0, 1.0) : 0.0;
      const Vec2 c = sgm.a + t * ab;
      if ((c - pa.position).norm() > orca_.neighbor_distance_m) continue;
      planes_.push_back(orca_half_plane(pa.position, pa.velocity, c, Vec2::Zero(), ra,
                                        orca_.obstacle_time_horizon_s, dt_s, 1.0));
    }
    const Vec2 preferred = pa.preferred_speed_mps * desired_direction(pa);
    return solver_.solve(planes_, preferred, orca_.max_speed_factor * pa.preferred_speed_mps);
  }

  SocialForceConfig config_;
  CrowdModel model_ = CrowdModel::kSocialForce;
  OrcaConfig orca_;
  double cos_half_fov_ = 0.0;
  std::vector<Pedestrian> peds_;
  std::vector<Vec2> acc_;
  std::vector<Vec2> next_velocity_;                   // ORCA scratch
  std::vector<VelocityHalfPlane> planes_;             // ORCA scratch
  std::vector<std::pair<double, std::size_t>> near_;  // ORCA scratch
  OrcaVelocitySolver solver_;
};

}  // namespace coconav::eval
