// The ODE engine (the only code that knows ODE): the robot built from its
// RobotModel as ODE bodies, hinges and contacts, stepped behind the engine
// seam (physics.hpp) for sim::Simulation.
#include <ode/ode.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <mutex>

#include "legged/model/leg_kinematics.hpp"
#include "physics.hpp"

namespace sim {
namespace {

using Mat3 = Eigen::Matrix3d;

std::once_flag ode_init;

Mat3 rot_x(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }
Mat3 rot_y(double a) { return Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(); }

void set_rotation(dBodyID b, const Mat3& r) {
  dMatrix3 m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m[4 * i + j] = r(i, j);
    m[4 * i + 3] = 0;
  }
  dBodySetRotation(b, m);
}
Mat3 rotation_of(dBodyID b) {
  const dReal* m = dBodyGetRotation(b);
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = m[4 * i + j];
  return r;
}
Vec3 vec(const dReal* v) { return {v[0], v[1], v[2]}; }

// Geom tags (dGeomSetData): feet carry 1 + leg, other robot parts a negative code.
constexpr std::intptr_t trunk_tag = -1;
constexpr std::intptr_t knee_tag = -2;

}  // namespace

namespace detail {
namespace {

class OdePhysics final : public Physics {
 public:
  using Physics::Physics;
  // Here, not in a wrapper: a constructor that throws after the world exists
  // must free it too.
  ~OdePhysics() override {
    if (contacts) dJointGroupDestroy(contacts);
    if (space) dSpaceDestroy(space);
    if (world) dWorldDestroy(world);
  }

  void build(double x, double y, double yaw);
  void place(const Vec3& p, const Mat3& r, const std::array<Vec3, legged::max_legs>& q) override;
  void step() override;
  void joint(int leg, int j, double& angle, double& rate) const override {
    const dJointID hinge = legs[static_cast<std::size_t>(leg)].joint[j];
    angle = dJointGetHingeAngle(hinge);
    rate = dJointGetHingeAngleRate(hinge);
  }
  void measure_body(legged::Measurement& m) const override;
  double total_mass() const override;
  Vec3 center_of_mass() const override;

 private:
  // f(body) for the trunk and every leg's hip, thigh and shank.
  template <class F>
  void each_body(F&& f) const;
  static void near_callback(void* data, dGeomID a, dGeomID b);
  void collide(dGeomID robot_geom, dGeomID other);

