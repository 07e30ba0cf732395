// What a robot's controller reads and writes, from Python: the sensor
// readings (IMU, encoders, contacts) the state estimator takes, its status,
// the simulated sensors that make readings from the simulator's truth, and
// the drives' commands (joint PD targets with a feed-forward torque).
// Everything is a copy: nothing handed to Python points into a C++ object.
#include "bind_sensors.hpp"

#include <string>

#include "legged/estimation/state_estimator.hpp"
#include "legged/model/joint_map.hpp"
#include "legged/model/robot_model.hpp"
#include "sim/sensors.hpp"

namespace mcts_gait_python {

using legged::max_legs;

py::array_t<double> legs_array(const LegArray& v, int legs) {
  py::array_t<double> a({legs, 3});
  auto w = a.mutable_unchecked<2>();
  for (int i = 0; i < legs; ++i)
    for (int j = 0; j < 3; ++j) w(i, j) = v[static_cast<std::size_t>(i)][j];
  return a;
}

LegArray legs_from(const InArray& a, const char* what) {
  if (a.ndim() != 2 || a.shape(1) != 3 || a.shape(0) > max_legs)
    throw py::value_error(std::string(what) +
                          ": needs an array of shape (legs, 3), legs <= " + std::to_string(max_legs));
  LegArray v;
  v.fill(legged::Vec3::Zero());
  auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) v[static_cast<std::size_t>(i)] = legged::Vec3(r(i, 0), r(i, 1), r(i, 2));
  return v;
}

py::array_t<double> drive_array(const PyDrives& d, legged::Vec3 legged::JointCommand::*member) {
  py::array_t<double> a({d.legs, 3});
  auto w = a.mutable_unchecked<2>();
  for (int i = 0; i < d.legs; ++i)
    for (int j = 0; j < 3; ++j) w(i, j) = (d.commands[static_cast<std::size_t>(i)].*member)[j];
  return a;
}

