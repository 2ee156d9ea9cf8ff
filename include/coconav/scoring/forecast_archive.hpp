// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Causal forecast logging: each forecast Ŷ_k^{1:H}, its track identities and its thresholds
/// q_{k+1}^{tau,raw} are stored when issued and scored tau steps later against the observations
/// (paper Section III-B, "Casual multi-step scores"; Algorithm 1, "Archive the issued forecasts,
/// identities, and thresholds"). Also produces the perception exception B_k of Theorem 1.

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "coconav/core/error.hpp"
#include "coconav/core/track_history.hpp"
#include "coconav/core/types.hpp"
#include "coconav/scoring/score.hpp"

namespace coconav {

/// Sizes and rules of the archive.
struct ArchiveConfig {
  int horizon = 12;     ///< H, steps, >= 1
  int max_tracks = 64;  ///< tracks per stored forecast, >= 1
  JointScore score = JointScore::kStacked;
  /// Radius around the robot (metres, > 0, +inf = every pedestrian) inside which a pedestrian
  /// is safety relevant for the perception exception B_k (the set J_k of the paper).
  double relevance_radius_m = std::numeric_limits<double>::infinity();

  /// @throws ConfigError naming the field.
  void validate() const {
    detail::require(horizon >= 1, "ArchiveConfig::horizon", "must be at least 1");
    detail::require(max_tracks >= 1, "ArchiveConfig::max_tracks", "must be at least 1");
    detail::require(relevance_radius_m > 0.0, "ArchiveConfig::relevance_radius_m",
                    "must be positive (use +inf for every pedestrian)");
    detail::require(score == JointScore::kStacked || score == JointScore::kMax,
                    "ArchiveConfig::score", "unknown joint score");
  }
};

/// The delayed score s_k^tau of the forecast issued at k - tau.
struct HorizonScore {
  bool available = false;  ///< a forecast for k - tau exists and matched >= 1: `score` is valid
  bool issued = false;     ///< a forecast for k - tau exists (available or not)
  double score = 0.0;      ///< s_k^tau, metres (Eq. compact_joint_score); 0 when unavailable
  /// q_{k-tau+1}^{tau,raw} stored with that forecast (the threshold the score is judged
  /// against); NaN when `issued` is false.
  double issued_q_raw = std::numeric_limits<double>::quiet_NaN();
  int matched = 0;  ///< |M_k^tau|: forecast tracks observed continuously since k - tau
  int missing = 0;  ///< forecast tracks not consistently matched (ended, or id reused)
};

/// Everything `ForecastArchive::evaluate()` learns at step k.
struct ArchiveReport {
  std::vector<HorizonScore> per_tau;  ///< size H, index tau - 1
  /// Relevant tracks of the forecast issued at k-1 that are not consistently matched at k.
  int missing_relevant = 0;
  /// Relevant tracks observed at k that the forecast issued at k-1 did not cover (births,
  /// reused ids, tracks the predictor dropped).
  int unforecast_relevant = 0;
  bool one_step_issued = false;  ///< a forecast for k-1 exists (otherwise B_k is not judged)
  bool time_rejected = false;    ///< k not strictly after the previous evaluate(): all empty

  /// B_k of Theorem 1: some safety-relevant pedestrian was not covered by the one-step
  /// certificate's forecast.
  bool perception_exception() const noexcept {
    return missing_relevant > 0 || unforecast_relevant > 0;
  }
};

/// Ring of H + 1 stored forecasts, allocated at construction (memory bounded by H whatever
/// the run length). Rules in docs/scoring.md.
class ForecastArchive {
 public:
  /// @throws ConfigError when `config` is invalid.
  explicit ForecastArchive(const ArchiveConfig& config) : config_(config) {
    config_.validate();
    const int h = config_.horizon;
    slots_.resize(static_cast<std::size_t>(h) + 1);
    for (Slot& s : slots_) {
      s.forecast = Forecast(h, config_.max_tracks);
      s.q_raw.assign(static_cast<std::size_t>(h), 0.0);
    }
    report_.per_tau.assign(static_cast<std::size_t>(h), HorizonScore{});
    errors_.assign(static_cast<std::size_t>(h) * static_cast<std::size_t>(config_.max_tracks), 0.0);
    normalized_.assign(static_cast<std::size_t>(config_.max_tracks), 0.0);
    error_count_.assign(static_cast<std::size_t>(h), 0);
  }

