// The MuJoCo engine of sim::Simulation (the only code that knows MuJoCo):
// the same robot as the ODE one (simulation.cpp), written as an MJCF model
// from the RobotModel and loaded from memory, stepped at the same dt. What
// the two share, and where they differ (contact model, the torque-speed
// limit), is in docs/mujoco-notes.md, "The generated model".
#include "sim/physics.hpp"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iomanip>
#include <mutex>
#include <numbers>
#include <sstream>
#include <vector>

namespace sim {

bool engine_available(Engine) { return true; }

namespace detail {
namespace {

using Mat3 = Eigen::Matrix3d;

std::once_flag handlers_installed;

// MuJoCo's default error handler waits for a key and exits; an error there
// is a bug (a model that loads does not raise one), so say so and abort.
[[noreturn]] void on_error(const char* message) {
  std::fprintf(stderr, "MuJoCo error (the simulation cannot go on): %s\n", message);
  std::abort();
}
// Warnings (a full contact buffer, a diverging state) are read from
// mjData::warning after each step instead; nothing is written to
// MUJOCO_LOG.TXT in the working directory.
void on_warning(const char*) {}

// ODE's capsule mass about its centre (dMassSetCapsuleTotal along z: a
// cylinder of `length` and two hemispheres), so that both engines' links
// weigh and turn alike.
Vec3 capsule_inertia(double mass, double radius, double length) {
  const double pi = std::numbers::pi, r = radius, l = length;
  const double cylinder = pi * r * r * l, caps = 4.0 / 3.0 * pi * r * r * r;
  const double a = mass * cylinder / (cylinder + caps), b = mass * caps / (cylinder + caps);
  const double across = a * (0.25 * r * r + l * l / 12) + b * (0.4 * r * r + 0.375 * r * l + 0.25 * l * l);
  return {across, across, (0.5 * a + 0.4 * b) * r * r};
}

// Geom groups of the contact filter: the ground (floor, belts) collides with
// the robot's trunk, knees and feet, nothing else with anything.
constexpr int ground_type = 1, ground_affinity = 0, robot_type = 0, robot_affinity = 1;

class MujocoPhysics final : public Physics {
 public:
  using Physics::Physics;
  ~MujocoPhysics() override {
    if (data) mj_deleteData(data);
    if (model) mj_deleteModel(model);
  }

  void build(double x, double y, double yaw);
  void place(const Vec3& p, const Mat3& r, const std::array<Vec3, legged::max_legs>& q) override;
  void step() override;
  void joint(int leg, int j, double& angle, double& rate) const override {
    const int id = joints[static_cast<std::size_t>(leg)][static_cast<std::size_t>(j)];
    angle = data->qpos[model->jnt_qposadr[id]];
    rate = data->qvel[model->jnt_dofadr[id]];
  }
  void measure_body(legged::Measurement& m) const override;
  double total_mass() const override {
    double total = 0;
    for (int b = 1; b < model->nbody; ++b)
      if (b != belt_body[0] && b != belt_body[1]) total += model->body_mass[b];
    return total;
  }

 private:
  [[nodiscard]] std::string mjcf() const;
  void after_step();  // contacts, falls

  mjModel* model = nullptr;
  mjData* data = nullptr;
  int trunk = -1, trunk_geom = -1, free_qpos = 0, free_dof = 0;
  std::array<std::array<int, 3>, legged::max_legs> joints{};
  std::array<int, legged::max_legs> foot_geom{}, knee_geom{};
  std::array<int, 2> belt_body{-1, -1}, belt_dof{-1, -1};  // left, right (Treadmills)
  std::array<bool, legged::max_legs> foot_contact{};
};

// The number as MJCF text, exact (17 significant digits).
std::string num(double v) {
  std::ostringstream out;
  out << std::setprecision(17) << v;
  return out.str();
}
std::string vec(const Vec3& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }

std::string MujocoPhysics::mjcf() const {
  const auto& r = robot;
  const ModelError& error = settings.model_error;
  const int n = r.leg_count();
  const double link_mass = settings.link_mass * error.link_mass_scale, hip_mass = settings.hip_mass * error.link_mass_scale;
  const double trunk_mass = error.mass_scale * r.mass - n * (2 * link_mass + hip_mass);
  Mat3 inertia = r.inertia;
  if (error.inertia_scale != Vec3::Ones())
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) inertia(i, j) *= std::sqrt(error.inertia_scale[i] * error.inertia_scale[j]);
  const double l1 = r.upper_length, l2 = r.lower_length, link_radius = 0.015;
  const Vec3 upper = capsule_inertia(link_mass, link_radius, l1), lower = capsule_inertia(link_mass, link_radius, l2);
  const double hip_inertia = 0.4 * hip_mass * 0.03 * 0.03;  // a sphere of 3 cm, as ODE's
  const std::string friction = num(r.friction) + " 0.005 0.0001";

