// What a closed-loop run measured (RunResult) and the recorder that takes
// it tick by tick, apart from the loop that drives the robot and from the
// CSV log.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "legged/control/robot_loop.hpp"
#include "legged/control/controller.hpp"
#include "legged/control/io.hpp"

namespace sim {

// How far the controller's estimate was from the truth (a run fed its
// estimate, RunSettings::State::estimated), over the settled part of the run.
struct EstimatorErrors {
  bool measured = false;          // the run was fed an estimate
  double velocity_rmse = 0;       // m/s, horizontal CoM velocity
  double height_rmse = 0;         // m, CoM height
  double roll_rms = 0;            // rad
  double pitch_rms = 0;           // rad
  double drift = 0;               // m, horizontal position error at the end (the estimate starts at the truth)
  double drift_per_metre = 0;     // drift over the horizontal path walked
  double yaw_drift = 0;           // rad, |yaw error| at the end
  std::uint64_t fault_ticks = 0;  // ticks whose estimator reported a fault
  std::string filter;             // the estimator's filter (legged::to_string(EstimatorFilter))
  std::string imu_site;           // the model's IMU site the sensors read; empty: derived from the true state
};

// Takes the estimator's errors tick by tick (the truth and the estimate).
class EstimatorRecorder {
 public:
  explicit EstimatorRecorder(double settle) : settle_(settle) {}
  void observe(const legged::Measurement& truth, const legged::Measurement& estimate, legged::EstimatorFault fault);
  void finish(EstimatorErrors& out) const;

 private:
  double settle_;
  double v2_ = 0, h2_ = 0, roll2_ = 0, pitch2_ = 0, path_ = 0;
  long samples_ = 0;
  bool started_ = false;
  Eigen::Vector2d last_xy_ = Eigen::Vector2d::Zero();
  double drift_ = 0, yaw_drift_ = 0;
  std::uint64_t faults_ = 0;
};

struct RunResult {
  bool fell = false;
  std::string fall_reason;
  double sim_time = 0;   // s simulated
  double wall_time = 0;  // s
  double realtime = 0;   // sim_time / wall_time
  double distance = 0;   // m, horizontal, start to end
  // The trunk's velocity in its heading frame (the command's frame),
  // averaged over time over the settled part of the run, [measure_from, T]
  // (default min(1 s, T/2)), against the command: |v_mean - v_cmd| (m/s);
  // its forward and lateral parts alone.
  double speed_error = 0;
  double mean_forward_speed = 0;
  double mean_lateral_speed = 0;
  // The same heading-frame velocity tick by tick against the command, RMS
  // over the settled part (m/s): the bias above and the gait's own swing
  // around it together. Both are against the run's command
  // (RunSettings::command): under RunSettings::command_changes they measure
  // the distance from the first command, not tracking.
  double velocity_rms_error = 0;
  double mean_yaw_rate = 0;         // rad/s over the settled part
  double yaw_rate_error = 0;        // |mean yaw rate - commanded|, rad/s
  double height_error_max = 0;      // m, max |trunk z - nominal| over the settled part
  double mean_mpc_cost = 0;         // mean J~ of the MPC solves over the settled part
  std::vector<double> plan_times;   // s, per plan: its computation (wall)
  std::vector<double> plan_solves;  // MPC solves per plan
  std::vector<double> mpc_times;    // s, per MPC solve: its computation (wall)
  std::vector<double> tick_times;   // s, per tick: the wall time of Controller::update (what the robot waits for)
  // Results taken up after the instant they were computed for, of all
  // taken up; job starts skipped (the job still busy); wall-clock ticks
  // that began more than one tick late (Timing::threaded only).
  std::uint64_t late_plans = 0, late_mpc = 0, skipped_plans = 0, skipped_mpc = 0, overruns = 0;
  std::array<int, legged::max_legs> lift_offs{};  // per leg, over the whole run
  // The legs' workspace, over the whole run: times a knee passed through
  // zero (its angle changed sign, beyond +-0.05 rad: the leg went straight
  // and bent the other way, which a knee with stops cannot), and the
  // largest hip-to-foot-centre distance over the leg's length (1: straight).
  int knee_crossings = 0;
  double max_leg_extension = 0;
  std::uint64_t mpc_failures = 0, plan_failures = 0, events = 0;
  std::vector<std::string> event_log;  // "t: what", the first 100
  // The surprise detector (ControllerStatus::surprise): how often it
  // started reporting a surprise (a zero surprise turning non-zero after
  // half a second of none), and
  // the ticks it reported one; plans whose search did not go on from the
  // last plan's tree (a tree drop: a velocity surprise or a mode the tree
  // does not hold), the first plan not counted. Over the whole run.
  int surprises = 0;
  std::uint64_t surprise_ticks = 0, ticks = 0;
  int tree_drops = 0;
  std::vector<legged::ContactMode> modes;  // the mode executed at each MPC solve (every 0.02 s)
  EstimatorErrors estimator;               // a run fed its estimate
  // The robot loop's own figures: the ticks' thread CPU time beside their
  // wall time, and (wall clock, RunSettings::probe) the steal probe's gaps.
  legged::LoopStats loop;
  bool wall_clock = false;  // the run was paced by the wall clock (Timing::threaded)
};

// The ticks' wall and thread CPU times and the steal probe's gaps, one line.
std::string tick_line(const RunResult& r);

// Takes a run's figures: observe() once per tick (the measurement the
// controller was given and its status after the tick), finish() at the end.
class MetricsRecorder {
 public:
  // `settle`: the start of the window the means are taken over (s).
  MetricsRecorder(const legged::RobotModel& robot, const legged::VelocityCommand& command, double settle,
                  const legged::Measurement& first);
  // `tick`: the wall time update() took (s).
  void observe(const legged::Measurement& m, const legged::ControllerStatus& st, double tick);
  // The figures from the last measurement, at simulated time `sim_time`.
  void finish(const legged::Measurement& last, double sim_time, const legged::ControllerStatus& st, RunResult& r);
  [[nodiscard]] const RunResult& result() const noexcept { return r_; }

