// URDF import: the keys of a robot config from a URDF (urdfdom parses it).
//
// What is read, in the zero pose (every joint angle 0), in the frame of the
// URDF's root link (the body):
// - the body: the root link and every link fixed to it;
// - the legs: each chain that leaves the body through a movable joint; a
//   leg is three revolute (or continuous) joints, ab/adduction about the
//   body's x axis, then hip flexion and knee about its y axis, with links
//   and fixed attachments between them, and a foot after the knee (a link
//   with a sphere collision, else the farthest link fixed to the shank);
//   the links may be bent and the joints' zeros anywhere (the lengths are
//   joint-to-joint distances in the leg's x-z plane);
// - mass: every link's; inertia about the whole robot's centre of mass;
// - hips: the hip-flexion joint's position relative to that centre of mass
//   moved sideways into the foot's plane: the sideways offsets of most
//   commercial legs (a thigh joint beside the ab/ad axis, a shank beside the
//   thigh) move the hip into the foot's plane, and the ab/ad axis stays
//   where the URDF has it: the sideways distance from it to that plane is
//   the leg's abduction_offset (the kinematics turn the foot about the true
//   axis); offsets along the axis or below it are folded into the hip;
// - link lengths: hip-flexion joint to knee, knee to the foot's centre, in
//   the leg's x-z plane; the legs must agree within 1 % (the model has one
//   pair of lengths);
// - torque limits: the joints' effort limits, the smallest over the legs;
// - body size: the largest box among the body's collision (else visual)
//   geometries; foot radius: the foot's sphere; names: the common prefix of
//   a leg's joint names.
// Legs are ordered front to back, left before right. Anything else is
// refused with a ConfigError that names the joint or link and the reason.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <utility>
#include <tuple>
#include <sstream>
#include <console_bridge/console.h>
#include <mutex>
#include <urdf_parser/urdf_parser.h>

#include "config_keys.hpp"

