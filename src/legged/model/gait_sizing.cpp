// The robot's size as the gait sees it: its reach, its gait length, how far
// a swing tips the body (swing_support_margin), and the gait timing sized
// from the robot by Froude-number similarity (gait_timing).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "legged/model/robot_model.hpp"

namespace legged {

double RobotModel::horizontal_reach() const noexcept {
  const double leg = upper_length + lower_length, drop = nominal_height - foot_radius;
  return std::sqrt(std::max(leg * leg - drop * drop, 0.0));
}

double RobotModel::gait_length() const noexcept {
  const double reach = horizontal_reach();
  if (legs.empty()) return reach;
  double lo = legs.front().hip.x(), hi = lo;
  for (const Leg& l : legs) {
    lo = std::min(lo, l.hip.x());
    hi = std::max(hi, l.hip.x());
  }
  const double half_spread = 0.5 * (hi - lo);
  return half_spread < 0.5 * reach ? reach : std::min(reach, half_spread);
}

namespace {

// The signed distance (m) of the origin from the convex hull of the first
// n of `points` (x, y): positive outside, 0 on its boundary (within 1e-12 m), negative inside
// (minus the distance to the nearest edge). A point or a segment has no
// inside. At most 5 points (a robot of 6 legs, one lifted): brute force over
// their pairs and triples.
using HullPoints = std::array<Eigen::Vector2d, 5>;
double distance_from_hull(const HullPoints& p, std::size_t n) noexcept {
  n = std::min(n, p.size());
  if (n == 0) return 0.0;
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  const Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  // Outside: the nearest point of the hull is on a segment between two points (or is one).
  double outside = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    outside = std::min(outside, p[i].norm());
    for (std::size_t j = i + 1; j < n; ++j) {
      const Eigen::Vector2d ab = p[j] - p[i];
      const double len2 = ab.squaredNorm();
      const double s = len2 > 0 ? std::clamp(-p[i].dot(ab) / len2, 0.0, 1.0) : 0.0;
      outside = std::min(outside, (p[i] + s * ab).norm());
    }
  }
  // Inside (or on the boundary): in some triangle of three of the points.
  bool inside = false;
  for (std::size_t i = 0; i < n && !inside; ++i)
    for (std::size_t j = i + 1; j < n && !inside; ++j)
      for (std::size_t k = j + 1; k < n && !inside; ++k) {
        if (std::abs(cross(p[i], p[j], p[k])) <= 0) continue;
        const double c1 = cross(p[i], p[j], origin), c2 = cross(p[j], p[k], origin), c3 = cross(p[k], p[i], origin);
        inside = (c1 >= 0 && c2 >= 0 && c3 >= 0) || (c1 <= 0 && c2 <= 0 && c3 <= 0);
      }
  // Within 1e-12 m of the boundary is on it (a symmetric robot's diagonal, rounding aside): +0.
  if (!inside) return outside > 1e-12 ? outside : 0.0;
  // The depth: the nearest line through a hull edge (a pair with every point on one side).
  double depth = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      const double len = (p[j] - p[i]).norm();
      if (i == j || !(len > 0)) continue;
      bool edge = true;
      for (std::size_t k = 0; k < n && edge; ++k) edge = cross(p[i], p[j], p[k]) >= -1e-12 * len;
      if (edge) depth = std::min(depth, std::abs(cross(p[i], p[j], origin)) / len);
    }
  return std::isfinite(depth) && depth > 1e-12 ? -depth : 0.0;
}

}  // namespace

double RobotModel::swing_support_margin() const noexcept {
  if (legs.size() < 2 || legs.size() > std::tuple_size_v<HullPoints> + 1) return 0.0;
  double margin = std::numeric_limits<double>::infinity();
  HullPoints others;
  for (std::size_t lifted = 0; lifted < legs.size(); ++lifted) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < legs.size(); ++i)
      if (i != lifted) others[n++] = Eigen::Vector2d(legs[i].hip.x(), legs[i].hip.y());
    margin = std::min(margin, distance_from_hull(others, n));
  }
  return margin;
}

GaitTiming RobotModel::gait_timing(double grid) const noexcept {
  using T = GaitTiming;
  GaitTiming t = timing;
  const double length = gait_length(), ratio = length / T::reference_length;
  // Dynamic similarity (equal Froude numbers v^2 / (g l)): times as sqrt(l / g).
  const double time_scale = std::sqrt(ratio * T::reference_gravity / gravity);
  if (!(t.tree_step > 0)) {
    const double step = T::reference_tree_step * time_scale;
    t.tree_step = grid > 0 ? std::max(grid, std::round(step / grid) * grid) : step;
  }
  // Where every swing tips the body (no leg lifts with the CoM over the
  // others), a swing as short as a tree step: measured on the tripod under
  // a changing command, 13 of 100 fell with two and none of 300 with one
  // (docs/design-notes.md, "The tripod's minimum swing"). A margin within
  // 1 % of the gait's length is an edge (a quadruped's diagonal).
  if (!(t.min_swing > 0)) t.min_swing = (swing_support_margin() > 0.01 * length ? 1 : 2) * t.tree_step;
  if (!(t.period > 0)) t.period = 5 * t.tree_step;
  if (!(t.stance_duration > 0)) t.stance_duration = 2.5 * t.tree_step;
  if (!(t.swing_height > 0)) t.swing_height = T::reference_swing_height * ratio;
  if (!(t.max_foot_offset > 0)) t.max_foot_offset = T::reference_foot_offset * ratio;
  if (!(t.recovery_time > 0)) t.recovery_time = t.period;
  // Velocities as length / time: sqrt(g l).
  if (!(t.surprise_velocity > 0)) t.surprise_velocity = T::reference_surprise_velocity * ratio / time_scale;
  return t;
}

}  // namespace legged
