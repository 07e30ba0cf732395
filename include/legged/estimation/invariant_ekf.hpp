/// @file
/// The contact-aided right-invariant extended Kalman filter of Hartley et
/// al. (2020), as a building block: the trunk's orientation, velocity and
/// position and each standing foot's position form one element of the Lie
/// group SE_{2+K}(3), with the IMU's gyro and accelerometer biases beside
/// it. The IMU propagates it; the legs' kinematics correct it.
///
/// The error is right-invariant: the truth is exp(xi) times the estimate.
/// With this choice the error's dynamics do not depend on the estimate's
/// orientation, and a foot's position measured in the body frame,
/// R^T (d - p), has an innovation R_hat y - (d_hat - p_hat) = xi_d - xi_p
/// whose Jacobian is constant: the filter's linearisation does not depend
/// on the orientation it estimates, where an EKF on roll and pitch does.
///
/// legged::LegKinematicEstimator drives it when its settings say
/// `filter = EstimatorFilter::invariant_ekf`; any other estimator may too.
/// Each call is bounded work on fixed-size storage: no allocation.
#pragma once

#include <array>

#include <Eigen/Core>

#include "legged/model/robot_model.hpp"
#include "legged/model/state.hpp"

namespace legged {

/// The filter's continuous-time noises (standard deviations).
struct InvariantEkfNoise {
  double gyro = 1e-3;        ///< rad/s per sqrt(Hz): the gyro's white noise
  double accel = 0.3;        ///< m/s^2 per sqrt(Hz): the accelerometer's (and the model's) white noise
  double gyro_bias = 1e-4;   ///< rad/s per sqrt(s): the gyro bias's random walk
  double accel_bias = 1e-3;  ///< m/s^2 per sqrt(s): the accelerometer bias's random walk
  double contact = 2e-3;     ///< m per sqrt(s): a standing foot's drift on the ground
};

/// The filter (see this file's description).
class InvariantEkf {
 public:
  /// Error states: orientation, velocity, position, a foot each, the two biases.
  static constexpr int max_states = 15 + 3 * max_legs;
  /// The error's covariance: fixed-size storage, `states()` square.
  using Covariance = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, max_states, max_states>;

  /// Starts from a trunk pose and velocity with the given standard
  /// deviations (the orientation's about the world's x and y axes, and
  /// about z, rad; m/s; m; the biases, starting at zero, rad/s and m/s^2).
  /// No foot stands until place_foot.
  void reset(int legs, const Mat3& rotation, const Vec3& velocity, const Vec3& position, double sigma_tilt,
             double sigma_yaw, double sigma_velocity, double sigma_position, double sigma_gyro_bias,
             double sigma_accel_bias);

  /// The IMU's step over dt: body-frame gyro (rad/s) and specific force
  /// (m/s^2) at the CoM, gravity (m/s^2, > 0, along -z), the standing feet
  /// and the world velocity of each (a round foot rolls; zero for a point).
  void propagate(const Vec3& gyro, const Vec3& specific_force, double gravity, double dt,
                 const std::array<Vec3, max_legs>& foot_rate, const InvariantEkfNoise& noise);

  /// Foot i touches down: it stands at p + R r (r: the foot from the CoM in
  /// the body frame, measured with standard deviation sigma), its error that
  /// of the position plus the measurement's.
  void place_foot(int i, const Vec3& r_body, double sigma);
  /// Foot i lifts (or slips): it leaves the filter.
  void lift_foot(int i);
  /// Whether foot i is in the filter.
  [[nodiscard]] bool standing(int i) const { return standing_[static_cast<std::size_t>(i)]; }

  /// The measurements of one tick, each linearised at the estimate the tick
  /// started from; apply() folds them into the estimate.
  /// Foot i seen from the trunk: R^T (d_i - p) = r_body, sigma in m.
  void measure_foot(int i, const Vec3& r_body, double sigma);
  /// Foot i's height in the world (the ground under it), sigma in m.
  void measure_foot_height(int i, double height, double sigma);
  /// The trunk's velocity in the body frame (a standing foot's kinematics), sigma in m/s.
  void measure_body_velocity(const Vec3& v_body, double sigma);
  /// The trunk's orientation (world from body), sigma in rad.
  void measure_orientation(const Mat3& rotation, double sigma);
  /// Turns the estimate about the world's vertical through the trunk by
  /// `angle` (rad): orientation, velocity and the feet about the trunk's
  /// position, which stays. The heading's uncertainty is then sigma (rad),
  /// as a turn about the trunk (its correlations with the other states are
  /// that turn's). For a heading reference (an IMU's own orientation) to
  /// set the heading, which the filter's start only defined.
  void turn_heading(double angle, double sigma);
  /// Applies the tick's measurements: X <- exp(xi) X, biases += their part.
  void apply();

  [[nodiscard]] const Mat3& rotation() const noexcept { return rotation_; }                   ///< world from body
  [[nodiscard]] const Vec3& velocity() const noexcept { return velocity_; }                   ///< world, m/s
  [[nodiscard]] const Vec3& position() const noexcept { return position_; }                   ///< world, m
  [[nodiscard]] const Vec3& foot(int i) const { return feet_[static_cast<std::size_t>(i)]; }  ///< world, m
  [[nodiscard]] const Vec3& gyro_bias() const noexcept { return gyro_bias_; }                 ///< body, rad/s
  [[nodiscard]] const Vec3& accel_bias() const noexcept { return accel_bias_; }               ///< body, m/s^2
  /// The error's covariance (orientation, velocity, position, feet, gyro bias, accel bias).
  [[nodiscard]] const Covariance& covariance() const noexcept { return P_; }
  /// States in use: 15 + 3 legs.
  [[nodiscard]] int states() const noexcept { return n_; }

 private:
  using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, max_states, 1>;
  static constexpr int R = 0, V = 3, P = 6, D = 9;
  [[nodiscard]] int foot_index(int i) const { return D + 3 * i; }
  [[nodiscard]] int gyro_bias_index() const { return D + 3 * legs_; }
  [[nodiscard]] int accel_bias_index() const { return D + 3 * legs_ + 3; }
  // One scalar measurement: innovation r0 at the tick's start, Jacobian row h
  // (up to four entries, index < 0 unused), variance var.
  void scalar_update(const std::array<int, 4>& index, const std::array<double, 4>& coef, double r0, double var);
  // Foot i's rows and columns: zero, diagonal one (not in the filter).
  void clear_foot(int i);

  int legs_ = 0, n_ = 15;
  Mat3 rotation_ = Mat3::Identity();
  Vec3 velocity_ = Vec3::Zero(), position_ = Vec3::Zero();
  std::array<Vec3, max_legs> feet_{};
  std::array<bool, max_legs> standing_{};
  Vec3 gyro_bias_ = Vec3::Zero(), accel_bias_ = Vec3::Zero();
  Covariance P_, M_;  // M_: workspace of the propagation
  Vector xi_;         // the tick's accumulated correction
  Vector ph_;         // workspace: P h
};

}  // namespace legged
