// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Sanitized, fixed-capacity pedestrian track histories Y_{k,j}^hist (paper Eq.
/// "compact_history"), the input of every predictor and of the forecast archive's track matching.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "coconav/core/error.hpp"
#include "coconav/core/types.hpp"

namespace coconav {

/// Sizes of the track store. Both are fixed at construction; nothing grows afterwards.
struct TrackHistoryConfig {
  int history_length = 8;  ///< L: positions kept per track (steps), >= 1
  int max_tracks = 64;     ///< tracks kept per step; further new tracks are counted as overflow

  /// @throws ConfigError naming the field when a size is below 1.
  void validate() const {
    detail::require(history_length >= 1, "TrackHistoryConfig::history_length",
                    "must be at least 1");
    detail::require(max_tracks >= 1, "TrackHistoryConfig::max_tracks", "must be at least 1");
  }
};

/// What `TrackHistory::update()` did with one frame. Every observation lands in exactly one of
/// accepted / rejected_non_finite / rejected_duplicate / rejected_overflow (unless the whole
/// frame was refused through `time_rejected`, in which case all counts are zero).
struct TrackUpdateStatus {
  int accepted = 0;             ///< observations stored (continuing or new tracks)
  int rejected_non_finite = 0;  ///< non-finite position, or radius non-finite or negative
  int rejected_duplicate = 0;   ///< a later valid observation of an id already stored this frame
  int rejected_overflow = 0;    ///< valid new tracks beyond max_tracks
  bool time_rejected = false;   ///< k not strictly increasing: nothing changed

  /// True when every observation was stored and the step was accepted.
  bool clean() const noexcept {
    return !time_rejected && rejected_non_finite == 0 && rejected_duplicate == 0 &&
           rejected_overflow == 0;
  }
};

/// The set J_k of tracked pedestrians with their last L positions.
///
/// Rules (see docs/scoring.md):
/// - A track continues only when it is observed at two consecutive steps k-1, k. A track not
///   observed at step k ends; when its id appears again later (id reuse, re-detection, or a gap
///   in the calls to `update()`), a new segment starts, with `since()` = the new first step and
///   the old positions discarded.
/// - Within one frame, the first valid observation of an id is kept; later ones are counted as
///   duplicates. Validity (finite position, finite non-negative radius) is checked first.
/// - Capacity: continuing tracks are kept first (they cannot overflow, since at most max_tracks
///   existed), then new tracks in observation order until max_tracks; the rest is overflow. A
///   repeated id whose first occurrence overflowed is counted as overflow too.
/// - Index order i = 0..size()-1 follows the order of the accepted observations in the frame.
///
/// All storage is allocated in the constructor; `update()` never allocates, throws or prints.
class TrackHistory {
 public:
  /// @throws ConfigError when `config` is invalid.
  explicit TrackHistory(const TrackHistoryConfig& config) : config_(config) {
    config_.validate();
    const std::size_t slots = 2 * static_cast<std::size_t>(config_.max_tracks);
    slot_id_.assign(slots, 0);
    slot_radius_.assign(slots, 0.0);
    slot_since_.assign(slots, 0);
    slot_last_.assign(slots, kNever);
    slot_length_.assign(slots, 0);
    slot_head_.assign(slots, 0);
    slot_obs_.assign(slots, -1);
    slot_points_.assign(slots * static_cast<std::size_t>(config_.history_length), Vec2::Zero());
    order_.assign(static_cast<std::size_t>(config_.max_tracks), 0);
    next_order_.assign(static_cast<std::size_t>(config_.max_tracks), 0);
  }

  const TrackHistoryConfig& config() const noexcept { return config_; }

