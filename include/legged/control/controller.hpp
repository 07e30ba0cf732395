// The paper's control framework at its rates: a gait source (the MCTS
// planner at 10 Hz, or a fixed gait), the MPC at 50 Hz on the 20 x 0.02 s
// grid following that gait's contact schedule, and the joint-torque law at
// 1 kHz (stance legs make the MPC's forces, swing legs follow a quintic
// swing to the MPC's foothold). Failures fall back: a failed MPC solve to the
// last good solution, then to a safe stance; a failed plan to the rest of the
// last good plan, then to standing. status().event says what happened.
#pragma once

#include <array>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "legged/model/contact.hpp"
#include "legged/gait/fixed_gait.hpp"
#include "legged/gait/gait_planner.hpp"
#include "legged/control/leg_controller.hpp"
#include "legged/model/leg_kinematics.hpp"
#include "legged/mpc/mpc.hpp"
#include "legged/mpc/reference.hpp"
#include "legged/model/robot_model.hpp"
#include "legged/model/state.hpp"

namespace legged {

using JointTorques = std::array<Vec3, max_legs>;  // per leg: hip ab/ad, hip flexion, knee (N m)

// What the controller is told each tick. Whatever fills it (the simulator's
// true state here, a state estimator on a robot) is the only thing that
// knows where it comes from.
struct Measurement {
  static std::array<Vec3, max_legs> zero_vectors() {
    std::array<Vec3, max_legs> a;
    a.fill(Vec3::Zero());
    return a;
  }

  double time = 0;                         // s
  BodyState body;                          // trunk; body.feet = foot contact points (world)
  // Zero, not left to Eigen's default constructor (which leaves a Vec3
  // uninitialised: a measurement filled for fewer legs than max_legs, or
  // without rates, was read as NaN).
  std::array<Vec3, max_legs> q = zero_vectors();     // joint angles
  std::array<Vec3, max_legs> qdot = zero_vectors();  // joint rates
  // Foot touches the ground, when has_contact. Used for one thing only: a
  // leg whose stance has begun but whose foot has not touched down yet keeps
  // reaching down (ControllerSettings::touchdown_depth) rather than pushing
  // its force into the air. A real robot takes it from its contact
  // estimator; without one (has_contact false) every foot is taken to land
  // on schedule.
  std::array<bool, max_legs> contact{};
  bool has_contact = false;
};

struct ControllerSettings {
  // "mcts", or a fixed gait name of FixedGait::names().
  std::string gait = "mcts";
  double gait_period = 0.5;          // s, fixed gaits
  PlannerSettings planner;           // mcts: replans every planner.dt seconds
  MpcSettings mpc = MpcSettings::control();  // solved every mpc.dt seconds
  ReferenceSettings reference;
  double swing_height = 0.08;        // m, apex above the higher end of the swing
  // A late touchdown (stance scheduled, foot still in the air): the swing
  // law holds the foot this far below its touchdown point, at rest in the
  // world, until the foot touches. Measured without it: at 2.5 m/s the
  // swing foot was 4 cm up at the scheduled touchdown, the stance force
  // J^T f then threw it 0.3 m sideways in 40 ms and the robot fell (8 of
  // 20 seeds). Negative: off (the stance force from the scheduled instant).
  double touchdown_depth = 0.03;
  LegGains gains;
  // Consecutive failed MPC solves that are bridged with the last good
  // solution before the controller switches to a safe stance.
  int max_mpc_failures = 5;
  // The command the MPC and the planner track moves towards the user's at
  // most this fast (m/s^2, rad/s^2): a step from 0 to 1 m/s otherwise asks
  // for forces the joints cannot make (measured: the knees saturate at 40 N m
  // and the trunk sinks to the ground within 0.3 s).
  double max_acceleration = 1.5;
  double max_yaw_acceleration = 3.0;
};

struct ControllerStatus {
  ContactMode mode;                 // the contact mode being executed
  Feet forces = Feet::Zero();       // the stance forces commanded (world, N)
  double mpc_cost = 0;              // J~ of the last MPC solve
  MpcStatus mpc_status = MpcStatus::invalid_input;
  int mpc_iterations = 0;
  double mpc_time = 0;              // s, the last MPC solve
  double plan_time = 0;             // s, the last plan
  double plan_cost = 0;             // J of the last plan
  PlanStats plan_stats;             // the last plan's statistics (MPC solves, iterations, stop reason)
  bool solved = false;              // an MPC solve happened this tick
  bool planned = false;             // a plan happened this tick
  bool safe_stance = false;         // in the safe-stance fallback
  std::uint64_t mpc_solves = 0, mpc_failures = 0, plans = 0, plan_failures = 0;
  std::string event;                // a fallback taken this tick, else empty
};

class Controller {
 public:
  // Throws std::invalid_argument naming the setting for an unknown gait or
  // rates the grids cannot follow.
  Controller(const RobotModel& robot, ControllerSettings settings);
  ~Controller();
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  // Throws std::invalid_argument for a non-finite command.
  void set_command(const VelocityCommand& command);
  [[nodiscard]] const VelocityCommand& command() const noexcept { return command_; }
  // The command being tracked now (the user's, rate limited).
  [[nodiscard]] const VelocityCommand& tracked_command() const noexcept { return tracked_; }

