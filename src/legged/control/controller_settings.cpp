// The controller's settings: their checks (ControllerSettings::validate(),
// TimingSettings::validate()), the names of their enums, and their
// resolution against the robot (controller_settings.hpp).
#include "controller_settings.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "legged/model/names.hpp"
#include "legged/model/settings_error.hpp"

namespace legged {
namespace {
constexpr double eps = 1e-6;

bool is_multiple(double a, double b) {
  const double r = a / b;
  return r >= 1 - 1e-9 && std::abs(r - std::round(r)) < 1e-6;
}
bool finite_non_negative(const Vec3& v) { return v.allFinite() && (v.array() >= 0).all(); }
// A joint gain: finite and at most `max` (a negative component: derived).
bool joint_gain(const Vec3& v, double max) { return v.allFinite() && (v.array() <= max).all(); }
std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g s", s);
  return buf;
}
}  // namespace

const char* to_string(Timing t) {
  switch (t) {
    case Timing::instant:
      return "instant";
    case Timing::lockstep:
      return "lockstep";
    case Timing::threaded:
      return "threaded";
  }
  return "unknown";
}

namespace {
constexpr EnumNames<DriveOutput, 2> drive_output_names("ControllerSettings::output",
                                                       {{{DriveOutput::torque, "torque"},
                                                         {DriveOutput::joint_pd, "joint_pd"}}});
constexpr EnumNames<ControllerSettings::SurpriseDetector, 2> surprise_detector_names(
    "ControllerSettings::surprise_detector", {{{ControllerSettings::SurpriseDetector::prediction, "prediction"},
                                               {ControllerSettings::SurpriseDetector::command, "command"}}});
}  // namespace

const char* to_string(DriveOutput o) { return drive_output_names.name(o); }
DriveOutput drive_output_named(const std::string& name) { return drive_output_names.parse(name); }

void TimingSettings::validate() const {
  require(std::isfinite(mpc_latency) && mpc_latency <= 10, "TimingSettings::mpc_latency",
          "must be a finite number of seconds, at most 10 (negative: one MPC period)");
  require(std::isfinite(plan_latency) && plan_latency <= 10, "TimingSettings::plan_latency",
          "must be a finite number of seconds, at most 10 (negative: one period of the gait source)");
  require(std::isfinite(plan_margin) && plan_margin >= 0 && plan_margin <= 10, "TimingSettings::plan_margin",
          "must be a number of seconds in [0, 10]");
  require(mpc_cpu >= -1 && mpc_cpu < 1024, "TimingSettings::mpc_cpu", "must be -1 (none) or a CPU number");
  require(plan_cpu >= -1 && plan_cpu < 1024, "TimingSettings::plan_cpu", "must be -1 (none) or a CPU number");
  require(mpc_priority >= 0 && mpc_priority <= 99, "TimingSettings::mpc_priority", "must be 0 (none) to 99");
  require(plan_priority >= 0 && plan_priority <= 99, "TimingSettings::plan_priority", "must be 0 (none) to 99");
}

