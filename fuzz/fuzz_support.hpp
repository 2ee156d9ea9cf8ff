// SPDX-License-Identifier: MIT
#pragma once

// Byte decoding shared by the libFuzzer targets: doubles that include NaN, +-inf, signed
// zeros, huge and tiny values as often as ordinary ones, and a failure macro that aborts (the
// fuzzer reports the input that reached it).

#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>

#define COCONAV_FUZZ_CHECK(cond)                                                    \
  do {                                                                              \
    if (!(cond)) {                                                                  \
      std::fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                 \
    }                                                                               \
  } while (0)

namespace coconav {
namespace fuzz {

/// Any double: one byte picks special values (NaN, +-inf, +-0, max, min, denormal, large),
/// an ordinary value in [-range, range], or the raw bits of 8 input bytes.
inline double any_double(FuzzedDataProvider& in, double range = 10.0) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  switch (in.ConsumeIntegralInRange<int>(0, 15)) {
    case 0:
      return std::numeric_limits<double>::quiet_NaN();
    case 1:
      return kInf;
    case 2:
      return -kInf;
    case 3:
      return -0.0;
    case 4:
      return std::numeric_limits<double>::max();
    case 5:
      return -std::numeric_limits<double>::max();
    case 6:
      return std::numeric_limits<double>::denorm_min();
    case 7:
      return in.ConsumeFloatingPointInRange<double>(-1e12, 1e12);
    case 8: {
      double d = 0.0;
      const auto bytes = in.ConsumeBytes<unsigned char>(sizeof(double));
      if (!bytes.empty()) std::memcpy(&d, bytes.data(), bytes.size());
      return d;
    }
    default:
      return in.ConsumeFloatingPointInRange<double>(-range, range);
  }
}

/// A double that is finite and in [lo, hi] most of the time and anything otherwise.
inline double mostly_in(FuzzedDataProvider& in, double lo, double hi) {
  if (in.ConsumeIntegralInRange<int>(0, 7) == 0) return any_double(in, hi - lo);
  return in.ConsumeFloatingPointInRange<double>(lo, hi);
}

}  // namespace fuzz
}  // namespace coconav
