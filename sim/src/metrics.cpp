#include "sim/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <numbers>
#include <sstream>

namespace sim {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

MetricsRecorder::MetricsRecorder(const legged::RobotModel& robot, const legged::VelocityCommand& command, double settle,
                                 const legged::Measurement& first)
    : nominal_height_(robot.nominal_height),
      command_(command),
      settle_(settle),
      legs_(robot.leg_count()),
      start_(first.body.position),
      previous_(legged::ContactMode::all_stance(robot.leg_count())),
      leg_length_(robot.upper_length + robot.lower_length),
      foot_radius_(robot.foot_radius) {
  for (const auto& leg : robot.legs) hips_.push_back(leg.hip);
  settle_yaw_ = yaw_unwrapped_ = last_yaw_ = legged::yaw_of(first.body.rotation);
}

void MetricsRecorder::observe(const legged::Measurement& m, const legged::ControllerStatus& st, double tick) {
  RunResult& r = r_;
  r.tick_times.push_back(tick);
  ++r.ticks;
  const bool surprised = st.surprise.squaredNorm() > 0;
  if (surprised) ++r.surprise_ticks;
  // One surprise: an onset after half a second without one (a push's
  // recovery may cross the threshold more than once).
  if (surprised && !surprised_ && m.time - last_surprised_ > 0.5) ++r.surprises;
  if (surprised) last_surprised_ = m.time;
  surprised_ = surprised;
  if (st.planned && plans_seen_++ > 0 && !st.plan_stats.reused_tree) ++r.tree_drops;
  if (st.planned) {
    r.plan_times.push_back(st.plan_time);
    r.plan_solves.push_back(static_cast<double>(st.plan_stats.mpc_solves));
  }
  if (st.solved) {
    r.mpc_times.push_back(st.mpc_time);
    r.modes.push_back(st.mode);
  }
  if (st.event) {
    ++r.events;
    if (r.event_log.size() < 100) {
      std::ostringstream e;
      e << std::fixed << std::setprecision(3) << m.time << ": " << st.event.text();
      r.event_log.push_back(e.str());
    }
  }
  for (int i = 0; i < legs_; ++i)
    if (previous_.stance(i) && !st.mode.stance(i)) ++r.lift_offs[static_cast<std::size_t>(i)];
  previous_ = st.mode;
  for (int i = 0; i < legs_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double knee = m.q[k][2];
    if (std::abs(knee) > 0.05) {
      const int sign = knee > 0 ? 1 : -1;
      if (knee_sign_[k] != 0 && sign != knee_sign_[k]) ++r.knee_crossings;
      knee_sign_[k] = sign;
    }
    const legged::Vec3 hip = m.body.position + m.body.rotation * hips_[k];
    const legged::Vec3 foot = m.body.feet.col(i) + legged::Vec3(0, 0, foot_radius_);
    r.max_leg_extension = std::max(r.max_leg_extension, (foot - hip).norm() / leg_length_);
  }
  const double yaw = legged::yaw_of(m.body.rotation);
  yaw_unwrapped_ += std::remainder(yaw - last_yaw_, 2 * std::numbers::pi);
  last_yaw_ = yaw;
  if (!settled_ && m.time >= settle_) {
    settled_ = true;
    settle_yaw_ = yaw_unwrapped_;
    settle_time_ = m.time;
  }
  if (settled_) {
    // The velocity in the heading frame of this instant (the command's
    // frame), summed: its time average is what the robot tracked.
    const double c = std::cos(yaw), s = std::sin(yaw);
    const Eigen::Vector2d v(c * m.body.velocity.x() + s * m.body.velocity.y(),
                            -s * m.body.velocity.x() + c * m.body.velocity.y());
    heading_velocity_sum_ += v;
    velocity_error2_sum_ += (v - Eigen::Vector2d(command_.vx, command_.vy)).squaredNorm();
    ++heading_samples_;
    r.height_error_max = std::max(r.height_error_max, std::abs(m.body.position.z() - nominal_height_));
    if (st.solved && st.mpc_status != legged::MpcStatus::invalid_input) {
      cost_sum_ += st.mpc_cost;
      ++cost_count_;
    }
  }
}

void MetricsRecorder::finish(const legged::Measurement& last, double sim_time, const legged::ControllerStatus& st,
                             RunResult& out) {
  RunResult& r = r_;
  r.sim_time = sim_time;
  r.distance = (last.body.position - start_).head<2>().norm();
  if (settled_ && r.sim_time > settle_time_ + 1e-6 && heading_samples_ > 0) {
    const double span = r.sim_time - settle_time_;
    // The time average of the heading-frame velocity against the command
    // (not the displacement over the time: on a turn that is a chord).
    const Eigen::Vector2d v = heading_velocity_sum_ / static_cast<double>(heading_samples_);
    r.mean_forward_speed = v.x();
    r.mean_lateral_speed = v.y();
    r.mean_yaw_rate = (yaw_unwrapped_ - settle_yaw_) / span;
    r.speed_error = std::hypot(v.x() - command_.vx, v.y() - command_.vy);
    r.velocity_rms_error = std::sqrt(velocity_error2_sum_ / static_cast<double>(heading_samples_));
    r.yaw_rate_error = std::abs(r.mean_yaw_rate - command_.yaw_rate);
  }
  r.mean_mpc_cost = cost_count_ > 0 ? cost_sum_ / static_cast<double>(cost_count_) : 0.0;
  r.mpc_failures = st.mpc_failures;
  r.plan_failures = st.plan_failures;
  r.late_plans = st.late_plans;
  r.late_mpc = st.late_mpc;
  r.skipped_plans = st.skipped_plans;
  r.skipped_mpc = st.skipped_mpc;
  out = std::move(r);
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(
      std::clamp(std::ceil(q * static_cast<double>(v.size())) - 1, 0.0, static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

int limit_cycle_period(const std::vector<legged::ContactMode>& modes, double dt, double window, double max_period) {
  const auto w = static_cast<std::size_t>(std::llround(window / dt));
  const auto pmax = static_cast<std::size_t>(std::llround(max_period / dt));
  if (modes.size() < w + pmax || w == 0) return 0;
  const std::size_t first = modes.size() - w;
  for (std::size_t p = 1; p <= pmax; ++p) {
    bool same = true;
    for (std::size_t t = first; t < modes.size() && same; ++t) same = modes[t] == modes[t - p];
    if (same) return static_cast<int>(p);
  }
  return 0;
}

std::string summary_line(const RunResult& r) {
  char buf[512];
  std::snprintf(
      buf, sizeof buf,
      "distance %.2f m  speed error %.3f m/s  falls %d  plan median %.1f ms  mpc median %.2f ms  realtime %.2f"
      "  |  tick p50/p99/p99.9/max %.0f/%.0f/%.0f/%.0f us  plan p50/p99/max %.1f/%.1f/%.1f ms"
      "  mpc p50/p99/max %.2f/%.2f/%.2f ms  late plans %llu/%zu  late mpc %llu/%zu  overruns %llu"
      "  knee crossings %d  max leg extension %.2f",
      r.distance, r.speed_error, r.fell ? 1 : 0, median(r.plan_times) * 1e3, median(r.mpc_times) * 1e3, r.realtime,
      quantile(r.tick_times, 0.5) * 1e6, quantile(r.tick_times, 0.99) * 1e6, quantile(r.tick_times, 0.999) * 1e6,
      quantile(r.tick_times, 1.0) * 1e6, quantile(r.plan_times, 0.5) * 1e3, quantile(r.plan_times, 0.99) * 1e3,
      quantile(r.plan_times, 1.0) * 1e3, quantile(r.mpc_times, 0.5) * 1e3, quantile(r.mpc_times, 0.99) * 1e3,
      quantile(r.mpc_times, 1.0) * 1e3, static_cast<unsigned long long>(r.late_plans), r.plan_times.size(),
      static_cast<unsigned long long>(r.late_mpc), r.mpc_times.size(), static_cast<unsigned long long>(r.overruns),
      r.knee_crossings, r.max_leg_extension);
  return buf;
}

std::string tick_line(const RunResult& r) {
  const legged::LoopStats& s = r.loop;
  auto us = [](const legged::LatencyHistogram& h, double q) { return (q >= 1.0 ? h.max() : h.quantile(q)) * 1e6; };
  char buf[512];
  int n = std::snprintf(buf, sizeof buf, "tick wall p50/p99/p99.9/max %.0f/%.0f/%.0f/%.0f us", us(s.update, 0.5),
                        us(s.update, 0.99), us(s.update, 0.999), us(s.update, 1.0));
  if (s.update_cpu.count() > 0)
    n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n),
                       "  thread CPU p50/p99/p99.9/max %.0f/%.0f/%.0f/%.0f us", us(s.update_cpu, 0.5),
                       us(s.update_cpu, 0.99), us(s.update_cpu, 0.999), us(s.update_cpu, 1.0));
  if (r.wall_clock && s.probe_time > 0) {
    const auto& g = s.probe_gaps;
    n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n),
                       "  |  steal probe (the loop's wait, %.1f s): gaps >= 10 us %llu, >= 100 us %llu, >= 1 ms %llu,"
                       " max %.0f us",
                       s.probe_time, static_cast<unsigned long long>(g.count_at_least(10e-6)),
                       static_cast<unsigned long long>(g.count_at_least(100e-6)),
                       static_cast<unsigned long long>(g.count_at_least(1e-3)), g.max() * 1e6);
  } else if (r.wall_clock) {
    std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), "  |  steal probe off");
  }
  return buf;
}

