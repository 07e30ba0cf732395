// The controller from Python: the body state and the measurement, the
// Controller (set_command, update -> torques, status), gait sources written
// in Python, and the simulator stepped tick by tick (Simulation).
//
// The GIL: released in Controller.update, in its close() (which joins the
// job threads) and around Simulation.step; a Python gait source takes it
// back for each question, on whatever thread asks (the plan thread with
// threaded timing, the caller's inside update() otherwise). No Python
// object outlives its C++ owner: status, measurements and schedules are
// handed out as copies, and a Controller holds its Python gait source until
// it is closed.
#include <atomic>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <utility>

#include "bind_sensors.hpp"
#include "common.hpp"
#include "run_python.hpp"
#include "legged/control/controller.hpp"
#include "legged/control/io.hpp"
#include "legged/estimation/state_estimator.hpp"
#include "legged/gait/gait_choice.hpp"
#include "legged/gait/gait_source.hpp"
#include "legged/model/state.hpp"
#include "sim/run.hpp"
#include "sim/simulation.hpp"

namespace mcts_gait_python {
namespace {

using legged::JointTorques;
using legged::max_legs;

// A gait source written in Python: an object with period(), horizon() and
// plan(request) -> ContactSchedule (or a list of ContactMode on the grid of
// its `dt` attribute... see mcts_gait.GaitSource), and optionally
// answers_at_once(). Each call takes the GIL; a Python exception becomes a
// C++ one carrying its text, which the controller treats as the source's
// failure (it follows the rest of its last schedule and reports it).
class PythonGaitSource final : public legged::GaitSource {
 public:
  // Takes the GIL itself (a controller may be built, and a run start, with it released).
  explicit PythonGaitSource(py::handle source) {
    py::gil_scoped_acquire gil;
    source_ = py::reinterpret_borrow<py::object>(source);
    period_ = source_.attr("period")().cast<double>();
    horizon_ = source_.attr("horizon")().cast<double>();
    at_once_ = py::hasattr(source_, "answers_at_once") && source_.attr("answers_at_once")().cast<bool>();
  }
  ~PythonGaitSource() override {
    py::gil_scoped_acquire gil;
    source_ = py::object();
  }
  PythonGaitSource(const PythonGaitSource&) = delete;
  PythonGaitSource& operator=(const PythonGaitSource&) = delete;

  [[nodiscard]] double period() const override { return period_; }
  [[nodiscard]] double horizon() const override { return horizon_; }
  [[nodiscard]] bool answers_at_once() const override { return at_once_; }

  legged::GaitOutcome plan(const legged::GaitRequest& request, legged::ContactSchedule& out) override {
    std::string error;
    legged::GaitOutcome outcome;
    {
      py::gil_scoped_acquire gil;
      try {
        py::object answer = source_.attr("plan")(request);
        if (py::isinstance<py::tuple>(answer)) {  // (schedule, cost)
          auto t = answer.cast<py::tuple>();
          if (t.size() != 2) throw py::value_error("plan() returned a tuple that is not (schedule, cost)");
          outcome.cost = t[1].cast<double>();
          answer = t[0];
        }
        out = answer.cast<legged::ContactSchedule>();
        outcome.ok = true;
      } catch (py::error_already_set& e) {
        error = std::string("Python gait source: ") + e.what();
      } catch (const py::cast_error& e) {
        error =
            std::string("Python gait source: plan() must return a ContactSchedule (or (schedule, cost)): ") + e.what();
      } catch (const std::exception& e) {
        error = std::string("Python gait source: ") + e.what();
      }
    }
    if (!error.empty()) throw std::runtime_error(error);
    return outcome;
  }

