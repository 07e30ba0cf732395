// Contact modes (which legs are down), schedules of modes on a time grid, and
// the minimum-swing rule that filters which mode may follow which.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "legged/model/robot_model.hpp"

namespace legged {

// A bitmask over legs: bit i set = leg i in stance.
class ContactMode {
 public:
  constexpr ContactMode() = default;
  constexpr ContactMode(std::uint8_t bits, int legs) : bits_(bits), legs_(static_cast<std::uint8_t>(legs)) {
    if (legs < 1 || legs > max_legs) throw std::invalid_argument("ContactMode: leg count must be 1..6");
    if (bits >> legs) throw std::invalid_argument("ContactMode: bits beyond the leg count");
  }
  static constexpr ContactMode all_stance(int legs) { return {static_cast<std::uint8_t>((1u << legs) - 1u), legs}; }
  static constexpr ContactMode all_swing(int legs) { return {0, legs}; }
  // "1011": character i is leg i (1 = stance).
  static ContactMode parse(const std::string& s) {
    std::uint8_t b = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s[i] == '1') b = static_cast<std::uint8_t>(b | (1u << i));
      else if (s[i] != '0') throw std::invalid_argument("ContactMode::parse: '" + s + "' is not a string of 0 and 1");
    }
    return {b, static_cast<int>(s.size())};
  }

  [[nodiscard]] constexpr bool stance(int leg) const noexcept { return (bits_ >> leg) & 1u; }
  [[nodiscard]] constexpr int legs() const noexcept { return legs_; }
  [[nodiscard]] constexpr std::uint8_t bits() const noexcept { return bits_; }
  [[nodiscard]] constexpr int stance_count() const noexcept { return std::popcount(static_cast<unsigned>(bits_)); }
  [[nodiscard]] constexpr ContactMode with(int leg, bool down) const {
    return {static_cast<std::uint8_t>(down ? bits_ | (1u << leg) : bits_ & ~(1u << leg)), legs_};
  }
  constexpr bool operator==(const ContactMode&) const = default;

  [[nodiscard]] std::string str() const {
    std::string s;
    for (int i = 0; i < legs_; ++i) s += stance(i) ? '1' : '0';
    return s;
  }

 private:
  std::uint8_t bits_ = 0;
  std::uint8_t legs_ = 0;
};

inline std::ostream& operator<<(std::ostream& os, const ContactMode& m) { return os << m.str(); }

// How long each leg has been in the air (0 for a leg in stance), at one instant.
struct SwingClock {
  ContactMode mode;
  std::array<double, max_legs> air_time{};  // s

  static SwingClock standing(int legs) { return {ContactMode::all_stance(legs), {}}; }
  // The clock after holding `next` for dt seconds.
  [[nodiscard]] SwingClock after(const ContactMode& next, double dt) const {
    SwingClock c{next, {}};
    for (int i = 0; i < next.legs(); ++i)
      c.air_time[static_cast<std::size_t>(i)] = next.stance(i) ? 0.0 : air_time[static_cast<std::size_t>(i)] + dt;
    return c;
  }
};

// A leg that lifts stays up at least min_swing_time: it may touch down again
// only once its air time has reached that. Applies across the start of a plan
// through the SwingClock's air times.
struct MinSwingRule {
  double min_swing_time = 0.2;  // s (the paper's value)

  [[nodiscard]] bool allows(const SwingClock& now, const ContactMode& next) const {
    for (int i = 0; i < next.legs(); ++i) {
      const auto t = now.air_time[static_cast<std::size_t>(i)];
      const bool in_air = !now.mode.stance(i);
      if (in_air && next.stance(i) && t + 1e-9 < min_swing_time) return false;
    }
    return true;
  }
  // Append every mode allowed after `now` (2^N at most).
  void feasible(const SwingClock& now, std::vector<ContactMode>& out) const {
    const int n = now.mode.legs();
    for (unsigned b = 0; b < (1u << n); ++b) {
      const ContactMode m(static_cast<std::uint8_t>(b), n);
      if (allows(now, m)) out.push_back(m);
    }
  }
  // Whether a whole sequence on a grid of dt seconds obeys the rule from `start`.
  [[nodiscard]] bool allows(SwingClock start, const std::vector<ContactMode>& seq, double dt) const {
    for (const auto& m : seq) {
      if (!allows(start, m)) return false;
      start = start.after(m, dt);
    }
    return true;
  }
};

// Modes on a fixed grid: modes[k] holds over [k dt, (k+1) dt).
struct ContactSchedule {
  double dt = 0.1;  // s
  std::vector<ContactMode> modes;

  [[nodiscard]] double duration() const noexcept { return dt * static_cast<double>(modes.size()); }
  [[nodiscard]] const ContactMode& at(double t) const {
    if (modes.empty()) throw std::out_of_range("ContactSchedule::at: empty schedule");
    const double k = std::floor(t / dt + 1e-9);
    const auto i = static_cast<std::size_t>(std::clamp(k, 0.0, static_cast<double>(modes.size() - 1)));
    return modes[i];
  }
  // The same schedule on another grid: step k takes the mode at k * new_dt;
  // past the end, the last mode holds.
  [[nodiscard]] ContactSchedule resampled(double new_dt, std::size_t steps) const {
    ContactSchedule s{new_dt, {}};
    s.modes.reserve(steps);
    for (std::size_t k = 0; k < steps; ++k) s.modes.push_back(at(static_cast<double>(k) * new_dt));
    return s;
  }
};

}  // namespace legged
