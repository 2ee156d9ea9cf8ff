// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// The predictor contract Phi_theta (paper Eq. "compact_prediction"), checked at compile time.
/// Written out as code in docs/functor_contracts.md.
///
/// A predictor is any callable `p` with
///   `bool p(const TrackHistory& tracks, Forecast& out)`
/// that appends one entry per forecast track to `out` (cleared by the caller; capacity and
/// horizon fixed by the caller), writes `out.at(j, tau)` for tau = 1..out.horizon(), and
/// returns false on failure. It is called once per planning cycle: it must not throw, print or
/// allocate after warm-up. Tracks it leaves out are charged to the perception exception B.

#include <type_traits>
#include <utility>

#include "coconav/core/track_history.hpp"
#include "coconav/core/types.hpp"

namespace coconav {
namespace detail {

template <class P, class = void>
struct IsPredictor : std::false_type {};

template <class P>
struct IsPredictor<P, std::void_t<decltype(std::declval<P&>()(std::declval<const TrackHistory&>(),
                                                              std::declval<Forecast&>()))>>
    : std::is_convertible<decltype(std::declval<P&>()(std::declval<const TrackHistory&>(),
                                                      std::declval<Forecast&>())),
                          bool> {};

}  // namespace detail

/// C++17 trait: true when `P&` can be called as `bool(const TrackHistory&, Forecast&)`.
template <class P>
struct is_predictor : detail::IsPredictor<P> {};

template <class P>
inline constexpr bool is_predictor_v = is_predictor<P>::value;

#if defined(__cpp_concepts) && __cpp_concepts >= 201907L
/// C++20 concept form of the predictor contract.
template <class P>
concept PredictorFor = requires(P& p, const TrackHistory& tracks, Forecast& out) {
  p(tracks, out);
  requires std::is_convertible_v<decltype(p(tracks, out)), bool>;
};
#endif

}  // namespace coconav