  std::ostringstream x;
  x << "<mujoco model=\"mcts_gait\">\n"
    // Radians, limits implied by ranges, and the masses we give, not ones inferred from geoms.
    << "  <compiler angle=\"radian\" autolimits=\"true\" inertiafromgeom=\"false\"/>\n"
    // Elliptic friction cones with a high impratio (no creep of a loaded foot), as legged models in MuJoCo use.
    << "  <option timestep=\"" << num(settings.dt) << "\" gravity=\"0 0 " << num(-r.gravity)
    << "\" integrator=\"Euler\" cone=\"elliptic\" impratio=\"100\"/>\n"
    << "  <size njmax=\"600\" nconmax=\"150\"/>\n"
    << "  <worldbody>\n";
  if (settings.treadmills) {
    // Two belts split at y = 0, boxes on slide joints along x (step() holds
    // their speed); their tops are the ground. 10 km long: a belt moves at
    // most 10 m/s for an hour (36 km) and is moved back by whole kilometres
    // (its top is uniform).
    for (int side = 0; side < 2; ++side) {
      const char* name = side == 0 ? "belt_left" : "belt_right";
      x << "    <body name=\"" << name << "\" pos=\"0 " << (side == 0 ? "500" : "-500") << " -0.05\">\n"
        << "      <joint name=\"" << name << "\" type=\"slide\" axis=\"1 0 0\"/>\n"
        << "      <inertial pos=\"0 0 0\" mass=\"10000\" diaginertia=\"1e6 1e6 1e6\"/>\n"
        << "      <geom type=\"box\" size=\"5000 500 0.05\" friction=\"" << friction << "\" contype=\"" << ground_type
        << "\" conaffinity=\"" << ground_affinity << "\"/>\n"
        << "    </body>\n";
    }
  } else {
    x << "    <geom name=\"floor\" type=\"plane\" size=\"0 0 1\" friction=\"" << friction << "\" contype=\""
      << ground_type << "\" conaffinity=\"" << ground_affinity << "\"/>\n";
  }
  // The trunk frame is the config's CoM (what the controller believes); the
  // inertial sits at the true one (ModelError::com_offset).
  x << "    <body name=\"trunk\" pos=\"0 0 2\">\n"
    << "      <freejoint name=\"root\"/>\n"
    << "      <inertial pos=\"" << vec(error.com_offset) << "\" mass=\"" << num(trunk_mass) << "\" fullinertia=\""
    << num(inertia(0, 0)) << " " << num(inertia(1, 1)) << " " << num(inertia(2, 2)) << " " << num(inertia(0, 1)) << " "
    << num(inertia(0, 2)) << " " << num(inertia(1, 2)) << "\"/>\n"
    << "      <geom name=\"trunk\" type=\"box\" size=\"" << vec(r.body_size / 2) << "\" friction=\"" << friction
    << "\" priority=\"1\" contype=\"" << robot_type
    << "\" conaffinity=\"" << robot_affinity << "\"/>\n";
  auto joint = [&](const std::string& name, const Vec3& axis) {
    x << "<joint name=\"" << name << "\" type=\"hinge\" pos=\"0 0 0\" axis=\"" << vec(axis) << "\"";
    if (error.joint_damping > 0) x << " damping=\"" << num(error.joint_damping) << "\"";
    // MuJoCo's friction loss is a soft constraint: below it a joint creeps,
    // the slower the stiffer the constraint; its time constant at the
    // smallest MuJoCo allows (2 dt) holds a light leg best (the test's).
    if (error.joint_friction > 0)
      x << " frictionloss=\"" << num(error.joint_friction) << "\" solreffriction=\"" << num(2 * settings.dt) << " 1\"";
    x << "/>\n";
  };
  for (int i = 0; i < n; ++i) {
    const auto& leg = r.legs[static_cast<std::size_t>(i)];
    const auto& mapped = map.joints[static_cast<std::size_t>(i)];
    const std::string p = "leg" + std::to_string(i) + "_";
    // Each hinge turns about the robot's axis (its sign times the
    // library's), so that its angle is the robot's encoder less the offset.
    x << "      <body name=\"" << p << "hip\" pos=\"" << vec(leg.hip) << "\">\n        ";
    joint(p + "abad", Vec3(mapped[0].sign, 0, 0));
    x << "        <inertial pos=\"0 0 0\" mass=\"" << num(hip_mass) << "\" diaginertia=\"" << num(hip_inertia) << " "
      << num(hip_inertia) << " " << num(hip_inertia) << "\"/>\n"
      << "        <body name=\"" << p << "thigh\" pos=\"0 0 0\">\n          ";
    joint(p + "hip", Vec3(0, mapped[1].sign, 0));
    x << "          <inertial pos=\"0 0 " << num(-l1 / 2) << "\" mass=\"" << num(link_mass) << "\" diaginertia=\""
      << vec(upper) << "\"/>\n"
      << "          <geom name=\"" << p << "knee\" type=\"sphere\" size=\"0.025\" pos=\"0 0 " << num(-l1 / 2)
      << "\" friction=\"" << friction << "\" priority=\"1\" contype=\"" << robot_type << "\" conaffinity=\"" << robot_affinity << "\"/>\n"
      << "          <body name=\"" << p << "shank\" pos=\"0 0 " << num(-l1) << "\">\n            ";
    joint(p + "knee", Vec3(0, mapped[2].sign, 0));
    x << "            <inertial pos=\"0 0 " << num(-l2 / 2) << "\" mass=\"" << num(link_mass) << "\" diaginertia=\""
      << vec(lower) << "\"/>\n"
      // priority 1 (the robot's geoms): theirs is the contact's friction (step() lowers it on the slippery patch).
      << "            <geom name=\"" << p << "foot\" type=\"sphere\" size=\"" << num(r.foot_radius) << "\" pos=\"0 0 "
      << num(-l2) << "\" friction=\"" << friction << "\" priority=\"1\" contype=\"" << robot_type
      << "\" conaffinity=\"" << robot_affinity << "\"/>\n"
      << "          </body>\n        </body>\n      </body>\n";
  }
  x << "    </body>\n  </worldbody>\n  <actuator>\n";
  // One torque motor per joint, in the robot's drive order (the map's index).
  std::vector<std::string> order(static_cast<std::size_t>(3 * n));
  const char* kinds[3] = {"abad", "hip", "knee"};
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 3; ++j)
      order[static_cast<std::size_t>(map.joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)].index)] =
          "leg" + std::to_string(i) + "_" + kinds[j] + "\" ctrlrange=\"" + num(-r.max_joint_torque[j]) + " " +
          num(r.max_joint_torque[j]);
  for (const auto& a : order) x << "    <motor joint=\"" << a << "\" gear=\"1\"/>\n";
  x << "  </actuator>\n</mujoco>\n";
  return x.str();
}

