#include "legged/gait/fixed_gait.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <stdexcept>

namespace legged {

ContactMode FixedGait::mode_at(double t) const {
  ContactMode m = ContactMode::all_swing(static_cast<int>(offsets.size()));
  for (std::size_t i = 0; i < offsets.size(); ++i) {
    double phase = t / period - offsets[i];
    phase -= std::floor(phase);
    // Exact grid points must not fall on the wrong side of the switch.
    if (phase > 1.0 - 1e-9) phase = 0.0;
    m = m.with(static_cast<int>(i), phase < duty_factor - 1e-9);
  }
  return m;
}

ContactSchedule FixedGait::schedule(double t0, double dt, std::size_t steps) const {
  ContactSchedule s{dt, {}};
  s.modes.reserve(steps);
  for (std::size_t k = 0; k < steps; ++k) s.modes.push_back(mode_at(t0 + static_cast<double>(k) * dt));
  return s;
}

const std::vector<std::string>& FixedGait::names() {
  static const std::vector<std::string> n{"trot", "pace", "bound", "walk", "pronk", "stand"};
  return n;
}

FixedGait FixedGait::named(const std::string& name, const RobotModel& robot, double period) {
  if (period == 0) period = robot.gait_timing().period;
  if (!(period > 0)) throw std::invalid_argument("FixedGait::named: period must be > 0 (0: the robot's)");
  const auto n = static_cast<std::size_t>(robot.leg_count());
  FixedGait g{name, period, 0.5, std::vector<double>(n, 0.0)};
  auto front = [&](std::size_t i) { return robot.legs[i].hip.x() > 0; };
  auto left = [&](std::size_t i) { return robot.legs[i].hip.y() > 0; };
  if (name == "trot") {
    for (std::size_t i = 0; i < n; ++i) g.offsets[i] = front(i) == left(i) ? 0.0 : 0.5;
  } else if (name == "pace") {
    for (std::size_t i = 0; i < n; ++i) g.offsets[i] = left(i) ? 0.0 : 0.5;
  } else if (name == "bound") {
    for (std::size_t i = 0; i < n; ++i) g.offsets[i] = front(i) ? 0.0 : 0.5;
  } else if (name == "pronk") {
    // all zero
  } else if (name == "stand") {
    g.duty_factor = 1.0 + 1e-6;
  } else if (name == "walk") {
    // Order the legs around the body (counter-clockwise from the front
    // right), one lifting every period / n.
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    auto angle = [&](std::size_t i) {
      const double a = std::atan2(robot.legs[i].hip.y(), robot.legs[i].hip.x());
      return a < 0 ? a + 2 * std::numbers::pi : a;
    };
    std::sort(order.begin(), order.end(), [&](auto a, auto b) { return angle(a) < angle(b); });
    for (std::size_t k = 0; k < n; ++k) g.offsets[order[k]] = static_cast<double>(k) / static_cast<double>(n);
    g.duty_factor = 1.0 - 1.0 / static_cast<double>(n);
  } else {
    std::string known;
    for (const auto& s : names()) known += (known.empty() ? "" : ", ") + s;
    throw std::invalid_argument("FixedGait::named: unknown gait '" + name + "' (known: " + known + ")");
  }
  return g;
}

}  // namespace legged
