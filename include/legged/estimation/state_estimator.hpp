/// @file
/// State estimation: what the robot's sensors (legged::SensorReadings) say
/// of the trunk and the feet, as the Measurement the controller takes.
///
/// legged::StateEstimator is the interface (write your own, or use a
/// simulator's truth); legged::LegKinematicEstimator is the stock one. It
/// runs one of two filters on the same sensor handling (fault and staleness
/// checks, the IMU's lever arm, the legs' kinematics with rolling feet, the
/// slip gate, the delay's prediction), chosen by its settings' `filter`:
///
/// EstimatorFilter::complementary (the default), in the spirit of MIT
/// Cheetah 3's position-velocity estimator (Bledt et al. 2018):
///  - orientation by a complementary filter on SO(3) (Mahony et al. 2008):
///    the gyro integrated, its bias and the roll and pitch corrected towards
///    the accelerometer's gravity direction while the trunk is not
///    accelerating hard (yaw is the gyro's alone), or the IMU's own
///    orientation where it gives one;
///  - trunk position and velocity and the feet by a linear Kalman filter:
///    the IMU's acceleration (rotated to the world, gravity removed) drives
///    the prediction; each foot the schedule and the contact sensor agree is
///    down is measured by the leg's kinematics (its position relative to
///    the trunk, its velocity zero, its height the ground's); a swinging
///    foot drifts freely; a stance foot whose kinematic velocity disagrees
///    with the estimate by more than slip_speed is taken to slip and is left
///    out that tick.
///
/// EstimatorFilter::invariant_ekf: the contact-aided right-invariant EKF of
/// Hartley et al. 2020 (legged::InvariantEkf): orientation, velocity,
/// position, the standing feet and both IMU biases in one filter, the IMU
/// propagating, each standing foot's kinematics (position, the trunk's
/// velocity) and height correcting. docs/results.md ("Estimation") measures
/// one against the other.
///
/// Each tick is bounded work on fixed-size storage: no allocation.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "legged/control/io.hpp"
#include "legged/estimation/invariant_ekf.hpp"
#include "legged/estimation/sensors.hpp"
#include "legged/model/contact.hpp"
#include "legged/model/leg_kinematics.hpp"
#include "legged/model/robot_model.hpp"