 private:
  double nominal_height_;
  legged::VelocityCommand command_;
  double settle_;
  int legs_;
  RunResult r_;
  legged::Vec3 start_;
  double settle_yaw_ = 0, yaw_unwrapped_ = 0, last_yaw_ = 0, settle_time_ = 0;
  bool settled_ = false;
  Eigen::Vector2d heading_velocity_sum_ = Eigen::Vector2d::Zero();
  double velocity_error2_sum_ = 0;
  long heading_samples_ = 0;
  double cost_sum_ = 0;
  long cost_count_ = 0;
  legged::ContactMode previous_;
  std::vector<legged::Vec3> hips_;
  double leg_length_ = 0, foot_radius_ = 0;
  std::array<int, legged::max_legs> knee_sign_{};
  bool surprised_ = false;
  double last_surprised_ = -1e9;
  int plans_seen_ = 0;
};

// The period of the executed contact pattern over the last `window` seconds
// of `modes` (sampled every `dt`): the smallest P (in samples, up to
// max_period) with modes[t] == modes[t - P] over the window, or 0 if none.
int limit_cycle_period(const std::vector<legged::ContactMode>& modes, double dt, double window, double max_period);

double median(std::vector<double> v);
// The q-quantile (0..1) of v, nearest rank; 0 for none.
double quantile(std::vector<double> v, double q);
// Roll, pitch and yaw (rad, z-y-x) of a rotation: the log's and the estimator errors' one convention.
legged::Vec3 roll_pitch_yaw(const Eigen::Matrix3d& r);
// The last line `walk` prints.
std::string summary_line(const RunResult& r);
// The surprise detector's counts in one line (surprises, per 10 s, ticks, tree drops).
std::string surprise_line(const RunResult& r);
// The estimator's errors in one line (walk prints it above the summary when the run was fed its estimate).
std::string estimator_line(const EstimatorErrors& e);

}  // namespace sim
