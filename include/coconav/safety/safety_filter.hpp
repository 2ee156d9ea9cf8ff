// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// The safety filter of Algorithm 1, lines 7-17: execute the nominal roll-out only if it is
/// certified, else the best certified contingency, else the braking roll-out, and record
/// N_k = 1{Gamma_k(Z_sel) = 0}.

#include <limits>

#include "coconav/certify/certifier.hpp"
#include "coconav/contingency/library.hpp"
#include "coconav/core/types.hpp"

namespace coconav {

/// Which roll-out the filter selected.
enum class Mode {
  kNominal,      ///< Z_nom, certified
  kContingency,  ///< a certified library candidate
  kBraking       ///< Z_br (certified or not; see FilterDecision::no_certified_action)
};

/// Human-readable name of a Mode.
inline const char* to_string(Mode m) noexcept {
  switch (m) {
    case Mode::kNominal:
      return "nominal";
    case Mode::kContingency:
      return "contingency";
    case Mode::kBraking:
      return "braking";
  }
  return "unknown";
}

/// What the filter executes when no roll-out could be certified (N_k = 1 either way).
enum class FallbackRule {
  kBrake,           ///< Z_br, as Algorithm 1 line 15 (the paper)
  kLeastViolating,  ///< the library candidate or Z_br with the largest margin m_k (least violating)
};

/// How a failed braking continuation counts (SafetyFilterConfig::braking_continuation).
enum class ContinuationRule {
  /// A roll-out whose continuation is not certified is not certified: nothing then certified
  /// falls back (N_k = 1).
  kRequired,
  /// Two tiers. Roll-outs whose continuation is certified are preferred (nominal, then the
  /// library's rule); only when there is none, a roll-out certified on its own (the certifier's
  /// verdict, which is all Theorem 1 needs) is executed with N_k = 0, again nominal first. In
  /// crowds that do not see the robot, a continuation is often impossible whatever the robot
  /// does (every place it could stop is walked into); there the strong tier would make every
  /// step a fallback (docs/guarantees.md). When neither tier has a roll-out, the
  /// least-violating fallback (FallbackRule::kLeastViolating) ranks by the certifier's margins.
  kPreferred,
};

/// Options of the safety filter. The defaults are Algorithm 1 of the paper.
struct SafetyFilterConfig {
  /// Accept a roll-out only if its braking continuation (its first control, then the brake:
  /// ContingencyLibrary::braking_continuation) is also certified, against pedestrians until
  /// standstill and against obstacles over the horizon. With a short pedestrian certificate
  /// (CertifierConfig::pedestrian_horizon) this keeps every certified step one from which the
  /// robot can still stop clear of the calibrated sets (docs/guarantees.md).
  bool braking_continuation = false;
  /// Steps after standstill during which the stopped robot of a braking continuation must
  /// still be certified against pedestrians (up to H): a robot that stops where a forecast
  /// walks into it within this time is not in a safe state. 0: the check ends at standstill.
  int continuation_hold_steps = 0;
  /// Whether the continuation is required of a certified roll-out or only preferred (ignored
  /// without braking_continuation).
  ContinuationRule continuation_rule = ContinuationRule::kRequired;
  /// When the braking continuation of a roll-out is not certified, also try its evasive
  /// continuations (its first control, then keep speed and turn left / right, or side-step
  /// left / right: ContingencyLibrary::continuation with ContingencyLibrary::evasive_tail),
  /// each certified against pedestrians over the whole horizon; the continuation is certified
  /// when one of them is (the one of largest margin counts). In a crowd that does not see the
  /// robot, stopping is often no safe state while stepping aside is. Ignored without
  /// braking_continuation. Off by default (docs/guarantees.md).
  bool evasive_continuations = false;
  FallbackRule fallback = FallbackRule::kBrake;  ///< what runs when nothing is certified
  /// With FallbackRule::kLeastViolating: a roll-out that keeps its clearance to every static
  /// obstacle (Certifier::obstacle_margin >= 0) ranks above every one that does not, and the
  /// margin decides within each group (the brake still wins ties). A wall or a disc is known
  /// exactly and a contact with it is certain, while a pedestrian's calibrated set is where a
  /// walker may be; the plain rule trades the two metre for metre and, in a walled corridor,
  /// drives the robot into the wall (docs/results.md, "Side walls"). false (default here): the
  /// plain rule; true in PlannerConfig's defaults (the `coconav` composition).
  bool static_obstacles_first = false;
};

/// Everything the filter decided at one step, for logging and the ledger.
struct FilterDecision {
  Mode mode = Mode::kBraking;
  int candidate = -1;                              ///< library index in kContingency, else -1
  ContingencyKind kind = ContingencyKind::kBrake;  ///< kNone in kNominal
  bool nominal_available = false;   ///< false when the caller passed no nominal (solver unusable)
  Certificate nominal;              ///< certificate of Z_nom (kInvalidInput, -inf when unavailable)
  Certificate selected;             ///< certificate of Z_sel
  bool no_certified_action = true;  ///< N_k = 1{Gamma_k(Z_sel) = 0}
  bool library_evaluated = false;   ///< the library is verified only when Z_nom fails
  int candidates_certified = 0;     ///< |C_k^lib| when the library was evaluated, else 0
  /// The selected roll-out's braking continuation is certified too (always true when it is
  /// certified and the filter checks no continuation; false when nothing is certified). False
  /// with a certified selection only under ContinuationRule::kPreferred (the weak tier).
  bool continuation_certified = false;
};

/// Algorithm 1, lines 7-17, as one call per planning step.
///
/// The filter owns no roll-outs: `selected()` points into the nominal roll-out or the library
/// passed to the last `select()`, which must stay alive and unchanged until the first control
/// has been read. No allocation, no throwing.
template <class Dynamics>
class SafetyFilter {
 public:
  SafetyFilter() = default;
  /// `horizon` sizes the scratch roll-out of the braking continuation (allocated here, so that
  /// select() never allocates); 0 defers that to the first select() that needs it.
  explicit SafetyFilter(const SafetyFilterConfig& config, int horizon = 0) : config_(config) {
    if (horizon >= 1) continuation_.resize(horizon, Dynamics::kStateSize, Dynamics::kControlSize);
  }

