#include "sim/run_log.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <stdexcept>

namespace sim {
namespace {
legged::Vec3 roll_pitch_yaw(const Eigen::Matrix3d& r) {
  return {std::atan2(r(2, 1), r(2, 2)), std::asin(std::clamp(-r(2, 0), -1.0, 1.0)), std::atan2(r(1, 0), r(0, 0))};
}
}  // namespace

std::vector<std::string> run_log_columns(int legs) {
  std::vector<std::string> c{"t",  "x",  "y",  "z",  "roll", "pitch",  "yaw",    "vx",
                             "vy", "vz", "wx", "wy", "wz",   "cmd_vx", "cmd_vy", "cmd_yaw_rate"};
  auto per_leg = [&](const std::string& prefix, const std::vector<std::string>& suffixes) {
    for (int i = 0; i < legs; ++i)
      for (const auto& s : suffixes) c.push_back(prefix + std::to_string(i) + s);
  };
  per_leg("c", {""});
  per_leg("touch", {""});
  per_leg("f", {"x", "y", "z"});
  per_leg("p", {"x", "y", "z"});
  for (const char* s : {"mpc_cost", "mpc_ms", "plan_ms", "plan_solves", "push_x", "push_y", "event", "tick_us",
                        "mpc_from", "mpc_effect", "plan_from", "plan_effect"})
    c.emplace_back(s);
  return c;
}

RunLog::RunLog(const std::string& path, int legs) : out_(path), legs_(legs) {
  if (!out_) throw std::runtime_error("log: cannot write " + path);
  const auto columns = run_log_columns(legs);
  for (std::size_t i = 0; i < columns.size(); ++i) out_ << (i ? "," : "") << columns[i];
  out_ << '\n' << std::setprecision(6);
}

void RunLog::write(const legged::Measurement& m, const legged::ControllerStatus& st,
                   const legged::VelocityCommand& c, const legged::Vec3& push, double tick) {
  const int n = legs_;
  const legged::Vec3 rpy = roll_pitch_yaw(m.body.rotation);
  out_ << m.time << ',' << m.body.position.x() << ',' << m.body.position.y() << ',' << m.body.position.z() << ','
       << rpy.x() << ',' << rpy.y() << ',' << rpy.z() << ',' << m.body.velocity.x() << ',' << m.body.velocity.y() << ','
       << m.body.velocity.z() << ',' << m.body.angular_velocity.x() << ',' << m.body.angular_velocity.y() << ','
       << m.body.angular_velocity.z() << ',' << c.vx << ',' << c.vy << ',' << c.yaw_rate;
  for (int i = 0; i < n; ++i) out_ << ',' << (st.mode.stance(i) ? 1 : 0);
  for (int i = 0; i < n; ++i) out_ << ',' << (m.contact[static_cast<std::size_t>(i)] ? 1 : 0);
  for (int i = 0; i < n; ++i) out_ << ',' << st.forces(0, i) << ',' << st.forces(1, i) << ',' << st.forces(2, i);
  for (int i = 0; i < n; ++i) out_ << ',' << m.body.feet(0, i) << ',' << m.body.feet(1, i) << ',' << m.body.feet(2, i);
  out_ << ',' << st.mpc_cost << ',' << (st.solved ? st.mpc_time * 1e3 : 0.0) << ','
       << (st.planned ? st.plan_time * 1e3 : 0.0) << ',' << (st.planned ? st.plan_stats.mpc_solves : 0) << ','
       << push.x() << ',' << push.y() << ',';
  if (!st.event.empty()) {
    std::string e = st.event;
    std::replace(e.begin(), e.end(), ',', ';');
    std::replace(e.begin(), e.end(), '\n', ' ');
    out_ << '"' << e << '"';
  }
  // When the results taken up this tick were computed from and for.
  out_ << ',' << tick * 1e6 << ',';
  if (st.solved) out_ << st.mpc_timing.input << ',' << st.mpc_timing.effect;
  else out_ << ',';
  out_ << ',';
  if (st.planned) out_ << st.plan_timing.input << ',' << st.plan_timing.effect;
  else out_ << ',';
  out_ << '\n';
}

}  // namespace sim
