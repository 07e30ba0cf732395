// The keys of a robot config as read (section.key -> text), with typed
// access that throws ConfigError naming the key. Private to the library:
// robot_model.cpp builds the model from them, urdf_import.cpp adds the keys
// a URDF gives.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "legged/model/robot_model.hpp"

namespace legged::detail {

struct Keys {
  std::string source;
  std::map<std::string, std::string> values;
  // Keys whose values came from a URDF (errors on them say so), and the URDF.
  std::set<std::string> from_urdf;
  std::string urdf_path;

  [[nodiscard]] bool has(const std::string& key) const { return values.count(key) != 0; }

  [[nodiscard]] const std::string& text(const std::string& key) const {
    auto it = values.find(key);
    if (it == values.end()) throw ConfigError(source, key, "missing (required)");
    return it->second;
  }

  // The key's value split at white space (names).
  [[nodiscard]] std::vector<std::string> words(const std::string& key) const {
    std::istringstream in(text(key));
    std::vector<std::string> out;
    for (std::string w; in >> w;) out.push_back(w);
    return out;
  }

  [[nodiscard]] std::vector<double> numbers(const std::string& key) const {
    std::vector<double> out = config_numbers(source, key, text(key));
    if (out.empty()) throw ConfigError(source, key, "empty (expected a number)");
    return out;
  }

  [[nodiscard]] double number(const std::string& key) const {
    const auto v = numbers(key);
    if (v.size() != 1) throw ConfigError(source, key, "expected one number, got " + std::to_string(v.size()));
    return v[0];
  }

  [[nodiscard]] double positive(const std::string& key) const {
    const double v = number(key);
    if (!(v > 0)) throw ConfigError(source, key, "must be > 0 (got " + text(key) + ")");
    return v;
  }

  [[nodiscard]] double number_or(const std::string& key, double fallback) const {
    return has(key) ? number(key) : fallback;
  }

  [[nodiscard]] Eigen::Vector3d vec3(const std::string& key) const {
    const auto v = numbers(key);
    if (v.size() != 3) throw ConfigError(source, key, "expected 3 numbers (x y z), got " + std::to_string(v.size()));
    return {v[0], v[1], v[2]};
  }
};

// Adds to `keys` what the URDF file at `path` gives (see README, "URDF
// import"); a key both files give is an error naming it. Throws ConfigError.
void add_urdf_keys(Keys& keys, const std::string& path);
// The same from the URDF's XML text; `path` names it in errors.
void add_urdf_keys_from_xml(Keys& keys, const std::string& xml, const std::string& path);

}  // namespace legged::detail
