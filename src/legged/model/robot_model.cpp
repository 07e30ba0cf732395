#include "legged/model/robot_model.hpp"

#include "config_keys.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <boost/program_options.hpp>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

namespace legged {

std::vector<double> config_numbers(const std::string& source, const std::string& key, const std::string& text) {
  std::istringstream in(text);
  std::vector<double> out;
  for (std::string word; in >> word;) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(word, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != word.size()) throw ConfigError(source, key, "'" + word + "' is not a number");
    if (!std::isfinite(v)) throw ConfigError(source, key, "'" + word + "' is not finite");
    out.push_back(v);
  }
  return out;
}

namespace {

namespace po = boost::program_options;
using detail::Keys;

po::options_description schema() {
  po::options_description d;
  auto add = [&](const std::string& key) { d.add_options()(key.c_str(), po::value<std::string>()); };
  for (const char* k : {"name",
                        "urdf",
                        "mjcf",
                        "body.mass",
                        "body.inertia",
                        "body.size",
                        "body.nominal_height",
                        "legs.count",
                        "legs.upper_length",
                        "legs.lower_length",
                        "legs.foot_radius",
                        "legs.friction",
                        "legs.max_normal_force",
                        "legs.max_joint_torque",
                        "legs.link_masses",
                        "world.gravity",
                        "gait.tree_step",
                        "gait.min_swing",
                        "gait.period",
                        "gait.stance_duration",
                        "gait.swing_height",
                        "gait.max_foot_offset",
                        "gait.recovery_time",
                        "gait.surprise_velocity",
                        "joints.order"})
    add(k);
  for (int i = 0; i < max_legs; ++i) {
    add("leg" + std::to_string(i) + ".name");
    add("leg" + std::to_string(i) + ".hip");
    add("leg" + std::to_string(i) + ".joints");
    add("leg" + std::to_string(i) + ".joint_sign");
    add("leg" + std::to_string(i) + ".joint_offset");
    add("leg" + std::to_string(i) + ".knee_direction");
    add("leg" + std::to_string(i) + ".abduction_offset");
  }
  return d;
}

// The key Boost.Program_Options complains about, from its exception.
std::string key_of(const po::error& e) {
  if (auto* w = dynamic_cast<const po::error_with_option_name*>(&e)) {
    std::string k = w->get_option_name();
    while (!k.empty() && k.front() == '-') k.erase(k.begin());
    return k.empty() ? std::string("<file>") : k;
  }
  return "<file>";
}

Keys read_keys(std::istream& in, const std::string& source) {
  Keys keys;
  keys.source = source;
  po::variables_map vm;
  try {
    // A [sensors] section is the robot's sensors' (the simulator reads it,
    // sim/include/sim/sensors.hpp): not the model's, and not an error here.
    const po::options_description known = schema();  // parsed_options points into it
    po::parsed_options parsed = po::parse_config_file(in, known, /*allow_unregistered=*/true);
    for (const auto& o : parsed.options)
      if (o.unregistered && o.string_key.rfind("sensors.", 0) != 0)
        throw ConfigError(source, o.string_key, "unknown key (see README, 'Robot config', for the keys)");
    std::erase_if(parsed.options, [](const po::option& o) { return o.unregistered; });
    po::store(parsed, vm);
  } catch (const po::unknown_option& e) {
    throw ConfigError(source, key_of(e), "unknown key (see README, 'Robot config', for the keys)");
  } catch (const po::multiple_occurrences& e) {
    throw ConfigError(source, key_of(e), "given more than once");
  } catch (const po::error& e) {
    throw ConfigError(source, key_of(e), e.what());
  }
  for (const auto& [k, v] : vm) keys.values[k] = v.as<std::string>();
  return keys;
}

// A value in [lo, hi] (the physical range of a legged robot's key), else
// a ConfigError naming the key, the value and the range.
double in_range(const Keys& k, const std::string& key, double v, double lo, double hi, const char* unit) {
  if (!(v >= lo && v <= hi)) {
    std::ostringstream why;
    why << "must be in [" << lo << ", " << hi << "] " << unit << " (got " << v << ")";
    throw ConfigError(k.source, key, why.str());
  }
  return v;
}

// The robot's joint names (leg<i>.joints, else <leg name>_abad/_hip/_knee),
// signs and zero offsets (leg<i>.joint_sign/joint_offset, library order)
// and its joint order (joints.order, by name; else leg by leg).
void read_joint_map(const Keys& k, RobotModel& m) {
  const int n = m.leg_count();
  JointMap& map = m.joint_map;
  map = JointMap::identity(n);
  std::map<std::string, int> index_of_name;  // name -> 3 leg + joint
  for (int i = 0; i < n; ++i) {
    const std::string sec = "leg" + std::to_string(i);
    Leg& leg = m.legs[static_cast<std::size_t>(i)];
    if (k.has(sec + ".joints")) {
      const std::vector<std::string> names = k.words(sec + ".joints");
      if (names.size() != 3)
        throw ConfigError(
            k.source, sec + ".joints",
            "expected 3 joint names (ab/adduction, hip flexion, knee), got " + std::to_string(names.size()));
      for (std::size_t j = 0; j < 3; ++j) leg.joint_names[j] = names[j];
    } else {
      leg.joint_names = {leg.name + "_abad", leg.name + "_hip", leg.name + "_knee"};
    }
    for (int j = 0; j < 3; ++j) {
      const std::string& name = leg.joint_names[static_cast<std::size_t>(j)];
      if (!index_of_name.emplace(name, 3 * i + j).second)
        throw ConfigError(k.source, k.has(sec + ".joints") ? sec + ".joints" : sec + ".name",
                          "joint name '" + name + "' is used twice (joint names must be unique)");
    }
    auto& joints = map.joints[static_cast<std::size_t>(i)];
    if (k.has(sec + ".joint_sign")) {
      const Eigen::Vector3d sign = k.vec3(sec + ".joint_sign");
      for (int j = 0; j < 3; ++j) {
        if (sign[j] != 1.0 && sign[j] != -1.0)
          throw ConfigError(
              k.source, sec + ".joint_sign",
              "each sign must be 1 or -1 (the robot's positive direction along or against the library's)");
        joints[static_cast<std::size_t>(j)].sign = sign[j];
      }
    }
    if (k.has(sec + ".joint_offset")) {
      const Eigen::Vector3d offset = k.vec3(sec + ".joint_offset");
      for (int j = 0; j < 3; ++j) {
        if (!(std::abs(offset[j]) <= 2 * 3.14159265358979323846))
          throw ConfigError(k.source, sec + ".joint_offset",
                            "each offset must be within +-2 pi rad (the robot's "
                            "reading with the leg straight down)");
        joints[static_cast<std::size_t>(j)].offset = offset[j];
      }
    }
  }
  if (!k.has("joints.order")) return;
  const std::vector<std::string> order = k.words("joints.order");
  if (order.size() != static_cast<std::size_t>(3 * n))
    throw ConfigError(k.source, "joints.order",
                      "expected the robot's " + std::to_string(3 * n) + " joint names in its order, got " +
                          std::to_string(order.size()));
  std::vector<bool> seen(static_cast<std::size_t>(3 * n), false);
  for (std::size_t r = 0; r < order.size(); ++r) {
    auto it = index_of_name.find(order[r]);
    if (it == index_of_name.end()) {
      std::string known;
      for (const auto& [name, idx] : index_of_name) known += (known.empty() ? "" : " ") + name;
      throw ConfigError(k.source, "joints.order",
                        "'" + order[r] + "' is not a joint of this robot (its joints: " + known + ")");
    }
    if (seen[static_cast<std::size_t>(it->second)])
      throw ConfigError(k.source, "joints.order", "'" + order[r] + "' is listed twice");
    seen[static_cast<std::size_t>(it->second)] = true;
    map.joints[static_cast<std::size_t>(it->second / 3)][static_cast<std::size_t>(it->second % 3)].index =
        static_cast<int>(r);
  }
}

// The trunk and what the legs share ([body], [legs], [world]).
void read_body(const Keys& k, RobotModel& m) {
  m.mass = k.positive("body.mass");
  // The ranges below hold robots from a few hundred grams to a tonne on any
  // planet a robot may walk on; outside them the physics (and ODE) break.
  in_range(k, "body.mass", m.mass, 0.1, 1000, "kg");

  const auto in = k.numbers("body.inertia");
  if (in.size() == 3) {
    m.inertia = Eigen::Vector3d(in[0], in[1], in[2]).asDiagonal();
  } else if (in.size() == 6) {  // ixx iyy izz ixy ixz iyz
    m.inertia << in[0], in[3], in[4], in[3], in[1], in[5], in[4], in[5], in[2];
  } else {
    throw ConfigError(
        k.source, "body.inertia",
        "expected 3 (ixx iyy izz) or 6 (ixx iyy izz ixy ixz iyz) numbers, got " + std::to_string(in.size()));
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(m.inertia);
  const Eigen::Vector3d p = eig.eigenvalues();
  if (!(p.minCoeff() > 0)) throw ConfigError(k.source, "body.inertia", "not positive definite");
  // A rigid body's principal moments obey the triangle inequality.
  if (p(0) + p(1) < p(2) * (1 - 1e-9) || p(0) + p(2) < p(1) * (1 - 1e-9) || p(1) + p(2) < p(0) * (1 - 1e-9))
    throw ConfigError(k.source, "body.inertia",
                      "principal moments violate the triangle inequality (no rigid body has them)");

  m.body_size = k.vec3("body.size");
  if (!(m.body_size.minCoeff() > 0)) throw ConfigError(k.source, "body.size", "every dimension must be > 0");
  for (int a = 0; a < 3; ++a) in_range(k, "body.size", m.body_size[a], 0.01, 5, "m");
  m.upper_length = k.positive("legs.upper_length");
  in_range(k, "legs.upper_length", m.upper_length, 0.01, 5, "m");
  m.lower_length = k.positive("legs.lower_length");
  in_range(k, "legs.lower_length", m.lower_length, 0.01, 5, "m");
  // A principal moment is at most the mass at the farthest a point of the
  // body can be: half the trunk's diagonal plus a stretched leg.
  const double reach = 0.5 * m.body_size.norm() + m.upper_length + m.lower_length;
  if (!(p.maxCoeff() <= m.mass * reach * reach))
    throw ConfigError(k.source, "body.inertia",
                      "a principal moment of " + std::to_string(p.maxCoeff()) +
                          " kg m^2 is more than the mass at the "
                          "body's farthest reach could have (" +
                          std::to_string(m.mass * reach * reach) + ")");
  if (!(p.minCoeff() >= 1e-6 * m.mass * reach * reach))
    throw ConfigError(k.source, "body.inertia",
                      "a principal moment is a millionth of what the body's size gives: too small");
  m.nominal_height = k.positive("body.nominal_height");
  if (m.nominal_height >= m.upper_length + m.lower_length)
    throw ConfigError(k.source, "body.nominal_height",
                      "must be below the stretched leg length legs.upper_length + legs.lower_length (" +
                          std::to_string(m.upper_length + m.lower_length) + " m)");
  m.foot_radius = k.number_or("legs.foot_radius", m.foot_radius);
  if (!(m.foot_radius > 0)) throw ConfigError(k.source, "legs.foot_radius", "must be > 0");
  in_range(k, "legs.foot_radius", m.foot_radius, 1e-3, 0.5 * std::min(m.upper_length, m.lower_length), "m");
  if (!(m.nominal_height > m.foot_radius + 0.1 * (m.upper_length + m.lower_length)))
    throw ConfigError(k.source, "body.nominal_height",
                      "must leave the legs room: above the foot radius plus a tenth "
                      "of the leg length");
  m.friction = k.positive("legs.friction");
  in_range(k, "legs.friction", m.friction, 0.01, 5, "(Coulomb mu; rubber on concrete is ~1)");
  m.gravity = k.number_or("world.gravity", m.gravity);
  if (!(m.gravity > 0)) throw ConfigError(k.source, "world.gravity", "must be > 0");
  in_range(k, "world.gravity", m.gravity, 0.1, 100, "m/s^2");
  m.max_normal_force = k.positive("legs.max_normal_force");
  in_range(k, "legs.max_normal_force", m.max_normal_force, 0.1 * m.weight(), 100 * m.weight(),
           "N (0.1 to 100 times the robot's weight)");
  m.max_joint_torque = k.vec3("legs.max_joint_torque");
  if (!(m.max_joint_torque.minCoeff() > 0))
    throw ConfigError(k.source, "legs.max_joint_torque", "every limit must be > 0");
  for (int a = 0; a < 3; ++a) in_range(k, "legs.max_joint_torque", m.max_joint_torque[a], 1e-3, 1e5, "N m");
}

// The legs' count and each leg's own section ([leg<i>]), after read_body().
void read_legs(const Keys& k, RobotModel& m) {
  // Within the trunk's reach: no farther from the CoM than half the trunk's
  // diagonal plus a stretched leg (as read_body() bounds the inertia).
  const double reach = 0.5 * m.body_size.norm() + m.upper_length + m.lower_length;
  const double count = k.number("legs.count");
  if (count != std::floor(count) || count < min_legs || count > max_legs)
    throw ConfigError(k.source, "legs.count",
                      "must be a whole number from " + std::to_string(min_legs) + " to " + std::to_string(max_legs) +
                          " (got " + k.text("legs.count") + ")");
  const int n = static_cast<int>(count);
  for (int i = 0; i < max_legs; ++i) {
    const std::string sec = "leg" + std::to_string(i);
    if (i >= n) {
      for (const char* f :
           {".hip", ".name", ".joints", ".joint_sign", ".joint_offset", ".knee_direction", ".abduction_offset"})
        if (k.has(sec + f))
          throw ConfigError(k.source, sec + f, "legs.count is " + std::to_string(n) + ", so there is no " + sec);
      continue;
    }
    Leg leg;
    leg.name = k.has(sec + ".name") ? k.text(sec + ".name") : sec;
    leg.hip = k.vec3(sec + ".hip");
    if (k.has(sec + ".knee_direction")) {
      const double dir = k.number(sec + ".knee_direction");
      if (dir != 1.0 && dir != -1.0)
        throw ConfigError(k.source, sec + ".knee_direction",
                          "must be 1 (the knee bends with the library's q2 >= 0, the foot moving back as it flexes) or "
                          "-1 (the other way); got " +
                              k.text(sec + ".knee_direction"));
      leg.knee_direction = static_cast<int>(dir);
    }
    if (k.has(sec + ".abduction_offset")) {
      leg.abduction_offset = k.number(sec + ".abduction_offset");
      if (!(std::abs(leg.abduction_offset) <= m.upper_length))
        throw ConfigError(k.source, sec + ".abduction_offset",
                          "must be within +-legs.upper_length (" + std::to_string(m.upper_length) +
                              " m): the leg's plane from its ab/ad axis along the body's y, m");
    }
    if (!(leg.hip.norm() <= reach))
      throw ConfigError(k.source, sec + ".hip",
                        "is " + std::to_string(leg.hip.norm()) +
                            " m from the CoM, out of the trunk's reach (half its "
                            "diagonal plus a leg: " +
                            std::to_string(reach) + " m)");
    for (const Leg& other : m.legs)
      if ((other.hip - leg.hip).norm() < 1e-6)
        throw ConfigError(k.source, sec + ".hip", "same position as " + other.name);
    m.legs.push_back(leg);
  }
}

// The legs' link masses, when the config gives them.
void read_link_masses(const Keys& k, RobotModel& m) {
  if (k.has("legs.link_masses")) {
    m.link_masses = k.vec3("legs.link_masses");
    for (int a = 0; a < 3; ++a) in_range(k, "legs.link_masses", m.link_masses[a], 0, 1e4, "kg");
    const double legs = m.link_masses.sum() * static_cast<double>(m.legs.size());
    if (!(legs <= 0.8 * m.mass)) {
      std::ostringstream why;
      why << "the legs would weigh " << legs << " kg of the robot's " << m.mass << " kg: at most 80 %";
      throw ConfigError(k.source, "legs.link_masses", why.str());
    }
  }
}

// The gait's scales the config sets ([gait]; the rest derive, gait_timing()).
void read_gait(const Keys& k, RobotModel& m) {
  const double leg = m.upper_length + m.lower_length;
  auto timing = [&](const char* key, double& field, double lo, double hi, const char* unit) {
    if (!k.has(key)) return;
    field = k.positive(key);
    in_range(k, key, field, lo, hi, unit);
  };
  constexpr double grid = GaitTiming::mpc_grid;
  timing("gait.tree_step", m.timing.tree_step, grid, 2.0, "s");
  // Plans and MPC solves share instants: the tree step is a whole number of
  // control MPC steps (the default's 0.02 s; with another MPC step, set
  // PlannerSettings::dt instead).
  if (k.has("gait.tree_step") && std::abs(m.timing.tree_step / grid - std::round(m.timing.tree_step / grid)) > 1e-6)
    throw ConfigError(k.source, "gait.tree_step",
                      "must be a multiple of the control MPC's step, 0.02 s (got " + k.text("gait.tree_step") + ")");
  timing("gait.min_swing", m.timing.min_swing, 0.005, 5.0, "s");
  timing("gait.period", m.timing.period, 0.02, 10.0, "s");
  timing("gait.stance_duration", m.timing.stance_duration, 0.005, 5.0, "s");
  timing("gait.swing_height", m.timing.swing_height, 1e-3, leg, "m (at most the leg's length)");
  timing("gait.max_foot_offset", m.timing.max_foot_offset, 1e-3, leg, "m (at most the leg's length)");
  timing("gait.recovery_time", m.timing.recovery_time, 0.01, 10.0, "s");
  timing("gait.surprise_velocity", m.timing.surprise_velocity, 1e-3, 10.0, "m/s");
}

RobotModel build(const Keys& k) {
  RobotModel m;
  m.name = k.has("name") ? k.text("name") : std::string("robot");
  read_body(k, m);
  read_legs(k, m);
  read_joint_map(k, m);
  read_link_masses(k, m);
  read_gait(k, m);
  return m;
}

// build(), with an error on a key the URDF gave saying so.
RobotModel build_checked(const Keys& k) {
  try {
    return build(k);
  } catch (const ConfigError& e) {
    if (!k.from_urdf.count(e.key())) throw;
    throw ConfigError(k.source, e.key(), e.reason() + " (the value comes from the URDF " + k.urdf_path + ")");
  }
}

// The `urdf` key's file, relative to the directory of the config that names it.
std::string urdf_beside(const Keys& k, const std::string& config_path) {
  const std::string& u = k.text("urdf");
  if (u.empty()) throw ConfigError(k.source, "urdf", "empty (expected the path of a URDF file)");
  if (u.front() == '/' || config_path.empty()) return u;
  const auto slash = config_path.find_last_of('/');
  return slash == std::string::npos ? u : config_path.substr(0, slash + 1) + u;
}

// An MJCF model is read through MuJoCo, which the library does not link: the
// simulator's import does (sim/, sim::load_robot).
void refuse_mjcf(const Keys& k) {
  if (k.has("mjcf"))
    throw ConfigError(k.source, "mjcf",
                      "names an MJCF model (" + k.text("mjcf") +
                          "): MuJoCo reads it, through the simulator's import (sim::load_robot; walk and experiments "
                          "use it), not RobotModel");
}

}  // namespace

RobotModel RobotModel::from_string(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  Keys k = read_keys(in, source);
  refuse_mjcf(k);
  if (k.has("urdf")) detail::add_urdf_keys(k, urdf_beside(k, ""));
  return build_checked(k);
}

RobotModel RobotModel::from_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "<file>", "cannot be opened");
  Keys k = read_keys(in, path);
  refuse_mjcf(k);
  if (k.has("urdf")) detail::add_urdf_keys(k, urdf_beside(k, path));
  return build_checked(k);
}

RobotModel RobotModel::from_urdf(const std::string& urdf_path, const std::string& ini_path) {
  std::ifstream in(ini_path);
  if (!in) throw ConfigError(ini_path, "<file>", "cannot be opened");
  Keys k = read_keys(in, ini_path);
  if (k.has("urdf"))
    throw ConfigError(ini_path, "urdf", "names a URDF, and from_urdf was given one too (" + urdf_path + "): give one");
  refuse_mjcf(k);
  detail::add_urdf_keys(k, urdf_path);
  return build_checked(k);
}

RobotModel RobotModel::from_urdf_xml(const std::string& urdf_xml, const std::string& ini_text,
                                     const std::string& source) {
  std::istringstream in(ini_text);
  Keys k = read_keys(in, source);
  if (k.has("urdf")) throw ConfigError(source, "urdf", "names a URDF, and from_urdf_xml was given one too: give one");
  refuse_mjcf(k);
  detail::add_urdf_keys_from_xml(k, urdf_xml, source + " (URDF text)");
  return build_checked(k);
}

}  // namespace legged
