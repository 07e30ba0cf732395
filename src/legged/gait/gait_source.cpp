#include "legged/gait/gait_source.hpp"

#include <cmath>

#include "legged/model/settings_error.hpp"

namespace legged {

FixedGaitSource::FixedGaitSource(FixedGait gait, double dt, double horizon) : gait_(std::move(gait)), dt_(dt) {
  require(std::isfinite(dt) && dt > 0, "FixedGaitSource::dt", "must be a finite number of seconds > 0");
  require(std::isfinite(horizon) && horizon >= dt && horizon <= 3600, "FixedGaitSource::horizon",
          "must be a number of seconds in [dt, 3600]");
  require(std::isfinite(gait_.period) && gait_.period > 0, "FixedGait::period",
          "must be a finite number of seconds > 0");
  steps_ = static_cast<std::size_t>(std::ceil(horizon / dt - 1e-9));
}

GaitOutcome FixedGaitSource::plan(const GaitRequest& request, ContactSchedule& out) {
  out.dt = dt_;
  out.modes.resize(steps_);
  // Step k's mode at its own start, as the MPC step it feeds will ask for it
  // (a grid point on a switch must not fall on the wrong side of it).
  for (std::size_t k = 0; k < steps_; ++k)
    out.modes[k] = gait_.mode_at(request.time + static_cast<double>(k) * dt_ + 1e-6);
  GaitOutcome o;
  o.ok = true;
  return o;
}

MctsGaitSource::MctsGaitSource(const RobotModel& robot, const PlannerSettings& settings) : planner_(robot, settings) {}

GaitOutcome MctsGaitSource::plan(const GaitRequest& request, ContactSchedule& out) {
  GaitOutcome o;
  planner_.plan_into(request.state, request.clock, request.command, request.reference, plan_,
                     PlanLimits{request.deadline, request.stop});
  o.cost = plan_.cost;
  o.stats = plan_.stats;
  if (!std::isfinite(plan_.cost) || plan_.cost >= planner_.settings().failed_solve_cost ||
      plan_.schedule.modes.empty()) {
    o.error = "no sequence with a successful MPC solve";
    return o;
  }
  out = plan_.schedule;  // storage reused once grown
  o.ok = true;
  return o;
}

}  // namespace legged
