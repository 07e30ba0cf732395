#include "legged/control/controller.hpp"

#include <cmath>
#include <stdexcept>

#include "controller_impl.hpp"
#include "grid.hpp"

namespace legged {

std::unique_ptr<GaitSource> fixed_gait_source(const FixedGait& gait, const ControllerSettings& settings) {
  return make_fixed_gait_source(gait, settings.mpc);
}

Controller::Impl::Impl(const RobotModel& r, ControllerSettings s, std::unique_ptr<GaitSource> g)
    : robot(r),
      settings(detail::resolved(r, (s.validate(), std::move(s)))),
      gait(std::move(g)),
      dt(settings.mpc.dt),
      shaper({settings.max_acceleration, settings.max_yaw_acceleration, settings.hold_gain, settings.hold_max_speed,
              settings.trim_time, settings.trim_max_speed}),
      schedules(robot.leg_count()),
      fallback(settings.max_mpc_failures, settings.safe_stance_time),
      balance(robot, settings.reference.ground_height),
      swings(robot, {dt, settings.mpc.steps, settings.swing_height, settings.max_swing_reach,
                     settings.reference.ground_height, settings.touchdown_depth}),
      torque_law(robot, settings.gains, settings.touchdown_depth, settings.joint_gains),
      mpc_job(robot, settings),
      plan_job(robot, detail::checked_source(gait.get(), settings), settings.timing.before_plan),
      mpc_runner(mpc_mode(settings.timing), settings.timing.measured,
                 [this](const detail::MpcInput& in, detail::MpcOutput& out, std::stop_token) { mpc_job(in, out); },
                 {settings.timing.mpc_cpu, settings.timing.mpc_priority, std::chrono::microseconds(200)}),
      plan_runner(plan_mode(settings.timing, *gait), settings.timing.measured,
                  [this](const detail::PlanInput& in, detail::PlanOutput& out, std::stop_token stop) {
                    plan_job(in, out, stop);
                  },
                  {settings.timing.plan_cpu, settings.timing.plan_priority, std::chrono::microseconds(1000)}) {
  const TimingSettings& tm = settings.timing;
  if (tm.mode != Timing::instant) {
    mpc_latency = tm.mpc_latency < 0 ? dt : tm.mpc_latency;
    plan_latency = gait->answers_at_once() ? 0.0 : tm.plan_latency < 0 ? gait->period() : tm.plan_latency;
  }
  estimator = std::make_unique<LegKinematicEstimator>(robot, LegKinematicEstimatorSettings{});
  mpc_in.modes.resize(static_cast<std::size_t>(settings.mpc.steps));
  clock = SwingClock::standing(robot.leg_count());
  executing = ContactMode::all_stance(robot.leg_count());
  status.mode = executing;
}

// ---- the tick ----------------------------------------------------------------

void Controller::Impl::update(const Measurement& m, JointTorques& torques) {
  if (!tick(m)) {
    // Nothing sensible can be computed from a NaN state: no torque at all.
    for (auto& tau : torques) tau.setZero();
    return;
  }
  const double t = m.time - start_time;
  if (settings.output == DriveOutput::torque) {
    torque_law(m, t, executing, forces, swings, torques);
    return;
  }
  torque_law.commands(m, t, executing, forces, swings, law_commands);
  drive_torques(law_commands, m.q, m.qdot, torques, robot.leg_count());
}

void Controller::Impl::update(const Measurement& m, DriveCommands& commands) {
  if (!tick(m)) {
    // No stiffness, no damping, no torque: the drives go limp.
    commands.fill(JointCommand{});
    return;
  }
  const double t = m.time - start_time;
  if (settings.output == DriveOutput::joint_pd) {
    torque_law.commands(m, t, executing, forces, swings, commands);
    return;
  }
  torque_law(m, t, executing, forces, swings, law_torques);
  torque_commands(law_torques, m.q, m.qdot, commands, robot.leg_count());
}

bool Controller::Impl::tick(const Measurement& m) {
  status.solved = status.planned = false;
  status.event.clear();
  status.estimator_fault = EstimatorFault::none;
  if (!started) {
    started = true;
    start_time = m.time;
  }
  if (!measurement_usable(m)) return false;
  const double t = m.time - start_time;
  mpc_runner.collect(t);
  if (plan_runner.collect(t)) offer_plan();
  const bool cycle = t + eps >= static_cast<double>(mpc_cycles) * dt;
  if (cycle) {
    account_clock(t);
    if (mpc_cycles > 0) {
      shaper.trim(m.body, dt, surprise.squaredNorm() > 0);
      shaper.ramp(dt);
    }
    if (fallback.leave_if_over(t, status.event)) schedules.clear();
  }
  if (plan_runner.due(t)) take_plan(t);
  bool stepped = false;
  if (mpc_runner.due(t)) {
    take_mpc(m, t);
    stepped = true;
  }
  if (cycle) {
    start_plan_if_due(m, t);
    stepped = start_mpc(m, t) || stepped;
    // No new solution at this step (late, skipped): the last good one's next step.
    if (!stepped) step_last_good(m, t);
    ++mpc_cycles;
  }
  if (balance.active()) balance.forces(m.body, executing, forces);
  swings.note_contacts(executing, m.contact, m.has_contact);
  status.mode = executing;
  status.forces = forces;
  status.safe_stance = fallback.safe_stance();
  return true;
}

bool Controller::Impl::measurement_usable(const Measurement& m) {
  bool finite = m.body.finite() && std::isfinite(m.time);
  for (int i = 0; i < robot.leg_count(); ++i)
    finite = finite && m.q[static_cast<std::size_t>(i)].allFinite() && m.qdot[static_cast<std::size_t>(i)].allFinite();
  if (finite) return true;
  status.event.kind = FallbackEvent::measurement_not_finite;
  return false;
}

Controller::Controller(const RobotModel& robot, ControllerSettings settings, std::unique_ptr<GaitSource> gait)
    : impl_(std::make_unique<Impl>(robot, std::move(settings), std::move(gait))) {}
Controller::~Controller() = default;

void Controller::set_command(const VelocityCommand& command) {
  if (!std::isfinite(command.vx) || !std::isfinite(command.vy) || !std::isfinite(command.yaw_rate))
    throw std::invalid_argument("Controller::set_command: vx, vy and yaw_rate must be finite");
  impl_->shaper.set(command);
}
const VelocityCommand& Controller::command() const noexcept { return impl_->shaper.command(); }
const VelocityCommand& Controller::tracked_command() const noexcept { return impl_->shaper.tracked(); }
void Controller::update(const Measurement& m, JointTorques& torques) { impl_->update(m, torques); }
void Controller::update(const Measurement& m, DriveCommands& commands) { impl_->update(m, commands); }
void Controller::update(const SensorReadings& readings, JointTorques& torques) {
  Impl& d = *impl_;
  d.estimator_status = d.estimator->update(readings, d.executing, d.estimate);
  d.update(d.estimate, torques);
  d.status.estimator_fault = d.estimator_status.fault;
}
void Controller::update(const SensorReadings& readings, DriveCommands& commands) {
  Impl& d = *impl_;
  d.estimator_status = d.estimator->update(readings, d.executing, d.estimate);
  d.update(d.estimate, commands);
  d.status.estimator_fault = d.estimator_status.fault;
}
void Controller::set_estimator(std::unique_ptr<StateEstimator> estimator) {
  if (!estimator) throw std::invalid_argument("Controller::set_estimator: a state estimator is needed");
  impl_->estimator = std::move(estimator);
}
void Controller::reset_estimate(const BodyState& initial, double time) { impl_->estimator->reset(initial, time); }
const Measurement& Controller::estimate() const noexcept { return impl_->estimate; }
const EstimatorStatus& Controller::estimator_status() const noexcept { return impl_->estimator_status; }
const ControllerStatus& Controller::status() const noexcept { return impl_->status; }
const RobotModel& Controller::robot() const noexcept { return impl_->robot; }
const ControllerSettings& Controller::settings() const noexcept { return impl_->settings; }
const MpcSolution& Controller::mpc_solution() const noexcept { return impl_->active.solution; }

}  // namespace legged
