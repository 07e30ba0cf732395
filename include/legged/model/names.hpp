/// @file
/// An enum's names, both ways, from one table: the name of a value, and the
/// value a name stands for, refusing any other name with an error that names
/// the setting and the names it knows ("ControllerSettings::output: must be
/// torque or joint_pd, got 'x'"). The enums a config or a command line names
/// (the drive output, the surprise detector, the estimator's filter, the
/// simulator's engine, what a run feeds the controller) are read and written
/// through one each, so that a name is spelt in one place.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <type_traits>

#include "legged/model/settings_error.hpp"

namespace legged {

/// One value of an enum and its name.
template <class E>
struct EnumName {
  E value;           ///< the value
  const char* name;  ///< its name: what to_string() gives and parse() reads
};

/// The names of the N values of enum E, for the setting `field`.
/// `Error` is the exception an unknown name throws: SettingsError (the
/// library's, constructed from the field and the reason) or a layer's own
/// type constructed from "field: reason".
template <class E, std::size_t N, class Error = SettingsError>
class EnumNames {
 public:
  /// The table: the setting's name, and each value with its name.
  constexpr EnumNames(const char* field, std::array<EnumName<E>, N> names) : field_(field), names_(names) {}

  /// The name of `e`; "unknown" for a value not in the table.
  [[nodiscard]] constexpr const char* name(E e) const noexcept {
    for (const auto& n : names_)
      if (n.value == e) return n.name;
    return "unknown";
  }

  /// The value named `text`. Throws Error naming the field, the names and
  /// `text` for any other name.
  [[nodiscard]] E parse(const std::string& text) const {
    for (const auto& n : names_)
      if (text == n.name) return n.value;
    const std::string reason = "must be " + known() + ", got '" + text + "'";
    if constexpr (std::is_constructible_v<Error, std::string, std::string>)
      throw Error(field_, reason);
    else
      throw Error(std::string(field_) + ": " + reason);
  }

  /// The names, as a message lists them: "a", "a or b", "a, b or c".
  [[nodiscard]] std::string known() const {
    std::string s;
    for (std::size_t i = 0; i < N; ++i) s += (i == 0 ? "" : i + 1 == N ? " or " : ", ") + std::string(names_[i].name);
    return s;
  }

  /// The setting the names are of ("ControllerSettings::output").
  [[nodiscard]] constexpr const char* field() const noexcept { return field_; }

 private:
  const char* field_;
  std::array<EnumName<E>, N> names_;
};

}  // namespace legged
