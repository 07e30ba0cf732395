// Simulated sensors: the simulator's true state as a robot's sensors would
// report it (legged::SensorReadings): an IMU on the trunk, the joint
// encoders and the foot contact switches, each with white noise, a bias that
// random-walks, quantisation, a delay and a sample rate, seeded (the same
// seed, the same readings). Noise densities follow the convention of
// datasheets and Kalibr: a white noise of density d (unit/sqrt(Hz)) sampled
// at rate f has a standard deviation d sqrt(f); a bias random walk of b
// (unit/sqrt(s)) moves by b sqrt(dt) a sample.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "legged/control/io.hpp"
#include "legged/estimation/sensors.hpp"
#include "legged/model/robot_model.hpp"

namespace sim {

// One channel's errors (per axis, the same for the three axes of a vector).
struct ChannelNoise {
  double density = 0;       // white noise density, unit/sqrt(Hz)
  double bias_walk = 0;     // bias random walk, unit/sqrt(s)
  double bias_initial = 0;  // standard deviation of the bias at start (a turn-on offset), unit
  double quantum = 0;       // resolution (one LSB), unit (0: none)
};

struct ImuSensorSettings {
  double rate = 1000;      // Hz, samples a second
  double delay = 0;        // s, from the instant measured to the reading's availability
  ChannelNoise gyro;       // rad/s
  ChannelNoise accel;      // m/s^2
  legged::ImuMount mount;  // where it sits on the trunk
};

struct EncoderSensorSettings {
  double rate = 1000;     // Hz
  double delay = 0;       // s
  ChannelNoise angle;     // rad, at the joint
  ChannelNoise velocity;  // rad/s, at the joint
};

struct ContactSensorSettings {
  bool present = true;  // the feet have contact switches (false: has_contact is false)
  double delay = 0;     // s
};

struct SensorSettings {
  ImuSensorSettings imu;
  EncoderSensorSettings joints;
  ContactSensorSettings feet;
  std::uint64_t seed = 1;

  // Perfect sensors: no noise, no delay, every tick.
  static SensorSettings ideal();
  // The defaults, from named parts' datasheets (docs/design-notes.md,
  // "Estimation"): a Bosch BMI088 IMU and 14-bit joint encoders.
  static SensorSettings datasheet();
  // Throws legged::SettingsError naming the field (SensorSettings::imu.rate, ...).
  void validate() const;
};

// The [sensors] section of an INI file (the robot's config may carry it:
// RobotModel ignores the section) over `settings`: each key it gives
// replaces that field, the rest stay. Keys (SI units: s, Hz, rad, m):
//   imu_rate, imu_delay, imu_position (x y z, body frame from the CoM),
//   imu_rpy (roll pitch yaw of the IMU's axes in the body, rad),
//   gyro_density, gyro_bias_walk, gyro_bias_initial, gyro_quantum (rad/s),
//   accel_density, accel_bias_walk, accel_bias_initial, accel_quantum (m/s^2),
//   joint_rate, joint_delay, angle_density, angle_bias_walk,
//   angle_bias_initial, angle_quantum (rad), velocity_density,
//   velocity_bias_walk, velocity_bias_initial, velocity_quantum (rad/s),
//   contact (true | false), contact_delay, seed.
// Throws legged::ConfigError naming the file and the key (sensors.<key>);
// a file without the section changes nothing.
void read_sensor_config(const std::string& path, SensorSettings& settings);
// The same from an INI's text (`source` names it in the errors).
void read_sensor_config_text(const std::string& text, const std::string& source, SensorSettings& settings);

class SimulatedSensors {
 public:
  static constexpr std::size_t history = 256;  // samples kept for the delays (at 1 kHz, 0.256 s)

  SimulatedSensors(const legged::RobotModel& robot, const SensorSettings& settings);

  // The readings available at truth.time, given the simulator's true state
  // then (its trunk acceleration is taken from the change of its velocity
  // since the last call). Call once a tick, with time going forward.
  // `model_gyro`/`model_accel` (both or neither): the engine's own IMU's
  // noise-free reading in the IMU's axes (Simulation::imu(), with the
  // settings' mount set to the model's), in place of the one derived from
  // the true state; the noise, rate and delay are the settings' still.
  void read(const legged::Measurement& truth, legged::SensorReadings& out, const legged::Vec3* model_gyro = nullptr,
            const legged::Vec3* model_accel = nullptr);

  [[nodiscard]] const SensorSettings& settings() const noexcept { return settings_; }

 private:
  template <class Sample>
  struct Delayed {
    std::array<Sample, history> ring{};
    std::size_t count = 0;  // samples pushed
    double next = 0;        // s, the next sample's instant (the rate)
    void push(const Sample& s) { ring[count++ % history] = s; }
    // The newest sample taken at or before `t`; false if none.
    [[nodiscard]] bool at(double t, Sample& out) const;
  };

  double gaussian(double sd);
  legged::Vec3 noisy(const legged::Vec3& v, const ChannelNoise& n, legged::Vec3& bias, double rate, double dt);

  legged::RobotModel robot_;
  SensorSettings settings_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  legged::Vec3 gyro_bias_, accel_bias_;
  std::array<legged::Vec3, legged::max_legs> angle_bias_{}, velocity_bias_{};
  bool started_ = false;
  double last_time_ = 0;
  legged::Vec3 last_velocity_ = legged::Vec3::Zero(), last_omega_ = legged::Vec3::Zero();
  Delayed<legged::ImuReading> imu_;
  Delayed<legged::EncoderReading> joints_;
  Delayed<legged::ContactReading> feet_;
};

}  // namespace sim
