#include "legged/estimation/invariant_ekf.hpp"

#include <cmath>

#include <Eigen/Geometry>

#include "legged/model/so3.hpp"

namespace legged {

void InvariantEkf::reset(int legs, const Mat3& rotation, const Vec3& velocity, const Vec3& position, double sigma_tilt,
                         double sigma_yaw, double sigma_velocity, double sigma_position, double sigma_gyro_bias,
                         double sigma_accel_bias) {
  legs_ = legs;
  n_ = 15 + 3 * legs;
  rotation_ = rotation;
  velocity_ = velocity;
  position_ = position;
  feet_.fill(Vec3::Zero());
  standing_.fill(false);
  gyro_bias_.setZero();
  accel_bias_.setZero();
  P_.setZero(n_, n_);
  M_.setZero(n_, n_);
  xi_.setZero(n_);
  ph_.setZero(n_);
  // The orientation uncertain about the trunk, the velocity and position
  // in the world independently: xi_R = theta, xi_v = dv + [v]x theta, xi_p
  // = dp + [p]x theta (a bare xi_R would turn the trunk about the world's
  // origin: a 0.05 rad roll correction moved it by 1.6 cm at the start).
  const Mat3 theta = Vec3(sigma_tilt * sigma_tilt, sigma_tilt * sigma_tilt, sigma_yaw * sigma_yaw).asDiagonal();
  const Mat3 vx = so3::hat(velocity), px = so3::hat(position);
  P_.block<3, 3>(R, R) = theta;
  P_.block<3, 3>(V, R) = vx * theta;
  P_.block<3, 3>(P, R) = px * theta;
  P_.block<3, 3>(R, V) = P_.block<3, 3>(V, R).transpose();
  P_.block<3, 3>(R, P) = P_.block<3, 3>(P, R).transpose();
  P_.block<3, 3>(V, V) = vx * theta * vx.transpose() + sigma_velocity * sigma_velocity * Mat3::Identity();
  P_.block<3, 3>(P, P) = px * theta * px.transpose() + sigma_position * sigma_position * Mat3::Identity();
  P_.block<3, 3>(V, P) = vx * theta * px.transpose();
  P_.block<3, 3>(P, V) = P_.block<3, 3>(V, P).transpose();
  P_.diagonal().segment<3>(gyro_bias_index()).setConstant(sigma_gyro_bias * sigma_gyro_bias);
  P_.diagonal().segment<3>(accel_bias_index()).setConstant(sigma_accel_bias * sigma_accel_bias);
  for (int i = 0; i < legs_; ++i) clear_foot(i);
}

void InvariantEkf::clear_foot(int i) {
  const int f = foot_index(i);
  P_.middleRows<3>(f).setZero();
  P_.middleCols<3>(f).setZero();
  P_.diagonal().segment<3>(f).setOnes();
}

void InvariantEkf::propagate(const Vec3& gyro, const Vec3& specific_force, double gravity, double dt,
                             const std::array<Vec3, max_legs>& foot_rate, const InvariantEkfNoise& noise) {
  if (!(dt > 0)) return;
  const Vec3 w = gyro - gyro_bias_, a = specific_force - accel_bias_;
  const Vec3 g(0, 0, -gravity);
  const Mat3 r = rotation_;
  const Vec3 acc = r * a + g;  // the trunk's world acceleration
  const int bg = gyro_bias_index(), ba = accel_bias_index();

  // The error's transition Phi = I + A dt (+ the dt^2 terms of the
  // position), A linearised at the estimate before this step (Hartley et
  // al. 2020, the right-invariant error with IMU biases):
  //   d(xi_R)/dt = -R dbg
  //   d(xi_v)/dt = [g]x xi_R - [v]x R dbg - R dba
  //   d(xi_p)/dt = xi_v - [p]x R dbg
  //   d(xi_d)/dt = [u]x xi_R - [d]x R dbg          (u: the foot's own rate)
  // M = Phi P, then P = M Phi^T, one block row (column) at a time.
  const Mat3 gx = so3::hat(g), vr = so3::hat(velocity_) * r, pr = so3::hat(position_) * r;
  const double h = dt, h2 = 0.5 * dt * dt;
  struct Block {
    int row, col;
    Mat3 m;
  };
  std::array<Block, 9 + 2 * max_legs> blocks{};
  std::size_t nb = 0;
  blocks[nb++] = {R, bg, -h * r};
  blocks[nb++] = {V, R, h * gx};
  blocks[nb++] = {V, bg, -h * vr - h2 * gx * r};
  blocks[nb++] = {V, ba, -h * r};
  blocks[nb++] = {P, V, Mat3::Identity() * h};
  blocks[nb++] = {P, R, h2 * gx};
  blocks[nb++] = {P, bg, -h * pr - h2 * vr};
  blocks[nb++] = {P, ba, -h2 * r};
  for (int i = 0; i < legs_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (!standing_[k]) continue;
    blocks[nb++] = {foot_index(i), R, h * so3::hat(foot_rate[k])};
    blocks[nb++] = {foot_index(i), bg, -h * so3::hat(feet_[k]) * r};
  }
  M_ = P_;
  for (std::size_t b = 0; b < nb; ++b)
    M_.middleRows<3>(blocks[b].row).noalias() += blocks[b].m * P_.middleRows<3>(blocks[b].col);
  P_ = M_;
  for (std::size_t b = 0; b < nb; ++b)
    P_.middleCols<3>(blocks[b].row).noalias() += M_.middleCols<3>(blocks[b].col) * blocks[b].m.transpose();

  // The noise, through the adjoint of the estimate: the gyro's enters every
  // group state x as [x]x R w_g (the orientation's as R w_g), the
  // accelerometer's the velocity as R w_a, a foot's its own position.
  std::array<Mat3, 3 + max_legs> s{};  // S_x, with S_x S_y^T the gyro's share of block (x, y)
  std::array<int, 3 + max_legs> at{};
  std::size_t ns = 0;
  s[ns] = Mat3::Identity();
  at[ns++] = R;
  s[ns] = so3::hat(velocity_);
  at[ns++] = V;
  s[ns] = so3::hat(position_);
  at[ns++] = P;
  for (int i = 0; i < legs_; ++i)
    if (standing_[static_cast<std::size_t>(i)]) {
      s[ns] = so3::hat(feet_[static_cast<std::size_t>(i)]);
      at[ns++] = foot_index(i);
    }
  const double qg = noise.gyro * noise.gyro * dt;
  for (std::size_t x = 0; x < ns; ++x)
    for (std::size_t y = 0; y < ns; ++y) P_.block<3, 3>(at[x], at[y]).noalias() += qg * s[x] * s[y].transpose();
  P_.diagonal().segment<3>(V).array() += noise.accel * noise.accel * dt;
  for (int i = 0; i < legs_; ++i)
    if (standing_[static_cast<std::size_t>(i)])
      P_.diagonal().segment<3>(foot_index(i)).array() += noise.contact * noise.contact * dt;
  P_.diagonal().segment<3>(bg).array() += noise.gyro_bias * noise.gyro_bias * dt;
  P_.diagonal().segment<3>(ba).array() += noise.accel_bias * noise.accel_bias * dt;

  // The state.
  position_ += velocity_ * dt + 0.5 * acc * dt * dt;
  velocity_ += acc * dt;
  rotation_ = so3::orthonormalize(rotation_ * so3::exp(w * dt));
  for (int i = 0; i < legs_; ++i)
    if (standing_[static_cast<std::size_t>(i)])
      feet_[static_cast<std::size_t>(i)] += foot_rate[static_cast<std::size_t>(i)] * dt;
}

void InvariantEkf::place_foot(int i, const Vec3& r_body, double sigma) {
  const auto k = static_cast<std::size_t>(i);
  const int f = foot_index(i);
  feet_[k] = position_ + rotation_ * r_body;
  // d = p + R r: the foot's error is the position's (the orientation's part
  // cancels in the right-invariant error) plus the measurement's.
  P_.middleRows<3>(f) = P_.middleRows<3>(P);
  P_.middleCols<3>(f) = P_.middleCols<3>(P);
  P_.block<3, 3>(f, f) = P_.block<3, 3>(P, P);
  P_.diagonal().segment<3>(f).array() += sigma * sigma;
  xi_.segment<3>(f) = xi_.segment<3>(P);
  standing_[k] = true;
}

void InvariantEkf::lift_foot(int i) {
  standing_[static_cast<std::size_t>(i)] = false;
  xi_.segment<3>(foot_index(i)).setZero();
  clear_foot(i);
}

void InvariantEkf::scalar_update(const std::array<int, 4>& index, const std::array<double, 4>& coef, double r0,
                                 double var) {
  // Linearised at the tick's start: the innovation less what the
  // corrections so far explain. P h, h P h^T + var, then the gain.
  double r = r0;
  ph_.setZero(n_);
  for (std::size_t j = 0; j < index.size(); ++j) {
    if (index[j] < 0) continue;
    r -= coef[j] * xi_[index[j]];
    ph_.noalias() += coef[j] * P_.col(index[j]);
  }
  double s = var;
  for (std::size_t j = 0; j < index.size(); ++j)
    if (index[j] >= 0) s += coef[j] * ph_[index[j]];
  if (!(s > 0) || !std::isfinite(r)) return;
  xi_.noalias() += ph_ * (r / s);
  P_.noalias() -= (ph_ / s) * ph_.transpose();
}

void InvariantEkf::measure_foot(int i, const Vec3& r_body, double sigma) {
  const auto k = static_cast<std::size_t>(i);
  if (!standing_[k]) return;
  // R_hat y - (d_hat - p_hat) = xi_d - xi_p; an isotropic noise stays
  // isotropic when rotated, so the three rows are independent.
  const Vec3 innovation = rotation_ * r_body - (feet_[k] - position_);
  const int f = foot_index(i);
  for (int c = 0; c < 3; ++c) scalar_update({f + c, P + c, -1, -1}, {1.0, -1.0, 0, 0}, innovation[c], sigma * sigma);
}

void InvariantEkf::measure_foot_height(int i, double height, double sigma) {
  const auto k = static_cast<std::size_t>(i);
  if (!standing_[k]) return;
  // d = exp(xi) d_hat: d_z = d_hat_z + (xi_R x d_hat)_z + xi_dz.
  const Vec3& d = feet_[k];
  const int f = foot_index(i);
  scalar_update({R, R + 1, f + 2, -1}, {d.y(), -d.x(), 1.0, 0}, height - d.z(), sigma * sigma);
}

void InvariantEkf::measure_body_velocity(const Vec3& v_body, double sigma) {
  // R^T v = R_hat^T (v_hat + xi_v): the innovation R_hat y - v_hat = xi_v.
  const Vec3 innovation = rotation_ * v_body - velocity_;
  for (int c = 0; c < 3; ++c) scalar_update({V + c, -1, -1, -1}, {1.0, 0, 0, 0}, innovation[c], sigma * sigma);
}

void InvariantEkf::measure_orientation(const Mat3& rotation, double sigma) {
  // R = exp(xi_R) R_hat: xi_R = log(R R_hat^T).
  const Vec3 innovation = so3::log(rotation * rotation_.transpose());
  for (int c = 0; c < 3; ++c) scalar_update({R + c, -1, -1, -1}, {1.0, 0, 0, 0}, innovation[c], sigma * sigma);
}

void InvariantEkf::turn_heading(double angle, double sigma) {
  const Mat3 turn = Eigen::AngleAxisd(angle, Vec3::UnitZ()).toRotationMatrix();
  rotation_ = so3::orthonormalize(turn * rotation_);
  velocity_ = turn * velocity_;
  for (int i = 0; i < legs_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (standing_[k]) feet_[k] = position_ + turn * (feet_[k] - position_);
  }
  // A heading error psi about the trunk, in the right-invariant error:
  // xi_R = psi z, xi_v = 0 (the velocity turns with it), xi_p = xi_d =
  // [p]x z psi (exp(xi) turns about the world's origin; this puts the trunk
  // back). Its old correlations go; sigma^2 g g^T comes in.
  Vector g = Vector::Zero(n_);
  g[R + 2] = 1;
  const Vec3 about = so3::hat(position_) * Vec3::UnitZ();
  g.segment<3>(P) = about;
  for (int i = 0; i < legs_; ++i)
    if (standing_[static_cast<std::size_t>(i)]) g.segment<3>(foot_index(i)) = about;
  // The error without its turn about the trunk is eta = (I - g e^T) xi (e:
  // the heading's unit vector, e^T g = 1, so eta has no heading); then
  // P <- cov(eta) + sigma^2 g g^T
  //    = P - g (Pe)^T - (Pe) g^T + (e^T P e + sigma^2) g g^T.
  ph_ = P_.col(R + 2);
  const double heading = ph_[R + 2];
  M_.noalias() = g * ph_.transpose();
  P_ -= M_;
  P_ -= M_.transpose();
  P_.noalias() += (heading + sigma * sigma) * g * g.transpose();
}

void InvariantEkf::apply() {
  if (!xi_.allFinite()) {  // nothing is folded in that is not a number
    xi_.setZero(n_);
    return;
  }
  const Vec3 phi = xi_.segment<3>(R);
  const Mat3 e = so3::exp(phi), j = so3::right_jacobian(-phi);  // the left Jacobian
  rotation_ = so3::orthonormalize(e * rotation_);
  velocity_ = e * velocity_ + j * xi_.segment<3>(V);
  position_ = e * position_ + j * xi_.segment<3>(P);
  for (int i = 0; i < legs_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (standing_[k]) feet_[k] = e * feet_[k] + j * xi_.segment<3>(foot_index(i));
  }
  gyro_bias_ += xi_.segment<3>(gyro_bias_index());
  accel_bias_ += xi_.segment<3>(accel_bias_index());
  xi_.setZero(n_);
  // Kept symmetric against rounding.
  M_ = P_.transpose();
  P_ = 0.5 * (P_ + M_);
}

}  // namespace legged