 private:
  py::object source_;
  double period_ = 0, horizon_ = 0;
  bool at_once_ = false;
};

// A state estimator written in Python: an object with reset(initial, time)
// and update(readings, scheduled) -> Measurement (or (Measurement,
// EstimatorFault)). Called inside the tick, taking the GIL. An exception
// from update() is the estimator's failure: the controller is handed a
// measurement that is not finite (its documented fallback: safe commands,
// the event measurement_not_finite) with the fault `lost`, and the text
// goes out as a RuntimeWarning. reset() raises to its caller as itself.
class PythonEstimator final : public legged::StateEstimator {
 public:
  explicit PythonEstimator(py::handle estimator) : estimator_(py::reinterpret_borrow<py::object>(estimator)) {}
  ~PythonEstimator() override {
    py::gil_scoped_acquire gil;
    estimator_ = py::object();
  }
  PythonEstimator(const PythonEstimator&) = delete;
  PythonEstimator& operator=(const PythonEstimator&) = delete;

  void reset(const legged::BodyState& initial, double time) override {
    py::gil_scoped_acquire gil;
    estimator_.attr("reset")(initial, time);
  }
  const legged::EstimatorStatus& update(const legged::SensorReadings& readings, const legged::ContactMode& scheduled,
                                        legged::Measurement& out) override {
    py::gil_scoped_acquire gil;
    status_ = {};
    try {
      py::object answer = estimator_.attr("update")(readings, scheduled);
      if (py::isinstance<py::tuple>(answer)) {
        const auto t = answer.cast<py::tuple>();
        if (t.size() != 2) throw py::value_error("update() returned a tuple that is not (Measurement, EstimatorFault)");
        status_.fault = t[1].cast<legged::EstimatorFault>();
        answer = t[0];
      }
      out = answer.cast<legged::Measurement>();
    } catch (const std::exception& e) {
      std::string text = std::string("Python state estimator: ") + e.what();
      if (dynamic_cast<const py::cast_error*>(&e) != nullptr)
        text = "Python state estimator: update() must return a Measurement (or (Measurement, EstimatorFault))";
      out.time = readings.time;
      out.body.position.setConstant(std::numeric_limits<double>::quiet_NaN());
      status_.fault = legged::EstimatorFault::lost;
      if (PyErr_WarnEx(PyExc_RuntimeWarning, text.c_str(), 1) != 0) PyErr_Clear();  // warnings as errors: not here
    }
    return status_;
  }

 private:
  py::object estimator_;
  legged::EstimatorStatus status_;
};

// A TypeError "<what> has no <method>() ..." for an object that is not a gait source.
void require_source_methods(const py::handle& object, const std::string& what) {
  if (const char* method = missing_method(object, {"period", "horizon", "plan"}))
    throw py::type_error(what + " has no " + method + "() (see mcts_gait.GaitSource)");
}

std::unique_ptr<legged::GaitSource> source_of(const legged::RobotModel& robot, const py::object& gait,
                                              const legged::ControllerSettings& settings) {
  if (py::isinstance<legged::GaitChoice>(gait))
    return legged::make_gait_source(robot, gait.cast<legged::GaitChoice>(), settings.mpc);
  if (py::isinstance<py::str>(gait)) {
    legged::GaitChoice choice;
    choice.name = gait.cast<std::string>();
    return legged::make_gait_source(robot, choice, settings.mpc);
  }
  require_source_methods(gait,
                         "Controller: gait must be a GaitChoice, a gait's name or a gait source (an object with "
                         "period(), horizon() and plan(request)); it");
  return std::make_unique<PythonGaitSource>(gait);
}

// sim::run with a gait source written in Python (GaitChoice::custom), the GIL
// released while the robot walks (the source takes it per question).
sim::RunResult run_with_gait_source(const legged::RobotModel& robot, sim::RunSettings settings,
                                    const py::object& source) {
  require_source_methods(source, "run: gait_source");
  // The lambda's copies (std::function copies in the run) share one
  // reference, dropped here with the GIL held.
  auto held = std::make_shared<py::object>(source);
  settings.gait.custom = [held](const legged::RobotModel&,
                                const legged::MpcSettings&) -> std::unique_ptr<legged::GaitSource> {
    return std::make_unique<PythonGaitSource>(*held);
  };
  return run_released(robot, std::move(settings));
}

// The Controller as Python holds it: closed explicitly (close(), a with
// block) or when collected, with the GIL released while its threads stop.
struct PyController {
  std::unique_ptr<legged::Controller> controller;
  int legs = 0;
  JointTorques torques{};
  std::atomic<bool> busy{false};

