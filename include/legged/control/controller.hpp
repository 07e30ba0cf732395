/// @file
/// The paper's control framework at its rates: a gait source (the MCTS
/// planner at 10 Hz, a fixed gait, or the user's own: legged::GaitSource),
/// the MPC at 50 Hz on the 20 x 0.02 s grid following its contact schedule,
/// and the joint-torque law at 1 kHz (stance legs make the MPC's forces,
/// swing legs follow a quintic swing to the MPC's foothold).
///
/// Three jobs at three rates. update() is the torque job: bounded work, it
/// never waits. The MPC job and the plan job each read a snapshot (the
/// measurement, the time, the command, the inputs being applied), predict the
/// body to the instant their result takes effect, and compute; where they run
/// is TimingSettings::mode: inside update() with their results taking effect
/// at once (instant, the paper's idealisation) or a latency later in the
/// controller's time (lockstep: deterministic, for simulation), or on their
/// own threads (threaded: a robot). A result that comes late is used for its
/// remaining horizon, never as if on time.
///
/// Failures fall back: a failed MPC solve to the last good solution, then to
/// a safe stance; a failed or missing plan to the rest of the last schedule,
/// then to standing. status().event says what happened (legged::ControllerEvent).
#pragma once

#include <array>
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "legged/control/controller_event.hpp"
#include "legged/control/io.hpp"
#include "legged/estimation/state_estimator.hpp"
#include "legged/control/leg_laws.hpp"
#include "legged/gait/gait_source.hpp"
#include "legged/model/contact.hpp"
#include "legged/model/leg_kinematics.hpp"
#include "legged/model/robot_model.hpp"
#include "legged/model/state.hpp"
#include "legged/mpc/mpc.hpp"
#include "legged/mpc/reference.hpp"

namespace legged {

/// Where the MPC and plan jobs run and when their results take effect.
enum class Timing {
  instant,   ///< inside update(), taking effect at once: computation is free (the paper's figures)
  lockstep,  ///< inside update(), taking effect a latency later (controller time): deterministic
  threaded,  ///< on their own threads; update() never waits for them
};
/// "instant", "lockstep" or "threaded".
const char* to_string(Timing t);

/// Where the controller's jobs run, their latencies and their threads.
struct TimingSettings {
  Timing mode = Timing::threaded;  ///< where the jobs run
  /// When a result takes effect after its input was taken, s; the job
  /// predicts the body to that instant (the rigid-body model, the inputs
  /// being applied) before it computes. Negative: one period of the job
  /// (the MPC's dt, the gait source's period). Not used by instant.
  double mpc_latency = -1;
  double plan_latency = -1;  ///< s, the plan job's latency (as mpc_latency)
  /// lockstep: a result takes effect at input + max(latency, the measured
  /// wall time of its computation) instead of input + latency (honest, not
  /// repeatable).
  bool measured = false;
  /// threaded: the gait source is asked to answer this long before its
  /// result takes effect (wall clock), s.
  double plan_margin = 0.02;
  /// threaded: the CPU each job's thread is pinned to (-1: none), and its
  /// SCHED_FIFO priority (1-99; 0: the default scheduler). On a shared core
  /// the MPC above the planner, so that it preempts it. Best effort: without
  /// the privilege a thread keeps the default. (The torque loop's own thread
  /// is the caller's: legged::RobotLoop places it.)
  int mpc_cpu = -1;
  int mpc_priority = 0;   ///< the MPC thread's SCHED_FIFO priority (0: none)
  int plan_cpu = -1;      ///< the plan thread's CPU (-1: none)
  int plan_priority = 0;  ///< the plan thread's SCHED_FIFO priority (0: none)
  /// Called at the start of every MPC and plan job, on the thread that runs
  /// it: instrumentation, and the tests' fault injection (a throw or a
  /// delay there is a throwing or slow job).
  std::function<void()> before_mpc;
  std::function<void()> before_plan;  ///< called at the start of every plan job (as before_mpc)

