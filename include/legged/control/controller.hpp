// The paper's control framework at its rates: a gait source (the MCTS
// planner at 10 Hz, a fixed gait, or the user's own: legged::GaitSource),
// the MPC at 50 Hz on the 20 x 0.02 s grid following its contact schedule,
// and the joint-torque law at 1 kHz (stance legs make the MPC's forces,
// swing legs follow a quintic swing to the MPC's foothold). Failures fall
// back: a failed MPC solve to the last good solution, then to a safe
// stance; a failed plan to the rest of the last schedule, then to standing.
// status().event says what happened.
#pragma once

#include <array>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "legged/control/io.hpp"
#include "legged/control/leg_controller.hpp"
#include "legged/gait/gait_source.hpp"
#include "legged/model/contact.hpp"
#include "legged/model/leg_kinematics.hpp"
#include "legged/model/robot_model.hpp"
#include "legged/model/state.hpp"
#include "legged/mpc/mpc.hpp"
#include "legged/mpc/reference.hpp"

namespace legged {

struct ControllerSettings {
  MpcSettings mpc = MpcSettings::control();  // solved every mpc.dt seconds
  // The references the MPC tracks, and that the gait source is asked to
  // plan against (GaitRequest::reference): one setting for both.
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
  double safe_stance_time = 1.0;     // s the safe stance lasts
  // The command the MPC and the planner track moves towards the user's at
  // most this fast (m/s^2, rad/s^2): a step from 0 to 1 m/s otherwise asks
  // for forces the joints cannot make (measured: the knees saturate at 40 N m
  // and the trunk sinks to the ground within 0.3 s).
  double max_acceleration = 1.5;
  double max_yaw_acceleration = 3.0;

  void validate() const;  // throws SettingsError naming the field
};

// The stock sources for a controller with these settings: a fixed gait
// sampled on the MPC's grid, each answer one gait period beyond the MPC's
// horizon (so that every swing's touchdown is in sight).
std::unique_ptr<GaitSource> fixed_gait_source(const FixedGait& gait, const ControllerSettings& settings);

struct ControllerStatus {
  ContactMode mode;                 // the contact mode being executed
  Feet forces = Feet::Zero();       // the stance forces commanded (world, N)
  double mpc_cost = 0;              // J~ of the last MPC solve
  MpcStatus mpc_status = MpcStatus::invalid_input;
  int mpc_iterations = 0;
  double mpc_time = 0;              // s, the last MPC solve
  double plan_time = 0;             // s, the last plan (the gait source's answer)
  double plan_cost = 0;             // what the source scored its last schedule at
  PlanStats plan_stats;             // the last plan's statistics (MPC solves, iterations, stop reason)
  bool solved = false;              // an MPC solve happened this tick
  bool planned = false;             // a plan happened this tick
  bool safe_stance = false;         // in the safe-stance fallback
  std::uint64_t mpc_solves = 0, mpc_failures = 0, plans = 0, plan_failures = 0;
  std::string event;                // a fallback taken this tick, else empty
};

class Controller {
 public:
  // Throws SettingsError naming the setting for values it cannot use, or a
  // gait source whose period or horizon the MPC cannot follow.
  Controller(const RobotModel& robot, ControllerSettings settings, std::unique_ptr<GaitSource> gait);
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
  [[nodiscard]] GaitSource& gait_source() noexcept { return *gait_; }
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

  // The steps of a tick.
  [[nodiscard]] bool measurement_usable(const Measurement& m, JointTorques& torques);
  void mpc_cycle(const Measurement& m, double t);
  void advance_contact_clock();
  void ramp_command();
  void update_safe_stance(double t);
  void replan_if_due(const Measurement& m, double t);
  void start_and_end_swings(const Measurement& m, double t, const ContactMode& next);
  void solve_mpc(const Measurement& m, double t);
  void aim_swings(double t);
  void torques_for(const Measurement& m, JointTorques& torques);

  [[nodiscard]] ContactMode scheduled_mode(double t) const;
  [[nodiscard]] double schedule_end() const;
  void enter_safe_stance(double t, const std::string& why);

  RobotModel robot_;
  ControllerSettings settings_;
  std::unique_ptr<GaitSource> gait_;
  LegKinematics leg_;
  VelocityCommand command_, tracked_;
  GaitRequest request_;                  // storage reused
  ContactSchedule answer_;               // the source's last answer (storage reused)
  Mpc mpc_;
  Reference reference_;
  MpcSolution solution_, good_;          // last solve, last usable solve
  int good_age_ = 0;                     // MPC steps since good_
  std::vector<ContactMode> modes_;       // the MPC's contact sequence
  bool have_solution_ = false;
  int failures_in_a_row_ = 0;

  // Timing on the controller's own clock (the measurement's time).
  bool started_ = false;
  double start_time_ = 0;
  long ticks_mpc_ = 0;              // MPC solves so far (its grid index)
  long plan_index_ = -1;            // index of the last question on the source's period
  // The schedule being followed, from schedule_start_ on.
  ContactSchedule schedule_;
  double schedule_start_ = 0;
  SwingClock clock_;                // executed contact and air times, at the last MPC cycle
  ContactMode executing_;
  std::array<Swing, max_legs> swing_{};
  Feet forces_ = Feet::Zero();      // stance forces held until the next solve
  double safe_until_ = 0;           // safe stance lasts until then (controller time)
  ControllerStatus status_;
};

}  // namespace legged