void MujocoPhysics::build(double px, double py, double yaw) {
  std::call_once(handlers_installed, [] {
    mju_user_error = on_error;
    mju_user_warning = on_warning;
  });
  if (settings.model_error.motor_max_speed > 0)
    throw SimError("model_error.motor_max_speed: the mujoco engine does not simulate the motors' torque-speed limit "
                   "(the ode engine does)");
  const std::string xml = mjcf();
  // 2.2.2 loads only files: the text goes into a virtual file system (2 MB: on the heap).
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* file = "mcts_gait_generated.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(xml.size())) != 0)
    throw SimError("engine mujoco: could not make the model's virtual file");
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), file)], xml.data(), xml.size());
  char message[1000] = "";
  model = mj_loadXML(file, vfs.get(), message, sizeof message);
  mj_deleteVFS(vfs.get());
  if (!model) throw SimError(std::string("engine mujoco: the generated model does not load: ") + message);
  data = mj_makeData(model);
  if (!data) throw SimError("engine mujoco: out of memory for the model's data");

  auto id = [&](int type, const std::string& name) {
    const int i = mj_name2id(model, type, name.c_str());
    if (i < 0) throw SimError("engine mujoco: the generated model lacks '" + name + "'");
    return i;
  };
  trunk = id(mjOBJ_BODY, "trunk");
  trunk_geom = id(mjOBJ_GEOM, "trunk");
  const int root = id(mjOBJ_JOINT, "root");
  free_qpos = model->jnt_qposadr[root];
  free_dof = model->jnt_dofadr[root];
  const char* kinds[3] = {"abad", "hip", "knee"};
  for (int i = 0; i < robot.leg_count(); ++i) {
    const std::string p = "leg" + std::to_string(i) + "_";
    for (int j = 0; j < 3; ++j) joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = id(mjOBJ_JOINT, p + kinds[j]);
    foot_geom[static_cast<std::size_t>(i)] = id(mjOBJ_GEOM, p + "foot");
    knee_geom[static_cast<std::size_t>(i)] = id(mjOBJ_GEOM, p + "knee");
  }
  if (settings.treadmills)
    for (int side = 0; side < 2; ++side) {
      const char* name = side == 0 ? "belt_left" : "belt_right";
      belt_body[static_cast<std::size_t>(side)] = id(mjOBJ_BODY, name);
      belt_dof[static_cast<std::size_t>(side)] = model->jnt_dofadr[id(mjOBJ_JOINT, name)];
    }
  place(Vec3(px, py, robot.nominal_height), Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix(),
        standing_posture(robot));
}

