// The MJCF import: a robot config that names an MJCF model (`mjcf =
// robot.xml`) becomes a legged::RobotModel through MuJoCo's compiled model.
// MuJoCo parses the file (includes, defaults, degrees or radians, inertias
// from geoms); the robot from its trunk down is then written as URDF text
// and read by the library's URDF import, so that both formats meet the same
// rules (three hinges a leg, ab/ad about x, hip and knee about y, a foot
// below the knee, legs of one length) and the same messages. The INI gives
// what a model does not say (body.nominal_height, legs.friction,
// legs.max_normal_force, ...). Also the helpers the MuJoCo engine shares
// (mujoco_model.hpp).
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iomanip>
#include <memory>
#include <mutex>
#include <sstream>
#include <vector>

#include "mujoco_model.hpp"
#include "physics.hpp"

namespace sim::detail {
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

std::string num(double v) {
  std::ostringstream out;
  out << std::setprecision(17) << v;
  return out.str();
}
std::string vec(const Vec3& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }
Vec3 vec3(const mjtNum* p) { return {p[0], p[1], p[2]}; }
Mat3 rotation(const mjtNum* q) { return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix(); }
// URDF's rpy: R = Rz(yaw) Ry(pitch) Rx(roll).
std::string rpy(const Mat3& r) {
  const double roll = std::atan2(r(2, 1), r(2, 2));
  const double pitch = std::atan2(-r(2, 0), std::hypot(r(2, 1), r(2, 2)));
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  return num(roll) + " " + num(pitch) + " " + num(yaw);
}
std::string name(const mjModel* m, int type, int id) {
  const char* n = mj_id2name(m, type, id);
  return n ? std::string(n) : std::string();
}
std::string body_name(const mjModel* m, int b) {
  const std::string n = name(m, mjOBJ_BODY, b);
  return n.empty() ? "body" + std::to_string(b) : n;
}
// XML-safe text (names go into attributes).
std::string xml(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '"')
      out += "&quot;";
    else if (c == '&')
      out += "&amp;";
    else if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else
      out += c;
  }
  return out;
}
bool has_plane(const mjModel* m) {
  for (int g = 0; g < m->ngeom; ++g)
    if (m->geom_bodyid[g] == 0 && m->geom_type[g] == mjGEOM_PLANE) return true;
  return false;
}
mjModel* load(const std::string& file, const mjVFS* vfs, const std::string& path) {
  char message[1000] = "";
  mjModel* m = mj_loadXML(file.c_str(), vfs, message, sizeof message);
  if (!m) throw SimError("mjcf: " + path + ": MuJoCo does not load it: " + message);
  return m;
}

}  // namespace

void install_handlers() {
  std::call_once(handlers_installed, [] {
    mju_user_error = on_error;
    mju_user_warning = on_warning;
  });
}

mjModel* load_model_file(const std::string& path, double friction) {
  install_handlers();
  mjModel* m = load(path, nullptr, path);
  if (has_plane(m)) return m;
  mj_deleteModel(m);
  // A scene beside the file that includes it and adds the floor (as
  // MuJoCo's own model collections do), in memory: the file is read from
  // its directory, and its includes and assets resolve from there. The
  // floor collides with every geom that collides with anything (all bits:
  // the file's own defaults apply to it too).
  const auto slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
  const std::string file = slash == std::string::npos ? path : path.substr(slash + 1);
  const std::string scene = "mcts_gait_scene_of_" + file;
  const std::string text =
      "<mujoco model=\"mcts_gait scene\">\n  <include file=\"" + xml(file) +
      "\"/>\n  <worldbody>\n    <geom name=\"mcts_gait_floor\" type=\"plane\" size=\"0 0 1\" friction=\"" +
      num(friction) +
      " 0.005 0.0001\" condim=\"3\" contype=\"2147483647\" conaffinity=\"2147483647\"/>\n"
      "  </worldbody>\n</mujoco>\n";
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), scene.c_str(), static_cast<int>(text.size())) != 0)
    throw SimError("mjcf: could not make the scene's virtual file");
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), scene.c_str())], text.data(), text.size());
  try {
    m = load(dir + scene, vfs.get(), path);
  } catch (...) {
    mj_deleteVFS(vfs.get());
    throw;
  }
  mj_deleteVFS(vfs.get());
  return m;
}

