// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Episode metrics of the closed-loop evaluation (paper Section V-C, after Mirsky et al. 2024)
/// and their aggregation over trials. Conventions (docs/evaluation.md):
///  - clearance = centre distance - (robot radius + pedestrian radius) (surface-to-surface);
///  - MD = per-episode minimum clearance over all simulation sub-steps, averaged over episodes;
///  - contact = clearance < 0 at any sub-step; CR = fraction of episodes with a contact;
///  - success = the robot centre within the goal tolerance before the time limit (contacts do
///    not end an episode and do not cancel a success, as in the paper's Table I);
///  - NT and PL = mean over successful episodes (NT_all/PL_all: over all episodes);
///  - means and sample standard deviations (n - 1; 0 for a single value).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "coconav/core/types.hpp"
#include "coconav/eval/planner_interface.hpp"

namespace coconav::eval {

/// HuNavSim proxemic bands on the clearance to the closest pedestrian, metres.
struct ProxemicBands {
  double intimate_m = 0.45;  ///< clearance below this: intimate
  double personal_m = 1.2;   ///< [intimate, personal): personal
  double social_m = 3.6;     ///< [personal, social): social
};

/// Per-step record for figures (optional; only when EpisodeOptions::record_trace).
struct TraceStep {
  std::int64_t step = 0;
  double time_s = 0.0;
  RobotState robot;
  double v_cmd = 0.0, omega_cmd = 0.0;
  PlanMode mode = PlanMode::kOther;
  bool no_certified_action = false;
  bool perception_exception = false;
  double min_clearance_m = std::numeric_limits<double>::infinity();  ///< at the step start
  std::vector<PedestrianObservation> pedestrians;  ///< ground truth at the step start
  std::vector<double> q_eff;                       ///< per tau (may be empty)
  std::vector<double> score;                       ///< per tau, NaN unavailable (may be empty)
  std::vector<double> issued_q_raw;                ///< per tau (may be empty)
  std::vector<PredictedTrack> predictions;         ///< optional
};

struct EpisodeTrace {
  StaticObstacles obstacles;
  Vec2 start = Vec2::Zero(), goal = Vec2::Zero();
  double robot_radius_m = 0.35;
  std::vector<TraceStep> steps;
};

/// Outcome and metrics of one episode. Every field except `trace` is serialised to JSON, so
/// that aggregates recomputed from merged shard files equal those of a single run.
struct EpisodeResult {
  // Identity.
  std::string scenario;  ///< "opposing", ..., or "replay:<file stem>"
  int peds = 0;          ///< configured pedestrian count (replay: 0)
  std::string method;
  std::uint64_t seed = 0;
  bool shift = false;
  // Outcome.
  bool success = false;
  bool timeout = false;
  bool collision = false;  ///< any robot-pedestrian contact
  /// The first contact of the episode happened with the robot moving faster than
  /// kActiveContactSpeedMps (the robot ran into someone); otherwise it was stopped or nearly so
  /// and was walked into (collision && !collision_active).
  bool collision_active = false;
  double first_contact_speed_mps = std::numeric_limits<double>::quiet_NaN();
  bool obstacle_collision = false;  ///< any robot-obstacle contact
  /// Two pedestrians came into contact (centre distance below the sum of their radii) at some
  /// sub-step: the crowd model's (or the recording's) own contacts, a reference for CR.
  bool crowd_contact = false;
  bool planner_error = false;  ///< plan() threw; the episode counts as a failure
  double time_s = 0.0;         ///< time at the end of the episode (goal time on success)
  double path_length_m = 0.0;
  double min_clearance_m = std::numeric_limits<double>::infinity();  ///< MD (surface)
  double min_obstacle_clearance_m = std::numeric_limits<double>::infinity();
  std::int64_t contact_substeps = 0;  ///< sub-steps with a pedestrian contact
  std::int64_t substeps = 0;
  std::int64_t steps = 0;  ///< planning steps (plan() calls)
  // Planner diagnostics.
  std::int64_t mode_counts[4] = {0, 0, 0, 0};  ///< indexed by PlanMode
  std::int64_t no_cert_steps = 0;              ///< steps with N_k (from PlanningOutput)
  std::int64_t exception_steps = 0;            ///< steps with B_k (from PlanningOutput)
  double cycle_ms_mean = 0.0;
  double cycle_ms_p99 = 0.0;
  double cycle_ms_max = 0.0;
  // Proxemics: sub-steps with the closest pedestrian in each band.
  std::int64_t intimate_substeps = 0, personal_substeps = 0, social_substeps = 0;
  // Calibration: per tau, forecasts judged and forecasts whose score exceeded the issued
  // threshold (empirical per-horizon coverage = 1 - miss / judged).
  std::vector<std::int64_t> cov_judged, cov_miss;
  /// Radii and errors at tau = stat_taus (1, H/2, H): median and p90 over the episode's steps
  /// of q_eff^tau, and over all matured per-pedestrian errors d^tau, metres (NaN: no sample).
  std::vector<int> stat_taus;
  std::vector<double> q_eff_median, q_eff_p90, err_median, err_p90;
  std::optional<LedgerSummary> ledger;
  // Geometry (for reproduction).
  Vec2 start = Vec2::Zero(), goal = Vec2::Zero();
  double replay_start_s = 0.0;  ///< replay: start time in the recording

