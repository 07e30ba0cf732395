// The MuJoCo engine of sim::Simulation (the only code that knows MuJoCo):
// the same robot as the ODE one (simulation.cpp), written as an MJCF model
// from the RobotModel and loaded from memory, stepped at the same dt. What
// the two share, and where they differ (contact model, the torque-speed
// limit), is in docs/mujoco-notes.md, "The generated model".
#include "physics.hpp"
#include "mujoco_model.hpp"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <algorithm>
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

  void build(double x, double y, double yaw);       // the generated model
  void build_user(double x, double y, double yaw);  // the user's (SimSettings::mjcf)
  void place(const Vec3& p, const Mat3& r, const std::array<Vec3, legged::max_legs>& q) override;
  void step() override;
  void joint(int leg, int j, double& angle, double& rate) const override {
    const auto i = static_cast<std::size_t>(leg), k = static_cast<std::size_t>(j);
    const int id = joints[i][k];
    // The robot's reading less the map's offset (Simulation adds it back):
    // the user's model's qpos is the robot's reading, the generated model's
    // hinges have no offset (as ODE's).
    const double offset = user_model ? map.joints[i][k].offset : 0.0;
    angle = offset == 0 ? data->qpos[model->jnt_qposadr[id]] : data->qpos[model->jnt_qposadr[id]] - offset;
    rate = data->qvel[model->jnt_dofadr[id]];
  }
  void measure_body(legged::Measurement& m) const override;
  bool imu(ModelImu& out) const override {
    if (imu_site < 0) return false;
    const char* name = mj_id2name(model, mjOBJ_SITE, imu_site);
    out.site = name ? name : "";
    out.mount = imu_mount;
    return true;
  }
  bool read_imu(Vec3& gyro, Vec3& accel) const override {
    if (imu_site < 0) return false;
    for (int c = 0; c < 3; ++c) {
      gyro[c] = data->sensordata[gyro_adr + c];
      accel[c] = data->sensordata[accel_adr + c];
    }
    return true;
  }
  Vec3 center_of_mass() const override {
    return Vec3(data->subtree_com[3 * trunk], data->subtree_com[3 * trunk + 1], data->subtree_com[3 * trunk + 2]);
  }
  double total_mass() const override {
    double total = 0;
    for (int b = 1; b < model->nbody; ++b)
      if (in_robot(b)) total += model->body_mass[b];
    return total;
  }

 private:
  [[nodiscard]] std::string mjcf() const;
  void make_data();
  void after_step();  // contacts, falls
  [[nodiscard]] bool in_robot(int body) const {
    for (int b = body; b > 0; b = model->body_parentid[b])
      if (b == trunk) return true;
    return false;
  }

  mjModel* model = nullptr;
  mjData* data = nullptr;
  int trunk = -1, trunk_geom = -1, free_qpos = 0, free_dof = 0;
  // The believed CoM (the RobotModel's body frame origin) in the trunk
  // body's frame: 0 for the generated model (its trunk frame is it), the
  // robot's CoM in its zero pose for the user's (the URDF import's origin).
  Vec3 com0 = Vec3::Zero();
  bool user_model = false;  // SimSettings::mjcf: the file's qpos are the robot's readings
  std::array<std::array<int, 3>, legged::max_legs> joints{};
  std::array<std::array<int, 3>, legged::max_legs> actuators{};
  std::array<std::array<double, 3>, legged::max_legs> gears{};
  std::array<int, legged::max_legs> foot_geom{}, knee_geom{};
  std::vector<char> robot_geom, ground_geom, foot_of;  // per geom
  // Per geom: the leg whose foot sphere shares its body (a user's model may
  // put the foot in the shank's body, with the shank's capsules), else -1.
  std::vector<char> beside_foot;
  std::array<int, 2> belt_body{-1, -1}, belt_dof{-1, -1};  // left, right (Treadmills)
  std::array<bool, legged::max_legs> foot_contact{};
  // The user's model's IMU: a site of the trunk carrying a gyro and an
  // accelerometer (their sensordata addresses), -1 where it has none.
  int imu_site = -1, gyro_adr = 0, accel_adr = 0;
  legged::ImuMount imu_mount;
  void find_imu();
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
  const ModelErrorSettings& error = settings.model_error;
  const int n = r.leg_count();
  const LinkMasses links = link_masses(r, settings);
  const double hip_mass = links.hip;
  const TrunkMass trunk_body = simulated_trunk(r, settings, links);
  const double trunk_mass = trunk_body.mass;
  const Mat3& inertia = trunk_body.inertia;
  const double l1 = r.upper_length, l2 = r.lower_length, link_radius = 0.015;
  const Vec3 upper = capsule_inertia(links.upper, link_radius, l1),
             lower = capsule_inertia(links.lower, link_radius, l2);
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
  // inertial sits at the true one (ModelErrorSettings::com_offset).
  x << "    <body name=\"trunk\" pos=\"0 0 2\">\n"
    << "      <freejoint name=\"root\"/>\n"
    << "      <inertial pos=\"" << vec(error.com_offset) << "\" mass=\"" << num(trunk_mass) << "\" fullinertia=\""
    << num(inertia(0, 0)) << " " << num(inertia(1, 1)) << " " << num(inertia(2, 2)) << " " << num(inertia(0, 1)) << " "
    << num(inertia(0, 2)) << " " << num(inertia(1, 2)) << "\"/>\n"
    << "      <geom name=\"trunk\" type=\"box\" size=\"" << vec(r.body_size / 2) << "\" friction=\"" << friction
    << "\" priority=\"1\" contype=\"" << robot_type << "\" conaffinity=\"" << robot_affinity << "\"/>\n";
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
    // The ab/ad hinge on its axis (Leg::abad_axis()), the thigh's joint at
    // the hip, the leg's plane, beside it by the leg's ab/ad offset.
    const std::string offset = vec(Vec3(0, leg.abduction_offset, 0));
    x << "      <body name=\"" << p << "hip\" pos=\"" << vec(leg.abad_axis()) << "\">\n        ";
    joint(p + "abad", Vec3(mapped[0].sign, 0, 0));
    x << "        <inertial pos=\"" << offset << "\" mass=\"" << num(hip_mass) << "\" diaginertia=\""
      << num(hip_inertia) << " " << num(hip_inertia) << " " << num(hip_inertia) << "\"/>\n"
      << "        <body name=\"" << p << "thigh\" pos=\"" << offset << "\">\n          ";
    joint(p + "hip", Vec3(0, mapped[1].sign, 0));
    x << "          <inertial pos=\"0 0 " << num(-l1 / 2) << "\" mass=\"" << num(links.upper) << "\" diaginertia=\""
      << vec(upper) << "\"/>\n"
      << "          <geom name=\"" << p << "knee\" type=\"sphere\" size=\"0.025\" pos=\"0 0 " << num(-l1 / 2)
      << "\" friction=\"" << friction << "\" priority=\"1\" contype=\"" << robot_type << "\" conaffinity=\""
      << robot_affinity << "\"/>\n"
      << "          <body name=\"" << p << "shank\" pos=\"0 0 " << num(-l1) << "\">\n            ";
    joint(p + "knee", Vec3(0, mapped[2].sign, 0));
    x << "            <inertial pos=\"0 0 " << num(-l2 / 2) << "\" mass=\"" << num(links.lower) << "\" diaginertia=\""
      << vec(lower)
      << "\"/>\n"
      // priority 1 (the robot's geoms): theirs is the contact's friction (step() lowers it on the slippery patch).
      << "            <geom name=\"" << p << "foot\" type=\"sphere\" size=\"" << num(r.foot_radius) << "\" pos=\"0 0 "
      << num(-l2) << "\" friction=\"" << friction << "\" priority=\"1\" contype=\"" << robot_type << "\" conaffinity=\""
      << robot_affinity << "\"/>\n"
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
  install_handlers();
  if (settings.model_error.motor_max_speed > 0)
    throw SimError(
        "model_error.motor_max_speed: the mujoco engine does not simulate the motors' torque-speed limit "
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
  make_data();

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
    for (int j = 0; j < 3; ++j)
      joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = id(mjOBJ_JOINT, p + kinds[j]);
    foot_geom[static_cast<std::size_t>(i)] = id(mjOBJ_GEOM, p + "foot");
    knee_geom[static_cast<std::size_t>(i)] = id(mjOBJ_GEOM, p + "knee");
    for (int j = 0; j < 3; ++j) {
      // The motors are in the robot's drive order.
      actuators[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] =
          map.joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)].index;
      gears[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = 1.0;
    }
  }
  robot_geom.assign(static_cast<std::size_t>(model->ngeom), 0);
  ground_geom.assign(static_cast<std::size_t>(model->ngeom), 0);
  foot_of.assign(static_cast<std::size_t>(model->ngeom), -1);
  beside_foot.assign(static_cast<std::size_t>(model->ngeom), -1);  // the generated feet have bodies of their own
  for (int g = 0; g < model->ngeom; ++g) {
    robot_geom[static_cast<std::size_t>(g)] = in_robot(model->geom_bodyid[g]);
    ground_geom[static_cast<std::size_t>(g)] = !robot_geom[static_cast<std::size_t>(g)];
  }
  for (int i = 0; i < robot.leg_count(); ++i)
    foot_of[static_cast<std::size_t>(foot_geom[static_cast<std::size_t>(i)])] = static_cast<char>(i);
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
  const Vec3 origin = p - r * com0;  // the trunk body's frame
  s[0] = origin.x();
  s[1] = origin.y();
  s[2] = origin.z();
  s[3] = quat.w();
  s[4] = quat.x();
  s[5] = quat.y();
  s[6] = quat.z();
  // Each hinge at the library's angle as the robot turns it: the user's
  // model at the robot's reading (the map's sign and offset), the generated
  // model's hinges about sign x the library's axis, without the offset.
  for (int i = 0; i < robot.leg_count(); ++i)
    for (int j = 0; j < 3; ++j) {
      const int id = joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      const auto& m = map.joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      const double angle = m.sign * q[static_cast<std::size_t>(i)][j];
      data->qpos[model->jnt_qposadr[id]] = !user_model || m.offset == 0 ? angle : angle + m.offset;
    }
  // The belts keep their speed (step() holds it).
  if (settings.treadmills) {
    data->qvel[belt_dof[0]] = settings.treadmills->left_speed;
    data->qvel[belt_dof[1]] = settings.treadmills->right_speed;
  }
  // Positions, velocities and contacts of this state (mj_step2 continues
  // from here); with a model's IMU also the accelerations its accelerometer
  // reads (mj_forward: step1's work and the acceleration sensors').
  if (imu_site >= 0)
    mj_forward(model, data);
  else
    mj_step1(model, data);
  after_step();
}

