// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// The one exception type of the library, thrown only at configuration time.

#include <stdexcept>
#include <string>

namespace coconav {

/// Thrown by constructors and `validate()` functions when a configuration is unusable.
///
/// The per-cycle path never throws: it reports through status fields instead. `field()` names
/// the offending configuration field (for example `"CpiConfig::alpha"`) so a caller can point
/// the user at the exact parameter.
class ConfigError : public std::invalid_argument {
 public:
  ConfigError(std::string field, const std::string& why)
      : std::invalid_argument(field + ": " + why), field_(std::move(field)) {}

  /// The configuration field that failed validation, as `"Struct::member"`.
  const std::string& field() const noexcept { return field_; }

 private:
  std::string field_;
};

namespace detail {

/// Throws ConfigError naming `field` unless `ok`.
inline void require(bool ok, const char* field, const char* why) {
  if (!ok) throw ConfigError(field, why);
}

}  // namespace detail
}  // namespace coconav