  /// Ingests the frame observed at planning step `k` (steps are integers, one per planning
  /// cycle). Complexity O(n * max_tracks) for n observations; no allocation.
  TrackUpdateStatus update(std::int64_t k,
                           const std::vector<PedestrianObservation>& observed) noexcept {
    TrackUpdateStatus status;
    if (has_step_ && k <= last_step_) {
      status.time_rejected = true;
      return status;
    }
    const bool consecutive = has_step_ && k == last_step_ + 1;
    const int n = static_cast<int>(observed.size());

    // Pass 1: continue existing tracks (only across consecutive steps).
    int continuing = 0;
    for (int o = 0; o < n; ++o) {
      const PedestrianObservation& obs = observed[static_cast<std::size_t>(o)];
      if (!valid(obs)) {
        ++status.rejected_non_finite;
        continue;
      }
      if (!consecutive) continue;
      const int s = active_slot_of(obs.id);
      if (s < 0 || slot_last_[us(s)] == k) continue;  // new track, or a duplicate (pass 2)
      slot_last_[us(s)] = k;
      slot_obs_[us(s)] = o;
      slot_radius_[us(s)] = obs.radius_m;
      slot_head_[us(s)] = (slot_head_[us(s)] + 1) % config_.history_length;
      point(s, slot_head_[us(s)]) = obs.position;
      if (slot_length_[us(s)] < config_.history_length) ++slot_length_[us(s)];
      ++continuing;
    }

    // Tracks not observed at k end: free their slots.
    for (int i = 0; i < size_; ++i) {
      const int s = order_[us(i)];
      if (slot_last_[us(s)] != k) slot_last_[us(s)] = kNever;
    }

    // Pass 2: in observation order, build the new index order, start new tracks, count
    // duplicates and overflow.
    int new_size = 0;
    int started = 0;  // continuing tracks keep their place: new ones get what is left
    for (int o = 0; o < n; ++o) {
      const PedestrianObservation& obs = observed[static_cast<std::size_t>(o)];
      if (!valid(obs)) continue;  // counted in pass 1
      const int s = slot_seen_at(obs.id, k);
      if (s >= 0) {
        if (slot_obs_[us(s)] == o) {
          next_order_[us(new_size++)] = s;
          ++status.accepted;
        } else {
          ++status.rejected_duplicate;
        }
        continue;
      }
      if (continuing + started >= config_.max_tracks) {
        ++status.rejected_overflow;
        continue;
      }
      const int f = free_slot(k);
      slot_id_[us(f)] = obs.id;
      slot_radius_[us(f)] = obs.radius_m;
      slot_since_[us(f)] = k;
      slot_last_[us(f)] = k;
      slot_obs_[us(f)] = o;
      slot_length_[us(f)] = 1;
      slot_head_[us(f)] = 0;
      point(f, 0) = obs.position;
      next_order_[us(new_size++)] = f;
      ++started;
      ++status.accepted;
    }
    order_.swap(next_order_);  // equal sizes: swaps buffers, no allocation
    size_ = new_size;
    last_step_ = k;
    has_step_ = true;
    return status;
  }

  /// Number of tracks observed at `last_step()`.
  int size() const noexcept { return size_; }
  bool empty() const noexcept { return size_ == 0; }

  /// Precondition for all indexed accessors: 0 <= i < size().
  TrackId id(int i) const noexcept { return slot_id_[us(slot(i))]; }
  /// Newest body radius R_j, metres.
  double radius(int i) const noexcept { return slot_radius_[us(slot(i))]; }
  /// Stored positions, 1..history_length (the segment length, capped at L).
  int length(int i) const noexcept { return slot_length_[us(slot(i))]; }
  /// Position `lag` steps before the newest (lag 0 = y_{k,j}); precondition 0 <= lag < length(i).
  const Vec2& position(int i, int lag) const noexcept {
    const int s = slot(i);
    const int h = config_.history_length;
    return slot_points_[us(s) * us(h) + us(((slot_head_[us(s)] - lag) % h + h) % h)];
  }
  /// First step of the current continuous segment of track i.
  std::int64_t since(int i) const noexcept { return slot_since_[us(slot(i))]; }

  /// Index of track `id` at last_step(), or -1. Linear in size().
  int find(TrackId id) const noexcept {
    for (int i = 0; i < size_; ++i)
      if (slot_id_[us(order_[us(i)])] == id) return i;
    return -1;
  }

  /// Step of the last accepted update(), or the minimum int64 before the first one.
  std::int64_t last_step() const noexcept {
    return has_step_ ? last_step_ : std::numeric_limits<std::int64_t>::min();
  }
  bool has_step() const noexcept { return has_step_; }