  const SafetyFilterConfig& config() const noexcept { return config_; }

  /// The certificate the filter requires of a roll-out `z` generated from x_k: the certifier's
  /// verdict on z, and, with SafetyFilterConfig::braking_continuation, on its braking
  /// continuation too (certified only if both are; margin and binding of the worse one). With
  /// SafetyFilterConfig::evasive_continuations, a certified evasive continuation stands in for
  /// a braking continuation that is not.
  Certificate certify(const Rollout& z, const ContingencyLibrary<Dynamics>& library,
                      const Certifier& certifier, const Forecast& forecast, const double* q_eff,
                      const StaticObstacles& obstacles) noexcept {
    Certificate c = certifier.certify(z, forecast, q_eff, obstacles);
    if (!config_.braking_continuation) return c;
    if (continuation_.horizon() != library.horizon()) {
      // Sized here only when the constructor was not given the horizon (allocates once).
      try {
        continuation_.resize(library.horizon(), Dynamics::kStateSize, Dynamics::kControlSize);
      } catch (...) {
        return Certificate{};  // cannot check the continuation: not certified
      }
    }
    const int standstill = library.braking_continuation(z, continuation_);
    const int checked =
        standstill + (config_.continuation_hold_steps > 0 ? config_.continuation_hold_steps : 0);
    Certificate b = certifier.certify(continuation_, forecast, q_eff, obstacles,
                                      checked < library.horizon() ? checked : 0);
    if (!b.certified && config_.evasive_continuations) {
      Certificate best;
      for (int i = 0; i < ContingencyLibrary<Dynamics>::kEvasiveTails; ++i) {
        library.continuation(z, library.evasive_tail(i), continuation_);
        const Certificate e = certifier.certify(continuation_, forecast, q_eff, obstacles, 0);
        if (e.certified && (!best.certified || e.margin > best.margin)) best = e;
      }
      if (best.certified) b = best;
    }
    if (!b.certified || b.margin < c.margin) {
      const bool both = c.certified && b.certified;
      c = b;
      c.certified = both;
    }
    return c;
  }