  EpisodeTrace trace;  ///< only filled when recording
};

/// Per-episode metric accumulator, fed by the runner (or by a test with a hand-made trace).
class EpisodeMetrics {
 public:
  /// Robot speed above which a contact counts as active (CR_active), m/s.
  static constexpr double kActiveContactSpeedMps = 0.1;

  explicit EpisodeMetrics(double robot_radius_m, const ProxemicBands& bands = ProxemicBands{})
      : robot_radius_m_(robot_radius_m), bands_(bands) {}

  /// One simulation sub-step: the robot at `p` among `peds` and `obstacles`.
  /// Returns the clearance to the closest pedestrian (inf without pedestrians).
  double substep(const Vec2& p, const std::vector<PedestrianObservation>& peds,
                 const StaticObstacles& obstacles, EpisodeResult& r,
                 double robot_speed_mps = 0.0) const {
    ++r.substeps;
    double c_min = std::numeric_limits<double>::infinity();
    for (const PedestrianObservation& o : peds)
      c_min = std::min(c_min, clearance(p, o.position, robot_radius_m_, o.radius_m));
    r.min_clearance_m = std::min(r.min_clearance_m, c_min);
    if (c_min < 0.0) {
      if (!r.collision) {
        r.first_contact_speed_mps = robot_speed_mps;
        r.collision_active = robot_speed_mps > kActiveContactSpeedMps;
      }
      r.collision = true;
      ++r.contact_substeps;
    }
    if (c_min < bands_.intimate_m) {
      ++r.intimate_substeps;
    } else if (c_min < bands_.personal_m) {
      ++r.personal_substeps;
    } else if (c_min < bands_.social_m) {
      ++r.social_substeps;
    }
    double o_min = std::numeric_limits<double>::infinity();
    for (const DiscObstacle& d : obstacles.discs)
      o_min = std::min(o_min, (p - d.center).norm() - d.radius_m - robot_radius_m_);
    for (const SegmentObstacle& s : obstacles.segments)
      o_min = std::min(o_min, distance_to_segment(p, s.a, s.b) - robot_radius_m_);
    r.min_obstacle_clearance_m = std::min(r.min_obstacle_clearance_m, o_min);
    if (o_min < 0.0) r.obstacle_collision = true;
    for (std::size_t a = 0; a < peds.size() && !r.crowd_contact; ++a) {
      for (std::size_t b = a + 1; b < peds.size(); ++b) {
        const double reach = peds[a].radius_m + peds[b].radius_m;
        if ((peds[a].position - peds[b].position).squaredNorm() < reach * reach) {
          r.crowd_contact = true;
          break;
        }
      }
    }
    return c_min;
  }

