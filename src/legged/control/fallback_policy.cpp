#include "fallback_policy.hpp"

#include <algorithm>
#include <cmath>

#include "grid.hpp"
#include "jobs.hpp"

namespace legged::detail {
namespace {
void describe(const MpcFailure& why, ControllerEvent& event) {
  event.cause = why.cause;
  event.mpc_status = why.status;
  event.set_detail(why.detail);
}
}  // namespace

void FallbackPolicy::succeeded(const MpcSolution& solution, double effect) {
  good_ = solution;
  good_effect_ = effect;
  have_good_ = true;
  failures_ = 0;
}

FallbackPolicy::Action FallbackPolicy::failed(double t, const MpcFailure& why, ControllerEvent& event) {
  ++failures_;
  if (have_good_ && !good_.inputs.empty() && failures_ <= max_failures_) {
    event.kind = FallbackEvent::mpc_bridged;
    describe(why, event);
    return Action::bridge;
  }
  if (!enter_safe_stance(t, why, event)) {
    event.kind = FallbackEvent::balancing_without_mpc;
    describe(why, event);
  }
  return Action::safe_stance;
}

bool FallbackPolicy::enter_safe_stance(double t, const MpcFailure& why, ControllerEvent& event) {
  if (safe_) return false;
  safe_ = true;
  safe_until_ = t + safe_stance_time_;
  event.kind = FallbackEvent::safe_stance_entered;
  event.safe_stance_time = safe_stance_time_;
  describe(why, event);
  return true;
}

bool FallbackPolicy::leave_if_over(double t, ControllerEvent& event) {
  if (!safe_ || t + eps < safe_until_) return false;
  safe_ = false;
  event.clear();
  event.kind = FallbackEvent::safe_stance_left;
  return true;
}

double FallbackPolicy::good_step(double t, double dt) const {
  return have_good_ ? step_covering(t, good_effect_, dt) : -1;
}

std::size_t FallbackPolicy::good_index(double t, double dt) const {
  const double last = static_cast<double>(good_.inputs.size() - 1);
  return static_cast<std::size_t>(std::clamp(good_step(t, dt), 0.0, last));
}

void FallbackPolicy::applied(double from, double to, double dt, AppliedInputs& a) const {
  a.valid = have_good_ && !good_.inputs.empty();
  a.dt = dt;
  a.modes.clear();
  a.inputs.clear();
  if (!a.valid) return;
  const double last = static_cast<double>(good_.inputs.size() - 1);
  const std::size_t first = good_index(from, dt);
  const auto end = static_cast<std::size_t>(std::clamp(std::ceil((to - good_effect_) / dt - eps), 0.0, last)) + 1;
  a.t_from = good_effect_ + static_cast<double>(first) * dt;
  for (std::size_t k = first; k < std::max(end, first + 1); ++k) {
    a.modes.push_back(good_.modes[k]);
    a.inputs.push_back(good_.inputs[k]);
  }
}

void FallbackPolicy::share_weight(const ContactMode& mode, int legs, double weight, Feet& forces) {
  int down = 0;
  for (int i = 0; i < legs; ++i) down += mode.stance(i) ? 1 : 0;
  for (int i = 0; i < legs; ++i) {
    if (!mode.stance(i))
      forces.col(i).setZero();
    else if (forces.col(i).isZero() && down > 0)
      forces.col(i) = Vec3(0, 0, weight / down);
  }
}

}  // namespace legged::detail