  void validate() const;  ///< throws SettingsError naming the field
};

/// What the tick hands the joints (ControllerSettings::output).
enum class DriveOutput {
  /// Joint torques: the drives are torque sources. Drive commands carry them
  /// as tau_ff with kp = kd = 0 (a drive evaluating one makes exactly the torque).
  torque,
  /// Joint PD targets with a feed-forward torque, for drives that close their
  /// own joint loop (legged::JointCommand): a swing leg's target from the
  /// inverse kinematics of its swing, a stance leg's force as tau_ff.
  joint_pd,
};
/// "torque" or "joint_pd".
const char* to_string(DriveOutput o);
/// The DriveOutput named `name` ("torque", "joint_pd"); throws SettingsError
/// naming ControllerSettings::output for anything else.
DriveOutput drive_output_named(const std::string& name);

/// Everything the controller is set with; 0 means "the robot's" where a comment says so.
struct ControllerSettings {
  MpcSettings mpc = MpcSettings::control();  ///< solved every mpc.dt seconds
  TimingSettings timing;                     ///< where the jobs run and their latencies
  /// The references the MPC tracks, and that the gait source is asked to
  /// plan against (GaitRequest::reference): one setting for both.
  ReferenceSettings reference;
  double swing_height = 0;  ///< m, apex above the higher end of the swing (0: the robot's, 0.08 for the paper's)
  /// A late touchdown (stance scheduled, foot still in the air): the swing
  /// law holds the foot this far below its touchdown point, at rest in the
  /// world, until the foot touches. Measured without it: at 2.5 m/s the
  /// swing foot was 4 cm up at the scheduled touchdown, the stance force
  /// J^T f then threw it 0.3 m sideways in 40 ms and the robot fell (8 of
  /// 20 seeds). Negative: off (the stance force from the scheduled instant).
  double touchdown_depth = 0.03;
  /// A swing's target stays within this horizontal distance (m) of its hip
  /// at the touchdown the MPC predicts (the MPC's rigid body knows no leg
  /// workspace; beyond it the leg lands straight and its knee passes through
  /// zero). 0: the planner's reach rule, 0.8 x RobotModel::horizontal_reach();
  /// negative: no limit.
  double max_swing_reach = 0;
  LegGains gains;  ///< the swing legs' PD gains
  /// What update() hands the joints: torques (the default) or joint PD
  /// commands (see DriveOutput and "Drive-level outputs" in
  /// docs/design-notes.md).
  DriveOutput output = DriveOutput::torque;
  /// The drives' joint gains with DriveOutput::joint_pd (negative
  /// components: derived from `gains`, nominal_joint_gains()).
  JointPdGains joint_gains;

  /// Consecutive failed MPC solves that are bridged with the last good
  /// solution before the controller switches to a safe stance.
  int max_mpc_failures = 5;
  double safe_stance_time = 1.0;  ///< s the safe stance lasts
  /// The command the MPC and the planner track moves towards the user's at
  /// most this fast (m/s^2, rad/s^2): a step from 0 to 1 m/s otherwise asks
  /// for forces the joints cannot make (measured: the knees saturate at 40 N m
  /// and the trunk sinks to the ground within 0.3 s).
  double max_acceleration = 1.5;
  double max_yaw_acceleration = 3.0;  ///< rad/s^2, the same for the yaw rate
  /// Station keeping: while the commanded linear velocity is zero, the jobs
  /// track hold_gain x (the position where it became zero - the CoM's),
  /// heading frame, at most hold_max_speed, on top of the command (so a belt
  /// or a push that carries the robot is walked back). 0: off. Measured
  /// (experiments run terrain, 3 seeds): spinning at 1 rad/s on the
  /// two-speed treadmill MCTS drifted 0.143 m without, 0.020 m with 2 1/s;
  /// standing with a foot on ice under a 40 N push, 0.019 m and 0.005 m.
  double hold_gain = 2.0;       ///< 1/s
  double hold_max_speed = 0.3;  ///< m/s
  /// Velocity trim: the jobs track the command minus the integral of the
  /// heading-frame velocity error over this time constant (s; 0: off), at
  /// most trim_max_speed, so that a steady error the model does not
  /// explain (a CoM offset, a heavier body, the legs' own mass) is walked
  /// out. Integrated only while the command is steady, no surprise is
  /// reported and the station keeping is off (a ramp's lag, a push and a
  /// walk back are not errors to learn). On by default since issue 23
  /// (docs/design-notes.md, "The velocity trim").
  double trim_time = 1.0;
  double trim_max_speed = 0.5;  ///< m/s
  /// How a velocity surprise (the part of the velocity error the reference
  /// lets decay, ReferenceSettings::recovery_time) is told from walking's
  /// own velocity swing.
  ///   prediction: what the MPC's solutions did not predict. Each solve
  ///     compares the state at its start with the last solution's prediction
  ///     for that instant; the misses are summed, decay with the recovery
  ///     time, and the part beyond surprise_threshold is the surprise (the
  ///     MPC and the planner both get it). A stride's swing is predicted, a
  ///     push is not: walking at 0.5 m/s the sum stays below 0.05 m/s (p99)
  ///     on the paper's robot and on the tripod, a 150 N push of 0.2 s
  ///     makes it 1.3 m/s.
  ///   command: the velocity error to the command beyond
  ///     ReferenceSettings::recovery_deadband (the reference's own rule;
  ///     walking's swing passes it on robots with a large one).
  /// Measured in docs/design-notes.md ("Pushes: the recovery reference and
  /// the surprise detector").
  enum class SurpriseDetector { prediction, command };
  SurpriseDetector surprise_detector = SurpriseDetector::prediction;  ///< how a surprise is told (see the enum)
  double surprise_threshold = 0;  ///< m/s (0: half the robot's surprise velocity, 0.1 m/s for the paper's robot)
  /// s: the prediction detector learns what the MPC's predictions miss
  /// every solve (a model that is not the robot: leg masses, a heavier
  /// body, an estimate's bias) as a running mean over this time, and sums
  /// only what is beyond it, so a steady miss is not a surprise while a
  /// push (over a tenth of a second) still is. 0: off (every miss counts).
  double surprise_bias_time = 2.0;
  /// While the command the MPC tracks changes between solves (the shaper's
  /// ramp towards a new command; not the station keeping's or the velocity
  /// trim's corrections), the detector adds no miss and learns none: the
  /// body is then doing what it was told, not what it was pushed to. A push during the ramp is then not followed by the
  /// reference (the MPC still starts from the measured state). Measured (small quadruped, a command every 1.5 s, 20 s,
  /// seeds 1-2): every surprise began 0.2-0.55 s after a command change, 5 and 4 in 20 s; 3 and 1 with the hold. False:
  /// every miss counts whatever the command does.
  bool surprise_holds_on_command_change = true;
  /// The learnt threshold: this many standard deviations of walking's own
  /// decaying sum of misses (with surprise_bias_time > 0). The detector
  /// looks at every solve, 500 times in 10 s at 50 Hz: at 3 deviations a
  /// normal sum crosses 0.27 % of the time, about once per 10 s, at 4 once
  /// per 30 minutes of independent solves. Measured (walk, small
  /// quadruped, a command drawn every 1.5 s, 20 s, seeds 1-3): 3 -> 1.5, 0.5
  /// and 2.5 surprises per 10 s, 4 -> 0, 0 and 0.5; a 150 N push at 0.5 m/s
  /// still one surprise on every robot in examples/config.
  double surprise_sigmas = 4.0;