  /// Forgets every track and the time base; keeps the storage.
  void reset() noexcept {
    for (auto& l : slot_last_) l = kNever;
    size_ = 0;
    has_step_ = false;
    last_step_ = 0;
  }

 private:
  static constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::min();

  static std::size_t us(int v) noexcept { return static_cast<std::size_t>(v); }
  static bool valid(const PedestrianObservation& obs) noexcept {
    return std::isfinite(obs.position.x()) && std::isfinite(obs.position.y()) &&
           std::isfinite(obs.radius_m) && obs.radius_m >= 0.0;
  }
  int slot(int i) const noexcept { return order_[us(i)]; }
  Vec2& point(int s, int ring) noexcept {
    return slot_points_[us(s) * us(config_.history_length) + us(ring)];
  }
  /// Slot of a track active at last_step_ with this id, or -1.
  int active_slot_of(TrackId id) const noexcept {
    for (int i = 0; i < size_; ++i) {
      const int s = order_[us(i)];
      if (slot_id_[us(s)] == id) return s;
    }
    return -1;
  }
  /// Slot already holding an observation of `id` at step k, or -1.
  int slot_seen_at(TrackId id, std::int64_t k) const noexcept {
    for (std::size_t s = 0; s < slot_id_.size(); ++s)
      if (slot_last_[s] == k && slot_id_[s] == id) return static_cast<int>(s);
    return -1;
  }
  /// A slot not in use at step k. Exists: at most max_tracks of the 2 * max_tracks slots are
  /// in use at k, because pass 2 stops allocating at max_tracks.
  int free_slot(std::int64_t k) const noexcept {
    for (std::size_t s = 0; s < slot_last_.size(); ++s)
      if (slot_last_[s] != k) return static_cast<int>(s);
    return 0;  // unreachable
  }

  TrackHistoryConfig config_;
  std::vector<TrackId> slot_id_;
  std::vector<double> slot_radius_;
  std::vector<std::int64_t> slot_since_;
  std::vector<std::int64_t> slot_last_;  // step last observed; kNever when free
  std::vector<int> slot_length_;
  std::vector<int> slot_head_;
  std::vector<int> slot_obs_;  // index of the observation that fed the slot at slot_last_
  std::vector<Vec2> slot_points_;
  std::vector<int> order_;       // index i -> slot
  std::vector<int> next_order_;  // scratch for update()
  int size_ = 0;
  std::int64_t last_step_ = 0;
  bool has_step_ = false;
};

/// |a| of track i (history index) of `tracks`, m/s^2, on a grid of dt_s seconds: the mean of
/// its last two velocity changes (its last four positions), one change with three positions, 0
/// with fewer. The motion part of the per-pedestrian scales (docs/scoring.md).
inline double recent_acceleration(const TrackHistory& tracks, int i, double dt_s) noexcept {
  const int n = tracks.length(i);
  if (n < 3) return 0.0;
  const auto change = [&](int lag) {
    const Vec2 a =
        tracks.position(i, lag) - 2.0 * tracks.position(i, lag + 1) + tracks.position(i, lag + 2);
    return a.norm() / (dt_s * dt_s);
  };
  return n >= 4 ? 0.5 * (change(0) + change(1)) : change(0);
}

/// Per-pedestrian motion factor of track i (docs/scoring.md, "Per-pedestrian scales"):
/// `new_track_scale` for a track observed once; else min(max_factor, 1 + c |a_i|), 1 when
/// c = 0 (PlannerConfig::acceleration_scale_s2pm, acceleration_scale_max, new_track_scale).
inline double motion_scale(const TrackHistory& tracks, int i, double dt_s, double c_s2pm,
                           double max_factor, double new_track_scale) noexcept {
  if (tracks.length(i) < 2) return new_track_scale;
  if (!(c_s2pm > 0.0)) return 1.0;
  return std::min(max_factor, 1.0 + c_s2pm * recent_acceleration(tracks, i, dt_s));
}

}  // namespace coconav
