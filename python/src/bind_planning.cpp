// The planning parts from Python: the references, the MPC (Mpc.solve on a
// state and a contact sequence), the MCTS gait planner (GaitPlanner.plan)
// and the fixed gaits. The GIL is released around every solve and plan.
// Results are copies: nothing handed to Python points into a C++ object.
#include <atomic>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "common.hpp"
#include "legged/gait/fixed_gait.hpp"
#include "legged/gait/gait_planner.hpp"
#include "legged/model/contact.hpp"
#include "legged/mpc/mpc.hpp"
#include "legged/mpc/reference.hpp"

namespace mcts_gait_python {
namespace {

using namespace legged;

double seconds(std::chrono::nanoseconds t) { return std::chrono::duration<double>(t).count(); }

// A contact sequence as Python gives it: a list of ContactMode (one per MPC
// step) or a ContactSchedule (sampled at each step's start).
std::vector<ContactMode> modes_for(const py::object& modes, const MpcSettings& s) {
  if (py::isinstance<ContactSchedule>(modes)) {
    const auto& schedule = modes.cast<const ContactSchedule&>();
    if (schedule.modes.empty()) throw py::value_error("Mpc.solve: modes: the ContactSchedule is empty");
    if (!(std::isfinite(schedule.dt) && schedule.dt > 0))
      throw py::value_error("Mpc.solve: modes: the ContactSchedule's dt must be a finite number > 0 s (got " +
                            std::to_string(schedule.dt) + ")");
    return schedule.resampled(s.dt, static_cast<std::size_t>(s.steps)).modes;
  }
  try {
    return modes.cast<std::vector<ContactMode>>();
  } catch (const py::cast_error&) {
    throw py::type_error("Mpc.solve: modes must be a list of ContactMode (one per step) or a ContactSchedule");
  }
}

// The MPC as Python holds it: the robot is copied in (the MPC reads it).
struct PyMpc {
  RobotModel robot;
  Mpc mpc;
  std::atomic<bool> busy{false};
  PyMpc(const RobotModel& r, const MpcSettings& s) : robot(r), mpc(robot, s) {}

  MpcSolution solve(const BodyState& state, const py::object& modes, const py::object& reference,
                    const ReferenceSettings& reference_settings) {
    const BusyGuard guard(busy, "Mpc");
    const MpcSettings& s = mpc.settings();
    const std::vector<ContactMode> sequence = modes_for(modes, s);
    Reference ref;
    if (py::isinstance<Reference>(reference)) {
      ref = reference.cast<Reference>();
    } else if (py::isinstance<VelocityCommand>(reference)) {
      const auto command = reference.cast<VelocityCommand>();
      py::gil_scoped_release release;
      make_reference(robot, state, command, s.dt, s.steps, reference_settings, ref);
    } else {
      throw py::type_error("Mpc.solve: reference must be a Reference (make_reference) or a VelocityCommand");
    }
    MpcSolution out;
    py::gil_scoped_release release;
    mpc.solve(state, sequence, ref, WarmStart{}, out);
    return out;
  }
};

// The planner as Python holds it: one call at a time; evaluate() only after a plan.
struct PyPlanner {
  GaitPlanner planner;
  int legs;
  bool planned = false;
  std::atomic<bool> busy{false};
  PyPlanner(const RobotModel& robot, const PlannerSettings& settings)
      : planner(robot, settings), legs(robot.leg_count()) {}