  void validate() const;  ///< throws SettingsError naming the field
};

/// The stock sources for a controller with these settings: a fixed gait
/// sampled on the MPC's grid, each answer one gait period beyond the MPC's
/// horizon (so that every swing's touchdown is in sight).
std::unique_ptr<GaitSource> fixed_gait_source(const FixedGait& gait, const ControllerSettings& settings);

/// The detector named `name`: "prediction" or "command"
/// (ControllerSettings::surprise_detector); throws SettingsError naming the
/// field for anything else.
ControllerSettings::SurpriseDetector surprise_detector_named(const std::string& name);
/// "prediction" or "command".
const char* to_string(ControllerSettings::SurpriseDetector d);

/// When a job's result was computed from and when it took effect
/// (controller time, s), and how long it computed (wall clock, s).
struct ResultTiming {
  double input = 0;    ///< the snapshot's time
  double effect = 0;   ///< the instant it was computed for
  double adopted = 0;  ///< the tick that took it up (> effect: it came late)
  double compute = 0;  ///< wall time of the computation
};

/// What the controller did in the last tick, and counts since it started.
struct ControllerStatus {
  ContactMode mode;                                 ///< the contact mode being executed
  Feet forces = Feet::Zero();                       ///< the stance forces commanded (world, N)
  double mpc_cost = 0;                              ///< J~ of the last MPC solve
  MpcStatus mpc_status = MpcStatus::invalid_input;  ///< the last MPC solve's status
  int mpc_iterations = 0;                           ///< the last MPC solve's solver iterations
  double mpc_time = 0;                              ///< s, the last MPC solve's computation (= mpc_timing.compute)
  double plan_time = 0;                             ///< s, the last plan's computation (the gait source's answer)
  double plan_cost = 0;                             ///< what the source scored its last schedule at
  PlanStats plan_stats;             ///< the last plan's statistics (MPC solves, iterations, stop reason)
  ResultTiming mpc_timing;          ///< of the last MPC solution taken up
  ResultTiming plan_timing;         ///< of the last plan taken up
  bool solved = false;              ///< an MPC solution was taken up this tick
  bool planned = false;             ///< a plan was taken up this tick
  bool safe_stance = false;         ///< in the safe-stance fallback
  std::uint64_t mpc_solves = 0;     ///< MPC solutions taken up
  std::uint64_t mpc_failures = 0;   ///< of them, failed (bridged or fallen back from)
  std::uint64_t plans = 0;          ///< plans taken up
  std::uint64_t plan_failures = 0;  ///< of them, failed (the last schedule followed on)
  /// Results taken up after the instant they were computed for, and job
  /// starts skipped because the job was still busy with the last one.
  std::uint64_t late_mpc = 0;
  std::uint64_t late_plans = 0;     ///< plans taken up after their instant
  std::uint64_t skipped_mpc = 0;    ///< MPC starts skipped (the job busy)
  std::uint64_t skipped_plans = 0;  ///< plan starts skipped (the job busy)
  /// A fallback taken this tick (false when none): an enum with its cause,
  /// no heap; event.text() is the sentence for a log.
  ControllerEvent event;
  /// The state estimator's fault in the last tick fed sensor readings
  /// (update(const SensorReadings&, ...)); none for a tick fed a Measurement.
  EstimatorFault estimator_fault = EstimatorFault::none;
  /// The velocity surprise (world x, y, m/s) the last MPC solution's
  /// reference decays (ControllerSettings::surprise_detector: with the
  /// command rule, the part of the error beyond the deadband).
  Eigen::Vector2d surprise = Eigen::Vector2d::Zero();
};

/// The paper's control framework at its rates (see this file's description):
/// the gait source, the MPC and the torque law as three jobs, with their
/// fallbacks. Build it with a robot, settings and a gait source, set a
/// command, then call update() at the torque rate.
class Controller {
 public:
  /// Throws SettingsError naming the setting for values it cannot use, or a
  /// gait source whose period or horizon the MPC cannot follow. With
  /// Timing::threaded the MPC and plan threads start here.
  Controller(const RobotModel& robot, ControllerSettings settings, std::unique_ptr<GaitSource> gait);
  /// Stops the threads (a plan in progress is asked to stop and is not
  /// waited for longer than its source takes to honour GaitRequest::stop).
  ~Controller();
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  /// Throws std::invalid_argument for a non-finite command.
  void set_command(const VelocityCommand& command);
  /// The user's command, as last set.
  [[nodiscard]] const VelocityCommand& command() const noexcept;
  /// The command being tracked now (the user's, rate limited).
  [[nodiscard]] const VelocityCommand& tracked_command() const noexcept;