namespace legged {

/// What went wrong with a tick's readings (the estimator then falls back).
enum class EstimatorFault : std::uint8_t {
  none,                 ///< every reading used
  imu_not_finite,       ///< a NaN or infinite IMU sample: the attitude and velocity coast on the last good one
  imu_stale,            ///< the IMU's timestamp did not advance for longer than stale_time: coasting
  encoders_not_finite,  ///< a NaN or infinite joint sample: the legs are not used, the last good angles are passed on
  encoders_stale,       ///< the encoders' timestamp did not advance for longer than stale_time
  lost,                 ///< a fault lasted longer than lost_time: the estimate is not trusted (Measurement not finite)
};

/// "none", "imu_not_finite", ...
const char* to_string(EstimatorFault f);

/// What the last update found.
struct EstimatorStatus {
  EstimatorFault fault = EstimatorFault::none;  ///< the worst fault of the tick
  double fault_time = 0;                        ///< s the current fault has lasted (0: none)
  std::array<bool, max_legs> trusted{};         ///< legs measured as standing this tick
  std::array<bool, max_legs> slipping{};        ///< stance legs left out as slipping this tick
  Vec3 gyro_bias = Vec3::Zero();                ///< the attitude filter's gyro bias estimate (body frame), rad/s
};

/// The interface: sensor readings and the contact the controller schedules
/// in, the controller's Measurement out.
class StateEstimator {
 public:
  virtual ~StateEstimator() = default;
  /// Starts (again) from a known state: the trunk's pose, velocity and feet.
  virtual void reset(const BodyState& initial, double time) = 0;
  /// One tick. `scheduled` is the contact mode the controller executes (the
  /// legs it expects down). Fills `out` (time, body, joints, contacts).
  virtual const EstimatorStatus& update(const SensorReadings& readings, const ContactMode& scheduled,
                                        Measurement& out) = 0;
};

/// Which filter the stock estimator runs (see this file's description).
enum class EstimatorFilter : std::uint8_t {
  complementary,  ///< a complementary attitude filter and a linear Kalman filter of position, velocity and feet
  invariant_ekf,  ///< one contact-aided right-invariant EKF of all of it (Hartley et al. 2020)
};

/// "complementary", "invariant_ekf".
const char* to_string(EstimatorFilter f);
/// The filter of that name ("complementary", "invariant_ekf"; "invariant-ekf"
/// too); throws SettingsError naming LegKinematicEstimatorSettings::filter
/// and the choices otherwise.
EstimatorFilter estimator_filter_named(const std::string& name);

/// The stock estimator's settings; every noise is a standard deviation.
struct LegKinematicEstimatorSettings {
  EstimatorFilter filter = EstimatorFilter::complementary;  ///< the filter (see this file's description)
  ImuMount imu;                                             ///< where the IMU sits on the trunk
  double ground_height = 0;                                 ///< m, the height of the ground stance feet stand on
  double attitude_gain = 2.0;  ///< 1/s, the complementary filter's pull towards the accelerometer
  double bias_gain = 0.05;     ///< 1/s^2, its gyro bias integrator
  /// The accelerometer corrects the attitude only while its magnitude is
  /// within this fraction of g (a trunk accelerating harder is not measuring
  /// gravity).
  double gravity_window = 0.15;
  /// s, the low-pass time constant of the trunk acceleration (from the
  /// velocity estimate) taken out of the accelerometer's reading before it
  /// corrects the attitude.
  double accel_filter_time = 0.02;
  double accel_noise = 0.3;                ///< m/s^2 (per sqrt(s) of prediction), the acceleration's
  double position_noise = 1e-3;            ///< m/sqrt(s), the trunk position's process noise
  double stance_foot_noise = 2e-3;         ///< m/sqrt(s), a standing foot's drift
  double swing_foot_noise = 10.0;          ///< m/sqrt(s), a foot in the air: free
  double kinematic_noise = 5e-3;           ///< m, a foot's position relative to the trunk by the leg's kinematics
  double kinematic_velocity_noise = 0.05;  ///< m/s, the trunk's velocity from a standing foot's kinematics
  double foot_height_noise = 5e-3;         ///< m, a standing foot's height (the ground's)
  double slip_speed = 0.3;                 ///< m/s: a standing foot whose velocity reading disagrees by more slips
  /// s: when every standing foot disagrees, the prediction is trusted this
  /// long; after it, the feet's median velocity is taken as the reference.
  double disagree_time = 0.05;
  double stale_time = 0.01;  ///< s a sensor's timestamp may stand still before it is stale
  double lost_time = 0.1;    ///< s of faults before the estimate is given up
  /// Carry the estimate (made at the samples' instants) on to the tick's
  /// time by the last rates: the sensors' delay is not passed on.
  bool predict_delay = true;
  // The invariant EKF's own (it shares accel_noise, stance_foot_noise as
  // the feet's drift, kinematic_noise, kinematic_velocity_noise and
  // foot_height_noise with the complementary filter).
  double gyro_noise = 1e-3;         ///< rad/s per sqrt(Hz), invariant_ekf: the gyro's white noise
  double gyro_bias_noise = 1e-4;    ///< rad/s per sqrt(s), invariant_ekf: the gyro bias's random walk
  double accel_bias_noise = 1e-3;   ///< m/s^2 per sqrt(s), invariant_ekf: the accelerometer bias's random walk
  double orientation_noise = 0.01;  ///< rad, invariant_ekf: an IMU's own orientation, where it gives one
  /// s, invariant_ekf: a foot joins the filter once it has stood this long
  /// (its touchdown's slide and bounce left out; see docs/design-notes.md,
  /// "Estimation").
  double touchdown_time = 0.005;
  /// Throws SettingsError naming the field.
  void validate() const;
};

/// The stock estimator (see this file's description).
class LegKinematicEstimator final : public StateEstimator {
 public:
  /// Throws SettingsError naming the field for bad settings.
  LegKinematicEstimator(const RobotModel& robot, const LegKinematicEstimatorSettings& settings);
  void reset(const BodyState& initial, double time) override;
  const EstimatorStatus& update(const SensorReadings& readings, const ContactMode& scheduled,
                                Measurement& out) override;

