#include "sim/sensors.hpp"

#include <Eigen/Geometry>
#include <boost/program_options.hpp>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <utility>

#include "legged/model/settings_error.hpp"

namespace sim {
namespace {
using legged::Vec3;

double quantised(double x, double q) { return q > 0 ? q * std::round(x / q) : x; }

// Throws SettingsError(field, reason) unless `ok` (a field name built here).
void require(bool ok, const std::string& field, const std::string& reason) {
  if (!ok) throw legged::SettingsError(field, reason);
}

void check(const ChannelNoise& n, const std::string& field) {
  require(std::isfinite(n.density) && n.density >= 0 && n.density <= 1e3, field + ".density", "must be in [0, 1000]");
  require(std::isfinite(n.bias_walk) && n.bias_walk >= 0 && n.bias_walk <= 1e3, field + ".bias_walk",
          "must be in [0, 1000]");
  require(std::isfinite(n.bias_initial) && n.bias_initial >= 0 && n.bias_initial <= 1e3, field + ".bias_initial",
          "must be in [0, 1000]");
  require(std::isfinite(n.quantum) && n.quantum >= 0 && n.quantum <= 1, field + ".quantum", "must be in [0, 1]");
}

void check_timing(double rate, double delay, const std::string& field) {
  require(std::isfinite(rate) && rate >= 1 && rate <= 100'000, field + ".rate", "must be in [1, 100000] Hz");
  const double most = static_cast<double>(SimulatedSensors::history - 2) / 1000.0;
  require(std::isfinite(delay) && delay >= 0 && delay <= most, field + ".delay",
          "must be a number of seconds in [0, " + std::to_string(most) + "]");
}
}  // namespace

SensorSettings SensorSettings::ideal() { return SensorSettings{}; }

// Bosch BMI088 (data sheet rev 1.9, BST-BMI088-DS000-19): gyro output noise
// 0.014 deg/s/sqrt(Hz) (Table 5), +-1000 deg/s range 32.768 LSB/(deg/s)
// (Table 5); accelerometer 190 ug/sqrt(Hz) on z, 160 on x and y (Table 4:
// the larger for the three axes), +-6 g range 5460 LSB/g (Table 4); gyro
// ODR 1000 Hz (116 Hz bandwidth). Turn-on offsets (gyro +-1 deg/s, accel
// 20 mg typical) are what a standstill calibration at power-on removes; the
// bias left is the offsets' temperature drift (Tables 4 and 5: 0.015
// deg/s/K, 0.2 mg/K) over 5 K of warm-up since (our assumption). The data
// sheet gives no bias instability (no random walk here) and no latency
// (one 1 ms tick of transport assumed).
// Joint encoders: a 14-bit magnetic encoder on the motor (16384 counts a
// turn, the ams AS5047P class of the MIT mini cheetah's actuator) behind a
// 6:1 gear (the mini cheetah's ab/ad and hip, Cheetah-Software
// MiniCheetah.h): 2 pi / 16384 / 6 rad a count at the joint; noise one
// count rms (no data sheet figure found: assumed); the velocity differenced
// at 1 kHz from those counts (sd sqrt(2/6) count / 1 ms); one tick of
// transport. Foot contact switches, one tick late.
SensorSettings SensorSettings::datasheet() {
  constexpr double deg = 3.14159265358979323846 / 180, g = 9.81, rate = 1000;
  SensorSettings s;
  s.imu.rate = rate;
  s.imu.delay = 0.001;
  s.imu.gyro = {0.014 * deg, 0.0, 0.015 * 5 * deg, 1.0 / 32.768 * deg};
  s.imu.accel = {190e-6 * g, 0.0, 0.2e-3 * 5 * g, g / 5460};
  const double count = 2 * 3.14159265358979323846 / 16384 / 6;
  s.joints.rate = rate;
  s.joints.delay = 0.001;
  s.joints.angle = {count / std::sqrt(rate), 0.0, 0.0, count};
  s.joints.velocity = {std::sqrt(2.0 / 6.0) * count * rate / std::sqrt(rate), 0.0, 0.0, 0.0};
  s.feet.present = true;
  s.feet.delay = 0.001;
  return s;
}

void SensorSettings::validate() const {
  check_timing(imu.rate, imu.delay, "SensorSettings::imu");
  check(imu.gyro, "SensorSettings::imu.gyro");
  check(imu.accel, "SensorSettings::imu.accel");
  require(imu.mount.position.allFinite() && imu.mount.position.norm() <= 10, "SensorSettings::imu.mount.position",
          "must be finite, within 10 m of the CoM");
  require((imu.mount.rotation.transpose() * imu.mount.rotation - legged::Mat3::Identity()).norm() < 1e-6 &&
              imu.mount.rotation.determinant() > 0,
          "SensorSettings::imu.mount.rotation", "must be a rotation matrix");
  check_timing(joints.rate, joints.delay, "SensorSettings::joints");
  check(joints.angle, "SensorSettings::joints.angle");
  check(joints.velocity, "SensorSettings::joints.velocity");
  check_timing(1000, feet.delay, "SensorSettings::feet");
}

template <class Sample>
bool SimulatedSensors::Delayed<Sample>::at(double t, Sample& out) const {
  const std::size_t n = std::min(count, history);
  for (std::size_t i = 0; i < n; ++i) {
    const Sample& s = ring[(count - 1 - i) % history];
    if (s.time <= t + 1e-9) {
      out = s;
      return true;
    }
  }
  return false;
}

SimulatedSensors::SimulatedSensors(const legged::RobotModel& robot, const SensorSettings& settings)
    : robot_(robot), settings_((settings.validate(), settings)), rng_(settings.seed) {
  auto initial = [this](const ChannelNoise& n) {
    return Vec3(gaussian(n.bias_initial), gaussian(n.bias_initial), gaussian(n.bias_initial));
  };
  gyro_bias_ = initial(settings_.imu.gyro);
  accel_bias_ = initial(settings_.imu.accel);
  for (auto& b : angle_bias_) b = initial(settings_.joints.angle);
  for (auto& b : velocity_bias_) b = initial(settings_.joints.velocity);
}

double SimulatedSensors::gaussian(double sd) { return sd > 0 ? sd * normal_(rng_) : 0.0; }

Vec3 SimulatedSensors::noisy(const Vec3& v, const ChannelNoise& n, Vec3& bias, double rate, double dt) {
  for (int c = 0; c < 3; ++c) bias[c] += gaussian(n.bias_walk * std::sqrt(dt));
  Vec3 out;
  for (int c = 0; c < 3; ++c) out[c] = quantised(v[c] + bias[c] + gaussian(n.density * std::sqrt(rate)), n.quantum);
  return out;
}

void SimulatedSensors::read(const legged::Measurement& truth, legged::SensorReadings& out, const Vec3* model_gyro,
                            const Vec3* model_accel) {
  const double t = truth.time;
  const double dt = started_ ? t - last_time_ : 0.0;
  const legged::BodyState& b = truth.body;
  const Vec3 a_world = dt > 0 ? Vec3((b.velocity - last_velocity_) / dt) : Vec3::Zero();
  const Vec3 alpha = dt > 0 ? Vec3((b.angular_velocity - last_omega_) / dt) : Vec3::Zero();
  const bool first = !started_;
  started_ = true;
  last_time_ = t;
  last_velocity_ = b.velocity;
  last_omega_ = b.angular_velocity;

  auto due = [t, first](double& next, double rate) {
    if (!first && t + 1e-9 < next) return false;
    next = (first || next + 1.0 / rate < t) ? t + 1.0 / rate : next + 1.0 / rate;
    return true;
  };
  const ImuSensorSettings& is = settings_.imu;
  if (due(imu_.next, is.rate)) {
    // The specific force where the IMU sits: the CoM's, plus the lever arm's
    // tangential and centripetal parts, in the IMU's axes.
    const Vec3& r = is.mount.position;
    const Vec3& w = b.angular_velocity;
    const Vec3 f_body =
        b.rotation.transpose() * (a_world + Vec3(0, 0, robot_.gravity)) + alpha.cross(r) + w.cross(w.cross(r));
    legged::ImuReading s;
    s.time = t;
    const bool model = model_gyro != nullptr && model_accel != nullptr;
    s.gyro = noisy(model ? *model_gyro : Vec3(is.mount.rotation.transpose() * w), is.gyro, gyro_bias_, is.rate,
                   1.0 / is.rate);
    s.accel = noisy(model ? *model_accel : Vec3(is.mount.rotation.transpose() * f_body), is.accel, accel_bias_, is.rate,
                    1.0 / is.rate);
    imu_.push(s);
  }
  const EncoderSensorSettings& js = settings_.joints;
  if (due(joints_.next, js.rate)) {
    legged::EncoderReading s;
    s.time = t;
    for (int i = 0; i < robot_.leg_count(); ++i) {
      const auto k = static_cast<std::size_t>(i);
      s.q[k] = noisy(truth.q[k], js.angle, angle_bias_[k], js.rate, 1.0 / js.rate);
      s.qdot[k] = noisy(truth.qdot[k], js.velocity, velocity_bias_[k], js.rate, 1.0 / js.rate);
    }
    joints_.push(s);
  }
  {
    legged::ContactReading s;
    s.time = t;
    s.has_contact = settings_.feet.present && truth.has_contact;
    if (s.has_contact) s.contact = truth.contact;
    feet_.push(s);
  }
  out.time = t;
  // What is available now: the newest sample at least `delay` old (at the
  // start, before any is that old, the first one).
  if (!imu_.at(t - is.delay, out.imu)) out.imu = imu_.ring[0];
  if (!joints_.at(t - js.delay, out.joints)) out.joints = joints_.ring[0];
  if (!feet_.at(t - settings_.feet.delay, out.feet)) out.feet = feet_.ring[0];
}

}  // namespace sim

namespace sim {
namespace {

namespace po = boost::program_options;

// One key's numbers, `count` of them, finite; else a ConfigError naming it.
std::vector<double> numbers(const std::string& source, const std::string& key, const std::string& text,
                            std::size_t count) {
  std::vector<double> out = legged::config_numbers(source, key, text);
  if (out.size() != count)
    throw legged::ConfigError(source, key,
                              "expected " + std::to_string(count) + " number" + (count > 1 ? "s" : "") + ", got " +
                                  std::to_string(out.size()));
  return out;
}

}  // namespace

void read_sensor_config_text(const std::string& text, const std::string& source, SensorSettings& settings) {
  SensorSettings s = settings;
  std::map<std::string, std::function<void(const std::string&, const std::string&)>> keys;
  auto number = [&](const char* name, double& field) {
    keys[name] = [&field, &source](const std::string& key, const std::string& v) {
      field = numbers(source, key, v, 1)[0];
    };
  };
  auto channel = [&](const std::string& prefix, ChannelNoise& n) {
    for (auto [suffix, field] : {std::pair<const char*, double*>{"_density", &n.density},
                                 {"_bias_walk", &n.bias_walk},
                                 {"_bias_initial", &n.bias_initial},
                                 {"_quantum", &n.quantum}})
      keys[prefix + suffix] = [field, &source](const std::string& key, const std::string& v) {
        *field = numbers(source, key, v, 1)[0];
      };
  };
  number("imu_rate", s.imu.rate);
  number("imu_delay", s.imu.delay);
  keys["imu_position"] = [&](const std::string& key, const std::string& v) {
    const auto p = numbers(source, key, v, 3);
    s.imu.mount.position = Vec3(p[0], p[1], p[2]);
  };
  keys["imu_rpy"] = [&](const std::string& key, const std::string& v) {
    const auto a = numbers(source, key, v, 3);
    for (double x : a)
      if (std::abs(x) > 2 * 3.14159265358979323846)
        throw legged::ConfigError(source, key, "each angle must be within +-2 pi rad");
    s.imu.mount.rotation = (Eigen::AngleAxisd(a[2], Vec3::UnitZ()) * Eigen::AngleAxisd(a[1], Vec3::UnitY()) *
                            Eigen::AngleAxisd(a[0], Vec3::UnitX()))
                               .toRotationMatrix();
  };
  channel("gyro", s.imu.gyro);
  channel("accel", s.imu.accel);
  number("joint_rate", s.joints.rate);
  number("joint_delay", s.joints.delay);
  channel("angle", s.joints.angle);
  channel("velocity", s.joints.velocity);
  keys["contact"] = [&](const std::string& key, const std::string& v) {
    if (v == "true" || v == "1")
      s.feet.present = true;
    else if (v == "false" || v == "0")
      s.feet.present = false;
    else
      throw legged::ConfigError(source, key, "must be true or false (the feet have contact switches), got '" + v + "'");
  };
  number("contact_delay", s.feet.delay);
  keys["seed"] = [&](const std::string& key, const std::string& v) {
    const double x = numbers(source, key, v, 1)[0];
    if (!(x >= 0 && x <= 1e15 && x == std::floor(x)))
      throw legged::ConfigError(source, key, "must be a whole number >= 0");
    s.seed = static_cast<std::uint64_t>(x);
  };

  po::options_description schema;
  for (const auto& [name, set] : keys) schema.add_options()(("sensors." + name).c_str(), po::value<std::string>());
  std::istringstream in(text);
  po::parsed_options parsed(&schema);
  try {
    parsed = po::parse_config_file(in, schema, /*allow_unregistered=*/true);
  } catch (const po::error& e) {
    throw legged::ConfigError(source, "sensors", e.what());
  }
  std::map<std::string, std::string> seen;
  for (const auto& o : parsed.options) {
    if (o.string_key.rfind("sensors.", 0) != 0) continue;  // the robot's keys
    if (o.unregistered) {
      std::string known;
      for (const auto& [name, set] : keys) known += (known.empty() ? "" : " ") + name;
      throw legged::ConfigError(source, o.string_key, "unknown key (the [sensors] keys: " + known + ")");
    }
    if (!seen.emplace(o.string_key, o.value.empty() ? std::string() : o.value.front()).second)
      throw legged::ConfigError(source, o.string_key, "given more than once");
  }
  for (const auto& [key, value] : seen) keys.at(key.substr(8))(key, value);
  try {
    s.validate();
  } catch (const legged::SettingsError& e) {
    throw legged::ConfigError(source, "sensors", e.what());
  }
  settings = s;
}

void read_sensor_config(const std::string& path, SensorSettings& settings) {
  std::ifstream in(path);
  if (!in) throw legged::ConfigError(path, "<file>", "cannot be opened");
  std::stringstream text;
  text << in.rdbuf();
  read_sensor_config_text(text.str(), path, settings);
}

}  // namespace sim