  dWorldID world = nullptr;
  dSpaceID space = nullptr;
  dGeomID ground = nullptr;
  dJointGroupID contacts = nullptr;
  dBodyID trunk = nullptr;
  struct LegParts {
    dBodyID hip = nullptr, upper = nullptr, lower = nullptr;
    dJointID joint[3] = {nullptr, nullptr, nullptr};
    dGeomID foot = nullptr, knee = nullptr;
  };
  // The robot's joints (RobotModel::joint_map): each hinge turns about the
  // robot's axis (its sign times the library's), so that ODE's angle is the
  // robot's encoder reading less its zero offset.
  std::array<LegParts, legged::max_legs> legs{};
  std::array<bool, legged::max_legs> foot_contact{};
  double soft_erp = 0.2, soft_cfm = 1e-5;
  std::array<std::array<dJointID, 3>, legged::max_legs> motors{};  // model_error.motor_max_speed's angular motors
  bool has_com_offset = false;  // settings.model_error.com_offset != 0: the trunk body is not at the frame's origin
};

void OdePhysics::build(double x, double y, double yaw) {
  const auto& r = robot;
  const int n = r.leg_count();
  has_com_offset = settings.model_error.com_offset != Vec3::Zero();
  world = dWorldCreate();
  dWorldSetGravity(world, 0, 0, -r.gravity);
  space = dSimpleSpaceCreate(nullptr);
  ground = dCreatePlane(space, 0, 0, 1, 0);
  contacts = dJointGroupCreate(0);
  // ERP and CFM of a spring-damper contact (ODE manual, "Soft constraint").
  const double h = settings.dt, k = settings.contact_stiffness, c = settings.contact_damping;
  soft_erp = h * k / (h * k + c);
  soft_cfm = 1.0 / (h * k + c);

  // The model error (SimSettings::validate has checked the masses add up).
  const ModelErrorSettings& error = settings.model_error;
  const LinkMasses links = link_masses(r, settings);
  const double hip_mass = links.hip;
  const TrunkMass trunk_body = detail::simulated_trunk(r, settings, links);
  const double trunk_mass = trunk_body.mass;
  const Mat3& inertia = trunk_body.inertia;

  // Build at q = 0 (legs straight down) high above the ground, so that every
  // hinge's zero angle is the straight leg; then place the standing posture.
  // The trunk body is at its true CoM, com_offset from the trunk frame's
  // origin p0 (the hips and the box are placed about p0).
  const Vec3 p0(0, 0, 2.0);
  trunk = dBodyCreate(world);
  dMass m;
  dMassSetParameters(&m, trunk_mass, 0, 0, 0, inertia(0, 0), inertia(1, 1), inertia(2, 2), inertia(0, 1), inertia(0, 2),
                     inertia(1, 2));
  dBodySetMass(trunk, &m);
  const Vec3 com0 = has_com_offset ? Vec3(p0 + error.com_offset) : p0;
  dBodySetPosition(trunk, com0.x(), com0.y(), com0.z());
  dGeomID box = dCreateBox(space, r.body_size.x(), r.body_size.y(), r.body_size.z());
  dGeomSetBody(box, trunk);
  if (has_com_offset) dGeomSetOffsetPosition(box, -error.com_offset.x(), -error.com_offset.y(), -error.com_offset.z());
  dGeomSetData(box, reinterpret_cast<void*>(trunk_tag));

  const double l1 = r.upper_length, l2 = r.lower_length, link_radius = 0.015;
  for (int i = 0; i < n; ++i) {
    auto& leg = legs[static_cast<std::size_t>(i)];
    const Vec3 hip = p0 + r.legs[static_cast<std::size_t>(i)].hip;
    const Vec3 abad = p0 + r.legs[static_cast<std::size_t>(i)].abad_axis();  // the hip itself without an ab/ad offset
    leg.hip = dBodyCreate(world);
    dMassSetSphereTotal(&m, hip_mass, 0.03);
    dBodySetMass(leg.hip, &m);
    dBodySetPosition(leg.hip, hip.x(), hip.y(), hip.z());
    leg.upper = dBodyCreate(world);
    dMassSetCapsuleTotal(&m, links.upper, 3, link_radius, l1);
    dBodySetMass(leg.upper, &m);
    dBodySetPosition(leg.upper, hip.x(), hip.y(), hip.z() - l1 / 2);
    leg.lower = dBodyCreate(world);
    dMassSetCapsuleTotal(&m, links.lower, 3, link_radius, l2);
    dBodySetMass(leg.lower, &m);
    dBodySetPosition(leg.lower, hip.x(), hip.y(), hip.z() - l1 - l2 / 2);

    // Hinges: body 1 the child, body 2 the parent. ODE's hinge angle grows
    // as body 1 turns positively about the axis (the ODE manual's convention,
    // checked by the posture test): about the robot's axis, the library's
    // x, y, y times the robot's sign, it reads the robot's angle.
    const auto& mapped = map.joints[static_cast<std::size_t>(i)];
    leg.joint[0] = dJointCreateHinge(world, nullptr);
    dJointAttach(leg.joint[0], leg.hip, trunk);
    dJointSetHingeAnchor(leg.joint[0], abad.x(), abad.y(), abad.z());
    dJointSetHingeAxis(leg.joint[0], mapped[0].sign, 0, 0);
    leg.joint[1] = dJointCreateHinge(world, nullptr);
    dJointAttach(leg.joint[1], leg.upper, leg.hip);
    dJointSetHingeAnchor(leg.joint[1], hip.x(), hip.y(), hip.z());
    dJointSetHingeAxis(leg.joint[1], 0, mapped[1].sign, 0);
    leg.joint[2] = dJointCreateHinge(world, nullptr);
    dJointAttach(leg.joint[2], leg.lower, leg.upper);
    dJointSetHingeAnchor(leg.joint[2], hip.x(), hip.y(), hip.z() - l1);
    dJointSetHingeAxis(leg.joint[2], 0, mapped[2].sign, 0);

    leg.foot = dCreateSphere(space, r.foot_radius);
    dGeomSetBody(leg.foot, leg.lower);
    dGeomSetOffsetPosition(leg.foot, 0, 0, -l2 / 2);
    dGeomSetData(leg.foot, reinterpret_cast<void*>(static_cast<std::intptr_t>(1 + i)));
    leg.knee = dCreateSphere(space, 0.025);
    dGeomSetBody(leg.knee, leg.upper);
    dGeomSetOffsetPosition(leg.knee, 0, 0, -l1 / 2);
    dGeomSetData(leg.knee, reinterpret_cast<void*>(knee_tag));
  }

  // Joint friction: each hinge's motor held at zero speed, at most the
  // friction's torque (ODE's way: exact static friction).
  if (error.joint_friction > 0)
    for (int i = 0; i < n; ++i)
      for (dJointID j : legs[static_cast<std::size_t>(i)].joint) {
        dJointSetHingeParam(j, dParamVel, 0.0);
        dJointSetHingeParam(j, dParamFMax, error.joint_friction);
      }
  // The motors' torque-speed line: an angular motor on each hinge's axis
  // (step() sets its target speed and largest torque). A velocity motor
  // with CFM e gives the torque (v_target - qdot_next) / e (ODE solves
  // J v_next = c - CFM lambda), so e = max_speed / tau_max is the line
  // tau_max (1 - qdot / max_speed), taken at the step's end: implicit.
  if (error.motor_max_speed > 0)
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < 3; ++j) {
        const auto& leg = legs[static_cast<std::size_t>(i)];
        dVector3 axis;
        dJointGetHingeAxis(leg.joint[j], axis);
        dJointID motor = dJointCreateAMotor(world, nullptr);
        dJointAttach(motor, dJointGetBody(leg.joint[j], 0), dJointGetBody(leg.joint[j], 1));
        dJointSetAMotorMode(motor, dAMotorUser);
        dJointSetAMotorNumAxes(motor, 1);
        dJointSetAMotorAxis(motor, 0, 1, axis[0], axis[1], axis[2]);  // fixed in the child (body 1)
        dJointSetAMotorParam(motor, dParamCFM, error.motor_max_speed / r.max_joint_torque[j]);
        dJointSetAMotorParam(motor, dParamFMax, 0.0);
        motors[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = motor;
      }

  // Standing: feet on the ground under the hips.
  place(Vec3(x, y, r.nominal_height), Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix(), standing_posture(r));
}

void OdePhysics::place(const Vec3& p, const Mat3& rot, const std::array<Vec3, legged::max_legs>& q) {
  const double l1 = robot.upper_length, l2 = robot.lower_length;
  auto put = [](dBodyID b, const Vec3& at, const Mat3& r) {
    dBodySetPosition(b, at.x(), at.y(), at.z());
    set_rotation(b, r);
    dBodySetLinearVel(b, 0, 0, 0);
    dBodySetAngularVel(b, 0, 0, 0);
  };
  put(trunk, has_com_offset ? Vec3(p + rot * settings.model_error.com_offset) : p, rot);
  for (int i = 0; i < robot.leg_count(); ++i) {
    const auto& leg = legs[static_cast<std::size_t>(i)];
    const Vec3& qi = q[static_cast<std::size_t>(i)];
    const legged::Leg& model_leg = robot.legs[static_cast<std::size_t>(i)];
    const Mat3 r_hip = rot * rot_x(qi[0]);
    // The hip flexion joint: on the ab/ad axis' circle, the offset turned with q0.
    const Vec3 hip = model_leg.abduction_offset == 0
                         ? Vec3(p + rot * model_leg.hip)
                         : Vec3(p + rot * model_leg.abad_axis() + r_hip * Vec3(0, model_leg.abduction_offset, 0));
    const Mat3 r_upper = r_hip * rot_y(qi[1]);
    const Mat3 r_lower = r_hip * rot_y(qi[1] + qi[2]);
    const Vec3 knee = hip + r_upper * Vec3(0, 0, -l1);
    put(leg.hip, hip, r_hip);
    put(leg.upper, hip + r_upper * Vec3(0, 0, -l1 / 2), r_upper);
    put(leg.lower, knee + r_lower * Vec3(0, 0, -l2 / 2), r_lower);
  }
}

void OdePhysics::near_callback(void* data, dGeomID a, dGeomID b) {
  auto* self = static_cast<OdePhysics*>(data);
  if (a == self->ground)
    self->collide(b, a);
  else if (b == self->ground)
    self->collide(a, b);
  // robot-robot pairs are ignored: the legs may pass through each other
}

void OdePhysics::collide(dGeomID part, dGeomID other) {
  constexpr int max_contacts = 4;
  dContact c[max_contacts];
  const int n = dCollide(part, other, max_contacts, &c[0].geom, sizeof(dContact));
  if (n == 0) return;
  const auto tag = reinterpret_cast<std::intptr_t>(dGeomGetData(part));
  if (tag > 0) {
    foot_contact[static_cast<std::size_t>(tag - 1)] = true;
  } else if (!fallen) {
    fall(std::string(tag == trunk_tag ? "the trunk" : "a knee") + " touched the ground at t = " + std::to_string(time) +
         " s");
  }
  for (int k = 0; k < n; ++k) {
    auto& s = c[k].surface;
    s.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
    s.mu = robot.friction;
    s.soft_erp = soft_erp;
    s.soft_cfm = soft_cfm;
    const double x = c[k].geom.pos[0], y = c[k].geom.pos[1];
    if (settings.slippery && settings.slippery->contains(x, y)) s.mu = settings.slippery->friction;
    if (settings.treadmills) {
      // The part is body 1: the constraint drives its velocity along fdir1 to motion1.
      s.mode |= dContactFDir1 | dContactMotion1;
      c[k].fdir1[0] = 1;
      c[k].fdir1[1] = 0;
      c[k].fdir1[2] = 0;
      c[k].fdir1[3] = 0;
      s.motion1 = y > 0 ? settings.treadmills->left_speed : settings.treadmills->right_speed;
    }
    dJointID j = dJointCreateContact(world, contacts, &c[k]);
    dJointAttach(j, dGeomGetBody(part), nullptr);
  }
}

void OdePhysics::step() {
  const ModelErrorSettings& error = settings.model_error;
  const bool speed_limit = error.motor_max_speed > 0, damping = error.joint_damping > 0;
  for (int i = 0; i < robot.leg_count(); ++i)
    for (int j = 0; j < 3; ++j) {
      const auto k = static_cast<std::size_t>(i);
      const dJointID joint = legs[k].joint[j];
      double tau = drive_torques[static_cast<std::size_t>(map.joints[k][static_cast<std::size_t>(j)].index)];
      if (speed_limit) {
        // The motor's torque through its constraint (torque-speed line, implicit): driving
        // towards the no-load speed the way the torque turns, at most the torque commanded.
        const dJointID motor = motors[k][static_cast<std::size_t>(j)];
        dJointSetAMotorParam(motor, dParamVel, std::copysign(error.motor_max_speed, tau));
        dJointSetAMotorParam(motor, dParamFMax, std::abs(tau));
        tau = 0;
      }
      // Viscous friction, in the hinge's own convention (the robot's drive: its torque and rate alike).
      if (damping) tau -= error.joint_damping * dJointGetHingeAngleRate(joint);
      if (!speed_limit || damping) dJointAddHingeTorque(joint, tau);
    }
  const Vec3 f = push_force();
  if (!f.isZero()) dBodyAddForce(trunk, f.x(), f.y(), f.z());
  foot_contact.fill(false);
  dSpaceCollide(space, this, &OdePhysics::near_callback);
  dWorldStep(world, settings.dt);
  dJointGroupEmpty(contacts);
  time += settings.dt;
  if (!fallen && rotation_of(trunk)(2, 2) < 0.5)
    fall("the trunk tipped over 60 degrees at t = " + std::to_string(time) + " s");
  const Vec3 p = vec(dBodyGetPosition(trunk));
  if (!fallen && !p.allFinite()) fall("the simulation diverged (NaN) at t = " + std::to_string(time) + " s");
}

void OdePhysics::measure_body(legged::Measurement& m) const {
  m.body.position = vec(dBodyGetPosition(trunk));
  m.body.velocity = vec(dBodyGetLinearVel(trunk));
  m.body.rotation = rotation_of(trunk);
  if (has_com_offset) {
    // The trunk frame's origin (the believed CoM), not the ODE body's (the true CoM).
    const Vec3 c = m.body.rotation * settings.model_error.com_offset;
    m.body.position -= c;
    m.body.velocity -= vec(dBodyGetAngularVel(trunk)).cross(c);
  }
  m.body.angular_velocity = m.body.rotation.transpose() * vec(dBodyGetAngularVel(trunk));
  for (int i = 0; i < robot.leg_count(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    m.body.feet.col(i) = vec(dGeomGetPosition(legs[k].foot)) - Vec3(0, 0, robot.foot_radius);
    m.contact[k] = foot_contact[k];
  }
  m.has_contact = true;
}

template <class F>
void OdePhysics::each_body(F&& f) const {
  f(trunk);
  for (int i = 0; i < robot.leg_count(); ++i) {
    const auto& leg = legs[static_cast<std::size_t>(i)];
    f(leg.hip);
    f(leg.upper);
    f(leg.lower);
  }
}

Vec3 OdePhysics::center_of_mass() const {
  dMass m;
  double total = 0;
  Vec3 moment = Vec3::Zero();
  each_body([&](dBodyID b) {  // an ODE body's position is its centre of mass
    dBodyGetMass(b, &m);
    const dReal* p = dBodyGetPosition(b);
    total += m.mass;
    moment += m.mass * Vec3(p[0], p[1], p[2]);
  });
  return moment / total;
}

double OdePhysics::total_mass() const {
  dMass m;
  double total = 0;
  each_body([&](dBodyID b) {
    dBodyGetMass(b, &m);
    total += m.mass;
  });
  return total;
}

}  // namespace

std::unique_ptr<Physics> make_ode(const legged::RobotModel& robot, const SimSettings& settings,
                                  const legged::JointMap& map, double x, double y, double yaw) {
  std::call_once(ode_init, [] { dInitODE2(0); });
  auto ode = std::make_unique<OdePhysics>(robot, settings, map);
  ode->build(x, y, yaw);
  return ode;
}

}  // namespace detail
}  // namespace sim
