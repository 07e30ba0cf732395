// The controller's hand-off of its jobs (Controller::Impl, controller_impl.hpp):
// the plan and MPC jobs asked for at their instants with their input
// snapshots, their results taken up when due, a failed solve bridged or
// stood out (FallbackPolicy), the swings aimed at what was taken up.
#include <algorithm>
#include <chrono>
#include <cmath>

#include "controller_impl.hpp"
#include "grid.hpp"

namespace legged {

void Controller::Impl::start_plan_if_due(const Measurement& m, double t) {
  if (fallback.safe_stance()) return;
  const long k = std::lround(detail::step_covering(t, 0.0, gait->period()));
  if (k <= plan_index) return;
  if (plan_runner.busy()) {  // the last plan is still computing or waiting to take effect
    ++status.skipped_plans;
    return;
  }
  plan_index = k;
  plan_in.t_input = t;
  plan_in.t_effect = t + plan_latency;
  plan_in.state = m.body;
  plan_in.clock = clock;
  plan_in.command = shaper.held(shaper.ahead(plan_latency), m.body);
  plan_in.reference = settings.reference;
  if (mpc_job.detects_surprise())
    plan_in.reference.surprise =
        surprise * std::exp(-std::max(plan_in.t_effect - surprise_time, 0.0) / settings.reference.recovery_time);
  fallback.applied(plan_in.t_input, plan_in.t_effect, dt, plan_in.applied);
  swings.forecast(m.body, plan_in.t_effect, plan_in.feet);
  plan_in.deadline = std::chrono::steady_clock::time_point::max();
  const bool threaded = plan_runner.mode() == detail::RunMode::threaded;
  if (threaded)
    plan_in.deadline = std::chrono::steady_clock::now() +
                       std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           std::chrono::duration<double>(std::max(plan_latency - settings.timing.plan_margin, 0.0)));
  if (!plan_runner.start(plan_in, t)) {
    ++status.skipped_plans;
    return;
  }
  if (threaded) return;
  offer_plan();
  if (plan_runner.due(t)) take_plan(t);
}

void Controller::Impl::take_plan(double t) {
  const detail::PlanOutput& p = plan_runner.result();
  plan_runner.taken();
  status.planned = true;
  status.plans += 1;
  status.plan_time = p.compute;
  status.plan_cost = p.outcome.cost;
  status.plan_stats = p.outcome.stats;
  status.plan_timing = {p.t_input, p.t_effect, t, p.compute};
  if (t > p.t_effect + eps) ++status.late_plans;
  if (schedules.has_next()) {  // offered: a usable plan
    schedules.adopt();
    return;
  }
  status.plan_failures += 1;
  status.event.clear();
  status.event.kind = FallbackEvent::plan_failed;
  status.event.cause = p.outcome.ok ? EventCause::plan_empty : EventCause::plan_error;
  if (!p.outcome.ok) status.event.set_detail(p.outcome.error);
}

bool Controller::Impl::start_mpc(const Measurement& m, double t) {
  if (mpc_runner.busy()) {
    ++status.skipped_mpc;
    return false;
  }
  mpc_in.t_input = t;
  mpc_in.t_effect = t + mpc_latency;
  mpc_in.state = m.body;
  for (std::size_t k = 0; k < mpc_in.modes.size(); ++k)
    mpc_in.modes[k] = scheduled_mode(mpc_in.t_effect + static_cast<double>(k) * dt);
  // Standing because no schedule covers now (safe stance, a gait source
  // that failed past its last plan's end, none yet): the MPC is asked to
  // stand still, not to move the body over feet that cannot step (measured:
  // standing under a 0.5 m/s reference after the planner failed, the
  // robot leaned on and fell within 0.8 s).
  const bool moving = scheduled(mpc_in.t_effect);
  mpc_in.tracked = moving ? shaper.ahead(mpc_latency) : VelocityCommand{};
  mpc_in.command = moving ? shaper.held(mpc_in.tracked, m.body) : VelocityCommand{};
  fallback.applied(mpc_in.t_input, mpc_in.t_effect, dt, mpc_in.applied);
  swings.forecast(m.body, mpc_in.t_effect, mpc_in.feet);
  if (!mpc_runner.start(mpc_in, t)) {
    ++status.skipped_mpc;
    return false;
  }
  if (!mpc_runner.due(t)) return false;  // threaded, or lockstep: later
  take_mpc(m, t);
  return true;
}

void Controller::Impl::take_mpc(const Measurement& m, double t) {
  std::swap(active, mpc_runner.result());
  mpc_runner.taken();
  if (active.error.empty()) {
    surprise = active.reference.surprise;
    surprise_time = active.t_effect;
    status.surprise = surprise;
  }
  const MpcSolution& sol = active.solution;
  const int n = robot.leg_count();
  status.solved = true;
  status.mpc_solves += 1;
  status.mpc_status = sol.status;
  status.mpc_iterations = sol.iterations;
  status.mpc_time = active.compute;
  status.mpc_timing = {active.t_input, active.t_effect, t, active.compute};
  if (t > active.t_effect + eps) ++status.late_mpc;
  // Steps of it already past (a late solution is used for the rest of its horizon).
  const auto k0 = static_cast<std::size_t>(std::max(0.0, detail::step_covering(t, active.t_effect, dt)));
  const ContactMode now =
      fallback.safe_stance() || k0 >= active.modes.size() ? ContactMode::all_stance(n) : active.modes[k0];
  const bool usable = active.error.empty() && sol.usable() && k0 < sol.inputs.size();
  if (usable) {
    balance.release();
    status.mpc_cost = sol.cost;
    forces = sol.inputs[k0].forces;
    fallback.succeeded(sol, active.t_effect);
  } else {
    // Failed: bridge with the last good solution, then stand.
    status.mpc_failures += 1;
    const detail::MpcFailure why = active.error.empty()
                                       ? detail::MpcFailure{EventCause::mpc_failed, sol.status, sol.message}
                                       : detail::MpcFailure{EventCause::mpc_threw, sol.status, active.error};
    if (fallback.failed(t, why, status.event) == detail::FallbackPolicy::Action::bridge) {
      forces = fallback.good().inputs[fallback.good_index(t, dt)].forces;
      detail::FallbackPolicy::share_weight(now, robot.leg_count(), robot.weight(), forces);
    } else {
      balance.hold(m.body);
    }
  }
  execute(m, t, now);
  aim_swings(t, active.error.empty() && sol.usable() ? &sol : nullptr, active.t_effect);
}

void Controller::Impl::step_last_good(const Measurement& m, double t) {
  const int n = robot.leg_count();
  const double k = fallback.good_step(t, dt);
  if (k < 0) {  // none yet: balance on every leg until the first solution
    if (!balance.active()) balance.hold(m.body);
    return;
  }
  const MpcSolution& good = fallback.good();
  if (k >= static_cast<double>(good.inputs.size())) {
    fallback.enter_safe_stance(t, {EventCause::no_solution, MpcStatus::solver_failed, {}}, status.event);
    execute(m, t, ContactMode::all_stance(n));
    if (!balance.active()) balance.hold(m.body);
    return;
  }
  const auto i = static_cast<std::size_t>(k);
  const ContactMode now = fallback.safe_stance() ? ContactMode::all_stance(n) : good.modes[i];
  forces = good.inputs[i].forces;
  if (fallback.safe_stance()) detail::FallbackPolicy::share_weight(now, n, robot.weight(), forces);
  execute(m, t, now);
  aim_swings(t, &good, fallback.good_effect());
}

}  // namespace legged
