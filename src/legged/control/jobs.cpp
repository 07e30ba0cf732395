#include "jobs.hpp"

#include <algorithm>
#include <cmath>

namespace legged::detail {
namespace {
constexpr double eps = 1e-9;
double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}
}  // namespace

void predict(const SrbDynamics& dynamics, const AppliedInputs& applied, double from, double to, BodyState& body,
             SwingClock* clock) {
  const int legs = dynamics.robot().leg_count();
  BodyInput stand;
  for (int i = 0; i < legs; ++i) stand.forces.col(i) = Vec3(0, 0, dynamics.robot().weight() / legs);
  const ContactMode all = ContactMode::all_stance(legs);
  double t = from;
  while (t < to - eps) {
    double next = std::min(to, t + 0.005);
    const ContactMode* mode = &all;
    const BodyInput* input = &stand;
    if (applied.valid && !applied.modes.empty()) {
      const double k = std::floor((t - applied.t_from) / applied.dt + 1e-6);
      const auto last = static_cast<double>(applied.modes.size() - 1);
      const auto i = static_cast<std::size_t>(std::clamp(k, 0.0, last));
      mode = &applied.modes[i];
      input = &applied.inputs[i];
      if (k < 0) next = std::min(next, applied.t_from);
      else if (k < last) next = std::min(next, applied.t_from + (k + 1) * applied.dt);
    }
    const double h = next - t;
    body = dynamics.step(body, *mode, *input, h);
    if (clock) *clock = clock->after(*mode, h);
    t = next;
  }
}

MpcJob::MpcJob(const RobotModel& robot, const ControllerSettings& settings)
    : robot_(robot),
      dynamics_(robot),
      mpc_settings_(settings.mpc),
      reference_(settings.reference),
      hook_(settings.timing.before_mpc),
      mpc_(robot, settings.mpc) {}

void MpcJob::operator()(const MpcInput& in, MpcOutput& out) {
  const auto start = std::chrono::steady_clock::now();
  out.t_input = in.t_input;
  out.t_effect = in.t_effect;
  out.modes = in.modes;
  out.error.clear();
  try {
    if (hook_) hook_();
    BodyState x = in.state;
    if (in.t_effect > in.t_input) {
      predict(dynamics_, in.applied, in.t_input, in.t_effect, x, nullptr);
      in.feet.apply(x, robot_.leg_count());
    }
    make_reference(robot_, x, in.command, mpc_settings_.dt, mpc_settings_.steps, reference_, out.reference);
    // The last usable solution, moved on to this one's start, seeds a
    // solver that takes a start (the QP ignores it).
    const int shift = have_last_ ? static_cast<int>(std::lround((in.t_effect - last_effect_) / mpc_settings_.dt)) : 0;
    mpc_.solve(x, in.modes, out.reference, WarmStart{have_last_ ? &last_ : nullptr, shift}, out.solution);
  } catch (const std::exception& e) {
    out.error = e.what();
    out.solution.status = MpcStatus::solver_failed;
    out.solution.message = out.error;
  } catch (...) {
    out.error = "an exception that is not a std::exception";
    out.solution.status = MpcStatus::solver_failed;
    out.solution.message = out.error;
  }
  have_last_ = out.error.empty() && out.solution.usable();
  if (have_last_) {
    last_ = out.solution;
    last_effect_ = in.t_effect;
  }
  out.compute = seconds_since(start);
}

PlanJob::PlanJob(const RobotModel& robot, GaitSource& source, std::function<void()> hook)
    : dynamics_(robot), source_(source), hook_(std::move(hook)) {}

void PlanJob::operator()(const PlanInput& in, PlanOutput& out, std::stop_token stop) {
  const auto start = std::chrono::steady_clock::now();
  out.t_input = in.t_input;
  out.t_effect = in.t_effect;
  try {
    if (hook_) hook_();
    request_.time = in.t_effect;
    request_.state = in.state;
    request_.clock = in.clock;
    if (in.t_effect > in.t_input) {
      predict(dynamics_, in.applied, in.t_input, in.t_effect, request_.state, &request_.clock);
      in.feet.apply(request_.state, dynamics_.robot().leg_count());
    }
    request_.command = in.command;
    request_.reference = in.reference;
    request_.deadline = in.deadline;
    request_.stop = stop;
    out.outcome = source_.plan(request_, out.schedule);
  } catch (const std::exception& e) {
    out.outcome = {};
    out.outcome.error = e.what();
  } catch (...) {
    out.outcome = {};
    out.outcome.error = "an exception that is not a std::exception";
  }
  out.compute = seconds_since(start);
}

}  // namespace legged::detail