void MujocoPhysics::place(const Vec3& p, const Mat3& r, const std::array<Vec3, legged::max_legs>& q) {
  mj_resetData(model, data);
  const Eigen::Quaterniond quat(r);
  mjtNum* s = data->qpos + free_qpos;
  s[0] = p.x();
  s[1] = p.y();
  s[2] = p.z();
  s[3] = quat.w();
  s[4] = quat.x();
  s[5] = quat.y();
  s[6] = quat.z();
  // The hinge about sign x the library's axis turns by sign x the library's angle.
  for (int i = 0; i < robot.leg_count(); ++i)
    for (int j = 0; j < 3; ++j) {
      const int id = joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      data->qpos[model->jnt_qposadr[id]] =
          map.joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)].sign * q[static_cast<std::size_t>(i)][j];
    }
  // The belts keep their speed (step() holds it).
  if (settings.treadmills) {
    data->qvel[belt_dof[0]] = settings.treadmills->left_speed;
    data->qvel[belt_dof[1]] = settings.treadmills->right_speed;
  }
  // Positions, velocities and contacts of this state (mj_step2 continues from here).
  mj_step1(model, data);
  after_step();
}

void MujocoPhysics::step() {
  for (int a = 0; a < 3 * robot.leg_count(); ++a) data->ctrl[a] = drive_torques[static_cast<std::size_t>(a)];
  const Vec3 f = push_force();
  mjtNum* push = data->xfrc_applied + 6 * trunk;  // world frame, at the (true) CoM
  push[0] = f.x();
  push[1] = f.y();
  push[2] = f.z();
  if (settings.slippery) {
    // Each robot geom's friction (they have priority over the ground's), by
    // where it is now (ODE's: by the contact point, the same within a step).
    // A frictionless contact is one of dimension 1: an elliptic cone of mu
    // = 0 is singular in MuJoCo (the state diverges).
    auto set = [&](int g) {
      const mjtNum* at = data->geom_xpos + 3 * g;
      const double mu = settings.slippery->contains(at[0], at[1]) ? settings.slippery->friction : robot.friction;
      model->geom_friction[3 * g] = mu;
      model->geom_condim[g] = mu > 0 ? 3 : 1;
    };
    set(trunk_geom);
    for (int i = 0; i < robot.leg_count(); ++i) {
      set(foot_geom[static_cast<std::size_t>(i)]);
      set(knee_geom[static_cast<std::size_t>(i)]);
    }
  }
  mj_step2(model, data);
  if (settings.treadmills)
    for (int side = 0; side < 2; ++side) {
      const int dof = belt_dof[static_cast<std::size_t>(side)];
      data->qvel[dof] = side == 0 ? settings.treadmills->left_speed : settings.treadmills->right_speed;
      const int q = model->jnt_qposadr[model->dof_jntid[dof]];
      if (std::abs(data->qpos[q]) > 1000) data->qpos[q] -= std::copysign(1000.0, data->qpos[q]);
    }
  mj_step1(model, data);
  time += settings.dt;
  after_step();
}

