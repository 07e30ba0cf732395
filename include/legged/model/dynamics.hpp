/// @file
/// Single-rigid-body dynamics with the rotation matrix as orientation: the
/// nonlinear discrete model, and its variation-based linearisation on SO(3)
/// (orientation as R = R_op exp(hat(xi))), as in the paper's simulation policy.
///
/// Linear state x = [p, v, xi, omega, p_feet] in R^(12+3N), input
/// u = [f_1..f_N, v_1..v_N] in R^(5N) (forces 3 each, horizontal foot
/// velocities 2 each), all world frame but omega (body frame).
#pragma once

#include <Eigen/Core>

#include "legged/model/contact.hpp"
#include "legged/model/robot_model.hpp"
#include "legged/model/state.hpp"

namespace legged {

/// Where each block sits in the linear state x and the input u (see dynamics.hpp).
struct StateLayout {
  int legs = 4;  ///< N, the number of legs
  /// Size of x, 12 + 3N.
  [[nodiscard]] int nx() const noexcept { return 12 + 3 * legs; }
  /// Size of u, 5N.
  [[nodiscard]] int nu() const noexcept { return 5 * legs; }
  /// Offsets in x of p, v, xi, omega and the first foot.
  /// @{
  static constexpr int p = 0, v = 3, xi = 6, omega = 9, feet = 12;
  /// @}
  /// Offset in x of foot i's position.
  [[nodiscard]] int foot(int i) const noexcept { return feet + 3 * i; }
  /// Offset in u of leg i's force.
  [[nodiscard]] int force(int i) const noexcept { return 3 * i; }
  /// Offset in u of foot i's horizontal velocity.
  [[nodiscard]] int foot_velocity(int i) const noexcept { return 3 * legs + 2 * i; }
};

/// The operating point of one step of the linearisation.
struct OperatingPoint {
  Vec3 position = Vec3::Zero();          ///< CoM position (world)
  Mat3 rotation = Mat3::Identity();      ///< body to world
  Vec3 angular_velocity = Vec3::Zero();  ///< body frame
  Feet feet = Feet::Zero();              ///< foot positions (world), column i = leg i
  Feet forces = Feet::Zero();            ///< the forces the step is linearised about (world), column i = leg i
};

/// x_next = A x + B u + d for one step of dt, with xi measured from the
/// operating rotation at this step (R = R_op exp(xi)) and, for x_next, from
/// R_op exp(dt * omega_op).
struct LinearStep {
  Eigen::MatrixXd A;  ///< state matrix
  Eigen::MatrixXd B;  ///< input matrix
  Eigen::VectorXd d;  ///< affine term, exact at the operating point
};

/// The single rigid body of a robot: its nonlinear step and its linearisation.
class SrbDynamics {
 public:
  /// The dynamics of `robot` (its mass, inertia and legs).
  explicit SrbDynamics(const RobotModel& robot);

  /// One explicit step of the nonlinear model (forces of swing legs and
  /// velocities of stance feet are ignored: the contact mode decides).
  [[nodiscard]] BodyState step(const BodyState& s, const ContactMode& mode, const BodyInput& u, double dt) const;

  /// The linearisation about `op`; writes into `out` (sized on first use).
  /// A is the identity in the velocity and feet rows; its position rows are
  /// p + dt v, its orientation rows touch only (xi, omega), its angular
  /// velocity rows not v. B moves v by dt/m I from each stance leg's force
  /// and p not at all, and a swing foot by dt times its own velocity only.
  /// The MPC's condensing relies on that structure (tests hold it:
  /// tests/legged/test_dynamics.cpp).
  void linearize(const OperatingPoint& op, const ContactMode& mode, double dt, LinearStep& out) const;

  /// Linear state of `s` relative to the operating rotation R_op.
  void to_vector(const BodyState& s, const Mat3& rotation_op, Eigen::Ref<Eigen::VectorXd> x) const;
  /// The body state a linear state stands for (rotation R_op exp(xi)).
  [[nodiscard]] BodyState from_vector(const Eigen::Ref<const Eigen::VectorXd>& x, const Mat3& rotation_op) const;
  /// The input `u` as the vector u of the layout.
  void to_vector(const BodyInput& u, Eigen::Ref<Eigen::VectorXd> out) const;

  /// Where each block sits in x and u.
  [[nodiscard]] const StateLayout& layout() const noexcept { return layout_; }
  /// The robot the dynamics are of.
  [[nodiscard]] const RobotModel& robot() const noexcept { return robot_; }

 private:
  RobotModel robot_;
  StateLayout layout_;
  Mat3 inertia_inv_;
};

}  // namespace legged
