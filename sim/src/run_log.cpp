#include "sim/run_log.hpp"

#include "sim/run.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <stdexcept>

namespace sim {

std::vector<std::string> run_log_columns(int legs, bool estimate) {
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
  per_leg("q", {"a", "h", "k"});  // joint angles: hip ab/adduction, hip flexion, knee (rad)
  // The plan taken up this tick: its search's iterations, and 1 if it went
  // on from the previous plan's subtree (empty on other ticks).
  c.emplace_back("plan_iterations");
  c.emplace_back("plan_reused");
  // The velocity surprise the MPC's reference decays (world, m/s; the
  // latest solution's, ControllerSettings::surprise_detector).
  c.emplace_back("surprise_x");
  c.emplace_back("surprise_y");
  if (estimate)
    for (const char* s :
         {"est_x", "est_y", "est_z", "est_vx", "est_vy", "est_vz", "est_roll", "est_pitch", "est_yaw", "est_fault"})
      c.emplace_back(s);
  return c;
}

RunLog::RunLog(const std::string& path, int legs, bool estimate) : out_(path), legs_(legs), estimate_(estimate) {
  if (!out_) throw std::runtime_error("log: cannot write " + path);
  const auto columns = run_log_columns(legs, estimate);
  for (std::size_t i = 0; i < columns.size(); ++i) out_ << (i ? "," : "") << columns[i];
  out_ << '\n' << std::setprecision(6);
}

void RunLog::write(const legged::Measurement& m, const legged::ControllerStatus& st, const legged::VelocityCommand& c,
                   const legged::Vec3& push, double tick, const legged::Measurement* estimate) {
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
  if (st.event) {
    std::string e = st.event.text();
    std::replace(e.begin(), e.end(), ',', ';');
    std::replace(e.begin(), e.end(), '\n', ' ');
    out_ << '"' << e << '"';
  }
  // When the results taken up this tick were computed from and for.
  out_ << ',' << tick * 1e6 << ',';
  if (st.solved)
    out_ << st.mpc_timing.input << ',' << st.mpc_timing.effect;
  else
    out_ << ',';
  out_ << ',';
  if (st.planned)
    out_ << st.plan_timing.input << ',' << st.plan_timing.effect;
  else
    out_ << ',';
  for (int i = 0; i < n; ++i) {
    const auto& q = m.q[static_cast<std::size_t>(i)];
    out_ << ',' << q.x() << ',' << q.y() << ',' << q.z();
  }
  if (st.planned)
    out_ << ',' << st.plan_stats.iterations << ',' << (st.plan_stats.reused_tree ? 1 : 0);
  else
    out_ << ",,";
  out_ << ',' << st.surprise.x() << ',' << st.surprise.y();
  if (estimate_) {
    const legged::BodyState& e = (estimate ? *estimate : m).body;
    const legged::Vec3 erpy = roll_pitch_yaw(e.rotation);
    out_ << ',' << e.position.x() << ',' << e.position.y() << ',' << e.position.z() << ',' << e.velocity.x() << ','
         << e.velocity.y() << ',' << e.velocity.z() << ',' << erpy.x() << ',' << erpy.y() << ',' << erpy.z() << ','
         << legged::to_string(st.estimator_fault);
  }
  out_ << '\n';
}

void write_run_description(const std::string& path, const legged::RobotModel& robot, const RunSettings& run) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << std::setprecision(9);
  auto vec = [&](const Eigen::Vector3d& v) { out << '[' << v.x() << ", " << v.y() << ", " << v.z() << ']'; };
  auto text = [&](const std::string& s) {
    out << '"';
    for (char ch : s) {
      if (ch == '"' || ch == '\\')
        out << '\\' << ch;
      else if (static_cast<unsigned char>(ch) < 0x20)
        out << ' ';
      else
        out << ch;
    }
    out << '"';
  };
  out << "{\n  \"robot\": {\"name\": ";
  text(robot.name);
  out << ", \"mass\": " << robot.mass << ", \"body_size\": ";
  vec(robot.body_size);
  out << ", \"nominal_height\": " << robot.nominal_height << ", \"upper_length\": " << robot.upper_length
      << ", \"lower_length\": " << robot.lower_length << ", \"foot_radius\": " << robot.foot_radius
      << ", \"max_normal_force\": " << robot.max_normal_force << ",\n    \"legs\": [";
  for (std::size_t i = 0; i < robot.legs.size(); ++i) {
    out << (i ? ", " : "") << "{\"name\": ";
    text(robot.legs[i].name);
    out << ", \"hip\": ";
    vec(robot.legs[i].hip);
    out << '}';
  }
  out << "]},\n  \"gait\": ";
  text(run.gait.custom ? std::string("custom") : run.gait.name);
  out << ", \"engine\": ";
  text(to_string(run.sim.engine));
  out << ", \"timing\": ";
  text(legged::to_string(run.controller.timing.mode));
  out << ", \"output\": ";
  text(legged::to_string(run.controller.output));
  out << ", \"command\": [" << run.command.vx << ", " << run.command.vy << ", " << run.command.yaw_rate
      << "], \"duration\": " << run.duration << ",\n  \"pushes\": [";
  for (std::size_t i = 0; i < run.sim.pushes.size(); ++i) {
    const auto& p = run.sim.pushes[i];
    out << (i ? ", " : "") << "{\"start\": " << p.start << ", \"duration\": " << p.duration << ", \"force\": ";
    vec(p.force);
    out << '}';
  }
  out << "],\n  \"treadmills\": ";
  if (run.sim.treadmills)
    out << "{\"left\": " << run.sim.treadmills->left_speed << ", \"right\": " << run.sim.treadmills->right_speed << '}';
  else
    out << "null";
  out << ",\n  \"slippery\": ";
  if (run.sim.slippery) {
    const auto& s = *run.sim.slippery;
    out << "{\"x\": [" << s.x_min << ", " << s.x_max << "], \"y\": [" << s.y_min << ", " << s.y_max
        << "], \"friction\": " << s.friction << '}';
  } else {
    out << "null";
  }
  // Only when the simulated robot was not the config's (the files of runs without stay as they were).
  const ModelErrorSettings& e = run.sim.model_error;
  if (!e.none()) {
    out << ",\n  \"model_error\": {\"mass_scale\": " << e.mass_scale << ", \"inertia_scale\": ";
    vec(e.inertia_scale);
    out << ", \"com_offset\": ";
    vec(e.com_offset);
    out << ", \"link_mass_scale\": " << e.link_mass_scale << ", \"joint_damping\": " << e.joint_damping
        << ", \"joint_friction\": " << e.joint_friction << ", \"motor_max_speed\": " << e.motor_max_speed << '}';
  }
  out << "\n}\n";
}

void write_events(const std::string& path, const RunResult& result) {
  std::ofstream out(path);
  for (const auto& e : result.event_log) out << e << "\n";
  if (result.fell) out << "fell: " << result.fall_reason << "\n";
  if (!out) throw std::runtime_error("cannot write " + path);
}

}  // namespace sim
