/// @file
/// The error every settings struct of the library throws for a value it
/// cannot use: what() is `"<field>: <reason>"`, field() names the field
/// ("PlannerSettings::horizon"), so a program can point at its own option
/// for it (the programs. table of options, apps/options, maps fields
/// to command-line options this way).
#pragma once

#include <stdexcept>
#include <string>

namespace legged {

/// The error a settings struct throws for a value it cannot use (see settings_error.hpp).
class SettingsError : public std::invalid_argument {
 public:
  /// The error for `field`, for `reason`.
  SettingsError(std::string field, const std::string& reason)
      : std::invalid_argument(field + ": " + reason), field_(std::move(field)) {}
  /// The name of the field refused ("PlannerSettings::horizon").
  [[nodiscard]] const std::string& field() const noexcept { return field_; }

 private:
  std::string field_;
};

/// Throws SettingsError(field, reason) unless `ok`.
inline void require(bool ok, const char* field, const std::string& reason) {
  if (!ok) throw SettingsError(field, reason);
}

}  // namespace legged
