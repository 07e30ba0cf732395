/// @file
/// Contact modes (which legs are down), schedules of modes on a time grid, and
/// the minimum-swing rule that filters which mode may follow which.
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

/// A bitmask over legs: bit i set = leg i in stance.
class ContactMode {
 public:
  /// No legs, no bits (a placeholder to assign to).
  constexpr ContactMode() = default;
  /// The mode `bits` over `legs` legs; throws std::invalid_argument for a leg count outside 1..6 or a bit beyond it.
  constexpr ContactMode(std::uint8_t bits, int legs) : bits_(bits), legs_(static_cast<std::uint8_t>(legs)) {
    if (legs < 1 || legs > max_legs) throw std::invalid_argument("ContactMode: leg count must be 1..6");
    if (bits >> legs) throw std::invalid_argument("ContactMode: bits beyond the leg count");
  }
  /// Every leg in stance.
  static constexpr ContactMode all_stance(int legs) { return {static_cast<std::uint8_t>((1u << legs) - 1u), legs}; }
  /// Every leg in the air.
  static constexpr ContactMode all_swing(int legs) { return {0, legs}; }
  /// "1011": character i is leg i (1 = stance).
  static ContactMode parse(const std::string& s) {
    std::uint8_t b = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s[i] == '1')
        b = static_cast<std::uint8_t>(b | (1u << i));
      else if (s[i] != '0')
        throw std::invalid_argument("ContactMode::parse: '" + s + "' is not a string of 0 and 1");
    }
    return {b, static_cast<int>(s.size())};
  }

  /// Whether leg `leg` is in stance.
  [[nodiscard]] constexpr bool stance(int leg) const noexcept { return (bits_ >> leg) & 1u; }
  /// The number of legs.
  [[nodiscard]] constexpr int legs() const noexcept { return legs_; }
  /// The bitmask: bit i set = leg i in stance.
  [[nodiscard]] constexpr std::uint8_t bits() const noexcept { return bits_; }
  /// How many legs are in stance.
  [[nodiscard]] constexpr int stance_count() const noexcept { return std::popcount(static_cast<unsigned>(bits_)); }
  /// The same mode with leg `leg` down (in stance) or up.
  [[nodiscard]] constexpr ContactMode with(int leg, bool down) const {
    return {static_cast<std::uint8_t>(down ? bits_ | (1u << leg) : bits_ & ~(1u << leg)), legs_};
  }
  /// Same legs, same bits.
  constexpr bool operator==(const ContactMode&) const = default;

  /// The mode as a string of 0 and 1 (see parse()).
  [[nodiscard]] std::string str() const {
    std::string s;
    for (int i = 0; i < legs_; ++i) s += stance(i) ? '1' : '0';
    return s;
  }

 private:
  std::uint8_t bits_ = 0;
  std::uint8_t legs_ = 0;
};

/// Writes the mode as str() does.
inline std::ostream& operator<<(std::ostream& os, const ContactMode& m) { return os << m.str(); }

/// How long each leg has been in the air (0 for a leg in stance), at one instant.
struct SwingClock {
  ContactMode mode;                         ///< the mode being held
  std::array<double, max_legs> air_time{};  ///< s

  /// The clock of a robot standing on all `legs` legs.
  static SwingClock standing(int legs) { return {ContactMode::all_stance(legs), {}}; }
  /// The clock after holding `next` for dt seconds.
  [[nodiscard]] SwingClock after(const ContactMode& next, double dt) const {
    SwingClock c{next, {}};
    for (int i = 0; i < next.legs(); ++i)
      c.air_time[static_cast<std::size_t>(i)] = next.stance(i) ? 0.0 : air_time[static_cast<std::size_t>(i)] + dt;
    return c;
  }
};

/// A leg that lifts stays up at least min_swing_time: it may touch down again
/// only once its air time has reached that. Applies across the start of a plan
/// through the SwingClock's air times.
struct MinSwingRule {
  double min_swing_time = 0.2;  ///< s (the paper's value)

  /// Whether `next` may follow `now`: no leg in the air touches down before min_swing_time.
  [[nodiscard]] bool allows(const SwingClock& now, const ContactMode& next) const {
    for (int i = 0; i < next.legs(); ++i) {
      const auto t = now.air_time[static_cast<std::size_t>(i)];
      const bool in_air = !now.mode.stance(i);
      if (in_air && next.stance(i) && t + 1e-9 < min_swing_time) return false;
    }
    return true;
  }
  /// Append every mode allowed after `now` (2^N at most).
  void feasible(const SwingClock& now, std::vector<ContactMode>& out) const {
    const int n = now.mode.legs();
    for (unsigned b = 0; b < (1u << n); ++b) {
      const ContactMode m(static_cast<std::uint8_t>(b), n);
      if (allows(now, m)) out.push_back(m);
    }
  }
  /// Whether a whole sequence on a grid of dt seconds obeys the rule from `start`.
  [[nodiscard]] bool allows(SwingClock start, const std::vector<ContactMode>& seq, double dt) const {
    for (const auto& m : seq) {
      if (!allows(start, m)) return false;
      start = start.after(m, dt);
    }
    return true;
  }
};

/// Modes on a fixed grid: modes[k] holds over [k dt, (k+1) dt).
struct ContactSchedule {
  double dt = 0.1;                 ///< s
  std::vector<ContactMode> modes;  ///< modes[k] holds over [k dt, (k+1) dt)
  /// The schedule's length in seconds: dt times the number of modes.

  [[nodiscard]] double duration() const noexcept { return dt * static_cast<double>(modes.size()); }
  /// The mode at time `t` (clamped into the schedule); throws std::out_of_range when empty.
  [[nodiscard]] const ContactMode& at(double t) const {
    if (modes.empty()) throw std::out_of_range("ContactSchedule::at: empty schedule");
    const double k = std::floor(t / dt + 1e-9);
    const auto i = static_cast<std::size_t>(std::clamp(k, 0.0, static_cast<double>(modes.size() - 1)));
    return modes[i];
  }
  /// The same schedule on another grid: step k takes the mode at k * new_dt;
  /// past the end, the last mode holds.
  [[nodiscard]] ContactSchedule resampled(double new_dt, std::size_t steps) const {
    ContactSchedule s{new_dt, {}};
    s.modes.reserve(steps);
    for (std::size_t k = 0; k < steps; ++k) s.modes.push_back(at(static_cast<double>(k) * new_dt));
    return s;
  }
};

}  // namespace legged