int free_trunk(const mjModel* m, const std::string& path) {
  int best = -1, most = -1;
  for (int b = 1; b < m->nbody; ++b) {
    if (m->body_parentid[b] != 0 || m->body_jntnum[b] != 1 || m->jnt_type[m->body_jntadr[b]] != mjJNT_FREE) continue;
    int joints = 0;
    for (int c = b + 1; c < m->nbody; ++c) {
      int a = c;
      while (a > b) a = m->body_parentid[a];
      if (a == b) joints += m->body_jntnum[c];
    }
    if (joints > most) {
      most = joints;
      best = b;
    }
  }
  if (best < 0)
    throw SimError("mjcf: " + path +
                   ": no body floats (a child of <worldbody> with a <freejoint/>): the robot's trunk must be one");
  return best;
}

Drive torque_drive(const mjModel* m, int joint, const std::string& path) {
  const std::string jn = name(m, mjOBJ_JOINT, joint);
  Drive d;
  for (int a = 0; a < m->nu; ++a) {
    if (m->actuator_trntype[a] != mjTRN_JOINT || m->actuator_trnid[2 * a] != joint) continue;
    std::string an = name(m, mjOBJ_ACTUATOR, a);
    if (an.empty()) an = "number " + std::to_string(a);
    if (d.actuator >= 0)
      throw SimError("mjcf: " + path + ": joint '" + jn + "' has two actuators (" +
                     name(m, mjOBJ_ACTUATOR, d.actuator) + ", " + an + "): give it one torque motor");
    const mjtNum* bias = m->actuator_biasprm + mjNBIAS * a;
    const mjtNum* gain = m->actuator_gainprm + mjNGAIN * a;
    const bool servo = m->actuator_biastype[a] != mjBIAS_NONE && (bias[1] != 0 || bias[2] != 0);
    if (servo)
      throw SimError(
          "mjcf: " + path + ": actuator '" + an + "' on joint '" + jn + "' is a " +
          (bias[1] != 0 ? "position servo (kp = " + num(gain[0]) + ")" : "velocity servo (kv = " + num(gain[0]) + ")") +
          "; mcts_gait commands joint torques: make it <motor joint=\"" + jn +
          "\" gear=\"1\" ctrlrange=\"-tau tau\"/> with the joint's torque limit");
    if (m->actuator_dyntype[a] != mjDYN_NONE || m->actuator_gaintype[a] != mjGAIN_FIXED ||
        m->actuator_biastype[a] == mjBIAS_MUSCLE || m->actuator_biastype[a] == mjBIAS_USER)
      throw SimError(
          "mjcf: " + path + ": actuator '" + an + "' on joint '" + jn +
          "' is not a torque motor (it has activation dynamics or a non-constant gain): make it <motor joint=\"" + jn +
          "\"/>");
    const double gear = m->actuator_gear[6 * a] * gain[0];
    if (!(std::abs(gear) > 0))
      throw SimError("mjcf: " + path + ": actuator '" + an + "' on joint '" + jn + "' has a zero gear or gain");
    d.actuator = a;
    d.gear = gear;
    double limit = 0;
    if (m->actuator_ctrllimited[a])
      limit =
          std::abs(gear) * std::max(std::abs(m->actuator_ctrlrange[2 * a]), std::abs(m->actuator_ctrlrange[2 * a + 1]));
    if (m->actuator_forcelimited[a]) {
      const double f = std::max(std::abs(m->actuator_forcerange[2 * a]), std::abs(m->actuator_forcerange[2 * a + 1]));
      limit = limit > 0 ? std::min(limit, f) : f;
    }
    if (!(limit > 0))
      throw SimError("mjcf: " + path + ": actuator '" + an + "' on joint '" + jn +
                     "' has no torque limit: give it ctrlrange=\"-tau tau\" (with ctrllimited, or autolimits) or a "
                     "forcerange");
    d.limit = limit;
  }
  if (d.actuator < 0)
    throw SimError("mjcf: " + path + ": joint '" + jn + "' has no actuator: give it <motor joint=\"" + jn +
                   "\" gear=\"1\" ctrlrange=\"-tau tau\"/> (mcts_gait commands joint torques)");
  return d;
}

