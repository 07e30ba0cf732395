// The simulator's closed-loop run (sim/): its settings, its result
// and run() itself, which releases the GIL while the robot walks.
#include <pybind11/iostream.h>

#include <iostream>
#include <memory>

#include "common.hpp"
#include "run_python.hpp"
#include "sim/metrics.hpp"
#include "sim/run.hpp"
#include "sim/run_log.hpp"
#include "sim/simulation.hpp"

namespace mcts_gait_python {
namespace {

// A std::vector<double> of the result as a 1-D numpy array (a copy).
py::array_t<double> array_of(const std::vector<double>& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

}  // namespace

sim::RunResult run_released(const legged::RobotModel& robot, sim::RunSettings settings) {
  // The progress stream: Python's sys.stdout (its buffer takes the GIL to write).
  std::unique_ptr<py::detail::pythonbuf> buffer;
  std::unique_ptr<std::ostream> progress;
  if (settings.progress != nullptr) {
    buffer = std::make_unique<py::detail::pythonbuf>(py::module_::import("sys").attr("stdout"));
    progress = std::make_unique<std::ostream>(buffer.get());
    settings.progress = progress.get();
  }
  sim::RunResult result;
  {
    py::gil_scoped_release release;
    result = sim::run(robot, settings);
    if (progress) progress->flush();
  }
  return result;
}

namespace {

void bind_run_simulator_settings(py::module_& m) {
  using sim::RunResult;
  using sim::RunSettings;
  py::enum_<sim::Engine>(m, "Engine", "The physics engine that steps the simulated robot.")
      .value("ode", sim::Engine::ode, "the Open Dynamics Engine (the default)")
      .value("mujoco", sim::Engine::mujoco, "MuJoCo (where this build found it: engine_available)");
  m.def("engine_available", &sim::engine_available, py::arg("engine"), "Whether this build has the engine.");
  py::enum_<RunSettings::State>(m, "StateSource", "What the controller is fed in a run.")
      .value("truth", RunSettings::State::truth, "the simulator's true state")
      .value("estimated", RunSettings::State::estimated, "its own estimate from the simulated sensors");

  Struct<sim::Push>(m, "Push", "A force on the trunk's CoM, world frame, over [start, start + duration).")
      .field("start", &sim::Push::start, "s")
      .field("duration", &sim::Push::duration, "s")
      .field("force", &sim::Push::force, "N, world frame, shape (3,)")
      .finish();
  Struct<sim::Treadmills>(m, "Treadmills", "Two belts along world x, split at y = 0 (left: y > 0).")
      .field("left_speed", &sim::Treadmills::left_speed, "m/s along +x")
      .field("right_speed", &sim::Treadmills::right_speed, "m/s along +x")
      .finish();
  Struct<sim::Patch>(m, "Patch", "A rectangle of the ground (world x, y) with its own friction coefficient.")
      .field("x_min", &sim::Patch::x_min, "m")
      .field("x_max", &sim::Patch::x_max, "m")
      .field("y_min", &sim::Patch::y_min, "m")
      .field("y_max", &sim::Patch::y_max, "m")
      .field("friction", &sim::Patch::friction, "Coulomb coefficient")
      .finish();
  Struct<sim::ModelErrorSettings>(m, "ModelErrorSettings",
                                  "How the simulated robot differs from the model the controller is given.")
      .field("mass_scale", &sim::ModelErrorSettings::mass_scale, "total mass x this, [0.5, 2]")
      .field("inertia_scale", &sim::ModelErrorSettings::inertia_scale,
             "the trunk's inertia per axis x these, each [0.25, 4]")
      .field("com_offset", &sim::ModelErrorSettings::com_offset, "m, trunk frame: the true CoM from the believed one")
      .field("link_mass_scale", &sim::ModelErrorSettings::link_mass_scale, "the legs' masses x this, [0.1, 10]")
      .field("joint_damping", &sim::ModelErrorSettings::joint_damping, "N m s/rad, every joint")
      .field("joint_friction", &sim::ModelErrorSettings::joint_friction, "N m, every joint (Coulomb)")
      .field("motor_max_speed", &sim::ModelErrorSettings::motor_max_speed, "rad/s, the motors' no-load speed (0: none)")
      .finish()
      .def("none", &sim::ModelErrorSettings::none, "Every field at its default.")
      .def("describe", &sim::ModelErrorSettings::describe, "The fields not at their default, for a reader.");
  Struct<sim::SimSettings>(m, "SimSettings", "The simulator: engine, step, contact, disturbances, model error.")
      .field("engine", &sim::SimSettings::engine, "Engine")
      .field("mjcf", &sim::SimSettings::mjcf, "the user's MJCF model for MuJoCo ('': the generated one)")
      .field("dt", &sim::SimSettings::dt, "s per step (1 kHz)")
      .field("link_mass", &sim::SimSettings::link_mass, "kg per thigh and per shank")
      .field("hip_mass", &sim::SimSettings::hip_mass, "kg")
      .field("contact_stiffness", &sim::SimSettings::contact_stiffness, "N/m")
      .field("contact_damping", &sim::SimSettings::contact_damping, "N s/m")
      .field("pushes", &sim::SimSettings::pushes, "a list of Push (assign a whole list: the attribute is a copy)")
      .field("treadmills", &sim::SimSettings::treadmills, "Treadmills or None")
      .field("slippery", &sim::SimSettings::slippery, "Patch or None")
      .field("model_error", &sim::SimSettings::model_error, "ModelErrorSettings")
      .finish()
      .def("validate", &sim::SimSettings::validate, py::arg("robot"),
           "Raises SimError naming the field; `robot` (a RobotModel) is the one simulated.");
  Struct<RunSettings::CommandChanges>(m, "CommandChanges",
                                      "A command drawn anew every `every` s (0: never), seeded, within the ranges.")
      .field("every", &RunSettings::CommandChanges::every, "s (0: never)")
      .field("vx_min", &RunSettings::CommandChanges::vx_min, "m/s")
      .field("vx_max", &RunSettings::CommandChanges::vx_max, "m/s")
      .field("vy_max", &RunSettings::CommandChanges::vy_max, "m/s, sideways within +-this")
      .field("yaw_rate_max", &RunSettings::CommandChanges::yaw_rate_max, "rad/s, within +-this")
      .field("seed", &RunSettings::CommandChanges::seed, "the draws' seed")
      .finish();
}

void bind_run_run_settings_and_result(py::module_& m) {
  using sim::RunResult;
  using sim::RunSettings;
  Struct<RunSettings>(m, "RunSettings",
                      "One closed-loop run: the robot in the simulator driven by the controller at 1 kHz. Lockstep "
                      "timing by default (deterministic: each computation takes effect one period after its input).")
      .field("controller", &RunSettings::controller, "ControllerSettings (timing.mode lockstep)")
      .field("gait", &RunSettings::gait, "GaitChoice (\"mcts\" by default)")
      .field("sim", &RunSettings::sim, "SimSettings")
      .field("command", &RunSettings::command, "VelocityCommand")
      .field("command_changes", &RunSettings::command_changes, "CommandChanges")
      .field("duration", &RunSettings::duration, "s of simulated time")
      .field("x", &RunSettings::x, "m, start position")
      .field("y", &RunSettings::y, "m")
      .field("yaw", &RunSettings::yaw, "rad, start heading")
      .field("log_path", &RunSettings::log_path,
             "a CSV log, one row per ms ('': none; run(..., log=True) reads one back)")
      .property(
          "progress", [](const RunSettings& s) { return s.progress != nullptr; },
          [](RunSettings& s, bool on) { s.progress = on ? &std::cout : nullptr; },
          "print a progress line per progress_every s of simulated time (to sys.stdout: a notebook shows it)")
      .field("progress_every", &RunSettings::progress_every, "s")
      .field("stop_on_fall", &RunSettings::stop_on_fall, "end the run at the first fall")
      .field("loop_cpu", &RunSettings::loop_cpu, "threaded timing: the loop's CPU (-1: none)")
      .field("loop_priority", &RunSettings::loop_priority, "threaded timing: its SCHED_FIFO priority (0: none)")
      .field("probe", &RunSettings::probe, "threaded timing: the steal probe between ticks")
      .field("measure_from", &RunSettings::measure_from, "s, the means' window start (negative: min(1 s, T/2))")
      .field("state", &RunSettings::state, "StateSource: truth or estimated")
      .field("sensors", &RunSettings::sensors, "SensorSettings (datasheet)")
      .field("estimator", &RunSettings::estimator, "EstimatorSettings")
      .finish()
      .def("validate", &RunSettings::validate, "Raises SettingsError naming the field (the run's own ones).");

  py::class_<sim::EstimatorErrors>(m, "EstimatorErrors",
                                   "How far the estimate was from the truth (a run fed its estimate).")
      .def_readonly("measured", &sim::EstimatorErrors::measured, "the run was fed an estimate")
      .def_readonly("velocity_rmse", &sim::EstimatorErrors::velocity_rmse, "m/s, horizontal CoM velocity")
      .def_readonly("height_rmse", &sim::EstimatorErrors::height_rmse, "m")
      .def_readonly("roll_rms", &sim::EstimatorErrors::roll_rms, "rad")
      .def_readonly("pitch_rms", &sim::EstimatorErrors::pitch_rms, "rad")
      .def_readonly("drift", &sim::EstimatorErrors::drift, "m, horizontal position error at the end")
      .def_readonly("drift_per_metre", &sim::EstimatorErrors::drift_per_metre, "drift over the path walked")
      .def_readonly("yaw_drift", &sim::EstimatorErrors::yaw_drift, "rad")
      .def_readonly("fault_ticks", &sim::EstimatorErrors::fault_ticks, "ticks the estimator reported a fault");

  py::class_<RunResult>(m, "RunResult",
                        "What a run measured (its figures; the log, if asked for, as numpy arrays in `log`).",
                        py::dynamic_attr())
      .def_readonly("fell", &RunResult::fell, "the robot fell (the run stopped there)")
      .def_readonly("fall_reason", &RunResult::fall_reason, "why it fell ('' when it did not)")
      .def_readonly("sim_time", &RunResult::sim_time, "s simulated")
      .def_readonly("wall_time", &RunResult::wall_time, "s")
      .def_readonly("realtime", &RunResult::realtime, "sim_time / wall_time")
      .def_readonly("distance", &RunResult::distance, "m, horizontal, start to end")
      .def_readonly("speed_error", &RunResult::speed_error, "m/s, |mean velocity - command| over the settled part")
      .def_readonly("mean_forward_speed", &RunResult::mean_forward_speed, "m/s, heading frame")
      .def_readonly("mean_lateral_speed", &RunResult::mean_lateral_speed, "m/s")
      .def_readonly("velocity_rms_error", &RunResult::velocity_rms_error,
                    "m/s, RMS of the heading-frame velocity minus the command, tick by tick, over the settled part")
      .def_readonly("mean_yaw_rate", &RunResult::mean_yaw_rate, "rad/s")
      .def_readonly("yaw_rate_error", &RunResult::yaw_rate_error, "rad/s")
      .def_readonly("height_error_max", &RunResult::height_error_max, "m")
      .def_readonly("mean_mpc_cost", &RunResult::mean_mpc_cost, "mean J of the MPC solves over the settled part")
      .def_property_readonly(
          "plan_times", [](const RunResult& r) { return array_of(r.plan_times); }, "s per plan (wall)")
      .def_property_readonly(
          "plan_solves", [](const RunResult& r) { return array_of(r.plan_solves); }, "MPC solves per plan")
      .def_property_readonly(
          "mpc_times", [](const RunResult& r) { return array_of(r.mpc_times); }, "s per MPC solve (wall)")
      .def_property_readonly(
          "tick_times", [](const RunResult& r) { return array_of(r.tick_times); },
          "s per tick: Controller::update's wall time")
      .def_readonly("late_plans", &RunResult::late_plans, "plans taken up after the instant they were computed for")
      .def_readonly("late_mpc", &RunResult::late_mpc, "MPC solutions taken up late")
      .def_readonly("skipped_plans", &RunResult::skipped_plans, "plan starts skipped (the job still busy)")
      .def_readonly("skipped_mpc", &RunResult::skipped_mpc, "MPC starts skipped (the job still busy)")
      .def_readonly("overruns", &RunResult::overruns,
                    "wall-clock ticks that began more than one tick late (threaded timing)")
      .def_property_readonly(
          "lift_offs", [](const RunResult& r) { return std::vector<int>(r.lift_offs.begin(), r.lift_offs.end()); },
          "lift-offs per leg slot (max_legs of them; the robot's legs first)")
      .def_readonly("knee_crossings", &RunResult::knee_crossings,
                    "times a knee passed through zero (straightened and bent the other way)")
      .def_readonly("max_leg_extension", &RunResult::max_leg_extension, "hip-to-foot over the leg's length, max")
      .def_readonly("mpc_failures", &RunResult::mpc_failures, "MPC solves that failed (bridged or fallen back from)")
      .def_readonly("plan_failures", &RunResult::plan_failures, "plans that failed (the last schedule followed on)")
      .def_readonly("events", &RunResult::events, "fallbacks taken (controller events)")
      .def_readonly("event_log", &RunResult::event_log, "\"t: what\", the first 100")
      .def_readonly("surprises", &RunResult::surprises, "times the surprise detector started reporting one")
      .def_readonly("surprise_ticks", &RunResult::surprise_ticks, "ticks with a surprise reported")
      .def_readonly("ticks", &RunResult::ticks, "controller ticks")
      .def_readonly("tree_drops", &RunResult::tree_drops,
                    "plans whose search did not go on from the last plan's tree (first plan not counted)")
      .def_readonly("modes", &RunResult::modes, "the ContactMode executed at each MPC solve")
      .def_readonly("estimator", &RunResult::estimator, "EstimatorErrors")
      .def_readonly("wall_clock", &RunResult::wall_clock, "paced by the wall clock (threaded timing)");
}

void bind_run_run_functions(py::module_& m) {
  using sim::RunResult;
  using sim::RunSettings;
  m.def("run", &run_released, py::arg("robot"), py::arg("settings"),
        "The closed loop: `robot` (a RobotModel) walks as `settings` (RunSettings) say; returns a RunResult. "
        "mcts_gait.run wraps it and can read the log back. The GIL is released while it runs.");
  m.def("summary_line", &sim::summary_line, py::arg("result"),
        "The last line `walk` prints (before its engine) for `result`, a RunResult.");
  m.def("surprise_line", &sim::surprise_line, py::arg("result"),
        "The surprise detector's counts in `result` (a RunResult), in one line.");
  m.def("estimator_line", &sim::estimator_line, py::arg("errors"),
        "The estimator's `errors` (RunResult.estimator, an EstimatorErrors) in one line.");
  m.def("tick_line", &sim::tick_line, py::arg("result"),
        "The ticks' wall and CPU times and the probe's gaps in `result` (a RunResult).");
  m.def("log_columns", &sim::run_log_columns, py::arg("legs"), py::arg("estimate") = false,
        "The CSV log's columns for a robot of `legs` legs; `estimate`: with the estimate's columns (a run fed its "
        "estimate).");
  m.def("write_run_description", &sim::write_run_description, py::arg("path"), py::arg("robot"), py::arg("settings"),
        "Writes run.json at `path` (beside a log, for tools/replay.py): the `robot` (RobotModel) and the `settings` "
        "(RunSettings) of the run.");
  m.def("write_events", &sim::write_events, py::arg("path"), py::arg("result"),
        "Writes the events of `result` (a RunResult) to `path` (events.txt beside a log).");
}

}  // namespace

void bind_run(py::module_& m) {
  bind_run_simulator_settings(m);
  bind_run_run_settings_and_result(m);
  bind_run_run_functions(m);
}

}  // namespace mcts_gait_python