namespace {

void bind_sensors_readings_and_status(py::module_& m) {
  using namespace legged;
  Struct<ImuReading>(m, "ImuReading", "One IMU sample, in the IMU's own axes.")
      .field("time", &ImuReading::time, "s, when it was sampled")
      .field("gyro", &ImuReading::gyro, "rad/s, angular velocity, IMU axes, shape (3,)")
      .field("accel", &ImuReading::accel,
             "m/s^2, specific force (acceleration minus gravity: +g up at rest), IMU axes, shape (3,)")
      .field("has_orientation", &ImuReading::has_orientation, "`orientation` holds the IMU's own attitude estimate")
      .field("orientation", &ImuReading::orientation, "world from IMU, shape (3, 3), when has_orientation")
      .finish();
  Struct<EncoderReading>(m, "EncoderReading",
                         "One sample of every joint encoder, in the library's joint order (per leg: ab/ad, hip, knee) "
                         "and signs (map a robot's own before).")
      .field("time", &EncoderReading::time, "s, when it was sampled")
      .property(
          "q", [](const EncoderReading& e) { return legs_array(e.q, max_legs); },
          [](EncoderReading& e, const InArray& a) { e.q = legs_from(a, "EncoderReading.q"); },
          "rad, joint angles, shape (6, 3): row i = leg i; set from (legs, 3)")
      .property(
          "qdot", [](const EncoderReading& e) { return legs_array(e.qdot, max_legs); },
          [](EncoderReading& e, const InArray& a) { e.qdot = legs_from(a, "EncoderReading.qdot"); },
          "rad/s, joint rates, shape (6, 3); set from (legs, 3)")
      .finish();
  Struct<ContactReading>(m, "ContactReading", "Foot contact sensing, if the robot has any.")
      .field("time", &ContactReading::time, "s, when it was sampled")
      .field("has_contact", &ContactReading::has_contact, "`contact` holds measured contacts")
      .property(
          "contact", [](const ContactReading& c) { return bools_of(c.contact); },
          [](ContactReading& c, const std::vector<bool>& v) { set_bools(c.contact, v, "ContactReading.contact"); },
          "per leg: the foot touches the ground")
      .finish();
  Struct<SensorReadings>(m, "SensorReadings",
                         "Everything the sensors said since the last tick (the latest sample of each): what "
                         "Controller.update takes on a robot, its state estimator turning it into the Measurement.")
      .field("time", &SensorReadings::time, "s, the tick's instant (each sample may be older)")
      .field("imu", &SensorReadings::imu, "the trunk's ImuReading")
      .field("joints", &SensorReadings::joints, "the EncoderReading")
      .field("feet", &SensorReadings::feet, "the ContactReading")
      .finish();

  py::enum_<EstimatorFault>(m, "EstimatorFault",
                            "What went wrong with a tick's readings (the estimator then falls back).")
      .value("none", EstimatorFault::none, "every reading used")
      .value("imu_not_finite", EstimatorFault::imu_not_finite,
             "a NaN or infinite IMU sample: coasting on the last good one")
      .value("imu_stale", EstimatorFault::imu_stale, "the IMU's timestamp did not advance for longer than stale_time")
      .value("encoders_not_finite", EstimatorFault::encoders_not_finite,
             "a NaN or infinite joint sample: the legs are not used")
      .value("encoders_stale", EstimatorFault::encoders_stale,
             "the encoders' timestamp did not advance for longer than stale_time")
      .value("lost", EstimatorFault::lost, "a fault lasted longer than lost_time: the estimate is not trusted");
  py::class_<EstimatorStatus>(m, "EstimatorStatus", "What the state estimator found in the last tick (a copy).")
      .def_readonly("fault", &EstimatorStatus::fault, "the worst EstimatorFault of the tick")
      .def_readonly("fault_time", &EstimatorStatus::fault_time, "s the current fault has lasted (0: none)")
      .def_property_readonly(
          "trusted", [](const EstimatorStatus& s) { return bools_of(s.trusted); },
          "per leg slot: measured as standing this tick")
      .def_property_readonly(
          "slipping", [](const EstimatorStatus& s) { return bools_of(s.slipping); },
          "per leg slot: a stance leg left out as slipping this tick")
      .def_readonly("gyro_bias", &EstimatorStatus::gyro_bias,
                    "rad/s, the attitude filter's gyro bias estimate, body frame");
}

void bind_sensors_sensors_and_drives(py::module_& m) {
  using namespace legged;
  py::class_<sim::SimulatedSensors>(m, "SimulatedSensors",
                                    "The simulator's sensors: noisy, delayed, rate-limited readings of its true state "
                                    "(SensorSettings: the IMU, the encoders, the contact switches).")
      .def(py::init<const RobotModel&, const sim::SensorSettings&>(), py::arg("robot"),
           py::arg_v("settings", sim::SensorSettings{}, "SensorSettings()"),
           "robot: the RobotModel sensed; settings: SensorSettings (SettingsError naming a bad field). Seeded by "
           "settings.seed.")
      .def(
          "read",
          [](sim::SimulatedSensors& s, const Measurement& truth) {
            SensorReadings out;
            s.read(truth, out);
            return out;
          },
          py::arg("truth"),
          "The SensorReadings available at truth.time, from `truth` (a Measurement: Simulation.measure()). Call "
          "once a tick, time going forward (the trunk's acceleration comes from the change of its velocity).")
      .def_property_readonly(
          "settings", [](const sim::SimulatedSensors& s) { return s.settings(); }, "the SensorSettings (a copy)");

  py::class_<PyDrives>(m, "DriveCommands",
                       "What the tick hands drives that run their own joint loop: per joint a PD target and a "
                       "feed-forward torque, tau = kp (q_des - q) + kd (qd_des - qdot) + tau_ff. Arrays of shape "
                       "(legs, 3): row i = leg i (ab/ad, hip, knee), the library's joint order and signs (a copy).")
      .def_property_readonly(
          "q_des", [](const PyDrives& d) { return drive_array(d, &JointCommand::q_des); },
          "rad, the angles the PD pulls towards")
      .def_property_readonly(
          "qd_des", [](const PyDrives& d) { return drive_array(d, &JointCommand::qd_des); },
          "rad/s, the rates it damps towards")
      .def_property_readonly(
          "kp", [](const PyDrives& d) { return drive_array(d, &JointCommand::kp); }, "N m/rad, the stiffness per joint")
      .def_property_readonly(
          "kd", [](const PyDrives& d) { return drive_array(d, &JointCommand::kd); }, "N m s/rad, the damping per joint")
      .def_property_readonly(
          "tau_ff", [](const PyDrives& d) { return drive_array(d, &JointCommand::tau_ff); },
          "N m, the feed-forward torque")
      .def(
          "torques",
          [](const PyDrives& d, const InArray& q, const InArray& qdot) {
            JointTorques tau{};
            drive_torques(d.commands, legs_from(q, "DriveCommands.torques: q"),
                          legs_from(qdot, "DriveCommands.torques: qdot"), tau, d.legs);
            return legs_array(tau, d.legs);
          },
          py::arg("q"), py::arg("qdot"),
          "The drives' law on joint angles `q` (rad) and rates `qdot` (rad/s), each of shape (legs, 3): the "
          "torques (N m, shape (legs, 3)) a drive running it would apply.");
}

void bind_sensors_joint_map(py::module_& m) {
  using namespace legged;
  // ---- the joint map -------------------------------------------------------
  using Flat = std::vector<double>;
  auto flat_in = [](const JointMap& map, const InArray& a, const char* what) {
    const auto n = static_cast<py::ssize_t>(3 * map.legs);
    if (a.ndim() != 1 || a.shape(0) != n)
      throw py::value_error(std::string(what) + ": needs " + std::to_string(n) +
                            " values (3 a leg, the robot's order)");
    return Flat(a.data(), a.data() + n);
  };
  py::class_<JointMap>(m, "JointMap",
                       "How a robot's own joints (its order, signs and zeros) map onto the library's (per leg: ab/ad, "
                       "hip, knee): q_robot = sign q_library + offset, qdot_robot = sign qdot_library, tau_robot = "
                       "sign tau_library. RobotModel.joint_map is the robot's (a copy).")
      .def(py::init([](const std::vector<std::vector<std::tuple<int, double, double>>>& legs) {
             JointMap map;
             if (legs.empty() || legs.size() > static_cast<std::size_t>(max_legs))
               throw py::value_error("JointMap: needs 1 to 6 legs of 3 (index, sign, offset) each");
             map.legs = static_cast<int>(legs.size());
             for (std::size_t i = 0; i < legs.size(); ++i) {
               if (legs[i].size() != 3)
                 throw py::value_error("JointMap: leg " + std::to_string(i) + " needs 3 (index, sign, offset), got " +
                                       std::to_string(legs[i].size()));
               for (std::size_t j = 0; j < 3; ++j) {
                 const auto& [index, sign, offset] = legs[i][j];
                 map.joints[i][j] = {index, sign, offset};
               }
             }
             map.validate();
             return map;
           }),
           py::arg("legs"),
           "`legs`: per leg, its 3 joints (ab/ad, hip, knee) as (index, sign, offset): the robot's joint index, +1 "
           "or -1, the robot's reading (rad) at the library's zero. SettingsError naming a bad one.")
      .def_static("identity", &JointMap::identity, py::arg("legs"),
                  "The library's own order, signs and zeros for `legs` legs.")
      .def_readonly("legs", &JointMap::legs, "legs mapped")
      .def_property_readonly(
          "joints",
          [](const JointMap& map) {
            py::list out;
            for (int i = 0; i < map.legs; ++i) {
              py::list leg;
              for (const auto& j : map.joints[static_cast<std::size_t>(i)])
                leg.append(py::make_tuple(j.index, j.sign, j.offset));
              out.append(leg);
            }
            return out;
          },
          "per leg, its 3 joints as (index, sign, offset)")
      .def(
          "to_library",
          [flat_in](const JointMap& map, const InArray& q_robot, const InArray& qdot_robot) {
            const Flat q = flat_in(map, q_robot, "JointMap.to_library: q_robot");
            const Flat qd = flat_in(map, qdot_robot, "JointMap.to_library: qdot_robot");
            LegArray ql, qdl;
            map.to_library(q, qd, ql, qdl);
            return py::make_tuple(legs_array(ql, map.legs), legs_array(qdl, map.legs));
          },
          py::arg("q_robot"), py::arg("qdot_robot"),
          "The robot's encoder angles `q_robot` (rad) and rates `qdot_robot` (rad/s), 3 x legs each in its order, "
          "as the library's: (q, qdot), each of shape (legs, 3).")
      .def(
          "to_robot",
          [](const JointMap& map, const InArray& q, const InArray& qdot) {
            Flat qr(static_cast<std::size_t>(3 * map.legs)), qdr(qr.size());
            map.to_robot(legs_from(q, "JointMap.to_robot: q"), legs_from(qdot, "JointMap.to_robot: qdot"), qr, qdr);
            return py::make_tuple(py::array_t<double>(static_cast<py::ssize_t>(qr.size()), qr.data()),
                                  py::array_t<double>(static_cast<py::ssize_t>(qdr.size()), qdr.data()));
          },
          py::arg("q"), py::arg("qdot"),
          "The library's angles `q` and rates `qdot` ((legs, 3) each) in the robot's order and signs: (q_robot, "
          "qdot_robot), 3 x legs each.")
      .def(
          "torques_to_robot",
          [](const JointMap& map, const InArray& tau) {
            Flat out(static_cast<std::size_t>(3 * map.legs));
            map.to_robot(legs_from(tau, "JointMap.torques_to_robot: tau"), out);
            return py::array_t<double>(static_cast<py::ssize_t>(out.size()), out.data());
          },
          py::arg("tau"), "The controller's torques `tau` ((legs, 3), N m) in the robot's order and signs (3 x legs).")
      .def(
          "drives_to_robot",
          [](const JointMap& map, const PyDrives& d) {
            std::vector<RobotJointCommand> out(static_cast<std::size_t>(3 * map.legs));
            to_robot(map, d.commands, out);
            py::dict r;
            const auto n = static_cast<py::ssize_t>(out.size());
            py::array_t<double> q(n), qd(n), kp(n), kd(n), ff(n);
            for (py::ssize_t k = 0; k < n; ++k) {
              const auto& c = out[static_cast<std::size_t>(k)];
              q.mutable_at(k) = c.q_des;
              qd.mutable_at(k) = c.qd_des;
              kp.mutable_at(k) = c.kp;
              kd.mutable_at(k) = c.kd;
              ff.mutable_at(k) = c.tau_ff;
            }
            r["q_des"] = q;
            r["qd_des"] = qd;
            r["kp"] = kp;
            r["kd"] = kd;
            r["tau_ff"] = ff;
            return r;
          },
          py::arg("drives"),
          "`drives` (DriveCommands) in the robot's order and signs: a dict of q_des (its readings: sign q + "
          "offset), qd_des, kp, kd, tau_ff, each 3 x legs, so that the robot's PD law on its own readings gives sign "
          "x the library's torque.")
      .def("library_joint", &JointMap::library_joint, py::arg("index"),
           "The library joint (leg, joint 0..2) that robot joint `index` is; (-1, -1) if none.");
}

}  // namespace

void bind_sensors(py::module_& m) {
  bind_sensors_readings_and_status(m);
  bind_sensors_sensors_and_drives(m);
  bind_sensors_joint_map(m);
}

}  // namespace mcts_gait_python