Foot foot_below(const mjModel* m, int knee) {
  const int knee_body = m->jnt_bodyid[knee];
  Foot best;
  double far = -1;
  for (int g = 0; g < m->ngeom; ++g) {
    // A sphere that collides (the URDF form's collision spheres).
    if (m->geom_type[g] != mjGEOM_SPHERE || (m->geom_contype[g] == 0 && m->geom_conaffinity[g] == 0)) continue;
    int b = m->geom_bodyid[g];
    while (b > knee_body) b = m->body_parentid[b];
    if (b != knee_body) continue;
    // In the knee body's frame at the model's zero pose: body_pos chains.
    Vec3 p = vec3(m->geom_pos + 3 * g);
    for (int c = m->geom_bodyid[g]; c != knee_body; c = m->body_parentid[c])
      p = vec3(m->body_pos + 3 * c) + rotation(m->body_quat + 4 * c) * p;
    const double d = (p - vec3(m->jnt_pos + 3 * knee)).norm();
    if (d > far) {
      far = d;
      best = {g, m->geom_size[3 * g]};
    }
  }
  return best;
}

std::string urdf_of(const mjModel* m, int trunk, const std::string& path) {
  std::vector<int> bodies;
  for (int b = trunk; b < m->nbody; ++b) {
    int a = b;
    while (a > trunk) a = m->body_parentid[a];
    if (a == trunk) bodies.push_back(b);
  }
  // Each link's frame is its body's moved to the body's hinge (URDF puts a
  // joint at its child link's origin).
  std::vector<Vec3> at(static_cast<std::size_t>(m->nbody), Vec3::Zero());
  std::ostringstream u;
  const std::string model_name = m->names[0] ? std::string(m->names) : std::string("mjcf robot");
  u << "<?xml version=\"1.0\"?>\n<robot name=\"" << xml(model_name) << "\">\n";
  for (int b : bodies) {
    const std::string bn = body_name(m, b);
    if (b != trunk && m->body_jntnum[b] > 1)
      throw SimError("mjcf: " + path + ": body '" + bn + "' has " + std::to_string(m->body_jntnum[b]) +
                     " joints: a leg's body turns about one hinge");
    if (b != trunk && m->body_jntnum[b] == 1) {
      const int j = m->body_jntadr[b];
      const std::string jn = name(m, mjOBJ_JOINT, j);
      if (m->jnt_type[j] != mjJNT_HINGE)
        throw SimError("mjcf: " + path + ": joint '" + (jn.empty() ? bn : jn) +
                       "' is not a hinge (slide, ball and free joints are not supported below the trunk)");
      if (jn.empty()) throw SimError("mjcf: " + path + ": the hinge of body '" + bn + "' has no name: give it one");
      if (m->qpos0[m->jnt_qposadr[j]] != 0)
        throw SimError("mjcf: " + path + ": joint '" + jn + "' has ref = " + num(m->qpos0[m->jnt_qposadr[j]]) +
                       ": its zero is not the pose the model is written in; ref 0 is supported");
      at[static_cast<std::size_t>(b)] = vec3(m->jnt_pos + 3 * j);
    }
    const Vec3 o = at[static_cast<std::size_t>(b)];
    u << "  <link name=\"" << xml(bn) << "\">\n";
    if (m->body_mass[b] > 0) {
      const mjtNum* i = m->body_inertia + 3 * b;
      u << "    <inertial><origin xyz=\"" << vec(vec3(m->body_ipos + 3 * b) - o) << "\" rpy=\""
        << rpy(rotation(m->body_iquat + 4 * b)) << "\"/><mass value=\"" << num(m->body_mass[b]) << "\"/><inertia ixx=\""
        << num(i[0]) << "\" iyy=\"" << num(i[1]) << "\" izz=\"" << num(i[2])
        << "\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>\n";
    }
    for (int g = 0; g < m->ngeom; ++g) {
      if (m->geom_bodyid[g] != b) continue;
      const int type = m->geom_type[g];
      if (type != mjGEOM_SPHERE && type != mjGEOM_BOX) continue;
      const bool collides = m->geom_contype[g] != 0 || m->geom_conaffinity[g] != 0;
      const mjtNum* size = m->geom_size + 3 * g;
      const std::string shape = type == mjGEOM_SPHERE ? "<sphere radius=\"" + num(size[0]) + "\"/>"
                                                      : "<box size=\"" + vec(2 * vec3(size)) + "\"/>";
      const char* tag = collides ? "collision" : "visual";
      u << "    <" << tag << "><origin xyz=\"" << vec(vec3(m->geom_pos + 3 * g) - o) << "\" rpy=\""
        << rpy(rotation(m->geom_quat + 4 * g)) << "\"/><geometry>" << shape << "</geometry></" << tag << ">\n";
    }
    u << "  </link>\n";
    if (b == trunk) continue;
    const int p = m->body_parentid[b];
    const Mat3 r = rotation(m->body_quat + 4 * b);
    const Vec3 origin = vec3(m->body_pos + 3 * b) + r * o - at[static_cast<std::size_t>(p)];
    if (m->body_jntnum[b] == 0) {
      u << "  <joint name=\"" << xml(bn) << "_weld\" type=\"fixed\"><parent link=\"" << xml(body_name(m, p))
        << "\"/><child link=\"" << xml(bn) << "\"/><origin xyz=\"" << vec(origin) << "\" rpy=\"" << rpy(r)
        << "\"/></joint>\n";
      continue;
    }
    const int j = m->body_jntadr[b];
    const std::string jn = name(m, mjOBJ_JOINT, j);
    const Drive d = torque_drive(m, j, path);
    const bool limited = m->jnt_limited[j];
    u << "  <joint name=\"" << xml(jn) << "\" type=\"" << (limited ? "revolute" : "continuous") << "\"><parent link=\""
      << xml(body_name(m, p)) << "\"/><child link=\"" << xml(bn) << "\"/><origin xyz=\"" << vec(origin) << "\" rpy=\""
      << rpy(r) << "\"/><axis xyz=\"" << vec(vec3(m->jnt_axis + 3 * j)) << "\"/><limit effort=\"" << num(d.limit)
      << "\" velocity=\"100\"";
    if (limited) u << " lower=\"" << num(m->jnt_range[2 * j]) << "\" upper=\"" << num(m->jnt_range[2 * j + 1]) << "\"";
    u << "/></joint>\n";
  }
  u << "</robot>\n";
  return u.str();
}