  PyController(const legged::RobotModel& robot, const legged::ControllerSettings& settings, const py::object& gait)
      : legs(robot.leg_count()) {
    auto source = source_of(robot, gait, settings);
    py::gil_scoped_release release;  // threaded timing: the plan thread may ask a Python source at once
    controller = std::make_unique<legged::Controller>(robot, settings, std::move(source));
  }
  ~PyController() { drop(); }
  PyController(const PyController&) = delete;
  PyController& operator=(const PyController&) = delete;

  void close() {
    if (!controller) return;
    const BusyGuard guard(busy, "Controller");
    drop();
  }
  void drop() {
    if (!controller) return;
    if (PyGILState_Check()) {
      py::gil_scoped_release release;
      controller.reset();
    } else {
      controller.reset();
    }
  }
  legged::Controller& get() {
    if (!controller) throw std::runtime_error("Controller: closed");
    return *controller;
  }
  // One tick on a Measurement or SensorReadings into `out` (torques or
  // drive commands), the GIL released; a TypeError naming `what` otherwise.
  template <class Out>
  void tick(const py::object& input, Out& out, const char* what) {
    const BusyGuard guard(busy, "Controller");
    legged::Controller& c = get();
    if (py::isinstance<legged::Measurement>(input)) {
      const auto& measurement = input.cast<const legged::Measurement&>();
      py::gil_scoped_release release;
      c.update(measurement, out);
    } else if (py::isinstance<legged::SensorReadings>(input)) {
      const auto& readings = input.cast<const legged::SensorReadings&>();
      py::gil_scoped_release release;
      c.update(readings, out);
    } else {
      throw py::type_error(std::string(what) + ": takes a Measurement or SensorReadings");
    }
  }
};

// The simulator as Python holds it: one call at a time.
struct PySimulation {
  sim::Simulation sim;
  std::atomic<bool> busy{false};
  PySimulation(const legged::RobotModel& robot, const sim::SimSettings& settings, double x, double y, double yaw)
      : sim(robot, settings, x, y, yaw) {}
};

}  // namespace

namespace {

void bind_control_state_types(py::module_& m) {
  using namespace legged;
  Struct<BodyState>(
      m, "BodyState",
      "The single rigid body: CoM position and velocity (world), orientation (body to world), angular "
      "velocity (body frame), feet (world, column i = leg i; 6 columns, those past the robot's legs unused).")
      .field("position", &BodyState::position, "m, world, shape (3,)")
      .field("velocity", &BodyState::velocity, "m/s, world, shape (3,)")
      .field("rotation", &BodyState::rotation, "body to world, shape (3, 3)")
      .field("angular_velocity", &BodyState::angular_velocity, "rad/s, body frame, shape (3,)")
      .field("feet", &BodyState::feet, "m, world, shape (3, 6): column i = leg i")
      .finish()
      .def("finite", &BodyState::finite, "Whether every entry is finite.");
  m.def(
      "standing_state", [](const RobotModel& r, const Vec3& at, double yaw) { return standing_state(r, at, yaw); },
      py::arg("robot"), py::arg("at") = Vec3::Zero(), py::arg("yaw") = 0.0,
      "`robot` standing still at its nominal height above `at` (m, world, shape (3,)), heading `yaw` (rad), feet "
      "under the hips.");

  py::class_<SwingClock>(m, "SwingClock", "The contact clock: the mode held and each leg's time in the air.")
      .def(py::init([](const ContactMode& mode, const std::vector<double>& air_time) {
             if (air_time.size() > static_cast<std::size_t>(mode.legs()))
               throw py::value_error("SwingClock: air_time has " + std::to_string(air_time.size()) +
                                     " entries for a mode of " + std::to_string(mode.legs()) + " legs");
             SwingClock c{mode, {}};
             for (std::size_t i = 0; i < air_time.size(); ++i) {
               if (!(air_time[i] >= 0))
                 throw py::value_error("SwingClock: air_time[" + std::to_string(i) + "] must be >= 0 s");
               if (mode.stance(static_cast<int>(i)) && air_time[i] != 0)
                 throw py::value_error("SwingClock: air_time[" + std::to_string(i) + "] must be 0: leg " +
                                       std::to_string(i) + " is in stance");
               c.air_time[i] = air_time[i];
             }
             return c;
           }),
           py::arg("mode"), py::arg("air_time") = std::vector<double>{},
           "mode: the ContactMode held; air_time: s in the air per leg (0 for a leg in stance; missing ones 0).")
      .def_static("standing", &SwingClock::standing, py::arg("legs"), "The clock of a robot standing on all its legs.")
      .def("after", &SwingClock::after, py::arg("next"), py::arg("dt"), "The clock after holding `next` for dt s.")
      .def_readonly("mode", &SwingClock::mode, "the ContactMode being held")
      .def_property_readonly(
          "air_time", [](const SwingClock& c) { return std::vector<double>(c.air_time.begin(), c.air_time.end()); },
          "s in the air per leg slot (0 in stance)");
  py::class_<GaitRequest>(m, "GaitRequest", "What the controller asks a gait source: the schedule from `time` on.")
      .def_readonly("time", &GaitRequest::time, "s, controller time at which the schedule starts")
      .def_readonly("state", &GaitRequest::state, "BodyState at `time`")
      .def_readonly("clock", &GaitRequest::clock, "SwingClock at `time`")
      .def_readonly("command", &GaitRequest::command, "the VelocityCommand tracked")
      .def_readonly("reference", &GaitRequest::reference, "the ReferenceSettings the MPC tracks");
  Struct<ContactSchedule>(m, "ContactSchedule", "Modes on a grid: modes[k] holds over [k dt, (k+1) dt).")
      .field("dt", &ContactSchedule::dt, "s per mode")
      .field("modes", &ContactSchedule::modes, "a list of ContactMode (assign a whole list: the attribute is a copy)")
      .finish()
      .def("duration", &ContactSchedule::duration, "s: dt x the number of modes")
      .def(
          "at",
          [](const ContactSchedule& s, double t) {
            if (!(std::isfinite(s.dt) && s.dt > 0))
              throw py::value_error("ContactSchedule.at: dt must be a finite number > 0 s");
            if (s.modes.empty()) throw py::index_error("ContactSchedule.at: the schedule is empty");
            if (!std::isfinite(t)) throw py::value_error("ContactSchedule.at: t must be finite");
            return s.at(t);
          },
          py::arg("t"), "The mode at time t (s; clamped into the schedule).");

  Struct<Measurement>(m, "Measurement",
                      "What the controller is told each tick (the simulator's truth, or an estimate on a robot).")
      .field("time", &Measurement::time, "s")
      .field("body", &Measurement::body, "BodyState (body.feet: the foot contact points, world)")
      .property(
          "q", [](const Measurement& s) { return legs_array(s.q, max_legs); },
          [](Measurement& s, const InArray& a) { s.q = legs_from(a, "Measurement.q"); },
          "rad, joint angles, shape (6, 3): row i = leg i (ab/ad, hip, knee); set from (legs, 3)")
      .property(
          "qdot", [](const Measurement& s) { return legs_array(s.qdot, max_legs); },
          [](Measurement& s, const InArray& a) { s.qdot = legs_from(a, "Measurement.qdot"); },
          "rad/s, joint rates, shape (6, 3); set from (legs, 3)")
      .property(
          "contact", [](const Measurement& s) { return bools_of(s.contact); },
          [](Measurement& s, const std::vector<bool>& c) { set_bools(s.contact, c, "Measurement.contact"); },
          "per leg: the foot touches the ground (used where has_contact)")
      .field("has_contact", &Measurement::has_contact, "`contact` holds measured contacts")
      .finish();
}

void bind_control_controller_status(py::module_& m) {
  using namespace legged;
  py::enum_<MpcStatus>(m, "MpcStatus", "How an MPC solve ended.")
      .value("ok", MpcStatus::ok, "solved to optimality")
      .value("not_converged", MpcStatus::not_converged, "stopped feasible but not optimal (usable)")
      .value("solver_failed", MpcStatus::solver_failed, "the solver found no usable answer")
      .value("invalid_input", MpcStatus::invalid_input, "the question was bad (a NaN, a wrong count of modes)");
  py::class_<ControllerStatus>(m, "ControllerStatus",
                               "What the controller did in the last tick, and counts since it started (a copy).")
      .def_readonly("mode", &ControllerStatus::mode, "the ContactMode executed")
      .def_readonly("forces", &ControllerStatus::forces, "N, world, the stance forces commanded, shape (3, 6)")
      .def_readonly("mpc_cost", &ControllerStatus::mpc_cost, "J of the last MPC solve")
      .def_readonly("mpc_status", &ControllerStatus::mpc_status, "MpcStatus of the last solve")
      .def_readonly("mpc_iterations", &ControllerStatus::mpc_iterations, "the last MPC solve's solver iterations")
      .def_readonly("mpc_time", &ControllerStatus::mpc_time, "s, the last solve's computation")
      .def_readonly("plan_time", &ControllerStatus::plan_time, "s, the last plan's computation")
      .def_readonly("plan_cost", &ControllerStatus::plan_cost, "what the gait source scored its last schedule at")
      .def_readonly("solved", &ControllerStatus::solved, "an MPC solution was taken up this tick")
      .def_readonly("planned", &ControllerStatus::planned, "a plan was taken up this tick")
      .def_readonly("safe_stance", &ControllerStatus::safe_stance, "in the safe-stance fallback")
      .def_readonly("mpc_solves", &ControllerStatus::mpc_solves, "MPC solutions taken up")
      .def_readonly("mpc_failures", &ControllerStatus::mpc_failures, "of them, failed (bridged or fallen back from)")
      .def_readonly("plans", &ControllerStatus::plans, "plans taken up")
      .def_readonly("plan_failures", &ControllerStatus::plan_failures,
                    "plans that failed (the last schedule followed on)")
      .def_readonly("late_mpc", &ControllerStatus::late_mpc, "MPC solutions taken up after their instant")
      .def_readonly("late_plans", &ControllerStatus::late_plans, "plans taken up after their instant")
      .def_readonly("skipped_mpc", &ControllerStatus::skipped_mpc, "MPC starts skipped (the job busy)")
      .def_readonly("skipped_plans", &ControllerStatus::skipped_plans, "plan starts skipped (the job busy)")
      .def_property_readonly(
          "event", [](const ControllerStatus& s) { return s.event ? s.event.text() : std::string(); },
          "the fallback taken this tick, as a sentence ('' for none)")
      .def_readonly("surprise", &ControllerStatus::surprise, "m/s, world x, y: the velocity surprise")
      .def_readonly("estimator_fault", &ControllerStatus::estimator_fault,
                    "the state estimator's EstimatorFault this tick (a tick fed SensorReadings; none otherwise)");
}

void bind_control_controller(py::module_& m) {
  using namespace legged;
  py::class_<PyController>(
      m, "Controller",
      "The paper's control framework at its rates: the gait source, the MPC and the torque law. Build it "
      "with a robot, settings and a gait, set a command, call update() at the torque rate (1 kHz). "
      "Use it in a with block, or close() it: that stops its threads. One call at a time (another "
      "meanwhile, from another Python thread, is a RuntimeError).")
      .def(py::init<const RobotModel&, const ControllerSettings&, const py::object&>(), py::arg("robot"),
           py::arg_v("settings", ControllerSettings{}, "ControllerSettings()"), py::arg("gait") = py::str("mcts"),
           "robot: the RobotModel to control (copied); settings: ControllerSettings ('the robot's' where 0); "
           "gait: a GaitChoice, a gait's name (\"mcts\", \"trot\", ...) or a gait source written in Python "
           "(mcts_gait.GaitSource). Raises SettingsError naming a bad setting.")
      .def(
          "set_command",
          [](PyController& c, const VelocityCommand& v) {
            const BusyGuard guard(c.busy, "Controller");
            c.get().set_command(v);
          },
          py::arg("command"),
          "`command`, a VelocityCommand (heading frame), to track from the next tick (ValueError for a non-finite "
          "one).")
      .def_property_readonly(
          "command", [](PyController& c) { return c.get().command(); }, "the user's command, as last set")
      .def_property_readonly(
          "tracked_command", [](PyController& c) { return c.get().tracked_command(); },
          "the command tracked now (rate limited)")
      .def(
          "update",
          [](PyController& c, const py::object& input) {
            c.tick(input, c.torques, "Controller.update");
            return legs_array(c.torques, c.legs);
          },
          py::arg("input"),
          "One tick: `input` in, the joint torques out (N m, shape (legs, 3): row i = leg i, ab/ad, hip, knee). "
          "`input` is a Measurement (the state, joints and contacts now: the simulator's truth, or your own "
          "estimate) or the robot's SensorReadings, which the controller's state estimator turns into the "
          "measurement (see use_estimator, reset_estimate).")
      .def(
          "update_drives",
          [](PyController& c, const py::object& input) {
            PyDrives out;
            out.legs = c.legs;
            c.tick(input, out.commands, "Controller.update_drives");
            return out;
          },
          py::arg("input"),
          "One tick as update(), the drives' commands out (DriveCommands: PD targets, gains and feed-forward "
          "torques per joint) for drives that run their own joint loop (ControllerSettings.output: "
          "DriveOutput.joint_pd gives stiffness; torque gives tau_ff alone). `input`: a Measurement or "
          "SensorReadings. An estimate that is not finite gives all-zero commands.")
      .def(
          "use_estimator",
          [](PyController& c, const py::object& estimator) {
            const BusyGuard guard(c.busy, "Controller");
            legged::Controller& controller = c.get();
            if (py::isinstance<LegKinematicEstimatorSettings>(estimator)) {
              controller.set_estimator(std::make_unique<LegKinematicEstimator>(
                  controller.robot(), estimator.cast<const LegKinematicEstimatorSettings&>()));
              return;
            }
            if (const char* method = missing_method(estimator, {"reset", "update"}))
              throw py::type_error(std::string("Controller.use_estimator: takes EstimatorSettings or a state "
                                               "estimator with reset(initial, time) and update(readings, "
                                               "scheduled); it has no ") +
                                   method + "()");
            controller.set_estimator(std::make_unique<PythonEstimator>(estimator));
          },
          py::arg("estimator"),
          "The state estimator for ticks fed SensorReadings, before the first of them. `estimator`: an "
          "EstimatorSettings (the stock estimator; set its imu to where the IMU sits; SettingsError naming a bad "
          "field), or one written in Python: an object with reset(initial: BodyState, time) and "
          "update(readings: SensorReadings, scheduled: ContactMode) -> Measurement (or (Measurement, "
          "EstimatorFault)), called inside the tick with the GIL. An exception from its update() is the "
          "estimator's failure: the tick falls back as for a lost estimate (fault lost, a RuntimeWarning with the "
          "text), it does not crash.")
      .def(
          "reset_estimate",
          [](PyController& c, const BodyState& initial, double time) {
            const BusyGuard guard(c.busy, "Controller");
            c.get().reset_estimate(initial, time);
          },
          py::arg("initial"), py::arg("time"),
          "Starts the estimator from `initial` (a BodyState: the robot's pose at power-on) at `time` (s).")
      .def_property_readonly(
          "estimate",
          [](PyController& c) {
            const BusyGuard guard(c.busy, "Controller");
            return c.get().estimate();
          },
          "the Measurement the last tick fed SensorReadings acted on (the estimate; a copy)")
      .def_property_readonly(
          "estimator_status",
          [](PyController& c) {
            const BusyGuard guard(c.busy, "Controller");
            return c.get().estimator_status();
          },
          "the EstimatorStatus after the last tick fed SensorReadings (a copy)")
      .def_property_readonly(
          "status",
          [](PyController& c) {
            const BusyGuard guard(c.busy, "Controller");
            return c.get().status();
          },
          "ControllerStatus of the last tick (a copy)")
      .def_property_readonly(
          "settings", [](PyController& c) { return c.get().settings(); },
          "the settings in use, 'the robot's' resolved (a copy)")
      .def("close", &PyController::close, "Stops the job threads (a plan in progress is asked to stop). Idempotent.")
      .def(
          "__enter__", [](PyController& c) -> PyController& { return c; }, py::return_value_policy::reference)
      .def("__exit__", [](PyController& c, const py::args&) { c.close(); });
}

void bind_control_simulation(py::module_& m) {
  using namespace legged;
  py::class_<PySimulation>(m, "Simulation",
                           "The simulated robot stepped from Python: set_torques, step, measure (the truth). One call "
                           "at a time (another meanwhile, from another Python thread, is a RuntimeError).")
      .def(py::init<const RobotModel&, const sim::SimSettings&, double, double, double>(), py::arg("robot"),
           py::arg_v("settings", sim::SimSettings{}, "SimSettings()"), py::arg("x") = 0.0, py::arg("y") = 0.0,
           py::arg("yaw") = 0.0,
           "`robot` (a RobotModel) standing at (x, y) m heading `yaw` rad, simulated as `settings` (SimSettings) say. "
           "Raises SimError naming a bad setting.")
      .def(
          "set_torques",
          [](PySimulation& s, const InArray& tau) {
            const BusyGuard guard(s.busy, "Simulation");
            s.sim.set_torques(legs_from(tau, "Simulation.set_torques"));
          },
          py::arg("torques"),
          "`torques`: N m, shape (legs, 3), row i = leg i (ab/ad, hip, knee), applied from the next step on.")
      .def(
          "step",
          [](PySimulation& s) {
            const BusyGuard guard(s.busy, "Simulation");
            py::gil_scoped_release release;
            s.sim.step();
          },
          "One step of settings.dt (the GIL released).")
      .def_property_readonly(
          "time", [](PySimulation& s) { return s.sim.time(); }, "s simulated")
      .def(
          "measure",
          [](PySimulation& s) {
            const BusyGuard guard(s.busy, "Simulation");
            return s.sim.measure();
          },
          "The true state as a Measurement.")
      .def_property_readonly(
          "fallen", [](PySimulation& s) { return s.sim.fallen(); }, "the robot has fallen (trunk low or tilted)")
      .def_property_readonly(
          "fall_reason", [](PySimulation& s) { return s.sim.fall_reason(); }, "why it fell ('' while it stands)");

  m.def("_run_with_gait_source", &run_with_gait_source, py::arg("robot"), py::arg("settings"), py::arg("gait_source"),
        "sim's run with a gait source written in Python (mcts_gait.run(..., gait_source=...)).");
}

}  // namespace

void bind_control(py::module_& m) {
  bind_control_state_types(m);
  bind_control_controller_status(m);
  bind_control_controller(m);
  bind_control_simulation(m);
}

}  // namespace mcts_gait_python