  const ArchiveConfig& config() const noexcept { return config_; }
  int horizon() const noexcept { return config_.horizon; }

  /// Scores every horizon at step k against `tracks` (already updated at k; when
  /// tracks.last_step() != k nothing counts as observed at k) and judges B_k around
  /// `robot_position` (metres). Call before `issue(k, ...)`. Never allocates.
  const ArchiveReport& evaluate(std::int64_t k, const TrackHistory& tracks,
                                const Vec2& robot_position) noexcept {
    ArchiveReport& r = report_;
    for (HorizonScore& h : r.per_tau) h = HorizonScore{};
    r.missing_relevant = 0;
    r.unforecast_relevant = 0;
    r.one_step_issued = false;
    r.time_rejected = false;
    for (int& c : error_count_) c = 0;
    if (has_evaluated_ && k <= last_evaluated_) {
      r.time_rejected = true;
      return r;
    }
    has_evaluated_ = true;
    last_evaluated_ = k;
    const bool observed_now = tracks.has_step() && tracks.last_step() == k;
    const double radius = config_.relevance_radius_m;

    for (int tau = 1; tau <= config_.horizon; ++tau) {
      const Slot* s = find_slot(k - tau);
      if (s == nullptr) continue;
      HorizonScore& h = r.per_tau[static_cast<std::size_t>(tau - 1)];
      h.issued = true;
      h.issued_q_raw = s->q_raw[static_cast<std::size_t>(tau - 1)];
      double* err = errors_for(tau);
      const Forecast& f = s->forecast;
      for (int j = 0; j < f.size(); ++j) {
        const int i = observed_now ? matched_index(tracks, f.id(j), k - tau) : -1;
        if (i < 0) {
          ++h.missing;
          if (tau == 1 && within(f.at(j, 1), s->robot_position, radius)) ++r.missing_relevant;
          continue;
        }
        const double e = individual_error(tracks.position(i, 0), f.at(j, tau));
        normalized_[static_cast<std::size_t>(h.matched)] = e / f.scale(j);
        err[h.matched++] = e;
      }
      error_count_[static_cast<std::size_t>(tau - 1)] = h.matched;
      if (h.matched > 0) {
        h.available = true;
        // Scores of the normalised errors d_j / sigma_j (Forecast::scale; exactly d_j when
        // every scale is 1), so that s <= q means d_j <= q sigma_j for every matched track.
        h.score = joint_score(normalized_.data(), h.matched, config_.score);
      }
      if (tau == 1) {
        r.one_step_issued = true;
        if (observed_now) {
          for (int i = 0; i < tracks.size(); ++i) {
            if (!within(tracks.position(i, 0), robot_position, radius)) continue;
            const bool continuing = tracks.since(i) <= k - 1 && tracks.length(i) >= 2;
            bool covered = continuing && f.find(tracks.id(i)) >= 0;
            // A continuing track the k-1 forecast left out because it was then outside the
            // relevance radius (J_{k-1} is the tracks within it) is not an exception: by the
            // radius condition it cannot violate the clearance at k (docs/scoring.md).
            if (!covered && continuing &&
                !within(tracks.position(i, 1), s->robot_position, radius)) {
              covered = true;
            }
            if (!covered) ++r.unforecast_relevant;
          }
        }
      }
    }
    return r;
  }

  /// Stores the forecast issued at step k with its thresholds `q_raw[tau-1]` =
  /// q_{k+1}^{tau,raw} (H values, +inf allowed) and the robot position (metres) at issue.
  ///
  /// Returns false and stores nothing when: k is not strictly after the previous issue,
  /// `forecast.horizon() != H`, `forecast.size() > max_tracks`, `q_raw` is null or holds a
  /// NaN, `robot_position` or a forecast position is non-finite. The horizons that would have
  /// scored it then report `issued = false` (no score, no B judged against it).
  bool issue(std::int64_t k, const Forecast& forecast, const double* q_raw,
             const Vec2& robot_position) noexcept {
    if (has_issued_ && k <= last_issued_) return false;
    if (forecast.horizon() != config_.horizon || forecast.size() > config_.max_tracks) return false;
    if (q_raw == nullptr || !robot_position.allFinite()) return false;
    for (int tau = 1; tau <= config_.horizon; ++tau)
      if (std::isnan(q_raw[tau - 1])) return false;
    for (int j = 0; j < forecast.size(); ++j) {
      for (int tau = 1; tau <= config_.horizon; ++tau) {
        if (!forecast.at(j, tau).allFinite()) return false;
      }
      if (!(std::isfinite(forecast.scale(j)) && forecast.scale(j) > 0.0)) return false;
    }

    Slot& s = slots_[slot_index(k)];
    s.step = k;
    s.valid = true;
    s.robot_position = robot_position;
    for (int tau = 1; tau <= config_.horizon; ++tau)
      s.q_raw[static_cast<std::size_t>(tau - 1)] = q_raw[tau - 1];
    s.forecast.clear();
    for (int j = 0; j < forecast.size(); ++j) {
      const int d = s.forecast.add(forecast.id(j), forecast.radius(j));
      s.forecast.set_scale(d, forecast.scale(j));
      for (int tau = 1; tau <= config_.horizon; ++tau) s.forecast.at(d, tau) = forecast.at(j, tau);
    }
    has_issued_ = true;
    last_issued_ = k;
    return true;
  }