namespace {
// New data for m, its trunk's free joint at the origin and unrotated (the
// rest at qpos0); the caller deletes it.
mjData* trunk_at_origin(const mjModel* m, int trunk) {
  mjData* d = mj_makeData(m);
  if (!d) throw SimError("engine mujoco: out of memory for the model's data");
  mjtNum* f = d->qpos + m->jnt_qposadr[m->body_jntadr[trunk]];
  f[0] = f[1] = f[2] = 0;
  f[3] = 1;
  f[4] = f[5] = f[6] = 0;
  return d;
}
}  // namespace

Vec3 zero_pose_com(const mjModel* m, int trunk) {
  mjData* d = trunk_at_origin(m, trunk);
  for (int j = 0; j < m->njnt; ++j)
    if (m->jnt_type[j] == mjJNT_HINGE) d->qpos[m->jnt_qposadr[j]] = 0;
  mj_kinematics(m, d);
  mj_comPos(m, d);
  const Vec3 c(d->subtree_com[3 * trunk], d->subtree_com[3 * trunk + 1], d->subtree_com[3 * trunk + 2]);
  mj_deleteData(d);
  return c;
}

MassAtPose standing_mass(const mjModel* m, int trunk, const legged::RobotModel& robot) {
  const auto q = standing_posture(robot);
  mjData* d = trunk_at_origin(m, trunk);
  for (int i = 0; i < robot.leg_count(); ++i)
    for (int j = 0; j < 3; ++j) {
      const auto li = static_cast<std::size_t>(i), lj = static_cast<std::size_t>(j);
      const int id = mj_name2id(m, mjOBJ_JOINT, robot.legs[li].joint_names[lj].c_str());
      if (id < 0) continue;  // checked where the engine is built
      const auto& map = robot.joint_map.joints[li][lj];
      d->qpos[m->jnt_qposadr[id]] = map.sign * q[li][j] + map.offset;
    }
  mj_kinematics(m, d);
  mj_comPos(m, d);
  MassAtPose out;
  out.com = Vec3(d->subtree_com[3 * trunk], d->subtree_com[3 * trunk + 1], d->subtree_com[3 * trunk + 2]);
  for (int b = 1; b < m->nbody; ++b) {
    if (m->body_rootid[b] != trunk) continue;
    Mat3 r;
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 3; ++c) r(a, c) = d->ximat[9 * b + 3 * a + c];
    const Vec3 diag(m->body_inertia[3 * b], m->body_inertia[3 * b + 1], m->body_inertia[3 * b + 2]);
    const Vec3 p = Vec3(d->xipos[3 * b], d->xipos[3 * b + 1], d->xipos[3 * b + 2]) - out.com;
    out.inertia += r * diag.asDiagonal() * r.transpose() +
                   m->body_mass[b] * (p.squaredNorm() * Mat3::Identity() - p * p.transpose());
  }
  mj_deleteData(d);
  return out;
}