  // One tick (call it at the torque rate, 1 kHz): the measurement in, the
  // joint torques out. Replans and re-solves the MPC when their time has come.
  void update(const Measurement& m, JointTorques& torques);

  [[nodiscard]] const ControllerStatus& status() const noexcept { return status_; }
  [[nodiscard]] const RobotModel& robot() const noexcept { return robot_; }
  [[nodiscard]] const ControllerSettings& settings() const noexcept { return settings_; }
  // The last MPC solution (its prediction), for logs and tests.
  [[nodiscard]] const MpcSolution& mpc_solution() const noexcept { return solution_; }

 private:
  struct Swing {
    bool active = false;
    double lift_off = 0;        // s
    SwingTrajectory trajectory; // world frame, foot contact point
    // After a swing: the foot has touched the ground since its stance began.
    // Until it has (a late touchdown), the leg keeps reaching for the ground
    // instead of pushing a force into the air.
    bool landed = true;
  };

  void replan(const Measurement& m);
  void solve_mpc(const Measurement& m);
  [[nodiscard]] ContactMode scheduled_mode(double t) const;
  void torques_for(const Measurement& m, JointTorques& torques);
  void enter_safe_stance(const Measurement& m, const std::string& why);

  RobotModel robot_;
  ControllerSettings settings_;
  LegKinematics leg_;
  VelocityCommand command_, tracked_;
  std::optional<FixedGait> fixed_;
  std::unique_ptr<GaitPlanner> planner_;
  Plan plan_;                            // the last plan (storage reused)
  Mpc mpc_;
  Reference reference_;
  MpcSolution solution_, good_;  // last solve, last usable solve
  int good_age_ = 0;                     // MPC steps since good_
  std::vector<ContactMode> modes_;  // the MPC's contact sequence
  bool have_solution_ = false;
  int failures_in_a_row_ = 0;

  // Timing on the controller's own clock (the measurement's time).
  bool started_ = false;
  double start_time_ = 0;
  long ticks_mpc_ = 0;              // MPC solves so far (its grid index)
  long plan_index_ = -1;            // tree-grid index of the last plan
  double mpc_time_ = 0;             // time of the last MPC solve
  // The plan being followed, from plan_start_ on the tree grid.
  std::vector<ContactMode> plan_modes_;
  double plan_start_ = 0;
  SwingClock clock_;                // executed contact and air times, at mpc_time_
  ContactMode executing_;
  std::array<Swing, max_legs> swing_{};
  Feet forces_ = Feet::Zero();      // stance forces held until the next solve
  double safe_until_ = 0;           // safe stance lasts until then (controller time)
  ControllerStatus status_;
};

}  // namespace legged