  Plan plan(const BodyState& state, const SwingClock& clock, const VelocityCommand& command,
            const ReferenceSettings& reference, double time_limit) {
    if (!(time_limit >= 0))  // NaN too
      throw py::value_error("GaitPlanner.plan: time_limit must be >= 0 s (got " + std::to_string(time_limit) + ")");
    const BusyGuard guard(busy, "GaitPlanner");
    Plan out;
    PlanLimits limits;
    py::gil_scoped_release release;
    // Beyond a year (or infinite) is no deadline: the nanosecond clock would overflow.
    if (time_limit > 0 && time_limit < 3.2e7)
      limits.deadline =
          std::chrono::steady_clock::now() +
          std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(time_limit));
    planner.plan_into(state, clock, command, reference, out, limits);
    planned = true;
    return out;
  }
  double evaluate(const std::vector<ContactMode>& sequence) {
    const BusyGuard guard(busy, "GaitPlanner");
    if (!planned) throw py::value_error("GaitPlanner.evaluate: no plan yet (it scores from the last plan's state)");
    const auto horizon = static_cast<std::size_t>(planner.settings().horizon);
    if (sequence.size() != horizon)
      throw py::value_error("GaitPlanner.evaluate: sequence needs " + std::to_string(horizon) +
                            " modes (the horizon), got " + std::to_string(sequence.size()));
    for (std::size_t k = 0; k < sequence.size(); ++k)
      if (sequence[k].legs() != legs)
        throw py::value_error("GaitPlanner.evaluate: sequence[" + std::to_string(k) + "] has " +
                              std::to_string(sequence[k].legs()) + " legs, the robot " + std::to_string(legs));
    py::gil_scoped_release release;
    return planner.evaluate(sequence);
  }
};

// (n, 3) array of one Vec3 member of each state.
template <class Get>
py::array_t<double> stacked(const std::vector<BodyState>& states, Get get) {
  py::array_t<double> a({static_cast<py::ssize_t>(states.size()), py::ssize_t{3}});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t k = 0; k < states.size(); ++k) {
    const Vec3 v = get(states[k]);
    for (int j = 0; j < 3; ++j) w(static_cast<py::ssize_t>(k), j) = v[j];
  }
  return a;
}

}  // namespace