void ControllerSettings::validate() const {
  mpc.validate();
  timing.validate();
  const ReferenceSettings& r = reference;
  require(std::isfinite(r.stance_duration) && r.stance_duration >= 0 && r.stance_duration <= 10,
          "ReferenceSettings::stance_duration", "must be a number of seconds in [0, 10] (0: the robot's)");
  require(std::isfinite(r.raibert_gain) && r.raibert_gain >= 0 && r.raibert_gain <= 1,
          "ReferenceSettings::raibert_gain", "must be a number of seconds in [0, 1]");
  require(std::isfinite(r.recovery_time) && r.recovery_time <= 10, "ReferenceSettings::recovery_time",
          "must be a number of seconds <= 10 (0: the robot's, negative: at once)");
  require(std::isfinite(r.recovery_deadband) && r.recovery_deadband >= 0 && r.recovery_deadband <= 10,
          "ReferenceSettings::recovery_deadband", "must be a number of m/s in [0, 10] (0: the robot's)");
  require(std::isfinite(r.max_foot_offset) && r.max_foot_offset >= 0 && r.max_foot_offset <= 10,
          "ReferenceSettings::max_foot_offset", "must be a number of metres in [0, 10] (0: the robot's)");
  require(std::isfinite(r.ground_height) && std::abs(r.ground_height) <= 1e3, "ReferenceSettings::ground_height",
          "must be a finite number of metres within +-1000");
  require(std::isfinite(swing_height) && swing_height >= 0 && swing_height <= 1, "ControllerSettings::swing_height",
          "must be a number of metres in [0, 1] (0: the robot's)");
  require(std::isfinite(max_swing_reach) && max_swing_reach <= 10, "ControllerSettings::max_swing_reach",
          "must be a finite number of metres, at most 10 (0: the robot's, negative: no limit)");
  require(std::isfinite(touchdown_depth) && touchdown_depth <= 0.2, "ControllerSettings::touchdown_depth",
          "must be a finite number of metres, at most 0.2 (negative: off)");
  require(finite_non_negative(gains.kp) && finite_non_negative(gains.kd), "ControllerSettings::gains",
          "kp and kd must be finite and >= 0");
  require(output == DriveOutput::torque || output == DriveOutput::joint_pd, "ControllerSettings::output",
          "must be torque or joint_pd");
  require(joint_gain(joint_gains.swing_kp, 1e4), "ControllerSettings::joint_gains.swing_kp",
          "must be finite, at most 1e4 N m/rad per joint (negative: from the swing gains)");
  require(joint_gain(joint_gains.swing_kd, 1e3), "ControllerSettings::joint_gains.swing_kd",
          "must be finite, at most 1e3 N m s/rad per joint (negative: from the swing gains)");
  require(joint_gain(joint_gains.stance_kd, 1e3), "ControllerSettings::joint_gains.stance_kd",
          "must be finite, at most 1e3 N m s/rad per joint (negative: a fifth of the derived swing damping)");
  require(max_mpc_failures >= 0, "ControllerSettings::max_mpc_failures", "must be >= 0");
  require(std::isfinite(safe_stance_time) && safe_stance_time > 0 && safe_stance_time <= 3600,
          "ControllerSettings::safe_stance_time", "must be a number of seconds in (0, 3600]");
  require(std::isfinite(max_acceleration) && max_acceleration > 0, "ControllerSettings::max_acceleration",
          "must be a finite number of m/s^2 > 0");
  require(std::isfinite(max_yaw_acceleration) && max_yaw_acceleration > 0, "ControllerSettings::max_yaw_acceleration",
          "must be a finite number of rad/s^2 > 0");
  require(std::isfinite(hold_gain) && hold_gain >= 0 && hold_gain <= 100, "ControllerSettings::hold_gain",
          "must be a number in [0, 100] 1/s (0: no station keeping)");
  require(std::isfinite(surprise_threshold) && surprise_threshold >= 0 && surprise_threshold <= 10,
          "ControllerSettings::surprise_threshold", "must be a number of m/s in [0, 10] (0: the robot's)");
  require(std::isfinite(surprise_sigmas) && surprise_sigmas >= 0 && surprise_sigmas <= 100,
          "ControllerSettings::surprise_sigmas", "must be a number in [0, 100]");
  require(std::isfinite(surprise_bias_time) && surprise_bias_time >= 0 && surprise_bias_time <= 1000,
          "ControllerSettings::surprise_bias_time", "must be a number of seconds in [0, 1000] (0: off)");
  require(surprise_detector == SurpriseDetector::prediction || surprise_detector == SurpriseDetector::command,
          "ControllerSettings::surprise_detector", "must be prediction or command");
  require(!reference.surprise, "ReferenceSettings::surprise",
          "is what the controller's detector measures, not a setting: leave it unset (see surprise_detector)");
  require(std::isfinite(trim_time) && trim_time >= 0 && trim_time <= 1000, "ControllerSettings::trim_time",
          "must be a number of seconds in [0, 1000] (0: off)");
  require(std::isfinite(trim_max_speed) && trim_max_speed >= 0 && trim_max_speed <= 10,
          "ControllerSettings::trim_max_speed", "must be a number of m/s in [0, 10]");
  require(std::isfinite(hold_max_speed) && hold_max_speed > 0 && hold_max_speed <= 10,
          "ControllerSettings::hold_max_speed", "must be a number of m/s in (0, 10]");
}

const char* to_string(ControllerSettings::SurpriseDetector d) { return surprise_detector_names.name(d); }
ControllerSettings::SurpriseDetector surprise_detector_named(const std::string& name) {
  return surprise_detector_names.parse(name);
}

namespace detail {

// The settings with what is "the robot's" (0) taken from it.
ControllerSettings resolved(const RobotModel& r, ControllerSettings s) {
  const GaitTiming t = r.gait_timing(s.mpc.dt);
  if (s.swing_height == 0) s.swing_height = t.swing_height;
  if (s.reference.stance_duration == 0) s.reference.stance_duration = t.stance_duration;
  if (s.reference.max_foot_offset == 0) s.reference.max_foot_offset = t.max_foot_offset;
  if (s.reference.recovery_time == 0) s.reference.recovery_time = t.recovery_time;
  if (s.reference.recovery_deadband == 0) s.reference.recovery_deadband = t.surprise_velocity;
  if (s.surprise_threshold == 0) s.surprise_threshold = t.surprise_threshold();
  if (s.max_swing_reach == 0) s.max_swing_reach = r.reach_limit();
  const JointPdGains derived = nominal_joint_gains(r, s.gains);
  for (int j = 0; j < 3; ++j) {
    if (s.joint_gains.swing_kp[j] < 0) s.joint_gains.swing_kp[j] = derived.swing_kp[j];
    if (s.joint_gains.swing_kd[j] < 0) s.joint_gains.swing_kd[j] = derived.swing_kd[j];
    if (s.joint_gains.stance_kd[j] < 0) s.joint_gains.stance_kd[j] = derived.stance_kd[j];
  }
  return s;
}

// The source, checked against the MPC it feeds.
GaitSource& checked_source(GaitSource* g, const ControllerSettings& s) {
  require(g != nullptr, "Controller::gait", "a gait source is needed");
  const double dt = s.mpc.dt, mpc_horizon = static_cast<double>(s.mpc.steps) * dt;
  require(std::isfinite(g->period()) && is_multiple(g->period(), dt), "GaitSource::period",
          "must be a multiple of the MPC's dt (" + seconds(dt) + "), got " + seconds(g->period()));
  require(g->horizon() + eps >= g->period() + mpc_horizon, "GaitSource::horizon",
          "a schedule must cover one period of the source (" + seconds(g->period()) + ") plus the MPC horizon (" +
              seconds(mpc_horizon) + "), got " + seconds(g->horizon()));
  return *g;
}

}  // namespace detail
}  // namespace legged
