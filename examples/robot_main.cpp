// robot_main: the main() of a robot built on the library's robot loop. The
// controller runs its MPC and planner on their own threads; the torque tick
// runs here, at 1 kHz on a real-time thread (legged::RobotLoop), between a
// read() of the robot's sensors and a write() of its joint torques.
//
// The two functions of `Hardware` are the only robot-specific part: this
// stand-in reports the robot standing still where it started (no physics,
// no drives), so the loop, its pacing and its statistics can be tried on any
// machine. Replace them with your robot's drivers and state estimate.
//
//   robot_main --robot examples/config/quadruped.ini --duration 2 --loop-cpu 0 --jobs-cpu 1 --priority 80
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <span>
#include <string>

#include "legged/control/controller.hpp"
#include "legged/control/robot_loop.hpp"
#include "legged/gait/gait_planner.hpp"
#include "legged/model/leg_kinematics.hpp"
#include "legged/model/settings_error.hpp"
#include "options/parser.hpp"

namespace {

// Your robot: sensors in, torques out.
class Hardware {
 public:
  explicit Hardware(const legged::RobotModel& robot)
      : start_(legged::standing_state(robot)),
        map_(robot.joint_map),
        joints_(static_cast<std::size_t>(3 * robot.leg_count())) {
    // The joint angles of that stance (the stand-in's encoders).
    for (int i = 0; i < robot.leg_count(); ++i) {
      const auto k = static_cast<std::size_t>(i);
      const auto leg = legged::LegKinematics::of(robot, i);
      const legged::Vec3 center = start_.feet.col(i) + legged::Vec3(0, 0, robot.foot_radius);
      const legged::Vec3 in_hip = start_.rotation.transpose() * (center - start_.position) - robot.legs[k].abad_axis();
      if (!leg.inverse(in_hip, q_[k]))
        throw std::runtime_error("the standing foot of leg " + robot.legs[k].name + " is out of its reach");
    }
    // ... as the robot's own encoders read them: its order, signs and zeros
    // (the config's joint map, RobotModel::joint_map).
    const auto joints = static_cast<std::size_t>(3 * robot.leg_count());
    map_.to_robot(q_, legged::Measurement::zero_vectors(), std::span(encoder_q_.data(), joints),
                  std::span(encoder_qd_.data(), joints));
  }

  // Fill the measurement: time (s), trunk pose and velocity, foot positions,
  // joint angles and rates (library order: legged::RobotModel::legs, joints
  // hip ab/ad, hip flexion, knee), contacts if the robot senses them.
  // A driver reads its encoders in the robot's own order into flat arrays;
  // the joint map turns them into the library's angles.
  void read(legged::Measurement& m) {
    m.time = static_cast<double>(ticks_) * 1e-3;
    m.body = start_;
    map_.to_library(std::span<const double>(encoder_q_.data(), joints_),
                    std::span<const double>(encoder_qd_.data(), joints_), m.q, m.qdot);
  }
  // Send the torques (N m, library order) to the drives, in the robot's
  // order and signs (the map again); false stops the loop.
  bool write(const legged::JointTorques& tau) {
    ++ticks_;
    map_.to_robot(tau, std::span(drive_tau_.data(), joints_));
    for (std::size_t r = 0; r < joints_; ++r) peak_ = std::max(peak_, std::abs(drive_tau_[r]));
    return true;
  }
  [[nodiscard]] double peak_torque() const { return peak_; }

 private:
  legged::BodyState start_;
  legged::JointMap map_;
  std::size_t joints_;
  std::array<legged::Vec3, legged::max_legs> q_ = legged::Measurement::zero_vectors();
  std::array<double, 3 * legged::max_legs> encoder_q_{}, encoder_qd_{}, drive_tau_{};  // the robot's order
  long ticks_ = 0;
  double peak_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  std::string robot_path = std::string(MCTS_GAIT_CONFIG_DIR) + "/quadruped.ini";
  double duration = 2.0, rate = 1000.0;
  int loop_cpu = -1, jobs_cpu = -1, priority = 0;
  options::Parser cli(
      "robot_main",
      "robot_main: the library's robot loop (1 kHz torque tick, MPC and planner threads) driving a stand-in robot\n"
      "  robot_main --robot examples/config/quadruped.ini --duration 2");
  cli.add(options::value("robot", robot_path, "robot config (INI)"));
  cli.add(options::value("duration", duration, "s of wall clock the loop runs"));
  cli.add(options::value("rate", rate, "ticks a second"));
  cli.add(options::value("loop-cpu", loop_cpu, "the torque loop's CPU (-1: any)"));
  cli.add(options::value("jobs-cpu", jobs_cpu, "the MPC's and the planner's CPU (-1: any)"));
  cli.add(options::value("priority", priority,
                         "SCHED_FIFO priority of the loop (the MPC gets 20 less, the planner 40 less; 0: the default "
                         "scheduler)"));
  if (const auto exit_code = cli.parse(argc, argv)) return *exit_code;
  try {
    const auto robot = legged::RobotModel::from_file(robot_path);
    legged::ControllerSettings settings;
    settings.timing.mode = legged::Timing::threaded;
    settings.timing.mpc_cpu = settings.timing.plan_cpu = jobs_cpu;
    settings.timing.mpc_priority = priority > 20 ? priority - 20 : 0;
    settings.timing.plan_priority = priority > 40 ? priority - 40 : 0;
    legged::RobotLoopSettings loop_settings;
    loop_settings.rate = rate;
    loop_settings.loop = {loop_cpu, priority};
    loop_settings.lock_memory = priority > 0;
    legged::require(std::isfinite(duration) && duration > 0 && duration <= 3600, "--duration",
                    "must be a number of seconds in (0, 3600]");
    legged::require(loop_settings.rate > 0, "--rate", "must be > 0 ticks a second");
    legged::RobotLoop loop(loop_settings);
    legged::Controller controller(robot, settings,
                                  std::make_unique<legged::MctsGaitSource>(robot, legged::PlannerSettings{}));
    Hardware hardware(robot);
    const auto ticks = static_cast<std::uint64_t>(duration * loop_settings.rate);
    std::cout << "robot_main: " << robot.name << ", " << ticks << " ticks at " << loop_settings.rate << " Hz\n";
    const legged::LoopStats& s = loop.run(
        controller, [&](legged::Measurement& m) { hardware.read(m); },
        [&](const legged::JointTorques& tau, double) { return hardware.write(tau); }, ticks);
    const auto& st = controller.status();
    std::printf(
        "ticks %llu  overruns %llu  update p50/p99/max %.0f/%.0f/%.0f us  lateness p99/max %.0f/%.0f us  "
        "mpc solves %llu  plans %llu  placed %s  memory locked %s  peak torque %.1f N m\n",
        static_cast<unsigned long long>(s.ticks), static_cast<unsigned long long>(s.overruns),
        s.update.quantile(0.5) * 1e6, s.update.quantile(0.99) * 1e6, s.update.max() * 1e6,
        s.lateness.quantile(0.99) * 1e6, s.lateness.max() * 1e6, static_cast<unsigned long long>(st.mpc_solves),
        static_cast<unsigned long long>(st.plans), s.placed ? "yes" : "no", s.memory_locked ? "yes" : "no",
        hardware.peak_torque());
    return 0;
  } catch (const legged::SettingsError& e) {
    std::cerr << "robot_main: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "robot_main: " << e.what() << "\n";
    return 2;
  }
}