namespace {

void bind_planning_references_and_solutions(py::module_& m) {
  // ---- references ----------------------------------------------------------
  Struct<StepReference>(m, "StepReference", "The reference at one MPC step (world frame unless said).")
      .field("position", &StepReference::position, "m, CoM position, world, shape (3,)")
      .field("velocity", &StepReference::velocity, "m/s, CoM velocity, world, shape (3,)")
      .field("rotation", &StepReference::rotation, "orientation, body to world, shape (3, 3)")
      .field("angular_velocity", &StepReference::angular_velocity, "rad/s, body frame, shape (3,)")
      .field("feet", &StepReference::feet, "m, foothold references, world, shape (3, 6): column i = leg i")
      .field("foot_offset", &StepReference::foot_offset,
             "m, the Raibert offset of the footholds, world x, y, shape (2,)")
      .finish();
  Struct<Reference>(m, "Reference", "What the MPC tracks: steps[k] at t_k = k dt, k = 0..N (N + 1 entries).")
      .field("dt", &Reference::dt, "s between steps")
      .field("command", &Reference::command, "the VelocityCommand the references follow")
      .field("steps", &Reference::steps, "a list of StepReference (a copy: assign a whole list)")
      .field("surprise", &Reference::surprise, "m/s, world x, y: the velocity surprise decaying in it, shape (2,)")
      .finish();
  m.def(
      "make_reference",
      [](const RobotModel& robot, const BodyState& state, const VelocityCommand& command, double dt, int steps,
         const ReferenceSettings& settings) {
        if (!(dt > 0)) throw py::value_error("make_reference: dt must be > 0 (got " + std::to_string(dt) + ")");
        if (steps < 1) throw py::value_error("make_reference: steps must be >= 1 (got " + std::to_string(steps) + ")");
        return make_reference(robot, state, command, dt, steps, settings);
      },
      py::arg("robot"), py::arg("state"), py::arg("command"), py::arg("dt") = 0.02, py::arg("steps") = 20,
      py::arg_v("settings", ReferenceSettings{}, "ReferenceSettings()"),
      "The references of `robot` (a RobotModel) from `state` (a BodyState) for `command` (a VelocityCommand), `steps` "
      "+ 1 of them `dt` s "
      "apart: start at the state's x, y and yaw, at the nominal height, level; move with the command; footholds "
      "under the hips, shifted by Raibert's rule (`settings`, a ReferenceSettings).");

  // ---- the MPC ---------------------------------------------------------------
  Struct<BodyInput>(m, "BodyInput", "One MPC step's input (world frame).")
      .field("forces", &BodyInput::forces, "N, ground reaction forces, world, shape (3, 6): column i = leg i")
      .field("foot_velocities", &BodyInput::foot_velocities,
             "m/s, horizontal foot velocities, world x, y, shape (2, 6): column i = leg i")
      .finish();
  py::class_<MpcSolution>(m, "MpcSolution", "What one MPC solve answers (a copy).")
      .def_readonly("status", &MpcSolution::status, "MpcStatus: ok, not_converged, solver_failed or invalid_input")
      .def_readonly("message", &MpcSolution::message, "why, when the status is not ok")
      .def_readonly("cost", &MpcSolution::cost, "J, the sum over the steps of the weighted squared errors")
      .def_readonly("iterations", &MpcSolution::iterations, "solver iterations (active-set steps, Ceres iterations)")
      .def_property_readonly(
          "solve_time", [](const MpcSolution& s) { return seconds(s.solve_time); }, "s, wall-clock time of the solve")
      .def_readonly("states", &MpcSolution::states, "x_0 .. x_N, the linear model's prediction (a list of BodyState)")
      .def_readonly("inputs", &MpcSolution::inputs, "u_0 .. u_{N-1} (a list of BodyInput)")
      .def_readonly("modes", &MpcSolution::modes, "the contact sequence solved for (a list of ContactMode)")
      .def_property_readonly(
          "positions",
          [](const MpcSolution& s) { return stacked(s.states, [](const BodyState& x) { return x.position; }); },
          "m, predicted CoM positions, world, shape (N + 1, 3)")
      .def_property_readonly(
          "velocities",
          [](const MpcSolution& s) { return stacked(s.states, [](const BodyState& x) { return x.velocity; }); },
          "m/s, predicted CoM velocities, world, shape (N + 1, 3)")
      .def_property_readonly(
          "forces",
          [](const MpcSolution& s) {
            const int legs = s.modes.empty() ? 0 : s.modes.front().legs();
            py::array_t<double> a(
                {static_cast<py::ssize_t>(s.inputs.size()), static_cast<py::ssize_t>(legs), py::ssize_t{3}});
            auto w = a.mutable_unchecked<3>();
            for (std::size_t k = 0; k < s.inputs.size(); ++k)
              for (int i = 0; i < legs; ++i)
                for (int j = 0; j < 3; ++j) w(static_cast<py::ssize_t>(k), i, j) = s.inputs[k].forces(j, i);
            return a;
          },
          "N, ground reaction forces, world, shape (N, legs, 3): [k, i] = leg i at step k")
      .def("usable", &MpcSolution::usable, "Whether it can be followed: ok, or not_converged (feasible, not optimal).");
}

void bind_planning_mpc_and_planner(py::module_& m) {
  py::class_<PyMpc>(m, "Mpc",
                    "The paper's single-rigid-body MPC on one time grid (MpcSettings: steps x dt, the problem, the "
                    "solver: the exact QP by default, or Ceres). Built once, solved many times.")
      .def(py::init<const RobotModel&, const MpcSettings&>(), py::arg("robot"),
           py::arg_v("settings", MpcSettings{}, "MpcSettings()"),
           "robot: a RobotModel (copied); settings: MpcSettings (SettingsError naming a bad field).")
      .def("solve", &PyMpc::solve, py::arg("state"), py::arg("modes"), py::arg("reference"),
           py::arg_v("reference_settings", ReferenceSettings{}, "ReferenceSettings()"),
           "Solve from `state` (a BodyState) over `modes` (a list of settings.steps ContactMode, mode k holding over "
           "[k dt, (k+1) dt), or a ContactSchedule, sampled at each step's start) tracking `reference`: a Reference "
           "(settings.steps + 1 entries) or a VelocityCommand, from which the references are made with "
           "`reference_settings`. A schedule shorter than the horizon holds its last mode to the end. One call at a "
           "time per Mpc (another meanwhile is a RuntimeError). Returns an MpcSolution; bad numbers (a NaN state, a "
           "wrong count of modes) come back "
           "as its status, not an exception. The GIL is released while it solves.")
      .def_property_readonly(
          "settings", [](const PyMpc& p) { return p.mpc.settings(); }, "the MpcSettings, as validated (a copy)");

  // ---- the gait planner ------------------------------------------------------
  py::class_<PlanStats>(m, "PlanStats", "What one plan took.")
      .def_readonly("iterations", &PlanStats::iterations, "search iterations")
      .def_readonly("rollouts", &PlanStats::rollouts, "rollouts")
      .def_readonly("mpc_solves", &PlanStats::mpc_solves, "MPC solves (a cache hit is not one)")
      .def_readonly("cache_hits", &PlanStats::cache_hits, "sequences whose cost came from the cache")
      .def_readonly("failed_solves", &PlanStats::failed_solves,
                    "MPC solves that failed (each scored failed_solve_cost)")
      .def_readonly("tree_path_cost", &PlanStats::tree_path_cost,
                    "J of the tree's recommended path (the paper's answer)")
      .def_readonly("reused_tree", &PlanStats::reused_tree, "the search went on from the previous plan's subtree")
      .def_property_readonly(
          "time", [](const PlanStats& s) { return seconds(s.time); }, "s, wall-clock time of the plan")
      .def_property_readonly(
          "stop", [](const PlanStats& s) { return std::string(mcts::to_string(s.stop)); }, "why the search stopped");
  py::class_<Plan>(m, "Plan", "A plan: the contact schedule, its cost and what it took (a copy).")
      .def_readonly("schedule", &Plan::schedule, "the ContactSchedule, on the tree grid (horizon modes of dt)")
      .def_readonly("cost", &Plan::cost, "J of the schedule")
      .def_readonly("stats", &Plan::stats, "PlanStats");

  py::class_<PyPlanner>(m, "GaitPlanner",
                        "The MCTS gait planner: from a state and a contact clock, the contact schedule that the "
                        "search finds cheapest for the MPC (PlannerSettings: horizon, dt, budget, search). One call "
                        "at a time per planner (another meanwhile, from another thread, is a RuntimeError).")
      .def(py::init<const RobotModel&, const PlannerSettings&>(), py::arg("robot"),
           py::arg_v("settings", PlannerSettings{}, "PlannerSettings()"),
           "robot: a RobotModel (copied); settings: PlannerSettings (SettingsError naming a bad field).")
      .def("plan", &PyPlanner::plan, py::arg("state"), py::arg("clock"), py::arg("command"),
           py::arg_v("reference", ReferenceSettings{}, "ReferenceSettings()"), py::arg("time_limit") = 0.0,
           "Plan from `state` (a BodyState) and `clock` (a SwingClock: the mode held, each leg's air time) for "
           "`command` (a VelocityCommand), scoring sequences against the references `reference` "
           "(ReferenceSettings) makes. time_limit: s, a deadline beyond the settings' budget (0 or infinite: none; "
           "ValueError if negative). Returns a Plan. The GIL is released while it plans.")
      .def("evaluate", &PyPlanner::evaluate, py::arg("sequence"),
           "J of `sequence` (a list of horizon ContactMode, the robot's legs) from the last plan's state, with the "
           "same MPC (ValueError before any plan or for a wrong length or leg count).")
      .def_property_readonly(
          "settings", [](const PyPlanner& p) { return p.planner.settings(); },
          "the PlannerSettings plans are made on ('the robot's' resolved; a copy)");

  // ---- fixed gaits -----------------------------------------------------------
  py::class_<FixedGait>(m, "FixedGait",
                        "A periodic gait: leg i in stance while frac(t / period - offsets[i]) < duty_factor.")
      .def_static("named", &FixedGait::named, py::arg("name"), py::arg("robot"), py::arg("period") = 0.0,
                  "A named gait for the robot's leg layout (fixed_gait_names(); period 0: the robot's). ValueError "
                  "for an unknown name.")
      .def_readonly("name", &FixedGait::name, "the gait's name")
      .def_readonly("period", &FixedGait::period, "s")
      .def_readonly("duty_factor", &FixedGait::duty_factor, "fraction of the period in stance")
      .def_readonly("offsets", &FixedGait::offsets, "per leg, fraction of the period in [0, 1)")
      .def("mode_at", &FixedGait::mode_at, py::arg("t"), "The ContactMode at time t (s).")
      .def("schedule", &FixedGait::schedule, py::arg("t0"), py::arg("dt"), py::arg("steps"),
           "A ContactSchedule of `steps` modes, at t0, t0 + dt, ...");
}

}  // namespace

void bind_planning(py::module_& m) {
  bind_planning_references_and_solutions(m);
  bind_planning_mpc_and_planner(m);
}

}  // namespace mcts_gait_python