legged::Vec3 roll_pitch_yaw(const Eigen::Matrix3d& r) {
  return {std::atan2(r(2, 1), r(2, 2)), std::asin(std::clamp(-r(2, 0), -1.0, 1.0)), std::atan2(r(1, 0), r(0, 0))};
}

namespace {
double wrapped(double a) { return std::atan2(std::sin(a), std::cos(a)); }
}  // namespace

void EstimatorRecorder::observe(const legged::Measurement& truth, const legged::Measurement& estimate,
                                legged::EstimatorFault fault) {
  const Eigen::Vector2d xy = truth.body.position.head<2>();
  if (started_) path_ += (xy - last_xy_).norm();
  started_ = true;
  last_xy_ = xy;
  faults_ += fault == legged::EstimatorFault::none ? 0 : 1;
  const legged::BodyState& t = truth.body;
  const legged::BodyState& e = estimate.body;
  if (!e.finite()) return;
  drift_ = (e.position.head<2>() - t.position.head<2>()).norm();
  const legged::Vec3 est = roll_pitch_yaw(e.rotation), tru = roll_pitch_yaw(t.rotation);
  yaw_drift_ = std::abs(wrapped(est.z() - tru.z()));
  if (truth.time < settle_) return;
  v2_ += (e.velocity.head<2>() - t.velocity.head<2>()).squaredNorm();
  h2_ += (e.position.z() - t.position.z()) * (e.position.z() - t.position.z());
  const double roll = wrapped(est.x() - tru.x());
  const double pitch = est.y() - tru.y();
  roll2_ += roll * roll;
  pitch2_ += pitch * pitch;
  ++samples_;
}

