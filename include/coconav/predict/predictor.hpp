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

/// How many tracks of `tracks`, in history order, a predictor with scratch for `max_tracks`
/// forecasts into `out`: all of them when they fit in both, else as many as fit in both
/// (`complete` is then set false; the others are charged to B by the caller).
inline int forecastable_tracks(const TrackHistory& tracks, const Forecast& out, int max_tracks,
                               bool& complete) noexcept {
  int n = tracks.size();
  complete = true;
  const int cap = out.capacity() - out.size();
  if (n > cap || n > max_tracks) {
    complete = false;
    n = cap < max_tracks ? cap : max_tracks;
    if (n < 0) n = 0;
  }
  return n;
}

/// Gives each of the n tracks written at `out` indices first..first+n-1 whose forecast has a
/// non-finite point the constant-velocity forecast of its newest displacement instead: a
/// non-finite state (possible only from non-finite inputs to a model) would poison the archive.
inline void replace_non_finite_forecasts(const TrackHistory& tracks, Forecast& out, int first,
                                         int n) noexcept {
  const int h = out.horizon();
  for (int i = 0; i < n; ++i) {
    bool finite = true;
    for (int tau = 1; tau <= h; ++tau) finite = finite && out.at(first + i, tau).allFinite();
    if (finite) continue;
    const Vec2& y0 = tracks.position(i, 0);
    const Vec2 v = tracks.length(i) > 1 ? Vec2(y0 - tracks.position(i, 1)) : Vec2(Vec2::Zero());
    for (int tau = 1; tau <= h; ++tau) out.at(first + i, tau) = y0 + tau * v;
  }
}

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