  /// One planning step: the planner's output and its wall-clock cycle time.
  void plan_step(const PlanningOutput& out, double cycle_ms, EpisodeResult& r) {
    ++r.steps;
    const int m = static_cast<int>(out.mode);
    ++r.mode_counts[(m >= 0 && m <= 3) ? m : 3];
    if (out.no_certified_action) ++r.no_cert_steps;
    if (out.perception_exception) ++r.exception_steps;
    cycle_ms_.push_back(cycle_ms);
    const CalibrationDiagnostics& c = out.calibration;
    const std::size_t h = std::min(c.score.size(), c.issued_q_raw.size());
    if (r.cov_judged.size() < h) {
      r.cov_judged.resize(h, 0);
      r.cov_miss.resize(h, 0);
    }
    for (std::size_t t = 0; t < h; ++t) {
      if (!std::isfinite(c.score[t]) || std::isnan(c.issued_q_raw[t])) continue;
      ++r.cov_judged[t];
      if (c.score[t] > c.issued_q_raw[t]) ++r.cov_miss[t];
    }
    const std::size_t hq = c.q_eff.size();
    if (hq > 0) {
      const std::size_t taus[3] = {1, std::max<std::size_t>(1, hq / 2), hq};
      for (int i = 0; i < 3; ++i) {
        const std::size_t t = taus[i] - 1;
        q_samples_[i].push_back(c.q_eff[t]);
        if (t < c.errors.size())
          err_samples_[i].insert(err_samples_[i].end(), c.errors[t].begin(), c.errors[t].end());
      }
      stat_taus_ = {static_cast<int>(taus[0]), static_cast<int>(taus[1]),
                    static_cast<int>(taus[2])};
    }
  }

  /// The q-quantile (0..1) of `v` by the nearest-rank rule (NaN when empty); +inf values count.
  static double quantile(std::vector<double> v, double q) {
    v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
    if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
    std::sort(v.begin(), v.end());
    auto idx = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
    idx = std::clamp<std::size_t>(idx, 1, v.size()) - 1;
    return v[idx];
  }

  /// Robot moved from a to b during one planning step.
  static void moved(const Vec2& a, const Vec2& b, EpisodeResult& r) {
    r.path_length_m += (b - a).norm();
  }

  /// Computes the cycle-time statistics (p99 = the ceil(0.99 n)-th smallest value).
  void finish(EpisodeResult& r) {
    if (!stat_taus_.empty()) {
      r.stat_taus = stat_taus_;
      r.q_eff_median.clear();
      r.q_eff_p90.clear();
      r.err_median.clear();
      r.err_p90.clear();
      for (int i = 0; i < 3; ++i) {
        r.q_eff_median.push_back(quantile(q_samples_[i], 0.5));
        r.q_eff_p90.push_back(quantile(q_samples_[i], 0.9));
        r.err_median.push_back(quantile(err_samples_[i], 0.5));
        r.err_p90.push_back(quantile(err_samples_[i], 0.9));
      }
    }
    if (cycle_ms_.empty()) return;
    double sum = 0.0;
    for (double v : cycle_ms_) sum += v;
    r.cycle_ms_mean = sum / static_cast<double>(cycle_ms_.size());
    std::vector<double> sorted = cycle_ms_;
    std::sort(sorted.begin(), sorted.end());
    const auto n = sorted.size();
    auto idx = static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(n)));
    idx = std::clamp<std::size_t>(idx, 1, n) - 1;
    r.cycle_ms_p99 = sorted[idx];
    r.cycle_ms_max = sorted.back();
  }

 private:
  double robot_radius_m_;
  ProxemicBands bands_;
  std::vector<double> cycle_ms_;
  std::vector<int> stat_taus_;
  std::vector<double> q_samples_[3], err_samples_[3];
};

/// Mean and sample standard deviation of finite values (NaN mean when there are none).
struct MeanStd {
  double mean = std::numeric_limits<double>::quiet_NaN();
  double stddev = std::numeric_limits<double>::quiet_NaN();
  int n = 0;
};

inline MeanStd mean_std(const std::vector<double>& values) {
  MeanStd m;
  double sum = 0.0;
  for (double v : values)
    if (std::isfinite(v)) sum += v, ++m.n;
  if (m.n == 0) return m;
  m.mean = sum / m.n;
  double ss = 0.0;
  for (double v : values)
    if (std::isfinite(v)) ss += (v - m.mean) * (v - m.mean);
  m.stddev = m.n > 1 ? std::sqrt(ss / (m.n - 1)) : 0.0;
  return m;
}

