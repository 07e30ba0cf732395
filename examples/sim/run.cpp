#include "sim/run.hpp"

#include "legged/model/settings_error.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <numbers>
#include <ostream>
#include <sstream>
#include <stdexcept>

namespace sim {
namespace {
using legged::Vec3;

Vec3 roll_pitch_yaw(const Eigen::Matrix3d& r) {
  return {std::atan2(r(2, 1), r(2, 2)), std::asin(std::clamp(-r(2, 0), -1.0, 1.0)), std::atan2(r(1, 0), r(0, 0))};
}
}  // namespace

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

void GaitChoice::validate() const {
  const auto& known = legged::FixedGait::names();
  if (name != "mcts" && std::find(known.begin(), known.end(), name) == known.end()) {
    std::string list = "mcts";
    for (const auto& g : known) list += ", " + g;
    throw legged::SettingsError("GaitChoice::name", "unknown gait '" + name + "' (known: " + list + ")");
  }
  legged::require(std::isfinite(period) && period > 0 && period <= 60, "GaitChoice::period",
                  "must be a number of seconds in (0, 60]");
  planner.validate();
}

std::unique_ptr<legged::GaitSource> make_gait_source(const legged::RobotModel& robot, const GaitChoice& choice,
                                                     const legged::ControllerSettings& controller) {
  if (choice.custom) return choice.custom(robot, controller);
  choice.validate();
  if (choice.name == "mcts") return std::make_unique<legged::MctsGaitSource>(robot, choice.planner);
  return legged::fixed_gait_source(legged::FixedGait::named(choice.name, robot, choice.period), controller);
}

void RunSettings::validate() const {
  using legged::require;
  require(std::isfinite(duration) && duration > 0 && duration <= 3600, "RunSettings::duration",
          "must be a number of seconds in (0, 3600]");
  const auto& c = command;
  require(std::isfinite(c.vx) && std::isfinite(c.vy) && std::abs(c.vx) <= 5 && std::abs(c.vy) <= 5,
          "RunSettings::command.vx/vy", "must be finite and within +-5 m/s");
  require(std::isfinite(c.yaw_rate) && std::abs(c.yaw_rate) <= 5, "RunSettings::command.yaw_rate",
          "must be finite and within +-5 rad/s");
  require(std::isfinite(x) && std::isfinite(y) && std::isfinite(yaw) && std::abs(x) <= 1e4 && std::abs(y) <= 1e4,
          "RunSettings::x/y/yaw", "the start pose must be finite, within 10 km of the origin");
  require(std::isfinite(progress_every) && progress_every > 0, "RunSettings::progress_every", "must be > 0 s");
  require(std::isfinite(measure_from), "RunSettings::measure_from", "must be a finite number of seconds");
}

RunResult run(const legged::RobotModel& robot, const RunSettings& settings) {
  settings.validate();
  Simulation sim(robot, settings.sim, settings.x, settings.y, settings.yaw);
  legged::Controller controller(robot, settings.controller, make_gait_source(robot, settings.gait, settings.controller));
  controller.set_command(settings.command);
  const int n = robot.leg_count();

  std::ofstream log;
  if (!settings.log_path.empty()) {
    log.open(settings.log_path);
    if (!log) throw std::runtime_error("log: cannot write " + settings.log_path);
    log << "t,x,y,z,roll,pitch,yaw,vx,vy,vz,wx,wy,wz,cmd_vx,cmd_vy,cmd_yaw_rate";
    for (int i = 0; i < n; ++i) log << ",c" << i;
    for (int i = 0; i < n; ++i) log << ",touch" << i;
    for (int i = 0; i < n; ++i) log << ",f" << i << "x,f" << i << "y,f" << i << "z";
    for (int i = 0; i < n; ++i) log << ",p" << i << "x,p" << i << "y,p" << i << "z";
    log << ",mpc_cost,mpc_ms,plan_ms,plan_solves,push_x,push_y,event\n";
    log << std::setprecision(6);
  }

  RunResult r;
  const auto steps = static_cast<long>(std::llround(settings.duration / settings.sim.dt));
  const double settle = settings.measure_from >= 0 ? std::min(settings.measure_from, settings.duration)
                                                   : std::min(1.0, settings.duration / 2);
  const auto wall0 = std::chrono::steady_clock::now();
  legged::JointTorques tau{};
  legged::Measurement m = sim.measure();
  const Vec3 start = m.body.position;
  Vec3 settle_position = start;
  double settle_yaw = legged::yaw_of(m.body.rotation), yaw_unwrapped = settle_yaw, last_yaw = settle_yaw;
  double settle_time = 0;
  bool settled = false;
  double cost_sum = 0;
  long cost_count = 0;
  legged::ContactMode previous = legged::ContactMode::all_stance(n);
  double next_progress = settings.progress_every;
  for (long k = 0; k < steps; ++k) {
    m = sim.measure();
    controller.update(m, tau);
    const auto& st = controller.status();
    if (st.planned) {
      r.plan_times.push_back(st.plan_time);
      r.plan_solves.push_back(static_cast<double>(st.plan_stats.mpc_solves));
    }
    if (st.solved) {
      r.mpc_times.push_back(st.mpc_time);
      r.modes.push_back(st.mode);
    }
    if (!st.event.empty()) {
      ++r.events;
      if (r.event_log.size() < 100) {
        std::ostringstream e;
        e << std::fixed << std::setprecision(3) << m.time << ": " << st.event;
        r.event_log.push_back(e.str());
      }
    }
    for (int i = 0; i < n; ++i)
      if (previous.stance(i) && !st.mode.stance(i)) ++r.lift_offs[static_cast<std::size_t>(i)];
    previous = st.mode;
    const double yaw = legged::yaw_of(m.body.rotation);
    yaw_unwrapped += std::remainder(yaw - last_yaw, 2 * std::numbers::pi);
    last_yaw = yaw;
    if (!settled && m.time >= settle) {
      settled = true;
      settle_position = m.body.position;
      settle_yaw = yaw_unwrapped;
      settle_time = m.time;
    }
    if (settled) {
      r.height_error_max = std::max(r.height_error_max, std::abs(m.body.position.z() - robot.nominal_height));
      if (st.solved && st.mpc_status != legged::MpcStatus::invalid_input) {
        cost_sum += st.mpc_cost;
        ++cost_count;
      }
    }
    if (log.is_open()) {
      const Vec3 rpy = roll_pitch_yaw(m.body.rotation);
      const Vec3 push = sim.push_force();
      const auto& c = controller.tracked_command();
      log << m.time << ',' << m.body.position.x() << ',' << m.body.position.y() << ',' << m.body.position.z() << ','
          << rpy.x() << ',' << rpy.y() << ',' << rpy.z() << ',' << m.body.velocity.x() << ',' << m.body.velocity.y()
          << ',' << m.body.velocity.z() << ',' << m.body.angular_velocity.x() << ',' << m.body.angular_velocity.y()
          << ',' << m.body.angular_velocity.z() << ',' << c.vx << ',' << c.vy << ',' << c.yaw_rate;
      for (int i = 0; i < n; ++i) log << ',' << (st.mode.stance(i) ? 1 : 0);
      for (int i = 0; i < n; ++i) log << ',' << (m.contact[static_cast<std::size_t>(i)] ? 1 : 0);
      for (int i = 0; i < n; ++i) log << ',' << st.forces(0, i) << ',' << st.forces(1, i) << ',' << st.forces(2, i);
      for (int i = 0; i < n; ++i) log << ',' << m.body.feet(0, i) << ',' << m.body.feet(1, i) << ',' << m.body.feet(2, i);
      log << ',' << st.mpc_cost << ',' << (st.solved ? st.mpc_time * 1e3 : 0.0) << ','
          << (st.planned ? st.plan_time * 1e3 : 0.0) << ',' << (st.planned ? st.plan_stats.mpc_solves : 0) << ',' << push.x() << ',' << push.y() << ',';
      if (!st.event.empty()) {
        std::string e = st.event;
        std::replace(e.begin(), e.end(), ',', ';');
        std::replace(e.begin(), e.end(), '\n', ' ');
        log << '"' << e << '"';
      }
      log << '\n';
    }
    sim.set_torques(tau);
    sim.step();
    if (sim.fallen() && !r.fell) {
      r.fell = true;
      r.fall_reason = sim.fall_reason();
      if (settings.stop_on_fall) break;
    }
    if (settings.progress && sim.time() + 1e-9 >= next_progress) {
      next_progress += settings.progress_every;
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
      const auto& p = m.body.position;
      *settings.progress << std::fixed << std::setprecision(2) << "t " << sim.time() << " s  x " << p.x() << " y "
                         << p.y() << " z " << std::setprecision(3) << p.z() << "  vx " << std::setprecision(2)
                         << m.body.velocity.x() << "  plans " << st.plans << "  mpc solves " << st.mpc_solves
                         << "  fallbacks " << r.events << "  realtime " << sim.time() / std::max(wall, 1e-9)
                         << std::defaultfloat << "\n";
    }
  }
  r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  m = sim.measure();
  r.sim_time = sim.time();
  r.realtime = r.sim_time / std::max(r.wall_time, 1e-9);
  r.distance = (m.body.position - start).head<2>().norm();
  if (settled && r.sim_time > settle_time + 1e-6) {
    const double span = r.sim_time - settle_time;
    const Vec3 v = (m.body.position - settle_position) / span;
    // Heading frame: the average heading over the window (the command's frame).
    const double heading = 0.5 * (settle_yaw + yaw_unwrapped);
    const double c = std::cos(heading), s = std::sin(heading);
    const double v_fwd = c * v.x() + s * v.y(), v_lat = -s * v.x() + c * v.y();
    r.mean_forward_speed = v_fwd;
    r.mean_yaw_rate = (yaw_unwrapped - settle_yaw) / span;
    r.speed_error = std::hypot(v_fwd - settings.command.vx, v_lat - settings.command.vy);
  }
  r.mean_mpc_cost = cost_count > 0 ? cost_sum / static_cast<double>(cost_count) : 0.0;
  const auto& st = controller.status();
  r.mpc_failures = st.mpc_failures;
  r.plan_failures = st.plan_failures;
  return r;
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
  char buf[256];
  std::snprintf(buf, sizeof buf, "distance %.2f m  speed error %.3f m/s  falls %d  plan median %.1f ms  mpc median %.2f ms  realtime %.2f",
                r.distance, r.speed_error, r.fell ? 1 : 0, median(r.plan_times) * 1e3, median(r.mpc_times) * 1e3,
                r.realtime);
  return buf;
}

}  // namespace sim
