#include "legged/model/dynamics.hpp"

#include "legged/model/so3.hpp"

namespace legged {

BodyState standing_state(const RobotModel& robot, const Vec3& at, double yaw) {
  BodyState s;
  s.rotation = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  s.position = at + Vec3(0, 0, robot.nominal_height);
  for (int i = 0; i < robot.leg_count(); ++i) {
    Vec3 hip = s.position + s.rotation * robot.legs[static_cast<std::size_t>(i)].hip;
    s.feet.col(i) = Vec3(hip.x(), hip.y(), at.z());
  }
  return s;
}

SrbDynamics::SrbDynamics(const RobotModel& robot)
    : robot_(robot), layout_{robot.leg_count()}, inertia_inv_(robot.inertia.inverse()) {}

BodyState SrbDynamics::step(const BodyState& s, const ContactMode& mode, const BodyInput& u, double dt) const {
  const Vec3 g(0, 0, -robot_.gravity);
  Vec3 force = Vec3::Zero();
  Vec3 torque_world = Vec3::Zero();
  for (int i = 0; i < layout_.legs; ++i) {
    if (!mode.stance(i)) continue;
    force += u.forces.col(i);
    torque_world += (s.feet.col(i) - s.position).cross(u.forces.col(i));
  }
  BodyState n = s;
  n.position = s.position + dt * s.velocity;
  n.velocity = s.velocity + dt * (force / robot_.mass + g);
  n.rotation = s.rotation * so3::exp(dt * s.angular_velocity);
  const Vec3 torque_body = s.rotation.transpose() * torque_world;
  const Vec3& w = s.angular_velocity;
  n.angular_velocity = w + dt * inertia_inv_ * (torque_body - w.cross(robot_.inertia * w));
  for (int i = 0; i < layout_.legs; ++i) {
    if (mode.stance(i)) continue;
    n.feet.col(i).head<2>() += dt * u.foot_velocities.col(i);
  }
  return n;
}

void SrbDynamics::to_vector(const BodyState& s, const Mat3& rotation_op, Eigen::Ref<Eigen::VectorXd> x) const {
  x.segment<3>(StateLayout::p) = s.position;
  x.segment<3>(StateLayout::v) = s.velocity;
  x.segment<3>(StateLayout::xi) = so3::log(rotation_op.transpose() * s.rotation);
  x.segment<3>(StateLayout::omega) = s.angular_velocity;
  for (int i = 0; i < layout_.legs; ++i) x.segment<3>(layout_.foot(i)) = s.feet.col(i);
}

BodyState SrbDynamics::from_vector(const Eigen::Ref<const Eigen::VectorXd>& x, const Mat3& rotation_op) const {
  BodyState s;
  s.position = x.segment<3>(StateLayout::p);
  s.velocity = x.segment<3>(StateLayout::v);
  s.rotation = rotation_op * so3::exp(x.segment<3>(StateLayout::xi));
  s.angular_velocity = x.segment<3>(StateLayout::omega);
  for (int i = 0; i < layout_.legs; ++i) s.feet.col(i) = x.segment<3>(layout_.foot(i));
  return s;
}

void SrbDynamics::to_vector(const BodyInput& u, Eigen::Ref<Eigen::VectorXd> out) const {
  for (int i = 0; i < layout_.legs; ++i) {
    out.segment<3>(layout_.force(i)) = u.forces.col(i);
    out.segment<2>(layout_.foot_velocity(i)) = u.foot_velocities.col(i);
  }
}

void SrbDynamics::linearize(const OperatingPoint& op, const ContactMode& mode, double dt, LinearStep& out) const {
  const int nx = layout_.nx(), nu = layout_.nu();
  out.A.setZero(nx, nx);
  out.B.setZero(nx, nu);
  out.d.setZero(nx);
  const Mat3 I3 = Mat3::Identity();
  const Mat3& Rt = op.rotation.transpose();
  const Vec3& w = op.angular_velocity;
  constexpr int p = StateLayout::p, v = StateLayout::v, xi = StateLayout::xi, om = StateLayout::omega;

  // Translation.
  out.A.block<3, 3>(p, p) = I3;
  out.A.block<3, 3>(p, v) = dt * I3;
  out.A.block<3, 3>(v, v) = I3;

  // Orientation: xi' = exp(-dt w_op) xi + dt Jr(dt w_op) (w - w_op).
  const Mat3 jr = so3::right_jacobian(dt * w);
  out.A.block<3, 3>(xi, xi) = so3::exp(-dt * w);
  out.A.block<3, 3>(xi, om) = dt * jr;

  // Angular velocity: w' = w + dt I^-1 (R^T sum r_i x f_i - w x I w), with
  // R^T = exp(-xi) R_op^T ~ (1 - hat(xi)) R_op^T.
  Vec3 torque_world = Vec3::Zero();
  Mat3 sum_hat_f = Mat3::Zero();
  for (int i = 0; i < layout_.legs; ++i) {
    if (!mode.stance(i)) continue;
    const Vec3 f = op.forces.col(i);
    const Vec3 r = op.feet.col(i) - op.position;
    torque_world += r.cross(f);
    sum_hat_f += so3::hat(f);
    out.A.block<3, 3>(om, layout_.foot(i)) = -dt * inertia_inv_ * Rt * so3::hat(f);
    out.B.block<3, 3>(om, layout_.force(i)) = dt * inertia_inv_ * Rt * so3::hat(r);
    out.B.block<3, 3>(v, layout_.force(i)) = (dt / robot_.mass) * I3;
  }
  const Mat3& J = robot_.inertia;
  out.A.block<3, 3>(om, om) = I3 - dt * inertia_inv_ * (so3::hat(w) * J - so3::hat(J * w));
  out.A.block<3, 3>(om, xi) = dt * inertia_inv_ * so3::hat(Rt * torque_world);
  out.A.block<3, 3>(om, p) = dt * inertia_inv_ * Rt * sum_hat_f;

  // Feet: stance feet stay, swing feet move horizontally with their input.
  for (int i = 0; i < layout_.legs; ++i) {
    out.A.block<3, 3>(layout_.foot(i), layout_.foot(i)) = I3;
    if (!mode.stance(i))
      out.B.block<2, 2>(layout_.foot(i), layout_.foot_velocity(i)) = dt * Eigen::Matrix2d::Identity();
  }

  // d makes the model exact at the operating point: d = f(x_op, u_op) - A x_op - B u_op.
  BodyState s;
  s.position = op.position;
  s.rotation = op.rotation;
  s.angular_velocity = w;
  s.feet = op.feet;
  BodyInput u;
  u.forces = op.forces;
  const BodyState next = step(s, mode, u, dt);
  // Fixed capacity (no heap): this runs once per step of every MPC solve.
  using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 12 + 3 * max_legs, 1>;
  Vec x_op(nx), x_next(nx), u_op(nu);
  to_vector(s, op.rotation, x_op);
  to_vector(next, op.rotation * so3::exp(dt * w), x_next);
  to_vector(u, u_op);
  out.d = x_next - out.A * x_op - out.B * u_op;
}

}  // namespace legged