/// Aggregate of the episodes of one (scenario, peds, method, shift) group.
struct RunSummary {
  std::string scenario;
  int peds = 0;
  std::string method;
  bool shift = false;
  std::uint64_t seed = 0;  ///< smallest episode seed (= the base seed S)
  int trials = 0;
  double SR = 0.0, CR = 0.0, CR_obstacle = 0.0, timeout_rate = 0.0;
  /// Episodes in which two pedestrians touched each other (EpisodeResult::crowd_contact): how
  /// often the crowd itself collides, robot or not. A robot-aware crowd treats the robot as one
  /// more pedestrian, so its walkers run into the robot as they run into each other.
  double CR_crowd = 0.0;
  /// CR split by the robot's speed at the episode's first contact: CR_active (> 0.1 m/s, the
  /// robot ran into someone) + CR_passive (stopped or nearly so, walked into) = CR.
  double CR_active = 0.0, CR_passive = 0.0;
  int planner_errors = 0;
  MeanStd MD, NT, PL, NT_all, PL_all;
  double min_MD = std::numeric_limits<double>::quiet_NaN();  ///< smallest episode MD
  /// Ledger numbers: means over the episodes that report a ledger (NaN when none does).
  double violation_rate = std::numeric_limits<double>::quiet_NaN();
  double violation_rate_max = std::numeric_limits<double>::quiet_NaN();
  double bound = std::numeric_limits<double>::quiet_NaN();
  double no_cert_rate = std::numeric_limits<double>::quiet_NaN();
  int bound_exceeded_episodes = 0;  ///< episodes with violation_rate > bound
  int ledger_episodes = 0;
  /// Step-pooled rates over all planning steps of the group (from PlanningOutput).
  double frac_nominal = 0.0, frac_contingency = 0.0, frac_braking = 0.0, frac_other = 0.0;
  double N_rate = 0.0, B_rate = 0.0;
  /// Step-weighted mean cycle time; mean and max over episodes of the per-episode p99.
  double cycle_ms_mean = 0.0, cycle_ms_p99 = 0.0, cycle_ms_p99_max = 0.0;
  /// Sub-step-pooled proxemic fractions.
  double intimate_frac = 0.0, personal_frac = 0.0, social_frac = 0.0;
  /// Per tau: empirical coverage 1 - miss/judged pooled over the group (empty: no calibration).
  std::vector<double> coverage;
  std::vector<std::int64_t> cov_judged;
  /// Radii and errors at tau = stat_taus (1, H/2, H): means over the episodes of each
  /// episode's median / p90 (EpisodeResult), metres; empty without calibration diagnostics.
  std::vector<int> stat_taus;
  std::vector<double> q_eff_median, q_eff_p90, err_median, err_p90;
};

