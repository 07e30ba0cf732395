/// @file
/// What a robot's sensors say in one tick, each reading with its own
/// timestamp: an IMU on the trunk (gyro, accelerometer, optionally its own
/// orientation), the joint encoders (angles and rates) and, if the robot has
/// them, foot contact switches or force sensors. A real robot fills these
/// from its drivers; the simulator from its true state through a sensor
/// model (noise, bias, quantisation, delay, rate). legged::StateEstimator
/// turns them into the Measurement the controller takes.
#pragma once

#include <array>

#include "legged/model/robot_model.hpp"
#include "legged/model/state.hpp"

namespace legged {

/// Where the IMU sits on the trunk.
struct ImuMount {
  Vec3 position = Vec3::Zero();      ///< the IMU's origin in the body frame (from the CoM), m
  Mat3 rotation = Mat3::Identity();  ///< the IMU's axes in the body frame (body from IMU)
};

/// One IMU sample, in the IMU's own axes.
struct ImuReading {
  double time = 0;           ///< s, when it was sampled
  Vec3 gyro = Vec3::Zero();  ///< angular velocity, rad/s
  /// Specific force (what an accelerometer measures: acceleration minus
  /// gravity, so +g up at rest), m/s^2.
  Vec3 accel = Vec3::Zero();
  bool has_orientation = false;         ///< `orientation` holds the IMU's own attitude estimate
  Mat3 orientation = Mat3::Identity();  ///< world from IMU, when has_orientation
};

/// One sample of every joint encoder, in the library's joint order (per
/// leg: hip ab/adduction, hip flexion, knee) and sign convention: a robot's
/// own order, signs and zero offsets are mapped before (a joint map).
struct EncoderReading {
  double time = 0;                                   ///< s, when it was sampled
  std::array<Vec3, max_legs> q = zero_vectors();     ///< joint angles, rad
  std::array<Vec3, max_legs> qdot = zero_vectors();  ///< joint rates, rad/s

  /// max_legs zero vectors.
  static std::array<Vec3, max_legs> zero_vectors() {
    std::array<Vec3, max_legs> a;
    a.fill(Vec3::Zero());
    return a;
  }
};

/// Foot contact sensing, if the robot has any.
struct ContactReading {
  double time = 0;                       ///< s, when it was sampled
  bool has_contact = false;              ///< `contact` holds measured contacts
  std::array<bool, max_legs> contact{};  ///< the foot touches the ground
};

/// Everything the sensors said since the last tick (the latest sample of each).
struct SensorReadings {
  double time = 0;        ///< s, the tick's instant (the robot's clock now; each sample may be older)
  ImuReading imu;         ///< the trunk's IMU
  EncoderReading joints;  ///< the joint encoders
  ContactReading feet;    ///< the foot contact sensors, if any
};

}  // namespace legged