  /// The last report (also returned by evaluate()).
  const ArchiveReport& report() const noexcept { return report_; }

  /// Per-pedestrian errors d_{k,j}^tau (metres) of the last evaluate(), in the order of the
  /// stored forecast's matched tracks; `error_count(tau)` of them (= per_tau[tau-1].matched).
  const double* errors(int tau) const noexcept {
    return errors_.data() + static_cast<std::size_t>(tau - 1) * us(config_.max_tracks);
  }
  int error_count(int tau) const noexcept {
    return error_count_[static_cast<std::size_t>(tau - 1)];
  }

  /// Allocated forecast slots: always H + 1, whatever the number of steps run.
  int slots() const noexcept { return static_cast<int>(slots_.size()); }
  /// Slots currently holding a forecast (<= slots()).
  int stored() const noexcept {
    int n = 0;
    for (const Slot& s : slots_) n += s.valid ? 1 : 0;
    return n;
  }

  /// Forgets all forecasts and the time base; keeps the storage.
  void reset() noexcept {
    for (Slot& s : slots_) s.valid = false;
    has_issued_ = has_evaluated_ = false;
    last_issued_ = last_evaluated_ = 0;
    for (HorizonScore& h : report_.per_tau) h = HorizonScore{};
    report_.missing_relevant = report_.unforecast_relevant = 0;
    report_.one_step_issued = report_.time_rejected = false;
  }

 private:
  struct Slot {
    bool valid = false;
    std::int64_t step = 0;
    Forecast forecast;
    std::vector<double> q_raw;
    Vec2 robot_position = Vec2::Zero();
  };

  static std::size_t us(int v) noexcept { return static_cast<std::size_t>(v); }

  std::size_t slot_index(std::int64_t k) const noexcept {
    const auto n = static_cast<std::int64_t>(slots_.size());
    return static_cast<std::size_t>(((k % n) + n) % n);
  }
  const Slot* find_slot(std::int64_t k) const noexcept {
    const Slot& s = slots_[slot_index(k)];
    return (s.valid && s.step == k) ? &s : nullptr;
  }
  double* errors_for(int tau) noexcept {
    return errors_.data() + static_cast<std::size_t>(tau - 1) * us(config_.max_tracks);
  }
  /// Index of the track with this id if it has been observed continuously since `issued_at`
  /// (the consistently matched set M_k^tau), else -1. A reused id starts a new segment after
  /// the forecast was issued and therefore never matches.
  static int matched_index(const TrackHistory& tracks, TrackId id,
                           std::int64_t issued_at) noexcept {
    const int i = tracks.find(id);
    return (i >= 0 && tracks.since(i) <= issued_at) ? i : -1;
  }
  /// Relevance test; a non-finite robot position makes every pedestrian relevant (the
  /// conservative side for B_k).
  static bool within(const Vec2& p, const Vec2& robot, double radius) noexcept {
    return std::isinf(radius) || !robot.allFinite() || (p - robot).norm() <= radius;
  }

  ArchiveConfig config_;
  std::vector<Slot> slots_;
  ArchiveReport report_;
  std::vector<double> errors_;
  std::vector<double> normalized_;  // d_j / sigma_j of one horizon (scratch of evaluate())
  std::vector<int> error_count_;
  bool has_issued_ = false;
  bool has_evaluated_ = false;
  std::int64_t last_issued_ = 0;
  std::int64_t last_evaluated_ = 0;
};

}  // namespace coconav