  /// Selects Z_sel.
  ///
  /// @param nominal   Z_nom, or nullptr when the solver result is unusable; a nullptr is treated
  ///                  exactly like a nominal roll-out that fails certification.
  /// @param library   contingency roll-outs already generated from x_k (`generate()`)
  /// @param q_eff     H values q_{k+1}^{tau,eff}
  const FilterDecision& select(const Rollout* nominal, const ContingencyLibrary<Dynamics>& library,
                               const Certifier& certifier, const Forecast& forecast,
                               const double* q_eff, const StaticObstacles& obstacles) noexcept {
    decision_ = FilterDecision{};
    decision_.nominal_available = nominal != nullptr;
    if (nominal != nullptr) {
      decision_.nominal = certify(*nominal, library, certifier, forecast, q_eff, obstacles);
      if (decision_.nominal.certified) {  // line 7-8: Gamma(Z_nom) = 1
        select_nominal(nominal, decision_.nominal, true);
        return decision_;
      }
    }
    // Lines 10-15: verify the library, argmax [m - J_sec] over C_lib, else Z_br.
    const FallbackSelection f = fallback(library, certifier, forecast, q_eff, obstacles);
    decision_.library_evaluated = true;
    decision_.candidates_certified = f.candidates_certified;
    if (!f.certificate.certified && weak_tier()) {
      // Weak tier: the certifier's own verdict, nominal first, then the library's rule.
      if (nominal != nullptr) {
        const Certificate c = certifier.certify(*nominal, forecast, q_eff, obstacles);
        if (c.certified) {
          select_nominal(nominal, c, false);
          return decision_;
        }
      }
      FallbackSelection least;
      FallbackSelection w = select_fallback_by(
          library,
          [&](const Rollout& z) noexcept {
            return certifier.certify(z, forecast, q_eff, obstacles);
          },
          &least);
      if (w.certificate.certified) {
        select_fallback_result(w, library);
        decision_.candidates_certified = w.candidates_certified;
        decision_.continuation_certified = false;
        return decision_;
      }
      // Nothing certified in either tier. The least-violating choice is ranked by the
      // certifier's own margins (tau <= H_c): what the robot is about to run into, not the
      // continuation's long-horizon sets.
      if (config_.fallback == FallbackRule::kLeastViolating) {
        take_least_violating(
            w, least, library,
            [&](const Rollout& z) noexcept {
              return certifier.certify(z, forecast, q_eff, obstacles);
            },
            certifier, obstacles);
        select_fallback_result(w, library);
        decision_.continuation_certified = false;
        return decision_;
      }
    }
    select_fallback_result(f, library);
    decision_.continuation_certified = decision_.selected.certified;
    return decision_;
  }

  /// Offers a second nominal roll-out after select() (e.g. the relaxed planner re-solved from
  /// the selected contingency): when the last decision was not the nominal and `nominal` is
  /// certified, it becomes Z_sel (mode kNominal) and true is returned; otherwise nothing
  /// changes. `nominal` must stay alive until the first control has been read.
  bool offer_nominal(const Rollout& nominal, const ContingencyLibrary<Dynamics>& library,
                     const Certifier& certifier, const Forecast& forecast, const double* q_eff,
                     const StaticObstacles& obstacles) noexcept {
    const bool strong_now = decision_.selected.certified && decision_.continuation_certified;
    if (decision_.mode == Mode::kNominal && strong_now) return false;
    const Certificate c = certify(nominal, library, certifier, forecast, q_eff, obstacles);
    if (c.certified) {
      select_nominal(&nominal, c, true);
      return true;
    }
    // Weak tier: replaces only an uncertified selection or a weak contingency.
    if (!weak_tier() || strong_now || decision_.mode == Mode::kNominal) return false;
    const Certificate w = certifier.certify(nominal, forecast, q_eff, obstacles);
    if (!w.certified) return false;
    select_nominal(&nominal, w, false);
    return true;
  }

  /// Whether select()/offer_nominal() fall back to the weak tier (ContinuationRule::kPreferred).
  bool weak_tier() const noexcept {
    return config_.braking_continuation &&
           config_.continuation_rule == ContinuationRule::kPreferred;
  }

  /// Z_sel of the last `select()`; its first control column is u_k. Precondition: `select()`
  /// has been called and its arguments are still alive.
  const Rollout& selected() const noexcept { return *selected_; }

  /// First control u_k = Pi_0(Z_sel) (Dynamics::kControlSize values).
  const double* first_control() const noexcept { return selected_->controls.col(0).data(); }

  const FilterDecision& decision() const noexcept { return decision_; }

 private:
  void select_nominal(const Rollout* nominal, const Certificate& c, bool continuation) noexcept {
    decision_.mode = Mode::kNominal;
    decision_.kind = ContingencyKind::kNone;
    decision_.candidate = -1;
    decision_.nominal_available = true;
    decision_.nominal = c;
    decision_.selected = c;
    decision_.no_certified_action = false;
    decision_.continuation_certified = continuation;
    selected_ = nominal;
  }