void MujocoPhysics::after_step() {
  foot_contact.fill(false);
  for (int c = 0; c < data->ncon; ++c) {
    const mjContact& k = data->contact[c];
    for (const int g : {k.geom1, k.geom2}) {
      if (g == trunk_geom) fall("the trunk touched the ground at t = " + std::to_string(time) + " s");
      for (int i = 0; i < robot.leg_count(); ++i) {
        if (g == foot_geom[static_cast<std::size_t>(i)]) foot_contact[static_cast<std::size_t>(i)] = true;
        if (g == knee_geom[static_cast<std::size_t>(i)]) fall("a knee touched the ground at t = " + std::to_string(time) + " s");
      }
    }
  }
  // MuJoCo resets a state that diverges and goes on; that is a fall here.
  for (const int w : {mjWARN_BADQPOS, mjWARN_BADQVEL, mjWARN_BADQACC})
    if (data->warning[w].number > 0)
      fall("the simulation diverged (MuJoCo reset a bad state) at t = " + std::to_string(time) + " s");
  if (data->warning[mjWARN_CONTACTFULL].number > 0 || data->warning[mjWARN_CNSTRFULL].number > 0)
    fall("MuJoCo's contact buffer overflowed at t = " + std::to_string(time) + " s");
  if (data->xmat[9 * trunk + 8] < 0.5) fall("the trunk tipped over 60 degrees at t = " + std::to_string(time) + " s");
  bool finite = true;
  for (int i = 0; i < 7; ++i) finite = finite && std::isfinite(data->qpos[free_qpos + i]);
  if (!finite) fall("the simulation diverged (NaN) at t = " + std::to_string(time) + " s");
}

void MujocoPhysics::measure_body(legged::Measurement& m) const {
  const mjtNum* p = data->xpos + 3 * trunk;
  m.body.position = Vec3(p[0], p[1], p[2]);
  // The free joint's velocity: the frame origin's, world frame; the angular one in the body frame.
  const mjtNum* v = data->qvel + free_dof;
  m.body.velocity = Vec3(v[0], v[1], v[2]);
  m.body.angular_velocity = Vec3(v[3], v[4], v[5]);
  const mjtNum* r = data->xmat + 9 * trunk;  // row-major
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m.body.rotation(i, j) = r[3 * i + j];
  for (int i = 0; i < robot.leg_count(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    const mjtNum* f = data->geom_xpos + 3 * foot_geom[k];
    m.body.feet.col(i) = Vec3(f[0], f[1], f[2] - robot.foot_radius);
    m.contact[k] = foot_contact[k];
  }
  m.has_contact = true;
}

}  // namespace

std::unique_ptr<Physics> make_mujoco(const legged::RobotModel& robot, const SimSettings& settings,
                                     const legged::JointMap& map, double x, double y, double yaw) {
  auto mujoco = std::make_unique<MujocoPhysics>(robot, settings, map);
  mujoco->build(x, y, yaw);
  return mujoco;
}

}  // namespace detail
}  // namespace sim
