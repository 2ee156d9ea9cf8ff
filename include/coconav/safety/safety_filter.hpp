// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// The safety filter of Algorithm 1, lines 7-17: execute the nominal roll-out only if it is
/// certified, else the best certified contingency, else the braking roll-out, and record
/// N_k = 1{Gamma_k(Z_sel) = 0}.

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
      decision_.nominal = certifier.certify(*nominal, forecast, q_eff, obstacles);
      if (decision_.nominal.certified) {  // line 7-8: Gamma(Z_nom) = 1
        decision_.mode = Mode::kNominal;
        decision_.kind = ContingencyKind::kNone;
        decision_.selected = decision_.nominal;
        decision_.no_certified_action = false;
        selected_ = nominal;
        return decision_;
      }
    }
    // Lines 10-15: verify the library, argmax [m - J_sec] over C_lib, else Z_br.
    const FallbackSelection f = select_fallback(library, certifier, forecast, q_eff, obstacles);
    decision_.library_evaluated = true;
    decision_.candidates_certified = f.candidates_certified;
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
    return decision_;
  }

  /// Z_sel of the last `select()`; its first control column is u_k. Precondition: `select()`
  /// has been called and its arguments are still alive.
  const Rollout& selected() const noexcept { return *selected_; }

  /// First control u_k = Pi_0(Z_sel) (Dynamics::kControlSize values).
  const double* first_control() const noexcept { return selected_->controls.col(0).data(); }

  const FilterDecision& decision() const noexcept { return decision_; }

 private:
  FilterDecision decision_;
  const Rollout* selected_ = nullptr;
};

}  // namespace coconav