  void select_fallback_result(const FallbackSelection& f,
                              const ContingencyLibrary<Dynamics>& library) noexcept {
    decision_.candidate = f.candidate;
    decision_.kind = f.kind;
    decision_.selected = f.certificate;
    if (f.candidate >= 0) {
      decision_.mode = Mode::kContingency;
      selected_ = &library.candidate(f.candidate);
    } else {
      decision_.mode = Mode::kBraking;
      selected_ = &library.braking();
    }
    decision_.no_certified_action = !decision_.selected.certified;  // line 17
  }

  // Eq. compact_fallback_short with the filter's certificate; with FallbackRule::kLeastViolating
  // and nothing certified, the candidate (or Z_br) of largest margin instead of Z_br.
  FallbackSelection fallback(const ContingencyLibrary<Dynamics>& library,
                             const Certifier& certifier, const Forecast& forecast,
                             const double* q_eff, const StaticObstacles& obstacles) noexcept {
    FallbackSelection least;
    FallbackSelection out = select_fallback_by(
        library,
        [&](const Rollout& z) noexcept {
          return certify(z, library, certifier, forecast, q_eff, obstacles);
        },
        &least);
    if (config_.fallback == FallbackRule::kLeastViolating) {
      take_least_violating(
          out, least, library,
          [&](const Rollout& z) noexcept {
            return certify(z, library, certifier, forecast, q_eff, obstacles);
          },
          certifier, obstacles);
    }
    return out;
  }

  // FallbackRule::kLeastViolating, by SafetyFilterConfig::static_obstacles_first: `least` (the
  // largest-margin uncertified candidate, found with the same `certify`) for the plain rule, or
  // the ranking with static obstacles first.
  template <class CertifyFn>
  void take_least_violating(FallbackSelection& out, const FallbackSelection& least,
                            const ContingencyLibrary<Dynamics>& library, CertifyFn&& certify,
                            const Certifier& certifier,
                            const StaticObstacles& obstacles) const noexcept {
    if (config_.static_obstacles_first) {
      take_least_violating_static_first(out, library, certify, certifier, obstacles);
    } else {
      take_least_violating(out, least);
    }
  }

  // SafetyFilterConfig::static_obstacles_first: an uncertified `out` (Z_br) is replaced by the
  // library candidate of the largest (obstacle margin >= 0, margin), ranked lexicographically,
  // when that key is larger than the brake's. Ties keep the brake; a certified `out` stays.
  template <class CertifyFn>
  static void take_least_violating_static_first(FallbackSelection& out,
                                                const ContingencyLibrary<Dynamics>& library,
                                                CertifyFn&& certify, const Certifier& certifier,
                                                const StaticObstacles& obstacles) noexcept {
    if (out.certificate.certified) return;
    const auto better = [](bool clear_a, double margin_a, bool clear_b, double margin_b) {
      return clear_a != clear_b ? clear_a : margin_a > margin_b;
    };
    bool best_clear = certifier.obstacle_margin(library.braking(), obstacles) >= 0.0;
    double best_margin = out.certificate.margin;
    int best = -1;
    Certificate best_cert;
    for (int i = 0; i < library.size(); ++i) {
      const Certificate c = certify(library.candidate(i));
      if (c.certified) continue;  // cannot happen: `out` is uncertified only when none is
      const bool clear = certifier.obstacle_margin(library.candidate(i), obstacles) >= 0.0;
      if (better(clear, c.margin, best_clear, best_margin)) {
        best = i;
        best_clear = clear;
        best_margin = c.margin;
        best_cert = c;
      }
    }
    if (best < 0) return;
    out.candidate = best;
    out.kind = library.kind(best);
    out.certificate = best_cert;
    out.no_certified_action = true;
  }

  // FallbackRule::kLeastViolating: an uncertified `out` (Z_br) is replaced by the uncertified
  // library candidate `least` when its margin is larger. The brake wins ties and every case
  // where it is certified.
  static void take_least_violating(FallbackSelection& out,
                                   const FallbackSelection& least) noexcept {
    if (out.certificate.certified || least.candidate < 0 ||
        !(least.certificate.margin > out.certificate.margin)) {
      return;
    }
    out.candidate = least.candidate;
    out.kind = least.kind;
    out.certificate = least.certificate;
    out.no_certified_action = true;
  }

  SafetyFilterConfig config_;
  Rollout continuation_;
  FilterDecision decision_;
  const Rollout* selected_ = nullptr;
};

}  // namespace coconav
