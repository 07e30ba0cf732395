#include "jobs.hpp"

#include <algorithm>
#include <cmath>

#include "grid.hpp"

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
      const double k = step_covering(t, applied.t_from, applied.dt);
      const auto last = static_cast<double>(applied.modes.size() - 1);
      const auto i = static_cast<std::size_t>(std::clamp(k, 0.0, last));
      mode = &applied.modes[i];
      input = &applied.inputs[i];
      if (k < 0)
        next = std::min(next, applied.t_from);
      else if (k < last)
        next = std::min(next, applied.t_from + (k + 1) * applied.dt);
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
      mpc_(robot, settings.mpc) {
  detect_ =
      reference_.recovery_time > 0 && settings.surprise_detector == ControllerSettings::SurpriseDetector::prediction;
  threshold_ = settings.surprise_threshold;
  bias_time_ = settings.surprise_bias_time;
  hold_on_command_change_ = settings.surprise_holds_on_command_change;
  sigmas_ = settings.surprise_sigmas;
}

// What the last solution predicted for this start and the state says
// instead: the surprise since the last solve (its own start came from the
// measurement then, so each part is counted once); the sum decays with the
// recovery time, and the part beyond the threshold is the reference's.
void MpcJob::update_surprise(const BodyState& x, double t, const VelocityCommand& command) {
  if (!detect_) return;
  const double tau = reference_.recovery_time;
  const double since = std::max(t - surprise_time_, 0.0);
  surprise_ *= std::exp(-since / tau);
  surprise_time_ = t;
  const bool command_changed = hold_on_command_change_ && !(command == last_command_);
  last_command_ = command;
  if (have_last_ && !last_.states.empty() && !command_changed) {
    const double k = (t - last_effect_) / mpc_settings_.dt;
    const double end = static_cast<double>(last_.states.size() - 1);
    if (k >= -eps && k <= end + eps) {
      const auto i = static_cast<std::size_t>(std::clamp(std::floor(k), 0.0, std::max(end - 1, 0.0)));
      const double a = std::clamp(k - static_cast<double>(i), 0.0, 1.0);
      const std::size_t j = std::min(i + 1, last_.states.size() - 1);
      const Eigen::Vector2d predicted =
          (1 - a) * last_.states[i].velocity.head<2>() + a * last_.states[j].velocity.head<2>();
      const Eigen::Vector2d innovation = x.velocity.head<2>() - predicted;
      if (innovation.allFinite()) {
        if (bias_time_ > 0) {
          // What is beyond the usual miss is the surprise; the usual miss
          // then learns this one, slowly (a push moves it by its length
          // over bias_time_).
          const Eigen::Vector2d miss = innovation - bias_;
          surprise_ += miss;
          // Learnt from walking only: not while a surprise is reported (a
          // push's own misses would raise the threshold under it).
          if (!reference_.surprise || reference_.surprise->squaredNorm() == 0) {
            const double w = std::min(since / bias_time_, 1.0);
            bias_ += miss * w;
            spread_ += (0.5 * miss.squaredNorm() - spread_) * w;
          }
        } else {
          surprise_ += innovation;
        }
      }
    }
  }
  // At most what the reference can use (its own cap) past the threshold: an
  // absurd measurement is forgotten as fast as a real push.
  double n = std::hypot(surprise_.x(), surprise_.y());
  // The threshold: the configured one, or walking's own spread if that is
  // larger (a sum of misses of spread s per solve, decaying over tau, has a
  // spread of s sqrt(tau / 2h) per axis; sigmas_ of those).
  double threshold = threshold_;
  if (bias_time_ > 0 && since > 0) threshold = std::max(threshold, sigmas_ * std::sqrt(spread_ * tau / (2 * since)));
  const double most = threshold + largest_followed_error(reference_.max_foot_offset, reference_.stance_duration);
  if (n > most) {
    surprise_ *= most / n;
    n = most;
  }
  if (n > threshold)
    reference_.surprise = Eigen::Vector2d(surprise_ * ((n - threshold) / n));
  else
    reference_.surprise = Eigen::Vector2d::Zero();
}

void MpcJob::operator()(const MpcInput& in, MpcOutput& out) {
  const auto start = std::chrono::steady_clock::now();
  out.t_input = in.t_input;
  out.t_effect = in.t_effect;
  out.modes = in.modes;
  out.reference.surprise.setZero();
  out.error.clear();
  try {
    if (hook_) hook_();
    BodyState x = in.state;
    if (in.t_effect > in.t_input) {
      predict(dynamics_, in.applied, in.t_input, in.t_effect, x, nullptr);
      in.feet.apply(x, robot_.leg_count());
    }
    update_surprise(x, in.t_effect, in.tracked);
    // No foot steps within the horizon (standing, a safe stance): the body
    // cannot go where the surprise sends it and keep its feet, so this
    // reference stops it (the sum is kept, decaying, for the plans).
    // Measured: a standing robot pushed 0.63 m/s sideways drifted 0.33 m
    // with the surprise in its reference, 0.02 m without.
    const int legs = robot_.leg_count();
    if (detect_ && std::none_of(in.modes.begin(), in.modes.end(),
                                [legs](const ContactMode& m) { return m.stance_count() < legs; }))
      reference_.surprise = Eigen::Vector2d::Zero();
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
