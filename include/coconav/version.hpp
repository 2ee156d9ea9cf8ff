// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// The library version: the single source that CMake reads at configure time.

#define COCONAV_VERSION_MAJOR 0
#define COCONAV_VERSION_MINOR 1
#define COCONAV_VERSION_PATCH 0

#define COCONAV_VERSION_STRING "0.1.0"

namespace coconav {

/// Version as (major, minor, patch), for run-time checks against the headers in use.
struct Version {
  int major;
  int minor;
  int patch;
};

/// The version of the headers this translation unit was compiled against.
inline constexpr Version kVersion{COCONAV_VERSION_MAJOR, COCONAV_VERSION_MINOR,
                                  COCONAV_VERSION_PATCH};

}  // namespace coconav
