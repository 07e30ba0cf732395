/// @file
/// Fixed (periodic) gaits from a period, a duty factor and per-leg phase
/// offsets: the baselines the MCTS gaits are compared with.
#pragma once

#include <string>
#include <vector>

#include "legged/model/contact.hpp"
#include "legged/model/robot_model.hpp"

namespace legged {

/// A periodic gait: each leg in stance for duty_factor of every period, from its own phase offset.
struct FixedGait {
  std::string name;             ///< the gait's name ("trot", ...)
  double period = 0.5;          ///< s
  double duty_factor = 0.5;     ///< fraction of the period in stance
  std::vector<double> offsets;  ///< per leg, fraction of the period in [0, 1)

  /// Leg i is in stance while frac(t / period - offset_i) < duty_factor.
  [[nodiscard]] ContactMode mode_at(double t) const;
  /// modes at t0, t0 + dt, ... (steps of them)
  [[nodiscard]] ContactSchedule schedule(double t0, double dt, std::size_t steps) const;

  /// Named gaits for any leg layout, from the hip positions (front = x > 0,
  /// left = y > 0; a leg on the centre line counts as right):
  ///   trot: diagonal pairs alternate; pace: left and right sides alternate;
  ///   bound: front and rear alternate; pronk: all legs together;
  ///   walk: one leg after another, in order around the body, duty 0.75;
  ///   stand: always in stance.
  /// period 0: the robot's (RobotModel::gait_timing(), 0.5 s for the paper's
  /// robot). Throws std::invalid_argument for an unknown name.
  static FixedGait named(const std::string& name, const RobotModel& robot, double period = 0);
  /// The names named() knows.
  static const std::vector<std::string>& names();
};

}  // namespace legged
