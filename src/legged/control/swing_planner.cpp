#include "swing_planner.hpp"

namespace legged::detail {

void SwingPlanner::execute(const BodyState& body, double t, const ContactMode& next) {
  for (int i = 0; i < robot_->leg_count(); ++i) {
    Swing& s = swings_[static_cast<std::size_t>(i)];
    if (!next.stance(i) && !s.active) {
      s.active = true;
      s.lift_off = t;
      s.trajectory.start = body.feet.col(i);
      s.trajectory.target = body.feet.col(i);
      s.trajectory.height = settings_.height;
      s.landed = false;
    } else if (next.stance(i)) {
      s.active = false;
    }
  }
}

void SwingPlanner::note_contacts(const ContactMode& executing, const std::array<bool, max_legs>& contact,
                                 bool has_contact) {
  for (int i = 0; i < robot_->leg_count(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (executing.stance(i) && (!has_contact || contact[k] || settings_.touchdown_depth < 0)) swings_[k].landed = true;
  }
}

Vec3 SwingPlanner::target(int i, std::size_t kk, const MpcSolution* sol, const Reference& ref,
                          const Vec3& current) const {
  Vec3 target;
  if (sol) {
    const BodyState& td = sol->states[std::min(kk, sol->states.size() - 1)];
    target = td.feet.col(i);
    if (settings_.max_reach > 0) {
      // Within reach of the hip where the MPC has the body at touchdown.
      const Vec3 hip = td.position + td.rotation * robot_->legs[static_cast<std::size_t>(i)].hip;
      const Eigen::Vector2d off = target.head<2>() - hip.head<2>();
      if (off.norm() > settings_.max_reach) target.head<2>() = hip.head<2>() + off * (settings_.max_reach / off.norm());
    }
  } else if (!ref.steps.empty()) {
    target = ref.steps[std::min(kk, ref.steps.size() - 1)].feet.col(i);
  } else {
    target = current;
  }
  target.z() = settings_.ground_height;
  return target;
}

void SwingPlanner::forecast(const BodyState& body, double at, FootForecast& f) const {
  for (int i = 0; i < robot_->leg_count(); ++i) {
    const Swing& s = swings_[static_cast<std::size_t>(i)];
    f.known[static_cast<std::size_t>(i)] = true;
    f.at.col(i) = s.active ? s.trajectory.position(at - s.lift_off) : Vec3(body.feet.col(i));
  }
}

}  // namespace legged::detail