  /// The estimate after the last update.
  [[nodiscard]] const BodyState& estimate() const noexcept { return body_; }
  /// The invariant EKF (its state and covariance; in use where the settings' filter says so).
  [[nodiscard]] const InvariantEkf& invariant_ekf() const noexcept { return ekf_; }
  /// The settings in use.
  [[nodiscard]] const LegKinematicEstimatorSettings& settings() const noexcept { return settings_; }

 private:
  static constexpr int max_states = 6 + 3 * max_legs;
  using StateVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, max_states, 1>;
  using Covariance = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, max_states, max_states>;

  // The tick's IMU sample (false, and `fault`, when it cannot be used).
  bool read_imu(const ImuReading& imu, double dt, bool ekf, EstimatorFault& fault);
  // The tick's encoder sample into q_, qdot_ (false, and `fault`, when it cannot be used).
  bool read_encoders(const EncoderReading& joints, double dt, EstimatorFault& fault);
  void update_attitude(const Vec3& gyro_body, const Vec3& accel_body, double dt);
  // `rolling`: each standing foot's contact point velocity (a round foot rolls).
  void predict(const Vec3& accel_world, double dt, const std::array<bool, max_legs>& standing,
               const std::array<Vec3, max_legs>& rolling);
  // The complementary filter's Kalman filter: the prediction, then each
  // leg's kinematics (`standing`: the legs measured as down).
  void update_kalman(double dt, const std::array<bool, max_legs>& standing, const std::array<Vec3, max_legs>& rolling,
                     const std::array<Vec3, max_legs>& rel, const std::array<Vec3, max_legs>& v_from, bool legs_ok);
  // The invariant EKF's tick: propagation, then the standing legs
  // (`centre`: each foot's centre from the CoM, body frame).
  void update_invariant_ekf(const ImuReading& imu, bool imu_ok, bool legs_ok, double dt,
                            const std::array<bool, max_legs>& standing, const std::array<Vec3, max_legs>& centre,
                            const std::array<Vec3, max_legs>& rolling, const std::array<Vec3, max_legs>& v_from);
  // One scalar measurement y = x[a] - x[b] (b < 0: y = x[a]) with variance r.
  void correct(int a, int b, double y, double r);
  void publish(const SensorReadings& readings, Measurement& out) const;

  RobotModel robot_;
  LegKinematicEstimatorSettings settings_;
  std::array<LegKinematics, max_legs> legs_{};  // each leg's own (ab/ad offset, knee direction)
  int n_ = 0;                                   // states: p (3), v (3), feet (3 each)
  StateVector x_;
  Covariance P_;
  Mat3 rotation_ = Mat3::Identity();
  Vec3 gyro_bias_ = Vec3::Zero();
  Vec3 omega_ = Vec3::Zero();  // body frame, bias removed
  BodyState body_;
  EstimatorStatus status_;
  double imu_time_ = 0, joints_time_ = 0, now_ = 0;
  double imu_still_ = 0, joints_still_ = 0;  // s each timestamp has not advanced
  bool started_ = false;
  std::array<Vec3, max_legs> q_{}, qdot_{};  // the last good joints
  Vec3 accel_world_ = Vec3::Zero();
  Vec3 linear_accel_ = Vec3::Zero();    // world, the trunk's acceleration from the velocity estimate, low-passed
  Vec3 specific_force_ = Vec3::Zero();  // world, the accelerometer's specific force at the CoM, low-passed alike
  double disagreeing_ = 0;              // s every standing foot has disagreed with the estimate
  // The body rate's derivative, differenced between IMU samples (the lever
  // arm's tangential part), and the sample it was differenced from.
  Vec3 omega_dot_ = Vec3::Zero(), last_gyro_ = Vec3::Zero();
  double last_gyro_time_ = 0;
  bool has_last_gyro_ = false;
  // The invariant EKF, and the last good IMU sample it is propagated with
  // (body frame: the gyro, the specific force at the CoM).
  InvariantEkf ekf_;
  InvariantEkfNoise ekf_noise_;
  Vec3 ekf_gyro_ = Vec3::Zero(), ekf_force_ = Vec3::Zero();
  bool heading_measured_ = false;            // an IMU's own orientation has set the EKF's heading
  double orientation_time_ = 0;              // the last IMU orientation sample fused (invariant_ekf)
  std::array<double, max_legs> down_for_{};  // s each foot has stood (invariant_ekf)
};

}  // namespace legged
