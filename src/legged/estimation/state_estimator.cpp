#include "legged/estimation/state_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "legged/model/names.hpp"
#include "legged/model/settings_error.hpp"
#include "legged/model/so3.hpp"

namespace legged {
namespace {
bool finite(const ImuReading& r) {
  return std::isfinite(r.time) && r.gyro.allFinite() && r.accel.allFinite() &&
         (!r.has_orientation || r.orientation.allFinite());
}
bool finite(const EncoderReading& r, int legs) {
  bool ok = std::isfinite(r.time);
  for (int i = 0; i < legs; ++i)
    ok = ok && r.q[static_cast<std::size_t>(i)].allFinite() && r.qdot[static_cast<std::size_t>(i)].allFinite();
  return ok;
}
// Each foot by its leg's kinematics (angles q, rates qdot, the trunk's
// rotation and body rate omega): its centre from the CoM in the body frame,
// its contact point relative to the CoM (world axes), the trunk velocity
// it implies if it stands still, and its rolling: the contact point's
// velocity as the round foot rolls.
void leg_odometry(const RobotModel& robot, const std::array<LegKinematics, max_legs>& kinematics, const Mat3& rotation,
                  const Vec3& omega, const std::array<Vec3, max_legs>& q_legs,
                  const std::array<Vec3, max_legs>& qdot_legs, std::array<Vec3, max_legs>& centre,
                  std::array<Vec3, max_legs>& rel, std::array<Vec3, max_legs>& v_from,
                  std::array<Vec3, max_legs>& rolling) {
  const Vec3 omega_world = rotation * omega;
  for (int i = 0; i < robot.leg_count(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    centre[k] = robot.legs[k].abad_axis() + kinematics[k].foot(q_legs[k]);
    const Vec3& r_body = centre[k];
    rel[k] = rotation * r_body - Vec3(0, 0, robot.foot_radius);
    const Vec3 rel_rate =
        omega_world.cross(rotation * r_body) + rotation * (kinematics[k].jacobian(q_legs[k]) * qdot_legs[k]);
    // A round foot rolls with its shank: its centre moves at w_shank x (r z)
    // over a contact point at rest (measured in ODE: taking the centre for
    // still under-read the trunk's speed by ~0.04 m/s at 0.5 m/s, 6 % of the
    // path in drift). The shank turns with the ab/ad joint about x and with
    // the hip and knee about the ab/ad-rotated y axis.
    const Vec3& q = q_legs[k];
    const Vec3& qd = qdot_legs[k];
    const Vec3 shank_body = qd.x() * Vec3::UnitX() + (qd.y() + qd.z()) * Vec3(0, std::cos(q.x()), std::sin(q.x()));
    const Vec3 centre_rate = (omega_world + rotation * shank_body).cross(Vec3(0, 0, robot.foot_radius));
    v_from[k] = centre_rate - rel_rate;
    rolling[k] = centre_rate;  // the contact point moves with the centre
  }
}

// The per-axis median of the standing feet's trunk velocities (v_from):
// what the majority of them says.
Vec3 median_of_standing(const std::array<Vec3, max_legs>& v_from, const std::array<bool, max_legs>& standing,
                        int legs) {
  Vec3 reference;
  for (int c = 0; c < 3; ++c) {
    std::array<double, max_legs> values{};
    std::size_t m = 0;
    for (int i = 0; i < legs; ++i)
      if (standing[static_cast<std::size_t>(i)]) values[m++] = v_from[static_cast<std::size_t>(i)][c];
    for (std::size_t a = 1; a < m; ++a)  // insertion sort: at most six values
      for (std::size_t b = a; b > 0 && values[b - 1] > values[b]; --b) std::swap(values[b - 1], values[b]);
    reference[c] = m % 2 ? values[m / 2] : 0.5 * (values[m / 2 - 1] + values[m / 2]);
  }
  return reference;
}
}  // namespace

const char* to_string(EstimatorFault f) {
  switch (f) {
    case EstimatorFault::none:
      return "none";
    case EstimatorFault::imu_not_finite:
      return "imu_not_finite";
    case EstimatorFault::imu_stale:
      return "imu_stale";
    case EstimatorFault::encoders_not_finite:
      return "encoders_not_finite";
    case EstimatorFault::encoders_stale:
      return "encoders_stale";
    case EstimatorFault::lost:
      return "lost";
  }
  return "unknown";
}

namespace {
constexpr EnumNames<EstimatorFilter, 2> filter_names("LegKinematicEstimatorSettings::filter",
                                                     {{{EstimatorFilter::complementary, "complementary"},
                                                       {EstimatorFilter::invariant_ekf, "invariant_ekf"}}});
}  // namespace

const char* to_string(EstimatorFilter f) { return filter_names.name(f); }

EstimatorFilter estimator_filter_named(const std::string& name) {
  // "invariant-ekf": the spelling of a command line's other words, read too.
  return filter_names.parse(name == "invariant-ekf" ? std::string("invariant_ekf") : name);
}

void LegKinematicEstimatorSettings::validate() const {
  const auto positive = [](double x, double most) { return std::isfinite(x) && x > 0 && x <= most; };
  require(imu.position.allFinite() && imu.position.norm() <= 10, "LegKinematicEstimatorSettings::imu.position",
          "must be finite, within 10 m of the CoM");
  require(imu.rotation.allFinite() && (imu.rotation.transpose() * imu.rotation - Mat3::Identity()).norm() < 1e-6 &&
              imu.rotation.determinant() > 0,
          "LegKinematicEstimatorSettings::imu.rotation", "must be a rotation matrix");
  require(std::isfinite(ground_height) && std::abs(ground_height) <= 1e3,
          "LegKinematicEstimatorSettings::ground_height", "must be a finite number of metres within +-1000");
  require(std::isfinite(attitude_gain) && attitude_gain >= 0 && attitude_gain <= 100,
          "LegKinematicEstimatorSettings::attitude_gain", "must be in [0, 100] 1/s");
  require(std::isfinite(bias_gain) && bias_gain >= 0 && bias_gain <= 100, "LegKinematicEstimatorSettings::bias_gain",
          "must be in [0, 100] 1/s^2");
  require(std::isfinite(gravity_window) && gravity_window > 0 && gravity_window < 1,
          "LegKinematicEstimatorSettings::gravity_window", "must be a fraction of g in (0, 1)");
  require(positive(accel_noise, 100), "LegKinematicEstimatorSettings::accel_noise", "must be in (0, 100] m/s^2");
  require(positive(position_noise, 10), "LegKinematicEstimatorSettings::position_noise",
          "must be in (0, 10] m/sqrt(s)");
  require(positive(stance_foot_noise, 10), "LegKinematicEstimatorSettings::stance_foot_noise",
          "must be in (0, 10] m/sqrt(s)");
  require(positive(swing_foot_noise, 1e3), "LegKinematicEstimatorSettings::swing_foot_noise",
          "must be in (0, 1000] m/sqrt(s)");
  require(positive(kinematic_noise, 1), "LegKinematicEstimatorSettings::kinematic_noise", "must be in (0, 1] m");
  require(positive(kinematic_velocity_noise, 10), "LegKinematicEstimatorSettings::kinematic_velocity_noise",
          "must be in (0, 10] m/s");
  require(positive(foot_height_noise, 1), "LegKinematicEstimatorSettings::foot_height_noise", "must be in (0, 1] m");
  require(positive(slip_speed, 100), "LegKinematicEstimatorSettings::slip_speed", "must be in (0, 100] m/s");
  require(positive(stale_time, 10), "LegKinematicEstimatorSettings::stale_time", "must be in (0, 10] s");
  require(positive(lost_time, 60), "LegKinematicEstimatorSettings::lost_time", "must be in (0, 60] s");
  require(positive(disagree_time, 10), "LegKinematicEstimatorSettings::disagree_time", "must be in (0, 10] s");
  require(positive(accel_filter_time, 10), "LegKinematicEstimatorSettings::accel_filter_time", "must be in (0, 10] s");
  require(filter == EstimatorFilter::complementary || filter == EstimatorFilter::invariant_ekf,
          "LegKinematicEstimatorSettings::filter", "must be complementary or invariant_ekf");
  require(positive(gyro_noise, 10), "LegKinematicEstimatorSettings::gyro_noise",
          "must be in (0, 10] rad/s per sqrt(Hz)");
  require(positive(gyro_bias_noise, 10), "LegKinematicEstimatorSettings::gyro_bias_noise",
          "must be in (0, 10] rad/s per sqrt(s)");
  require(positive(accel_bias_noise, 100), "LegKinematicEstimatorSettings::accel_bias_noise",
          "must be in (0, 100] m/s^2 per sqrt(s)");
  require(positive(orientation_noise, 10), "LegKinematicEstimatorSettings::orientation_noise",
          "must be in (0, 10] rad");
  require(std::isfinite(touchdown_time) && touchdown_time >= 0 && touchdown_time <= 1,
          "LegKinematicEstimatorSettings::touchdown_time", "must be in [0, 1] s");
}

LegKinematicEstimator::LegKinematicEstimator(const RobotModel& robot, const LegKinematicEstimatorSettings& settings)
    : robot_(robot), settings_((settings.validate(), settings)) {
  for (int i = 0; i < robot_.leg_count(); ++i) legs_[static_cast<std::size_t>(i)] = LegKinematics::of(robot_, i);
  reset(standing_state(robot_), 0.0);
}

void LegKinematicEstimator::reset(const BodyState& initial, double time) {
  const int legs = robot_.leg_count();
  n_ = 6 + 3 * legs;
  x_.setZero(n_);
  x_.segment<3>(0) = initial.position;
  x_.segment<3>(3) = initial.velocity;
  for (int i = 0; i < legs; ++i) x_.segment<3>(6 + 3 * i) = initial.feet.col(i);
  // Uncertain enough to be corrected: 10 cm, 1 m/s, 10 cm a foot.
  P_.setZero(n_, n_);
  P_.diagonal().segment<3>(0).setConstant(1e-2);
  P_.diagonal().segment<3>(3).setConstant(1.0);
  P_.diagonal().tail(n_ - 6).setConstant(1e-2);
  rotation_ = initial.rotation;
  omega_ = initial.angular_velocity;
  gyro_bias_.setZero();
  body_ = initial;
  status_ = EstimatorStatus{};
  imu_time_ = joints_time_ = now_ = time;
  imu_still_ = joints_still_ = 0;
  started_ = false;
  q_.fill(Vec3::Zero());
  qdot_.fill(Vec3::Zero());
  accel_world_.setZero();
  linear_accel_.setZero();
  disagreeing_ = 0;
  specific_force_ = Vec3(0, 0, robot_.gravity);
  omega_dot_.setZero();
  last_gyro_.setZero();
  last_gyro_time_ = 0;
  has_last_gyro_ = false;
  // The invariant EKF: as uncertain as the Kalman filter above (10 cm, 1
  // m/s), 0.1 rad of roll and pitch, biases of a consumer IMU's turn-on
  // spread. The heading is the world frame's definition (nothing measures
  // it): 1 mrad. (With 0.1 rad, the first second's corrections turned it
  // by about 1 deg, which the feet then hold: measured, quadruped at 2.5 m/s.)
  ekf_.reset(legs, initial.rotation, initial.velocity, initial.position, 0.1, 1e-3, 1.0, 0.1, 0.005, 0.1);
  ekf_noise_ = {settings_.gyro_noise, settings_.accel_noise, settings_.gyro_bias_noise, settings_.accel_bias_noise,
                settings_.stance_foot_noise};
  ekf_gyro_ = initial.angular_velocity;
  heading_measured_ = false;
  orientation_time_ = 0;
  down_for_.fill(0.0);
  ekf_force_ = initial.rotation.transpose() * Vec3(0, 0, robot_.gravity);
}

void LegKinematicEstimator::update_attitude(const Vec3& gyro_body, const Vec3& accel_body, double dt) {
  // Mahony's complementary filter: e rotates the estimated "up" (the world z
  // axis seen in the body) towards the measured one, while the specific
  // force is about g (the trunk is not accelerating hard).
  Vec3 e = Vec3::Zero();
  const double a = accel_body.norm(), g = robot_.gravity;
  if (a > (1 - settings_.gravity_window) * g && a < (1 + settings_.gravity_window) * g) {
    const Vec3 up_measured = accel_body / a;
    const Vec3 up_estimated = rotation_.transpose() * Vec3::UnitZ();
    e = up_measured.cross(up_estimated);
  }
  gyro_bias_ -= settings_.bias_gain * e * dt;
  omega_ = gyro_body - gyro_bias_;
  rotation_ = rotation_ * so3::exp((omega_ + settings_.attitude_gain * e) * dt);
  Eigen::Quaterniond q(rotation_);
  q.normalize();
  rotation_ = q.toRotationMatrix();
}

void LegKinematicEstimator::predict(const Vec3& accel_world, double dt, const std::array<bool, max_legs>& standing,
                                    const std::array<Vec3, max_legs>& rolling) {
  if (!(dt > 0)) return;
  for (int i = 0; i < robot_.leg_count(); ++i)
    if (standing[static_cast<std::size_t>(i)]) x_.segment<3>(6 + 3 * i) += rolling[static_cast<std::size_t>(i)] * dt;
  x_.segment<3>(0) += x_.segment<3>(3) * dt + 0.5 * accel_world * dt * dt;
  x_.segment<3>(3) += accel_world * dt;
  // P = F P F^T + Q, F = I with dt I from v to p: rows, then columns.
  P_.middleRows<3>(0) += dt * P_.middleRows<3>(3);
  P_.middleCols<3>(0) += dt * P_.middleCols<3>(3);
  P_.diagonal().segment<3>(0).array() += settings_.position_noise * settings_.position_noise * dt;
  P_.diagonal().segment<3>(3).array() += settings_.accel_noise * settings_.accel_noise * dt;
  for (int i = 0; i < robot_.leg_count(); ++i) {
    const double s = standing[static_cast<std::size_t>(i)] ? settings_.stance_foot_noise : settings_.swing_foot_noise;
    P_.diagonal().segment<3>(6 + 3 * i).array() += s * s * dt;
  }
}

void LegKinematicEstimator::correct(int a, int b, double y, double r) {
  const StateVector ph = b < 0 ? StateVector(P_.col(a)) : StateVector(P_.col(a) - P_.col(b));
  const double predicted = b < 0 ? x_[a] : x_[a] - x_[b];
  const double s = (b < 0 ? ph[a] : ph[a] - ph[b]) + r;
  if (!(s > 0)) return;
  x_ += ph * ((y - predicted) / s);
  P_.noalias() -= (ph / s) * ph.transpose();
}

// The IMU's sample: stale or not finite (`fault`, false), else the attitude
// (the complementary filter's; the EKF's propagates in its update) and the
// acceleration that drives the prediction, from the specific force at the CoM.
bool LegKinematicEstimator::read_imu(const ImuReading& imu, double dt, bool ekf, EstimatorFault& fault) {
  bool imu_ok = finite(imu);
  if (!imu_ok) {
    fault = EstimatorFault::imu_not_finite;
  } else {
    // A sample held from an earlier tick (an IMU slower than the tick) is
    // the latest there is; one that has not changed for stale_time is stale.
    imu_still_ = imu.time > imu_time_ ? 0.0 : imu_still_ + dt;
    imu_time_ = std::max(imu_time_, imu.time);
    if (imu_still_ > settings_.stale_time) {
      imu_ok = false;
      fault = EstimatorFault::imu_stale;
    }
  }
  if (imu_ok) {
    const Mat3& r_bi = settings_.imu.rotation;
    const Vec3 gyro_body = r_bi * imu.gyro;
    if (ekf) {
      // The invariant EKF propagates with this sample below; the attitude
      // of the tick's start serves the lever arm and the legs.
      omega_ = gyro_body - ekf_.gyro_bias();
    } else if (imu.has_orientation) {
      rotation_ = imu.orientation * r_bi.transpose();
      omega_ = gyro_body;
    } else {
      // The gravity the accelerometer feels is its specific force less the
      // trunk's own acceleration, both low-passed alike in the world (the
      // latter from the velocity estimate, which the legs' kinematics hold
      // to the truth), so that walking's accelerations do not tilt the
      // attitude.
      update_attitude(gyro_body, rotation_.transpose() * (specific_force_ - linear_accel_), dt);
    }
    // The specific force at the CoM (the IMU's lever arm's centripetal and
    // tangential parts removed: a_imu = a_com + w' x r + w x (w x r)), in
    // the world, gravity added back. w' is the gyro differenced between its
    // samples (held while a slower IMU repeats one).
    const Vec3& lever = settings_.imu.position;
    if (imu.time > last_gyro_time_ || !has_last_gyro_) {
      const double h = imu.time - last_gyro_time_;
      omega_dot_ = has_last_gyro_ && h > 0 && h < 0.1 ? Vec3((gyro_body - last_gyro_) / h) : Vec3(Vec3::Zero());
      last_gyro_ = gyro_body;
      last_gyro_time_ = imu.time;
      has_last_gyro_ = true;
    }
    const Vec3 at_com = r_bi * imu.accel - omega_dot_.cross(lever) - omega_.cross(omega_.cross(lever));
    if (ekf) {
      ekf_gyro_ = gyro_body;
      ekf_force_ = at_com;
      accel_world_ = rotation_ * (at_com - ekf_.accel_bias()) - Vec3(0, 0, robot_.gravity);
    } else {
      accel_world_ = rotation_ * at_com - Vec3(0, 0, robot_.gravity);
    }
  } else if (!ekf) {
    rotation_ = rotation_ * so3::exp(omega_ * dt);  // coast on the last rate and acceleration
  }
  return imu_ok;
}

// The encoders' sample into q_ and qdot_: false (`fault`, unless the IMU's
// came first) when it is not finite or stale.
bool LegKinematicEstimator::read_encoders(const EncoderReading& joints, double dt, EstimatorFault& fault) {
  const int legs = robot_.leg_count();
  bool legs_ok = finite(joints, legs);
  if (!legs_ok) {
    if (fault == EstimatorFault::none) fault = EstimatorFault::encoders_not_finite;
  } else {
    if (joints.time > joints_time_) {
      joints_still_ = 0;
      joints_time_ = joints.time;
    } else {
      joints_still_ += dt;
    }
    if (joints_still_ > settings_.stale_time) {
      legs_ok = false;
      if (fault == EstimatorFault::none) fault = EstimatorFault::encoders_stale;
    } else {
      for (int i = 0; i < legs; ++i) {
        q_[static_cast<std::size_t>(i)] = joints.q[static_cast<std::size_t>(i)];
        qdot_[static_cast<std::size_t>(i)] = joints.qdot[static_cast<std::size_t>(i)];
      }
    }
  }
  return legs_ok;
}

const EstimatorStatus& LegKinematicEstimator::update(const SensorReadings& readings, const ContactMode& scheduled,
                                                     Measurement& out) {
  const int legs = robot_.leg_count();
  const bool ekf = settings_.filter == EstimatorFilter::invariant_ekf;
  const double t = std::isfinite(readings.time) ? readings.time : now_;
  const double dt = started_ && std::isfinite(t) ? std::clamp(t - now_, 0.0, 0.1) : 0.0;
  if (std::isfinite(t) && (!started_ || t > now_)) now_ = t;
  started_ = true;
  EstimatorFault fault = EstimatorFault::none;
  status_.trusted.fill(false);
  status_.slipping.fill(false);

  // The IMU: the attitude, and the acceleration that drives the prediction.
  const bool imu_ok = read_imu(readings.imu, dt, ekf, fault);
  // The encoders.
  const bool legs_ok = read_encoders(readings.joints, dt, fault);

  // Which feet stand: the schedule and the contact sensor agree.
  std::array<bool, max_legs> standing{};
  for (int i = 0; i < legs; ++i) {
    const auto k = static_cast<std::size_t>(i);
    standing[k] = legs_ok && scheduled.stance(i) && (!readings.feet.has_contact || readings.feet.contact[k]);
  }
  std::array<Vec3, max_legs> centre{}, rel{}, v_from{}, rolling{};
  if (legs_ok) leg_odometry(robot_, legs_, rotation_, omega_, q_, qdot_, centre, rel, v_from, rolling);
  // A standing foot that disagrees with the estimate slips. If every one
  // does, the prediction (the accelerometer, which feels a push) is trusted
  // for up to disagree_time; if they go on disagreeing longer (the estimate
  // itself is off), they are judged against their median instead: the
  // majority's velocity. (Judging at once by the median let two feet
  // touching down at speed pull the estimate from 2.5 m/s to 0 in one tick.)
  const Vec3 v_hat = (ekf ? ekf_.velocity() : Vec3(x_.segment<3>(3))) + accel_world_ * dt;  // as predicted below
  int agree = 0, down = 0;
  for (int i = 0; i < legs; ++i)
    if (standing[static_cast<std::size_t>(i)]) {
      ++down;
      agree += (v_from[static_cast<std::size_t>(i)] - v_hat).norm() <= settings_.slip_speed ? 1 : 0;
    }
  Vec3 reference = v_hat;
  disagreeing_ = down > 0 && agree == 0 ? disagreeing_ + dt : 0.0;
  const bool snap = down > 0 && agree == 0 && disagreeing_ > settings_.disagree_time;
  if (snap) reference = median_of_standing(v_from, standing, legs);

  for (int i = 0; i < legs; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (standing[k] && (v_from[k] - reference).norm() > settings_.slip_speed) {
      status_.slipping[k] = true;  // free to move, as a foot in the air
      standing[k] = false;
    }
  }
  if (ekf) {
    update_invariant_ekf(readings.imu, imu_ok, legs_ok, dt, standing, centre, rolling, v_from);
    for (int i = 0; i < legs; ++i) {
      const auto k = static_cast<std::size_t>(i);
      status_.trusted[k] = standing[k] && ekf_.standing(i);
      // The feet from the trunk with the orientation the tick ended with.
      if (legs_ok) rel[k] = rotation_ * centre[k] - Vec3(0, 0, robot_.foot_radius);
    }
  } else {
    update_kalman(dt, standing, rolling, rel, v_from, legs_ok);
  }
  const Vec3 velocity = ekf ? ekf_.velocity() : Vec3(x_.segment<3>(3));

  // The trunk's acceleration, from the estimate's velocity (low-passed).
  if (dt > 0) {
    // (A tick that snaps to the feet's median is a correction of the
    // estimate, not an acceleration of the trunk: its jump is left out.)
    const Vec3 dv = snap ? accel_world_ : Vec3((velocity - body_.velocity) / dt);
    const double k = std::min(1.0, dt / settings_.accel_filter_time);
    linear_accel_ += (dv - linear_accel_) * k;
    specific_force_ += (accel_world_ + Vec3(0, 0, robot_.gravity) - specific_force_) * k;
  }
  // The estimate; the feet where the legs have them now.
  body_.position = ekf ? ekf_.position() : Vec3(x_.segment<3>(0));
  body_.velocity = velocity;
  body_.rotation = rotation_;
  body_.angular_velocity = omega_;
  for (int i = 0; i < legs; ++i)
    body_.feet.col(i) = legs_ok ? Vec3(body_.position + rel[static_cast<std::size_t>(i)])
                        : ekf   ? (ekf_.standing(i) ? Vec3(ekf_.foot(i) - Vec3(0, 0, robot_.foot_radius))
                                                    : Vec3(body_.feet.col(i)))  // the last estimate
                                : Vec3(x_.segment<3>(6 + 3 * i));
  status_.gyro_bias = gyro_bias_;
  status_.fault_time = fault == EstimatorFault::none ? 0.0 : status_.fault_time + dt;
  status_.fault = status_.fault_time > settings_.lost_time ? EstimatorFault::lost : fault;
  publish(readings, out);
  return status_;
}

void LegKinematicEstimator::update_kalman(double dt, const std::array<bool, max_legs>& standing,
                                          const std::array<Vec3, max_legs>& rolling,
                                          const std::array<Vec3, max_legs>& rel,
                                          const std::array<Vec3, max_legs>& v_from, bool legs_ok) {
  const int legs = robot_.leg_count();
  predict(accel_world_, dt, standing, rolling);

  const double rk = settings_.kinematic_noise * settings_.kinematic_noise;
  const double rv = settings_.kinematic_velocity_noise * settings_.kinematic_velocity_noise;
  const double rh = settings_.foot_height_noise * settings_.foot_height_noise;
  for (int i = 0; legs_ok && i < legs; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const int f = 6 + 3 * i;
    for (int c = 0; c < 3; ++c) correct(f + c, c, rel[k][c], rk);
    if (!standing[k]) continue;
    status_.trusted[k] = true;
    for (int c = 0; c < 3; ++c) correct(3 + c, -1, v_from[k][c], rv);
    correct(f + 2, -1, settings_.ground_height, rh);
  }
}

void LegKinematicEstimator::update_invariant_ekf(const ImuReading& imu, bool imu_ok, bool legs_ok, double dt,
                                                 const std::array<bool, max_legs>& standing,
                                                 const std::array<Vec3, max_legs>& centre,
                                                 const std::array<Vec3, max_legs>& rolling,
                                                 const std::array<Vec3, max_legs>& v_from) {
  // The IMU's step (the last good sample while the IMU is faulty: coasting),
  // then each standing foot: one that has stood for touchdown_time (since it
  // touched down or stopped slipping) is placed where the leg puts it; one
  // in the filter already is measured (its position from the trunk, its
  // height, the trunk's velocity it implies). A foot in the air or slipping
  // leaves the filter. Without good encoders the feet are neither measured
  // nor dropped: they hold. (Measured, hexapod, small quadruped and quadruped at
  // 2.5 m/s, 5 seeds each: feet joining at once gave a mean yaw drift of
  // 0.83 deg in 20 s and a velocity RMSE of 0.030 m/s, 5 ms later 0.55 deg
  // and 0.019 m/s; at 0.5 and 1.5 m/s it changed little.)
  ekf_.propagate(ekf_gyro_, ekf_force_, robot_.gravity, dt, rolling, ekf_noise_);
  const double foot_height = settings_.ground_height + robot_.foot_radius;
  for (int i = 0; legs_ok && i < robot_.leg_count(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    down_for_[k] = standing[k] ? down_for_[k] + dt : 0.0;
    // (1 us of slack: the ticks' dt add up to touchdown_time give or take a rounding.)
    if (!standing[k] || down_for_[k] < settings_.touchdown_time - 1e-6) {
      if (ekf_.standing(i)) ekf_.lift_foot(i);
      continue;
    }
    if (!ekf_.standing(i)) {
      ekf_.place_foot(i, centre[k], settings_.kinematic_noise);
      continue;
    }
    ekf_.measure_foot(i, centre[k], settings_.kinematic_noise);
    ekf_.measure_foot_height(i, foot_height, settings_.foot_height_noise);
    ekf_.measure_body_velocity(rotation_.transpose() * v_from[k], settings_.kinematic_velocity_noise);
  }
  if (imu_ok && imu.has_orientation && (!heading_measured_ || imu.time > orientation_time_)) {
    // An IMU that gives its orientation is a heading reference: its first
    // sample turns the estimate to its heading about the trunk (the
    // filter's own heading is only the start's), then each new sample (not
    // one held over ticks) is a measurement.
    const Mat3 measured = imu.orientation * settings_.imu.rotation.transpose();
    if (!heading_measured_) {
      const Mat3 r = ekf_.rotation();
      ekf_.turn_heading(std::atan2(measured(1, 0), measured(0, 0)) - std::atan2(r(1, 0), r(0, 0)),
                        settings_.orientation_noise);
    }
    heading_measured_ = true;
    orientation_time_ = imu.time;
    ekf_.measure_orientation(measured, settings_.orientation_noise);
  }
  ekf_.apply();
  rotation_ = ekf_.rotation();
  gyro_bias_ = ekf_.gyro_bias();
  omega_ = ekf_gyro_ - gyro_bias_;
}

void LegKinematicEstimator::publish(const SensorReadings& readings, Measurement& out) const {
  out.time = now_;  // the tick's clock
  out.body = body_;
  // The samples are older than the tick (a sensor's delay): the estimate is
  // of their instant, carried on to now by the last rates (measured: with 5
  // ms of IMU and encoder delay and no such step the quadruped fell at 1.0
  // m/s).
  const double imu_age = settings_.predict_delay ? std::clamp(now_ - imu_time_, 0.0, settings_.stale_time) : 0.0;
  const double joint_age = settings_.predict_delay ? std::clamp(now_ - joints_time_, 0.0, settings_.stale_time) : 0.0;
  if (imu_age > 0) {
    out.body.position += body_.velocity * imu_age + 0.5 * accel_world_ * imu_age * imu_age;
    out.body.velocity += accel_world_ * imu_age;
    out.body.rotation = body_.rotation * so3::exp(omega_ * imu_age);
  }
  if (status_.fault == EstimatorFault::lost) {
    // Given up: the controller's own fallback for a measurement it cannot use.
    out.body.position.setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  out.q = q_;
  out.qdot = qdot_;
  if (joint_age > 0)
    for (int i = 0; i < robot_.leg_count(); ++i)
      out.q[static_cast<std::size_t>(i)] += qdot_[static_cast<std::size_t>(i)] * joint_age;
  out.has_contact = readings.feet.has_contact;
  out.contact = readings.feet.contact;
}

}  // namespace legged