void MujocoPhysics::step() {
  for (int i = 0; i < robot.leg_count(); ++i)
    for (int j = 0; j < 3; ++j) {
      const auto li = static_cast<std::size_t>(i), lj = static_cast<std::size_t>(j);
      data->ctrl[actuators[li][lj]] = drive_torques[static_cast<std::size_t>(map.joints[li][lj].index)] / gears[li][lj];
    }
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
    const auto g1 = static_cast<std::size_t>(k.geom1), g2 = static_cast<std::size_t>(k.geom2);
    // A robot geom on the ground: a foot's is a contact, any other's a fall.
    std::size_t part;
    if (robot_geom[g1] && ground_geom[g2])
      part = g1;
    else if (robot_geom[g2] && ground_geom[g1])
      part = g2;
    else
      continue;
    if (foot_of[part] >= 0) {
      foot_contact[static_cast<std::size_t>(foot_of[part])] = true;
      continue;
    }
    if (k.dist > 0) continue;  // within a geom's margin, not touching
    if (const int leg = beside_foot[part]; leg >= 0) {
      // The shank's own geom at its end, as a soft foot sinks (Menagerie's
      // Go1 foot, solimp width 3 cm, lets its calf's capsule down): the
      // foot's contact; farther up the shank a fall.
      const int f = foot_geom[static_cast<std::size_t>(leg)];
      const Vec3 centre(data->geom_xpos[3 * f], data->geom_xpos[3 * f + 1], data->geom_xpos[3 * f + 2]);
      if ((Vec3(k.pos[0], k.pos[1], k.pos[2]) - centre).norm() <= model->geom_size[3 * f] + 0.25 * robot.lower_length) {
        foot_contact[static_cast<std::size_t>(leg)] = true;
        continue;
      }
    }
    if (!fallen) {
      const int g = static_cast<int>(part);
      std::string what;
      if (g == trunk_geom)
        what = "the trunk";
      else if (std::find(knee_geom.begin(), knee_geom.begin() + robot.leg_count(), g) !=
               knee_geom.begin() + robot.leg_count())
        what = "a knee";
      else if (const char* body = mj_id2name(model, mjOBJ_BODY, model->geom_bodyid[g]))
        what = std::string("the body '") + body + "'";
      else
        what = "body " + std::to_string(model->geom_bodyid[g]);
      fall(what + " touched the ground at t = " + std::to_string(time) + " s");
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
  const mjtNum* r = data->xmat + 9 * trunk;  // row-major
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m.body.rotation(i, j) = r[3 * i + j];
  // The free joint's velocity: the trunk frame origin's, world frame; the angular one in the body frame.
  const mjtNum* v = data->qvel + free_dof;
  m.body.angular_velocity = Vec3(v[3], v[4], v[5]);
  m.body.position = Vec3(p[0], p[1], p[2]);
  m.body.velocity = Vec3(v[0], v[1], v[2]);
  if (com0 != Vec3::Zero()) {
    // The believed CoM's point of the trunk.
    const Vec3 c = m.body.rotation * com0;
    m.body.position += c;
    m.body.velocity += (m.body.rotation * m.body.angular_velocity).cross(c);
  }
  for (int i = 0; i < robot.leg_count(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    const mjtNum* f = data->geom_xpos + 3 * foot_geom[k];
    m.body.feet.col(i) = Vec3(f[0], f[1], f[2] - robot.foot_radius);
    m.contact[k] = foot_contact[k];
  }
  m.has_contact = true;
}

void MujocoPhysics::find_imu() {
  // The first site of the trunk body with both a gyro and an accelerometer.
  for (int s = 0; s < model->nsensor && imu_site < 0; ++s) {
    if (model->sensor_type[s] != mjSENS_GYRO || model->sensor_objtype[s] != mjOBJ_SITE) continue;
    const int site = model->sensor_objid[s];
    if (model->site_bodyid[site] != trunk) continue;
    for (int a = 0; a < model->nsensor; ++a)
      if (model->sensor_type[a] == mjSENS_ACCELEROMETER && model->sensor_objtype[a] == mjOBJ_SITE &&
          model->sensor_objid[a] == site) {
        imu_site = site;
        gyro_adr = model->sensor_adr[s];
        accel_adr = model->sensor_adr[a];
        break;
      }
  }
  if (imu_site < 0) return;
  // The controller's body frame is the trunk body's, its origin moved to the believed CoM.
  imu_mount.position =
      Vec3(model->site_pos[3 * imu_site], model->site_pos[3 * imu_site + 1], model->site_pos[3 * imu_site + 2]) - com0;
  const mjtNum* q = model->site_quat + 4 * imu_site;  // w x y z
  imu_mount.rotation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}

void MujocoPhysics::make_data() {
  data = mj_makeData(model);
  if (!data) throw SimError("engine mujoco: out of memory for the model's data");
}

void MujocoPhysics::build_user(double px, double py, double yaw) {
  install_handlers();
  user_model = true;
  const std::string& path = settings.mjcf;
  // What the generated model has and the user's does not.
  if (settings.treadmills)
    throw SimError("treadmill: the belts are the generated model's; not with an MJCF model (mjcf)");
  if (settings.slippery) throw SimError("slippery patch: the generated model's; not with an MJCF model (mjcf)");
  if (!settings.model_error.none())
    throw SimError("model_error: an MJCF model is the simulated robot as its file says (" +
                   settings.model_error.describe() + " is for the generated model): edit the file instead");
  model = load_model_file(path, robot.friction);
  // One step a tick: the simulation's dt, whatever the file's timestep (its
  // other options, the integrator, the cone, the solver, stay the file's).
  model->opt.timestep = settings.dt;
  make_data();
  trunk = free_trunk(model, path);
  free_qpos = model->jnt_qposadr[model->body_jntadr[trunk]];
  free_dof = model->jnt_dofadr[model->body_jntadr[trunk]];
  // The robot's CoM standing (its legs in the standing posture), trunk
  // frame: the RobotModel's origin (the MJCF import's, standing_mass()).
  com0 = standing_mass(model, trunk, robot).com;
  for (int i = 0; i < robot.leg_count(); ++i) {
    const auto li = static_cast<std::size_t>(i);
    for (int j = 0; j < 3; ++j) {
      const auto lj = static_cast<std::size_t>(j);
      const std::string& name = robot.legs[li].joint_names[lj];
      const int id = mj_name2id(model, mjOBJ_JOINT, name.c_str());
      if (id < 0 || model->jnt_type[id] != mjJNT_HINGE)
        throw SimError("mjcf: " + path + " has no hinge joint '" + name + "' (the robot model's leg " +
                       robot.legs[li].name + ")");
      joints[li][lj] = id;
      const Drive d = torque_drive(model, id, path);
      actuators[li][lj] = d.actuator;
      gears[li][lj] = d.gear;
    }
    const Foot foot = foot_below(model, joints[li][2]);
    if (foot.geom < 0)
      throw SimError("mjcf: " + path + ": the leg " + robot.legs[li].name + " has no sphere geom below its knee '" +
                     robot.legs[li].joint_names[2] + "' (its foot)");
    foot_geom[li] = foot.geom;
    knee_geom[li] = -1;
  }
  trunk_geom = -1;
  robot_geom.assign(static_cast<std::size_t>(model->ngeom), 0);
  ground_geom.assign(static_cast<std::size_t>(model->ngeom), 0);
  foot_of.assign(static_cast<std::size_t>(model->ngeom), -1);
  for (int g = 0; g < model->ngeom; ++g) {
    robot_geom[static_cast<std::size_t>(g)] = in_robot(model->geom_bodyid[g]);
    ground_geom[static_cast<std::size_t>(g)] = model->geom_bodyid[g] == 0;  // the world's (the floor)
  }
  for (int i = 0; i < robot.leg_count(); ++i)
    foot_of[static_cast<std::size_t>(foot_geom[static_cast<std::size_t>(i)])] = static_cast<char>(i);
  find_imu();
  beside_foot.assign(static_cast<std::size_t>(model->ngeom), -1);
  for (int g = 0; g < model->ngeom; ++g)
    for (int i = 0; i < robot.leg_count(); ++i)
      if (g != foot_geom[static_cast<std::size_t>(i)] &&
          model->geom_bodyid[g] == model->geom_bodyid[foot_geom[static_cast<std::size_t>(i)]])
        beside_foot[static_cast<std::size_t>(g)] = static_cast<char>(i);
  place(Vec3(px, py, robot.nominal_height), Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix(),
        standing_posture(robot));
}

}  // namespace

std::unique_ptr<Physics> make_mujoco(const legged::RobotModel& robot, const SimSettings& settings,
                                     const legged::JointMap& map, double x, double y, double yaw) {
  auto mujoco = std::make_unique<MujocoPhysics>(robot, settings, map);
  if (settings.mjcf.empty())
    mujoco->build(x, y, yaw);
  else
    mujoco->build_user(x, y, yaw);
  return mujoco;
}

}  // namespace detail
}  // namespace sim
