/// @file
/// References for the MPC: the base trajectory integrated from a velocity
/// command, and Raibert-style foothold references that move with the body.
#pragma once

#include <optional>
#include <vector>

#include "legged/model/robot_model.hpp"
#include "legged/model/state.hpp"

namespace legged {

/// The reference at one step t_k: the body's pose and rates, and the footholds.
struct StepReference {
  Vec3 position = Vec3::Zero();          ///< CoM position (world)
  Vec3 velocity = Vec3::Zero();          ///< CoM velocity (world)
  Mat3 rotation = Mat3::Identity();      ///< orientation, body to world
  Vec3 angular_velocity = Vec3::Zero();  ///< body frame
  Feet feet = Feet::Zero();              ///< foothold references (world): hip + offset
  /// The foothold's offset from the hip (world x, y): a foot in stance is
  /// referenced to its hip, feet - offset (see make_reference).
  Eigen::Vector2d foot_offset = Eigen::Vector2d::Zero();
};

/// How make_reference builds the references.
struct ReferenceSettings {
  /// s: the T_stance of the Raibert term v * T_stance / 2. 0: the robot's
  /// (RobotModel::gait_timing(): 0.25 for the paper's robot).
  double stance_duration = 0;
  double raibert_gain = 0.03;  ///< s: k in k * (v - v_cmd), the velocity-error correction
  /// m: the Raibert offset is clipped to this radius (0: the robot's, 0.25 for the paper's).
  double max_foot_offset = 0;
  double ground_height = 0.0;  ///< m, the ground's z: footholds on it, the CoM the nominal height above it
  /// s: how the reference takes the body from a velocity surprise back to
  /// the command. Negative: at once (the paper's: the reference starts where
  /// the body is and moves with the command, so after a push the MPC plans
  /// to stop the body where it stands, and the feet land under the hips of
  /// that plan, behind the moving body). > 0: the part of the horizontal
  /// velocity error beyond recovery_deadband decays as exp(-t /
  /// recovery_time); the reference's velocity, its path and its hips move
  /// with it, and the footholds follow Raibert's rule with that velocity,
  /// v T_stance / 2 + k (v - v_cmd): after a push the feet step out towards
  /// where the body is going. Errors within the deadband (the stride's own)
  /// are corrected at once, as before. 0: the robot's (GaitTiming: the
  /// period, 0.5 s for the paper's robot; the deadband its surprise
  /// velocity, 0.2 m/s). Measured in docs/design-notes.md ("Pushes: the
  /// recovery reference and the surprise detector") and docs/results.md
  /// ("Push robustness").
  double recovery_time = 0.0;
  double recovery_deadband = 0.0;  ///< m/s (0: the robot's)
  /// The surprise itself (world x, y, m/s), when a detector measured it:
  /// the controller's is what the last MPC solutions did not predict
  /// (ControllerSettings::surprise). Set, it replaces the deadband rule: this
  /// part of the error decays, the rest is corrected at once; still capped
  /// as the deadband rule's is. Ignored when the recovery is off.
  std::optional<Eigen::Vector2d> surprise;
};

/// steps[k] is the reference at t_k = k dt, k = 0..N (N + 1 entries).
struct Reference {
  double dt = 0.02;                  ///< s
  VelocityCommand command;           ///< the command the references follow
  std::vector<StepReference> steps;  ///< steps[k] at t_k = k dt
  /// The velocity surprise (world x, y, m/s) at step 0 that decays in it
  /// (ReferenceSettings::recovery_time; zero with the recovery off).
  Eigen::Vector2d surprise = Eigen::Vector2d::Zero();
};

/// From the current state: start at its x, y and yaw, at the nominal height,
/// level; move with the command (heading frame) and turn at the yaw rate.
/// Footholds: under each hip of the reference pose, shifted by
/// v_cmd * T_stance / 2 + k (v - v_cmd), clipped (StepReference::foot_offset).
/// The MPC holds a swinging foot to the foothold and a standing one to the
/// point under its hip: so a touchdown lands where the stance that follows it
/// is centred under the hip (Raibert's rule for the stance time planned).
void make_reference(const RobotModel& robot, const BodyState& state, const VelocityCommand& cmd, double dt, int steps,
                    const ReferenceSettings& settings, Reference& out);
/// The same, returning a new reference.
Reference make_reference(const RobotModel& robot, const BodyState& state, const VelocityCommand& cmd, double dt,
                         int steps, const ReferenceSettings& settings = {});

/// The largest velocity error (m/s) whose Raibert offset v T_stance / 2 the
/// foothold clip still lets through: the cap on a surprise the reference
/// lets decay (2 m/s for the paper's robot).
inline double largest_followed_error(double max_foot_offset, double stance_duration) {
  return max_foot_offset / (0.5 * stance_duration);
}

/// Heading (yaw) of a rotation, about world z.
double yaw_of(const Mat3& rotation);

}  // namespace legged