namespace legged::detail {
namespace {

using Iso = Eigen::Isometry3d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

Iso to_iso(const urdf::Pose& p) {
  Iso t = Iso::Identity();
  t.linear() =
      Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  t.translation() = Vec3(p.position.x, p.position.y, p.position.z);
  return t;
}

std::string num(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

std::string vec(const Vec3& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }

// A number for a message: 4 significant digits (num() is for keys, exact).
std::string shown(double v) {
  std::ostringstream s;
  s << std::setprecision(4) << v;
  return s.str();
}
std::string shown(const Vec3& v) { return shown(v.x()) + " " + shown(v.y()) + " " + shown(v.z()); }

// What a message calls the robot's file: the URDF's path, or, for URDF text
// (from_urdf_xml: the config's source already names it), "the model".
std::string model_named(const std::string& src) {
  const std::string text = " (URDF text)";
  return src.size() >= text.size() && src.compare(src.size() - text.size(), text.size(), text) == 0
             ? std::string("the model")
             : "the URDF " + src;
}

bool movable(const urdf::Joint& j) { return j.type != urdf::Joint::FIXED; }

// A link's collision (or visual) elements: urdfdom keeps them in an array
// when there are several and in the single member otherwise.
template <class T>
std::vector<std::shared_ptr<T>> elements(const std::vector<std::shared_ptr<T>>& array,
                                         const std::shared_ptr<T>& single) {
  if (!array.empty()) return array;
  if (single) return {single};
  return {};
}

// A link and everything fixed to it (a rigid group), with their poses.
struct Group {
  std::vector<std::pair<urdf::LinkConstSharedPtr, Iso>> links;
  std::vector<std::pair<urdf::JointConstSharedPtr, Iso>> exits;  // movable joints out, pose of the parent link
};

Group rigid_group(const urdf::LinkConstSharedPtr& first, const Iso& pose) {
  Group g;
  std::vector<std::pair<urdf::LinkConstSharedPtr, Iso>> todo{{first, pose}};
  while (!todo.empty()) {
    auto [link, t] = todo.back();
    todo.pop_back();
    g.links.emplace_back(link, t);
    for (std::size_t c = 0; c < link->child_joints.size(); ++c) {
      const auto& j = link->child_joints[c];
      if (movable(*j)) {
        g.exits.emplace_back(j, t);
      } else {
        todo.emplace_back(link->child_links[c], t * to_iso(j->parent_to_joint_origin_transform));
      }
    }
  }
  return g;
}

struct MassSum {
  double mass = 0;
  Vec3 moment = Vec3::Zero();                         // sum of m p
  std::vector<std::tuple<double, Vec3, Mat3>> parts;  // mass, CoM, inertia about it (body frame)

  void add(const Group& g) {
    for (const auto& [link, t] : g.links) {
      if (!link->inertial) continue;
      const auto& in = *link->inertial;
      if (!(in.mass >= 0) || !std::isfinite(in.mass))
        throw std::runtime_error("link " + link->name + ": mass " + num(in.mass) + " is not a mass");
      if (in.mass == 0) continue;
      const Iso c = t * to_iso(in.origin);
      Mat3 i;
      i << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      if (!i.allFinite()) throw std::runtime_error("link " + link->name + ": inertia is not finite");
      parts.emplace_back(in.mass, c.translation(), c.linear() * i * c.linear().transpose());
      mass += in.mass;
      moment += in.mass * c.translation();
    }
  }
};

struct LegShape {
  std::string name;
  Vec3 hip;          // hip-flexion joint, body frame (root link)
  double upper = 0;  // m
  double lower = 0;  // m
  Vec3 torque;       // effort limits; 0 where the URDF has none
  std::array<std::string, 3> joints;
  double foot_radius = 0;  // 0: no sphere found
  // The joint map's part (RobotModel::joint_map): +-1 where the URDF's axis
  // points along or against the library's (x, y, y), and the URDF's reading
  // in the library's zero pose (the straight leg), sign x the URDF pose's
  // library angle negated.
  Vec3 sign = Vec3::Ones();
  Vec3 offset = Vec3::Zero();
  // The knee's position limits (URDF reading, rad), where it has them.
  std::optional<std::pair<double, double>> knee_limits;
  // +1 or -1 (Leg::knee_direction): -1 where the knee's limits, in the
  // library's angles, lie more below zero than above.
  int knee_direction = 1;
  // m: the leg's plane (the foot's y) from the ab/ad joint, along the body's y.
  double abduction_offset = 0;
};

constexpr double axis_tolerance = 0.9998;  // cos(~1.1 deg)

// The foot of the shank's rigid group (its knee at `knee`): a sphere
// collision on the shank or fixed to it (the one farthest from the knee,
// its radius into `radius`), else the farthest link fixed to the shank;
// `best` the foot's distance from the knee.
std::optional<Vec3> find_foot(const Group& group, const Vec3& knee, double& radius, double& best) {
  std::optional<Vec3> foot;
  for (const auto& [link, t] : group.links)
    for (const auto& c : elements(link->collision_array, link->collision)) {
      if (!c->geometry || c->geometry->type != urdf::Geometry::SPHERE) continue;
      const Vec3 p = t * to_iso(c->origin).translation();
      const double d = (p - knee).norm();
      if (d > best) {
        best = d;
        foot = p;
        radius = static_cast<const urdf::Sphere&>(*c->geometry).radius;
      }
    }
  if (!foot) {
    for (std::size_t g = 1; g < group.links.size(); ++g) {
      const Vec3 p = group.links[g].second.translation();
      const double d = (p - knee).norm();
      if (d > best) {
        best = d;
        foot = p;
      }
    }
  }
  return foot;
}

// A leg's name: its joints' common prefix, without trailing separators
// (none: the first joint's child link's name).
std::string leg_name(const urdf::ModelInterface& model, const std::array<std::string, 3>& joints) {
  std::string prefix = joints[0];
  for (const auto& name : joints)
    prefix = prefix.substr(
        0, static_cast<std::size_t>(std::mismatch(prefix.begin(), prefix.end(), name.begin(), name.end()).first -
                                    prefix.begin()));
  while (!prefix.empty() && (prefix.back() == '_' || prefix.back() == '-' || prefix.back() == '/')) prefix.pop_back();
  return prefix.empty() ? model.getJoint(joints[0])->child_link_name : prefix;
}

// The leg that leaves the body through `j0` (its parent link at
// `parent_pose`), its links' masses added to `mass`; or a ConfigError
// saying why the chain is not a leg this library can drive.
LegShape read_leg(const urdf::ModelInterface& model, const std::string& src, const urdf::JointConstSharedPtr& j0,
                  const Iso& parent_pose, MassSum& mass) {
  LegShape leg;
  std::array<Vec3, 3> joint_at;
  urdf::JointConstSharedPtr j = j0;
  Iso parent = parent_pose;
  Group group;
  for (std::size_t i = 0; i < 3; ++i) {
    if (j->type != urdf::Joint::REVOLUTE && j->type != urdf::Joint::CONTINUOUS)
      throw ConfigError(src, "joint " + j->name,
                        "is not revolute (prismatic, planar and floating joints are not supported in a leg)");
    if (j->mimic)
      throw ConfigError(src, "joint " + j->name, "mimics another joint: a leg's three joints must be independent");
    const Iso pose = parent * to_iso(j->parent_to_joint_origin_transform);
    joint_at[i] = pose.translation();
    leg.joints[i] = j->name;
    leg.torque[static_cast<int>(i)] = j->limits ? j->limits->effort : 0.0;
    if (i == 2 && j->type == urdf::Joint::REVOLUTE && j->limits && j->limits->upper > j->limits->lower)
      leg.knee_limits = std::make_pair(j->limits->lower, j->limits->upper);
    const Vec3 a(j->axis.x, j->axis.y, j->axis.z);
    if (!(a.norm() > 0)) throw ConfigError(src, "joint " + j->name, "has a zero axis");
    const Vec3 axis = pose.linear() * a.normalized();
    const Vec3 want = i == 0 ? Vec3::UnitX() : Vec3::UnitY();
    leg.sign[static_cast<int>(i)] = axis.dot(want) > 0 ? 1.0 : -1.0;
    if (!(std::abs(axis.dot(want)) >= axis_tolerance))
      throw ConfigError(src, "joint " + j->name,
                        "turns about (" + shown(axis) + ") in the body frame; a leg's " +
                            (i == 0 ? std::string("first joint (ab/adduction) must turn about the body's x axis")
                                    : std::string("second and third joints (hip flexion, knee) must turn about the "
                                                  "body's y axis")));
    const auto link = model.getLink(j->child_link_name);
    if (!link) throw ConfigError(src, "joint " + j->name, "has no child link");
    group = rigid_group(link, pose);
    mass.add(group);
    if (i < 2) {
      if (group.exits.empty())
        throw ConfigError(src, "joint " + leg.joints[0],
                          "starts a chain of " + std::to_string(i + 1) + " actuated joint" + (i ? "s" : "") +
                              "; a leg has 3 (ab/adduction, hip flexion, knee)");
      if (group.exits.size() > 1)
        throw ConfigError(src, "link " + link->name,
                          "has " + std::to_string(group.exits.size()) + " movable joints below it (" +
                              group.exits[0].first->name + ", " + group.exits[1].first->name +
                              "): a leg is one chain of 3 joints");
      j = group.exits[0].first;
      parent = group.exits[0].second;
    }
  }
  if (!group.exits.empty())
    throw ConfigError(src, "joint " + group.exits[0].first->name,
                      "is a fourth actuated joint in the leg that starts at " + leg.joints[0] +
                          "; a leg has 3 (ab/adduction, hip flexion, knee)");
  double best = -1;
  const std::optional<Vec3> foot = find_foot(group, joint_at[2], leg.foot_radius, best);
  if (!foot || best < 1e-3)
    throw ConfigError(src, "joint " + leg.joints[2],
                      "has no foot below it: give the shank a sphere collision at the foot, or a link fixed at the "
                      "foot (as most URDFs do: <joint type=\"fixed\"> to a foot link)");
  // The links are the joint-to-joint distances in the leg's sagittal (x, z)
  // plane: how a link is bent, and where the URDF puts a joint's zero, do
  // not matter to the model (its q = 0 hangs the foot below the hip; which
  // way a knee bends is its knee_direction, from its limits, below). The
  // model's leg plane is the foot's, y = foot.y: sideways offsets between
  // the joints (a shank beside the thigh, a thigh joint beside the ab/ad
  // axis) move the hip into it.
  auto sagittal = [](const Vec3& d) { return Vec3(d.x(), 0, d.z()); };
  const Vec3 thigh = sagittal(joint_at[2] - joint_at[1]), shank = sagittal(*foot - joint_at[2]);
  leg.hip = Vec3(joint_at[1].x(), foot->y(), joint_at[1].z());
  const Vec3 abad = leg.hip - joint_at[0];
  // The sideways part turns with the ab/ad joint (Leg::abduction_offset);
  // the rest, along the ab/ad axis or below it, stays folded into the hip.
  if (std::abs(abad.y()) > 1e-9) leg.abduction_offset = abad.y();
  if (!(abad.norm() <= thigh.norm()))
    throw ConfigError(src, "joint " + leg.joints[1],
                      "the leg's plane (its foot's y) and its thigh joint are " + shown(abad.norm()) +
                          " m from the ab/adduction joint " + leg.joints[0] +
                          ": more than the thigh's length; not a leg shape this library supports");
  leg.upper = thigh.norm();
  leg.lower = shank.norm();
  // The URDF's zero pose in the library's angles: the ab/ad at 0 (the leg's
  // plane is taken vertical there, above), the thigh and the shank at their
  // directions' angles from straight down (the library's q1 turns the thigh
  // from -z towards -x, q1 + q2 the shank). A URDF reading of 0 there means
  // offset = -sign x that angle.
  const double thigh_angle = std::atan2(-thigh.x(), -thigh.z()), shank_angle = std::atan2(-shank.x(), -shank.z());
  const Vec3 zero_pose(0, thigh_angle, shank_angle - thigh_angle);
  for (int a = 0; a < 3; ++a) leg.offset[a] = zero_pose[a] == 0 ? 0.0 : -leg.sign[a] * zero_pose[a];
  // The knee's direction from its limits: the library's angle is
  // sign x (reading - offset); a knee whose range lies mostly below the
  // library's zero (Go1's and A1's, [-2.8, -0.9] rad) bends the
  // other way, and the inverse kinematics must put it there.
  if (leg.knee_limits) {
    const double a = leg.sign[2] * (leg.knee_limits->first - leg.offset[2]),
                 b = leg.sign[2] * (leg.knee_limits->second - leg.offset[2]);
    if (a + b < 0) leg.knee_direction = -1;
  }
  leg.name = leg_name(model, leg.joints);
  return leg;
}

// The largest box of the body (collision boxes first, else visual), as the
// extent of its axis-aligned bounding box in the body frame.
std::optional<Vec3> body_box(const Group& body) {
  for (bool collision : {true, false}) {
    std::optional<Vec3> best;
    for (const auto& [link, t] : body.links) {
      std::vector<std::pair<urdf::GeometrySharedPtr, urdf::Pose>> geoms;
      if (collision) {
        for (const auto& c : elements(link->collision_array, link->collision))
          geoms.emplace_back(c->geometry, c->origin);
      } else {
        for (const auto& v : elements(link->visual_array, link->visual)) geoms.emplace_back(v->geometry, v->origin);
      }
      for (const auto& [g, origin] : geoms) {
        if (!g || g->type != urdf::Geometry::BOX) continue;
        const auto& d = static_cast<const urdf::Box&>(*g).dim;
        const Mat3 r = (t * to_iso(origin)).linear();
        const Vec3 extent = r.cwiseAbs() * Vec3(d.x, d.y, d.z);
        if (!best || extent.prod() > best->prod()) best = extent;
      }
    }
    if (best) return best;
  }
  return std::nullopt;
}

// The legs that leave `body` (the rigid group named `body_name`), their
// links' masses added to `mass`; 2 to 6 of them, else a ConfigError.
std::vector<LegShape> read_legs(const urdf::ModelInterface& model, const std::string& src, const Group& body,
                                const std::string& body_name, MassSum& mass) {
  std::vector<LegShape> legs;
  for (const auto& [j, pose] : body.exits) {
    if (j->type == urdf::Joint::FLOATING || j->type == urdf::Joint::PLANAR || j->type == urdf::Joint::PRISMATIC)
      throw ConfigError(src, "joint " + j->name,
                        "leaves the body and is not revolute: every movable joint of the body must start a leg");
    legs.push_back(read_leg(model, src, j, pose, mass));
  }
  if (legs.size() < static_cast<std::size_t>(min_legs) || legs.size() > static_cast<std::size_t>(max_legs)) {
    std::string list;
    for (const auto& l : legs) list += (list.empty() ? "" : ", ") + l.joints[0];
    throw ConfigError(src, "legs.count",
                      "the URDF's body (" + body_name + ") has " + std::to_string(legs.size()) + " legs (" +
                          (list.empty() ? std::string("none") : list) + "); " + std::to_string(min_legs) + " to " +
                          std::to_string(max_legs) + " are supported");
  }
  return legs;
}

// The robot's inertia about its CoM `com`, from its parts' (parallel axes).
Mat3 inertia_about(const MassSum& mass, const Vec3& com) {
  Mat3 inertia = Mat3::Zero();
  for (const auto& [m, c, i] : mass.parts) {
    const Vec3 r = c - com;
    inertia += i + m * (r.squaredNorm() * Mat3::Identity() - r * r.transpose());
  }
  return inertia;
}

// The legs front to back, then left to right (hips within 1 cm in x are a
// row); a ConfigError for legs of different lengths.
void sort_and_check_legs(std::vector<LegShape>& legs, const std::string& src) {
  std::stable_sort(legs.begin(), legs.end(), [](const LegShape& a, const LegShape& b) {
    const double ra = std::round(a.hip.x() / 0.01), rb = std::round(b.hip.x() / 0.01);
    return ra != rb ? ra > rb : a.hip.y() > b.hip.y();
  });
  const LegShape& first = legs.front();
  for (const auto& l : legs) {
    for (const auto& [len, ref, what, joint] : {std::tuple{l.upper, first.upper, "thigh", l.joints[2]},
                                                std::tuple{l.lower, first.lower, "shank", l.joints[2]}})
      if (std::abs(len - ref) > 0.01 * ref)
        throw ConfigError(src, "joint " + joint,
                          std::string("the leg's ") + what + " is " + shown(len) + " m, the first leg's (" +
                              first.name + ") " + shown(ref) + " m: legs of different lengths are not supported");
  }
}

// Each leg's section: its name (made unique), hip, joints, signs, zeros,
// and where the URDF says so, its knee's direction and its ab/ad offset.
template <class Set>
void set_leg_keys(const Keys& keys, Set& set, const std::vector<LegShape>& legs, const Vec3& com) {
  for (std::size_t i = 0; i < legs.size(); ++i) {
    const std::string sec = "leg" + std::to_string(i);
    bool repeated = false;
    for (std::size_t k = 0; k < i; ++k) repeated = repeated || legs[k].name == legs[i].name;
    std::ostringstream name;
    name << legs[i].name;
    if (repeated) name << '_' << i;
    set(sec + ".name", name.str());
    set(sec + ".hip", vec(legs[i].hip - com));
    set(sec + ".joints", legs[i].joints[0] + " " + legs[i].joints[1] + " " + legs[i].joints[2]);
    set(sec + ".joint_sign", vec(legs[i].sign));
    set(sec + ".joint_offset", vec(legs[i].offset));
    // The config may say otherwise (its knee_direction wins over the limits' guess).
    if (legs[i].knee_direction != 1 && !keys.has(sec + ".knee_direction"))
      set(sec + ".knee_direction", std::to_string(legs[i].knee_direction));
    if (legs[i].abduction_offset != 0 && !keys.has(sec + ".abduction_offset"))
      set(sec + ".abduction_offset", num(legs[i].abduction_offset));
  }
}

void add_from_model(Keys& keys, const urdf::ModelInterface& model, const std::string& src) {
  keys.urdf_path = src;
  auto root = model.getRoot();
  if (!root) throw ConfigError(src, "<urdf>", "has no root link");
  // A world link with one floating joint to the robot: start at the robot.
  if (root->child_joints.size() == 1 && root->child_joints[0]->type == urdf::Joint::FLOATING)
    root = root->child_links[0];
  const Group body = rigid_group(root, Iso::Identity());
  MassSum mass;
  mass.add(body);
  std::vector<LegShape> legs = read_legs(model, src, body, root->name, mass);
  if (!(mass.mass > 0))
    throw ConfigError(src, "body.mass", "the URDF's links carry no mass (no <inertial> with a mass > 0)");
  const Vec3 com = mass.moment / mass.mass;
  const Mat3 inertia = inertia_about(mass, com);
  sort_and_check_legs(legs, src);
  auto set = [&](const std::string& key, const std::string& value) {
    if (keys.has(key))
      throw ConfigError(keys.source, key,
                        "is given by " + model_named(src) + " (" + value + "): remove it from the config");
    keys.values[key] = value;
    keys.from_urdf.insert(key);
  };
  if (!model.getName().empty() && !keys.has("name")) {
    keys.values["name"] = model.getName();
    keys.from_urdf.insert("name");
  }
  set("body.mass", num(mass.mass));
  set("body.inertia", num(inertia(0, 0)) + " " + num(inertia(1, 1)) + " " + num(inertia(2, 2)) + " " +
                          num(inertia(0, 1)) + " " + num(inertia(0, 2)) + " " + num(inertia(1, 2)));
  // The body's box, if the URDF has one as long as half the hips' span (a
  // small box is a sensor's or a mount's, not the trunk's).
  double span_x = 0, span_y = 0;
  for (const auto& a : legs)
    for (const auto& b : legs) {
      span_x = std::max(span_x, std::abs(a.hip.x() - b.hip.x()));
      span_y = std::max(span_y, std::abs(a.hip.y() - b.hip.y()));
    }
  const auto box = body_box(body);
  if (box && (*box).x() >= 0.5 * span_x && (*box).y() >= 0.25 * span_y) {
    set("body.size", vec(*box));
  } else if (!keys.has("body.size")) {
    throw ConfigError(keys.source, "body.size",
                      "missing: " + model_named(src) + " has no box for the body " +
                          (box ? "at least half as long as its hips' spread along x (" + shown(span_x) +
                                     " m) and a quarter as wide as along y (" + shown(span_y) +
                                     " m; its largest box: " + shown(*box) + " m)"
                               : std::string("(meshes only)")) +
                          "; give body.size = length width height (m) in the config");
  }
  double upper = 0, lower = 0;
  for (const auto& l : legs) {
    upper += l.upper / static_cast<double>(legs.size());
    lower += l.lower / static_cast<double>(legs.size());
  }
  set("legs.upper_length", num(upper));
  set("legs.lower_length", num(lower));
  set("legs.count", std::to_string(legs.size()));
  bool radius = true, torque = true;
  Vec3 limit = Vec3::Constant(std::numeric_limits<double>::infinity());
  for (const auto& l : legs) {
    radius = radius && l.foot_radius > 0;
    torque = torque && l.torque.minCoeff() > 0;
    limit = limit.cwiseMin(l.torque);
  }
  if (radius) {
    double r = legs.front().foot_radius;
    for (const auto& l : legs) r = std::min(r, l.foot_radius);
    set("legs.foot_radius", num(r));
  }
  if (torque)
    set("legs.max_joint_torque", vec(limit));
  else if (!keys.has("legs.max_joint_torque"))
    throw ConfigError(keys.source, "legs.max_joint_torque",
                      "a joint of " + model_named(src) + " has no effort limit: give the limits in the config");
  set_leg_keys(keys, set, legs, com);
}

}  // namespace

void add_urdf_keys_from_xml(Keys& keys, const std::string& xml, const std::string& path) {
  // urdfdom says why it refuses a file through console_bridge: catch its
  // errors for our message instead of letting them reach stderr.
  struct Capture : console_bridge::OutputHandler {
    std::string errors;
    void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
      if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) errors += (errors.empty() ? "" : "; ") + text;
    }
  } capture;
  static std::mutex console;  // console_bridge's handler is global
  urdf::ModelInterfaceSharedPtr model;
  {
    const std::lock_guard lock(console);
    console_bridge::useOutputHandler(&capture);
    try {
      model = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      capture.errors += e.what();
      model.reset();
    }
    console_bridge::restorePreviousOutputHandler();
  }
  if (!model)
    throw ConfigError(path, "<urdf>",
                      "urdfdom could not parse it" + (capture.errors.empty() ? std::string() : ": " + capture.errors));
  try {
    add_from_model(keys, *model, path);
  } catch (const ConfigError&) {
    throw;
  } catch (const std::exception& e) {
    throw ConfigError(path, "<urdf>", e.what());
  }
}

void add_urdf_keys(Keys& keys, const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(keys.source, "urdf", "cannot open the URDF " + path);
  std::stringstream text;
  text << in.rdbuf();
  add_urdf_keys_from_xml(keys, text.str(), path);
}

}  // namespace legged::detail
