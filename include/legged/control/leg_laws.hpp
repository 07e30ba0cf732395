/// @file
/// The joint-torque law of the paper's framework, per leg: a stance leg makes
/// the MPC's ground reaction force, a swing leg tracks its swing trajectory
/// with a PD law on the foot; torques saturate at the config's limits. And
/// the same laws as commands to drives that close their own joint PD loop
/// (legged::JointCommand): a PD target in joint space and a feed-forward
/// torque.
#pragma once

#include <Eigen/Core>

#include "legged/control/io.hpp"
#include "legged/model/leg_kinematics.hpp"
#include "legged/model/state.hpp"

namespace legged {

/// A foot's swing from lift-off to touchdown: x, y by a minimum-jerk quintic,
/// z by two quintics (up to `height` above the higher end at mid-swing, then
/// down), so position, velocity and acceleration are continuous and the
/// velocity is zero at both ends.
struct SwingTrajectory {
  Vec3 start = Vec3::Zero();   ///< where the foot lifted off (m)
  Vec3 target = Vec3::Zero();  ///< where it touches down (m)
  double duration = 0.2;       ///< s
  double height = 0.08;        ///< m

  /// The foot at t seconds after lift-off (clamped to [0, duration]).
  [[nodiscard]] Vec3 position(double t) const;
  /// The foot's velocity at t seconds after lift-off (zero outside the swing).
  [[nodiscard]] Vec3 velocity(double t) const;
};

/// The swing legs' PD gains on the foot (body frame, per axis).
struct LegGains {
  Vec3 kp{500.0, 500.0, 500.0};  ///< N/m, on the foot position error (body frame)
  Vec3 kd{15.0, 15.0, 15.0};     ///< N s/m, on the foot velocity error
};

/// The joint drives' PD gains when the controller outputs drive commands
/// (DriveOutput::joint_pd), per joint: hip ab/ad, hip flexion, knee. A
/// negative component is derived from the swing law's Cartesian gains
/// (ControllerSettings::gains) by nominal_joint_gains(); the controller's
/// settings() hold the values in use.
struct JointPdGains {
  /// N m/rad, the stiffness of a swing leg (and of a leg reaching down for a
  /// late touchdown). Derived: the Cartesian kp mapped to the joint,
  /// diag(J^T diag(kp) J) at the nominal posture (45, 45, 24 N m/rad on the
  /// paper's robot with the stock 500 N/m: the same foot stiffness, joint by
  /// joint, where the robot stands).
  Vec3 swing_kp = Vec3::Constant(-1);
  /// N m s/rad, a swing leg's damping. Derived: diag(J^T diag(kd) J) at the
  /// nominal posture (1.35, 1.35, 0.73 N m s/rad with the stock 15 N s/m).
  Vec3 swing_kd = Vec3::Constant(-1);
  /// N m s/rad, a stance leg's damping, on the joint rates a foot at rest on
  /// the ground would not have (a slip; the estimate's error): its target
  /// rates are those of the foot standing still while the body moves, so it
  /// does not drag the body. Derived: a fifth of the derived swing damping
  /// (0.27, 0.27, 0.15 N m s/rad on the paper's robot, about 3 N s/m at the
  /// foot: a 0.1 m/s slip is resisted with 0.3 N, the foot carries 50 N to
  /// 120 N).
  Vec3 stance_kd = Vec3::Constant(-1);
};

/// The derived JointPdGains (see each field) of `robot` for the swing law's
/// Cartesian `gains`: the nominal posture is the foot straight below the hip
/// with the CoM at RobotModel::nominal_height (hip heights averaged over the
/// legs).
JointPdGains nominal_joint_gains(const RobotModel& robot, const LegGains& gains);

/// tau = J^T F with F the force the leg applies at the foot, in the body frame:
///  stance: F = -R^T f, so that the ground pushes back on the foot with the
///          MPC's force f (world frame);
///  swing:  F = kp (p_des - p) + kd (v_des - v), all in the body frame.
/// (The paper writes tau = J^T [c f + (1 - c)(kp (p_est - p_des) + ...)]; the
/// signs here are the ones that make the foot move towards its target and the
/// ground carry the robot.) Where a joint would pass its limit, the stance
/// torques are scaled down as a whole (the foot force keeps its direction,
/// and so stays in its friction cone); the swing torques are clamped to
/// +-limit each.
Vec3 stance_torques(const LegKinematics& leg, const Vec3& q, const Mat3& body_rotation, const Vec3& ground_force_world,
                    const Vec3& limit);
/// The swing law's torques (see stance_torques for both laws).
Vec3 swing_torques(const LegKinematics& leg, const Vec3& q, const Vec3& qdot, const Vec3& foot_target_body,
                   const Vec3& foot_velocity_target_body, const LegGains& gains, const Vec3& limit);

/// The joint torques that hold a leg's own links against gravity
/// (RobotModel::link_masses, each at its link's middle): -sum_i J_i^T m_i
/// g_body, J_i the Jacobian of link i's middle; g_body is gravity in the body
/// frame (R^T (0, 0, -g)). Zero for zero masses.
Vec3 leg_gravity_torques(const LegKinematics& leg, const Vec3& link_masses, const Vec3& q, const Mat3& body_rotation,
                         double gravity);

/// J(q)^-1 v: the joint rates that move the foot at v (hip frame). False,
/// with qd zero, where J(q) is singular (|det J| below 5% of l1 l2 (l1 + l2):
/// a knee within a few degrees of straight, or the foot on the ab/ad axis).
bool joint_rates(const LegKinematics& leg, const Vec3& q, const Vec3& v, Vec3& qd);

/// The swing law as a drive command: q_des the inverse kinematics of the
/// foot target (hip frame, body axes; out of reach: the nearest reachable
/// posture), qd_des = J(q_des)^-1 of the target velocity (zero where J(q_des)
/// is singular, joint_rates()), the gains, and tau_ff = 0 (the swing law has
/// no feed-forward term; the drive saturates its own torque).
JointCommand swing_command(const LegKinematics& leg, const Vec3& foot_target_body,
                           const Vec3& foot_velocity_target_body, const Vec3& kp, const Vec3& kd);
/// The joint rates at angles q that keep a standing foot still while the
/// trunk moves as `body` says (its velocity, rotation and angular velocity;
/// the leg kinematics' origin, Leg::abad_axis(), at `hip`, body frame): the foot, a ball of radius
/// `foot_radius` fixed to the shank, rolls without slipping on the point
/// below its centre, so its centre moves at w_shank x (r z) (r = 0: a point
/// foot, the centre at rest). Solves (J + r [z_body]x S) qd = R^T (r w x z -
/// v - w x rel), with S the shank's rotation axes per joint; false, with qd
/// zero, where that matrix is singular (as joint_rates()).
bool standing_joint_rates(const LegKinematics& leg, const Vec3& hip, double foot_radius, const Vec3& q,
                          const BodyState& body, Vec3& qd);

/// The stance law as a drive command: tau_ff = stance_torques() (exactly the
/// torque the torque output gives), kp = 0, q_des = q, kd = `damping`,
/// qd_des = `rates_at_rest` (standing_joint_rates(): the damping acts only
/// on what a foot standing still would not do).
JointCommand stance_command(const LegKinematics& leg, const Vec3& q, const Mat3& body_rotation,
                            const Vec3& ground_force_world, const Vec3& limit, const Vec3& rates_at_rest,
                            const Vec3& damping);

}  // namespace legged