void EstimatorRecorder::finish(EstimatorErrors& out) const {
  out.measured = true;
  const double n = static_cast<double>(std::max(samples_, 1L));
  out.velocity_rmse = std::sqrt(v2_ / n);
  out.height_rmse = std::sqrt(h2_ / n);
  out.roll_rms = std::sqrt(roll2_ / n);
  out.pitch_rms = std::sqrt(pitch2_ / n);
  out.drift = drift_;
  out.drift_per_metre = path_ > 0.1 ? drift_ / path_ : 0.0;
  out.yaw_drift = yaw_drift_;
  out.fault_ticks = faults_;
}

std::string surprise_line(const RunResult& r) {
  std::ostringstream out;
  const double per10 = r.sim_time > 0 ? 10.0 * r.surprises / r.sim_time : 0.0;
  out << std::fixed << std::setprecision(1) << "surprises " << r.surprises << " (" << per10 << " per 10 s), in "
      << (r.ticks ? 100.0 * static_cast<double>(r.surprise_ticks) / static_cast<double>(r.ticks) : 0.0)
      << " % of the ticks; tree drops " << r.tree_drops;
  return out.str();
}

std::string estimator_line(const EstimatorErrors& e) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "estimator: velocity RMSE %.3f m/s  height RMSE %.1f mm  roll/pitch RMS %.2f/%.2f deg  drift %.3f m "
                "(%.1f %% of the path)  yaw drift %.2f deg  fault ticks %llu",
                e.velocity_rmse, e.height_rmse * 1e3, e.roll_rms * 180 / std::numbers::pi,
                e.pitch_rms * 180 / std::numbers::pi, e.drift, e.drift_per_metre * 100,
                e.yaw_drift * 180 / std::numbers::pi, static_cast<unsigned long long>(e.fault_ticks));
  return std::string(buf) + "  filter " + e.filter +
         (e.imu_site.empty() ? "  imu from the true state" : "  imu the model's site '" + e.imu_site + "'");
}

}  // namespace sim