/// Aggregates one group of episodes (all with the same scenario/peds/method/shift), in the
/// order given (callers sort first so that sums are bit-identical across shard merges).
inline RunSummary summarize(const std::vector<const EpisodeResult*>& eps) {
  RunSummary s;
  if (eps.empty()) return s;
  s.scenario = eps.front()->scenario;
  s.peds = eps.front()->peds;
  s.method = eps.front()->method;
  s.shift = eps.front()->shift;
  s.seed = eps.front()->seed;
  s.trials = static_cast<int>(eps.size());
  std::vector<double> md, nt, pl, nt_all, pl_all, viol, bound, nocert, p99;
  int succ = 0, coll = 0, coll_active = 0, ocoll = 0, tout = 0, ccoll = 0;
  std::vector<std::vector<double>> stats[4];  // q_med, q_p90, e_med, e_p90: [tau][episode]
  std::int64_t steps = 0, modes[4] = {0, 0, 0, 0}, ncount = 0, bcount = 0, sub = 0, inti = 0,
               pers = 0, soc = 0;
  double cyc_sum = 0.0;
  std::vector<std::int64_t> judged, miss;
  for (const EpisodeResult* e : eps) {
    s.seed = std::min(s.seed, e->seed);
    succ += e->success;
    coll += e->collision;
    coll_active += e->collision && e->collision_active;
    ocoll += e->obstacle_collision;
    ccoll += e->crowd_contact;
    if (!e->stat_taus.empty()) {
      if (s.stat_taus.empty()) s.stat_taus = e->stat_taus;
      const std::vector<double>* src[4] = {&e->q_eff_median, &e->q_eff_p90, &e->err_median,
                                           &e->err_p90};
      for (int m = 0; m < 4; ++m) {
        if (stats[m].size() < src[m]->size()) stats[m].resize(src[m]->size());
        for (std::size_t t = 0; t < src[m]->size(); ++t) stats[m][t].push_back((*src[m])[t]);
      }
    }
    tout += e->timeout;
    s.planner_errors += e->planner_error;
    md.push_back(e->min_clearance_m);
    nt_all.push_back(e->time_s);
    pl_all.push_back(e->path_length_m);
    if (e->success) nt.push_back(e->time_s), pl.push_back(e->path_length_m);
    if (e->ledger) {
      viol.push_back(e->ledger->violation_rate);
      bound.push_back(e->ledger->bound);
      nocert.push_back(e->ledger->steps > 0 ? static_cast<double>(e->ledger->no_certified) /
                                                  static_cast<double>(e->ledger->steps)
                                            : std::numeric_limits<double>::quiet_NaN());
      if (e->ledger->violation_rate > e->ledger->bound) ++s.bound_exceeded_episodes;
    }
    steps += e->steps;
    for (int m = 0; m < 4; ++m) modes[m] += e->mode_counts[m];
    ncount += e->no_cert_steps;
    bcount += e->exception_steps;
    cyc_sum += e->cycle_ms_mean * static_cast<double>(e->steps);
    if (e->steps > 0) p99.push_back(e->cycle_ms_p99);
    sub += e->substeps;
    inti += e->intimate_substeps;
    pers += e->personal_substeps;
    soc += e->social_substeps;
    if (judged.size() < e->cov_judged.size()) {
      judged.resize(e->cov_judged.size(), 0);
      miss.resize(e->cov_judged.size(), 0);
    }
    for (std::size_t t = 0; t < e->cov_judged.size(); ++t) {
      judged[t] += e->cov_judged[t];
      miss[t] += t < e->cov_miss.size() ? e->cov_miss[t] : 0;
    }
  }
  const double n = static_cast<double>(eps.size());
  s.SR = succ / n;
  s.CR = coll / n;
  s.CR_active = coll_active / n;
  s.CR_passive = (coll - coll_active) / n;
  s.CR_obstacle = ocoll / n;
  s.CR_crowd = ccoll / n;
  std::vector<double>* dst[4] = {&s.q_eff_median, &s.q_eff_p90, &s.err_median, &s.err_p90};
  for (int m = 0; m < 4; ++m) {
    for (const std::vector<double>& v : stats[m]) dst[m]->push_back(mean_std(v).mean);
  }
  s.timeout_rate = tout / n;
  s.MD = mean_std(md);
  for (double v : md)
    if (std::isfinite(v)) s.min_MD = std::isnan(s.min_MD) ? v : std::min(s.min_MD, v);
  s.NT = mean_std(nt);
  s.PL = mean_std(pl);
  s.NT_all = mean_std(nt_all);
  s.PL_all = mean_std(pl_all);
  s.ledger_episodes = static_cast<int>(viol.size());
  if (!viol.empty()) {
    s.violation_rate = mean_std(viol).mean;
    s.violation_rate_max = *std::max_element(viol.begin(), viol.end());
    s.bound = mean_std(bound).mean;
    s.no_cert_rate = mean_std(nocert).mean;
  }
  if (steps > 0) {
    const double st = static_cast<double>(steps);
    s.frac_nominal = static_cast<double>(modes[0]) / st;
    s.frac_contingency = static_cast<double>(modes[1]) / st;
    s.frac_braking = static_cast<double>(modes[2]) / st;
    s.frac_other = static_cast<double>(modes[3]) / st;
    s.N_rate = static_cast<double>(ncount) / st;
    s.B_rate = static_cast<double>(bcount) / st;
    s.cycle_ms_mean = cyc_sum / st;
  }
  if (!p99.empty()) {
    s.cycle_ms_p99 = mean_std(p99).mean;
    s.cycle_ms_p99_max = *std::max_element(p99.begin(), p99.end());
  }
  if (sub > 0) {
    s.intimate_frac = static_cast<double>(inti) / static_cast<double>(sub);
    s.personal_frac = static_cast<double>(pers) / static_cast<double>(sub);
    s.social_frac = static_cast<double>(soc) / static_cast<double>(sub);
  }
  s.cov_judged = judged;
  for (std::size_t t = 0; t < judged.size(); ++t) {
    s.coverage.push_back(judged[t] > 0
                             ? 1.0 - static_cast<double>(miss[t]) / static_cast<double>(judged[t])
                             : std::numeric_limits<double>::quiet_NaN());
  }
  return s;
}

}  // namespace coconav::eval