  /// One tick (call it at the torque rate, 1 kHz): the measurement in, the
  /// joint torques out. Bounded work whatever the jobs are doing. With
  /// DriveOutput::joint_pd: the torques the drives' PD law makes at the
  /// measured angles and rates (drive_torques() of the tick's commands,
  /// before any saturation).
  void update(const Measurement& m, JointTorques& torques);
  /// One tick with the drives' commands out (ControllerSettings::output):
  /// DriveOutput::torque: kp = kd = 0, tau_ff = the torques update(m,
  /// JointTorques&) gives, q_des and qd_des the measured angles and rates;
  /// DriveOutput::joint_pd: a landed stance leg kp = 0, kd the stance
  /// damping, tau_ff its stance torque, qd_des the rates of its foot at
  /// rest; a swing (or late-touchdown) leg its PD target from the inverse
  /// kinematics, the swing gains, tau_ff = 0. A measurement that is not
  /// finite (the estimator lost) gives all-zero commands in both modes: no
  /// stiffness, no damping, no torque. Legs past the robot's count: zero.
  void update(const Measurement& m, DriveCommands& commands);

  /// One tick from the robot's sensors: the state estimator (the stock
  /// LegKinematicEstimator unless set_estimator() gave another) turns the
  /// readings into the measurement, told which legs the controller has
  /// down, then update(const Measurement&, ...) runs on it. Bounded work.
  void update(const SensorReadings& readings, JointTorques& torques);
  /// The same, with the drives' commands out (update(const Measurement&, DriveCommands&)).
  void update(const SensorReadings& readings, DriveCommands& commands);
  /// Replaces the state estimator (before the first tick fed readings).
  /// Throws std::invalid_argument for a null one.
  void set_estimator(std::unique_ptr<StateEstimator> estimator);
  /// Starts the estimator from a known state (the robot's pose at power-on).
  void reset_estimate(const BodyState& initial, double time);
  /// The measurement the last tick fed sensor readings acted on (the estimate).
  [[nodiscard]] const Measurement& estimate() const noexcept;
  /// The estimator's status after the last tick fed sensor readings.
  [[nodiscard]] const EstimatorStatus& estimator_status() const noexcept;

  /// What the last tick did (ControllerStatus).
  [[nodiscard]] const ControllerStatus& status() const noexcept;
  /// The robot the controller was built for.
  [[nodiscard]] const RobotModel& robot() const noexcept;
  /// The settings in use, with "the robot's" (0) values resolved.
  [[nodiscard]] const ControllerSettings& settings() const noexcept;
  /// The MPC solution being executed (its prediction), for logs and tests.
  [[nodiscard]] const MpcSolution& mpc_solution() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace legged
