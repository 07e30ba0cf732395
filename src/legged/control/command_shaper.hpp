// The command shaper (private to the controller): the user's velocity
// command, the one tracked (moved towards the user's at bounded
// accelerations, ControllerSettings::max_acceleration), and station keeping
// (while the commanded linear velocity is zero, a walk back to where it
// became zero, ControllerSettings::hold_gain).
#pragma once

#include "legged/gait/gait_source.hpp"
#include "legged/model/state.hpp"

namespace legged::detail {

class CommandShaper {
 public:
  struct Limits {
    double max_acceleration = 1.5;      // m/s^2
    double max_yaw_acceleration = 3.0;  // rad/s^2
    double hold_gain = 2.0;             // 1/s (0: no station keeping)
    double hold_max_speed = 0.3;        // m/s
    double trim_time = 0;               // s (0: no velocity trim)
    double trim_max_speed = 0.5;        // m/s
  };
  explicit CommandShaper(const Limits& limits) : limits_(limits) {}

  // The user's command (checked finite by the controller).
  void set(const VelocityCommand& c) { command_ = c; }
  [[nodiscard]] const VelocityCommand& command() const noexcept { return command_; }
  // The command being tracked now.
  [[nodiscard]] const VelocityCommand& tracked() const noexcept { return tracked_; }

  // One step of dt seconds towards the user's command.
  void ramp(double dt);
  // The tracked command `ahead` seconds on, ramped as ramp() will (what a
  // job's result will be tracking when it takes effect).
  [[nodiscard]] VelocityCommand ahead(double ahead) const;
  // `c` plus the station-keeping velocity (heading frame) towards the
  // anchor: set at the first call with the user's and the tracked linear
  // velocity zero, dropped at the first call with either non-zero.
  [[nodiscard]] VelocityCommand held(VelocityCommand c, const BodyState& body);

  // One step of dt seconds of the velocity trim's integral of the body's
  // heading-frame velocity error against the tracked command; not while
  // the command ramps, `hold` (a surprise) or the station keeping is on.
  void trim(const BodyState& body, double dt, bool hold);
  [[nodiscard]] const Eigen::Vector2d& trimmed() const noexcept { return trim_; }

  [[nodiscard]] bool holding() const noexcept { return holding_; }
  [[nodiscard]] const Vec3& anchor() const noexcept { return hold_at_; }

 private:
  Limits limits_;
  VelocityCommand command_, tracked_;
  bool holding_ = false;
  Vec3 hold_at_ = Vec3::Zero();
  Eigen::Vector2d trim_ = Eigen::Vector2d::Zero();  // heading frame, m/s
};

}  // namespace legged::detail