legged::RobotModel robot_from_mjcf(const std::string& mjcf_path, const std::string& ini_text,
                                   const std::string& source) {
  install_handlers();
  mjModel* m = load(mjcf_path, nullptr, mjcf_path);  // as written (no floor: the robot is what is read)
  std::string urdf;
  try {
    urdf = urdf_of(m, free_trunk(m, mjcf_path), mjcf_path);
  } catch (...) {
    mj_deleteModel(m);
    throw;
  }
  // The legs' link masses (RobotModel::link_masses: the torque law holds
  // heavy legs up), averaged over the legs: what each joint's body carries
  // below it less what the next joint's does.
  legged::RobotModel robot;
  try {
    robot = legged::RobotModel::from_urdf_xml(urdf, ini_text, source + " with the MJCF " + mjcf_path);
    Vec3 links = Vec3::Zero();
    for (const auto& leg : robot.legs) {
      std::array<double, 3> carried{};
      for (int j = 0; j < 3; ++j) {
        const int id = mj_name2id(m, mjOBJ_JOINT, leg.joint_names[static_cast<std::size_t>(j)].c_str());
        carried[static_cast<std::size_t>(j)] = id < 0 ? 0.0 : m->body_subtreemass[m->jnt_bodyid[id]];
      }
      links += Vec3(carried[0] - carried[1], carried[1] - carried[2], carried[2]);
    }
    robot.link_masses = links / static_cast<double>(robot.legs.size());
    // The controller's CoM and inertia where the robot stands, not where the
    // zero pose (the import's) has them: the hips move by the CoM's shift,
    // the posture with them (a few fixed-point steps; the shift's change is
    // second order).
    const int trunk = free_trunk(m, mjcf_path);
    const legged::RobotModel zero_pose = robot;
    const Vec3 c0 = zero_pose_com(m, trunk);  // the RobotModel's origin so far
    Vec3 shift = Vec3::Zero();                // the standing CoM less c0, trunk frame
    for (int it = 0; it < 6; ++it) {
      for (std::size_t i = 0; i < robot.legs.size(); ++i) robot.legs[i].hip = zero_pose.legs[i].hip - shift;
      shift = standing_mass(m, trunk, robot).com - c0;
    }
    for (std::size_t i = 0; i < robot.legs.size(); ++i) robot.legs[i].hip = zero_pose.legs[i].hip - shift;
    robot.inertia = standing_mass(m, trunk, robot).inertia;
  } catch (...) {
    mj_deleteModel(m);
    throw;
  }
  mj_deleteModel(m);
  return robot;
}

}  // namespace sim::detail
