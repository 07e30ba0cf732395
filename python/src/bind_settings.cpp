// The settings structs, keyword-constructible (common.hpp's Struct): the
// MPC's, the planner's, the gait choice, the controller's, the sensors' and
// the estimator's. Each validate() raises SettingsError naming the field.
// Fields that hold C++ callables (TimingSettings::before_mpc, GaitChoice::
// custom) are not offered here.
#include <chrono>

#include "common.hpp"
#include "legged/control/controller.hpp"
#include "legged/estimation/state_estimator.hpp"
#include "legged/gait/gait_choice.hpp"
#include "legged/gait/gait_planner.hpp"
#include "legged/mpc/condensed_problem.hpp"
#include "legged/mpc/mpc.hpp"
#include "sim/sensors.hpp"

namespace mcts_gait_python {

namespace {

void bind_settings_enums(py::module_& m) {
  using namespace legged;
  py::enum_<Timing>(m, "Timing", "Where the controller's jobs run and when their results take effect.")
      .value("instant", Timing::instant, "inside update(), at once: computation is free")
      .value("lockstep", Timing::lockstep, "inside update(), a latency later: deterministic")
      .value("threaded", Timing::threaded, "on their own threads; update() never waits");
  py::enum_<DriveOutput>(m, "DriveOutput", "What the tick hands the joints.")
      .value("torque", DriveOutput::torque, "joint torques")
      .value("joint_pd", DriveOutput::joint_pd, "joint PD targets with a feed-forward torque");
  py::enum_<Linearization>(m, "Linearization", "How each MPC step is linearised.")
      .value("per_mode", Linearization::per_mode, "about the reference, the weight shared by that step's stance legs")
      .value("fixed", Linearization::fixed, "one operating point whatever the contacts (the MIQP's)");
  py::enum_<FrictionParameterization>(m, "FrictionParameterization", "How Ceres keeps forces in the pyramid.")
      .value("box", FrictionParameterization::box, "bounds on the pyramid's coordinates")
      .value("smooth", FrictionParameterization::smooth, "a smooth map onto the pyramid");
  py::enum_<ControllerSettings::SurpriseDetector>(m, "SurpriseDetector", "How a velocity surprise is told.")
      .value("prediction", ControllerSettings::SurpriseDetector::prediction, "what the MPC's solutions did not predict")
      .value("command", ControllerSettings::SurpriseDetector::command, "the velocity error to the command");

  py::enum_<EstimatorFilter>(m, "EstimatorFilter", "Which filter the stock state estimator runs.")
      .value("complementary", EstimatorFilter::complementary,
             "an attitude filter and a linear Kalman filter of position, velocity and feet")
      .value("invariant_ekf", EstimatorFilter::invariant_ekf,
             "one contact-aided right-invariant EKF of all of it (Hartley et al. 2020)");
}

void bind_settings_mpc_and_search(py::module_& m) {
  using namespace legged;
  // ---- the MPC ----
  Struct<MpcWeights>(m, "MpcWeights",
                     "Diagonal weights of the MPC's squared errors (Table I of the paper, "
                     "but the velocity's: 1e3 both ways, the paper's 1e2, 1e1, 1e1 let the planner pick "
                     "gaits that sway)")
      .field("position", &MpcWeights::position, "CoM position x, y, z, shape (3,)")
      .field("velocity", &MpcWeights::velocity, "CoM velocity x, y, z, world axes (default 1e3, 1e3, 1e1)")
      .field("orientation", &MpcWeights::orientation, "orientation error (xi) x, y, z")
      .field("angular_velocity", &MpcWeights::angular_velocity, "angular velocity (body frame) x, y, z")
      .field("foot", &MpcWeights::foot, "foot position x, y (z not weighed)")
      .field("force", &MpcWeights::force, "ground reaction force x, y, z (> 0)")
      .field("foot_velocity", &MpcWeights::foot_velocity, "swing foot velocity x, y, shape (2,) (> 0)")
      .finish();
  Struct<MpcProblemSettings>(m, "MpcProblemSettings", "What the MPC problem is, apart from its grid and its solver.")
      .field("weights", &MpcProblemSettings::weights, "MpcWeights")
      .field("max_foot_speed", &MpcProblemSettings::max_foot_speed, "m/s, a swing foot's horizontal speed bound")
      .field("linearization", &MpcProblemSettings::linearization, "Linearization")
      .field("friction_fraction", &MpcProblemSettings::friction_fraction,
             "the pyramid |f_x|, |f_y| <= this x mu x f_z; 1/sqrt(2) (default) inscribes it in the cone")
      .finish()
      .def("validate", &MpcProblemSettings::validate, "Raises SettingsError naming the field.");
  Struct<ActiveSetSettings>(m, "ActiveSetSettings", "The MPC's exact QP solver (the default).")
      .field("max_iterations", &ActiveSetSettings::max_iterations,
             "active-set steps; < 0: 10 (variables + constraints) + 10")
      .finish()
      .def("validate", &ActiveSetSettings::validate, "Raises SettingsError naming the field.");
  Struct<CeresSettings>(m, "CeresSettings", "The MPC as a Ceres bounded least-squares problem.")
      .field("max_iterations", &CeresSettings::max_iterations, "Ceres iterations")
      .field("function_tolerance", &CeresSettings::function_tolerance, "stop when |delta cost| / cost falls below")
      .field("friction", &CeresSettings::friction, "FrictionParameterization")
      .field("full_report", &CeresSettings::full_report, "keep Ceres' full report")
      .finish()
      .def("validate", &CeresSettings::validate, "Raises SettingsError naming the field.");
  Struct<MpcSettings>(m, "MpcSettings", "The MPC's grid (steps of dt), its problem and its solver.")
      .field("steps", &MpcSettings::steps, "horizon length N")
      .field("dt", &MpcSettings::dt, "s per step")
      .field("problem", &MpcSettings::problem, "MpcProblemSettings")
      .field("solver", &MpcSettings::solver, "ActiveSetSettings (the exact QP) or CeresSettings")
      .finish()
      .def_static("control", &MpcSettings::control, "The controller's MPC: 20 x 0.02 s.")
      .def_static("rollout", &MpcSettings::rollout, "The planner's rollouts: 6 x 0.1 s.")
      .def("validate", &MpcSettings::validate, "Raises SettingsError naming the field.");

  // ---- the search and the planner ----
  Struct<mcts::Options>(m, "SearchOptions", "The generic MCTS's options (mcts::Options).")
      .field("exploration", &mcts::Options::exploration, "c of the confidence bound (in units of the values' spread)")
      .field("rollouts_per_node", &mcts::Options::rollouts_per_node, "random completions averaged per new node (n_sim)")
      .field("rollouts_per_expansion", &mcts::Options::rollouts_per_expansion,
             "rollouts of one expansion at most (0: no cap)")
      .field("seed", &mcts::Options::seed, "same seed, same search")
      .field("threads", &mcts::Options::threads, "rollouts of one expansion run on this many threads")
      .field("max_nodes", &mcts::Options::max_nodes, "the tree's node cap")
      .field("normalize_exploration", &mcts::Options::normalize_exploration,
             "scale the exploration by the spread of the values seen")
      .finish()
      .def("validate", &mcts::Options::validate, "Raises ValueError naming the field.");
  Struct<mcts::Budget>(m, "Budget", "When a search stops; the first rule that fires ends it (0: no limit).")
      .field("max_iterations", &mcts::Budget::max_iterations, "expansions")
      .field("max_evaluations", &mcts::Budget::max_evaluations, "rollouts")
      .field("stop_at_full_depth", &mcts::Budget::stop_at_full_depth,
             "the paper's rule: stop when selection reaches the horizon")
      .field("stable_iterations", &mcts::Budget::stable_iterations,
             "stop when the recommended path holds this many iterations")
      .property(
          "time_limit", [](const mcts::Budget& b) { return std::chrono::duration<double>(b.time_limit).count(); },
          [](mcts::Budget& b, double seconds) {
            b.time_limit = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(seconds));
          },
          "s, wall-clock deadline (anytime; 0: none)")
      .finish();
}

void bind_settings_planner(py::module_& m) {
  using namespace legged;
  Struct<PlannerSettings>(m, "PlannerSettings",
                          "The MCTS gait planner's settings (Table I's defaults where it gives them).")
      .field("horizon", &PlannerSettings::horizon, "tree steps (1..10)")
      .field("dt", &PlannerSettings::dt, "s per tree step (0: the robot's)")
      .field("min_swing_time", &PlannerSettings::min_swing_time, "s (0: the robot's)")
      .field("contact_cost", &PlannerSettings::contact_cost, "R_c, per leg in the air per step")
      .field("mpc", &PlannerSettings::mpc, "the rollouts' MpcProblemSettings")
      .field("mpc_solver", &PlannerSettings::mpc_solver, "the rollouts' solver: ActiveSetSettings or CeresSettings")
      .field("search", &PlannerSettings::search, "SearchOptions (c = 1.5, n_sim = 9)")
      .field("budget", &PlannerSettings::budget, "Budget (20 expansions, stop at full depth)")
      .field("rollouts_per_expansion", &PlannerSettings::rollouts_per_expansion, "0: from the robot; negative: no cap")
      .field("expansion_batch", &PlannerSettings::expansion_batch, "new children per expansion (0: from the robot)")
      .field("cache", &PlannerSettings::cache, "remember every full sequence's cost within a plan")
      .field("reuse_tree", &PlannerSettings::reuse_tree, "keep the subtree under the step executed")
      .field("reuse_max_velocity_error", &PlannerSettings::reuse_max_velocity_error,
             "m/s: drop the tree beyond this velocity miss (0: the robot's; negative: off)")
      .field("answer_best_evaluated", &PlannerSettings::answer_best_evaluated,
             "answer the cheapest sequence evaluated (False: the tree's path, the paper's)")
      .field("failed_solve_cost", &PlannerSettings::failed_solve_cost, "J of a sequence whose MPC failed")
      .field("max_reach", &PlannerSettings::max_reach,
             "m, a stance foot's reach from its hip (0: the robot's; negative: none)")
      .field("reach_cost", &PlannerSettings::reach_cost, "added to J per step a stance foot is beyond max_reach")
      .field("min_stance_legs", &PlannerSettings::min_stance_legs, "legs down at every step at least (0: the robot's)")
      .finish()
      .def("validate", &PlannerSettings::validate, "Raises SettingsError naming the field.")
      .def("use_paper_search", &PlannerSettings::use_paper_search,
           "The paper's planner as written (raw c, the tree's path).");
  Struct<GaitChoice>(m, "GaitChoice", "Which gait source drives the controller: a fixed gait by name, or \"mcts\".")
      .field("name", &GaitChoice::name, "\"mcts\" or a fixed gait's name (fixed_gait_names())")
      .field("period", &GaitChoice::period, "s, a fixed gait's period (0: the robot's)")
      .field("planner", &GaitChoice::planner, "PlannerSettings, for \"mcts\"")
      .finish()
      .def("validate", &GaitChoice::validate, "Raises SettingsError naming the field.");
  m.def("fixed_gait_names", &FixedGait::names, "The fixed gaits GaitChoice.name may name.");
}

void bind_settings_controller(py::module_& m) {
  using namespace legged;
  // ---- the controller ----
  Struct<TimingSettings>(m, "TimingSettings", "Where the controller's jobs run, their latencies and their threads.")
      .field("mode", &TimingSettings::mode, "Timing")
      .field("mpc_latency", &TimingSettings::mpc_latency, "s from input to effect (negative: one MPC period)")
      .field("plan_latency", &TimingSettings::plan_latency, "s (negative: one plan period)")
      .field("measured", &TimingSettings::measured, "lockstep: charge the measured computation time (not repeatable)")
      .field("plan_margin", &TimingSettings::plan_margin, "threaded: s before its effect a plan is due")
      .field("mpc_cpu", &TimingSettings::mpc_cpu, "threaded: the MPC thread's CPU (-1: none)")
      .field("mpc_priority", &TimingSettings::mpc_priority, "its SCHED_FIFO priority (0: none)")
      .field("plan_cpu", &TimingSettings::plan_cpu, "threaded: the plan thread's CPU (-1: none)")
      .field("plan_priority", &TimingSettings::plan_priority, "its SCHED_FIFO priority (0: none)")
      .finish()
      .def("validate", &TimingSettings::validate, "Raises SettingsError naming the field.");
  Struct<ReferenceSettings>(m, "ReferenceSettings", "The references the MPC tracks and the planner plans against.")
      .field("stance_duration", &ReferenceSettings::stance_duration,
             "s, T_stance of the foothold rule (0: the robot's)")
      .field("raibert_gain", &ReferenceSettings::raibert_gain, "s, k in k (v - v_cmd)")
      .field("max_foot_offset", &ReferenceSettings::max_foot_offset, "m, the foothold offset's clip (0: the robot's)")
      .field("ground_height", &ReferenceSettings::ground_height, "m, the ground's z")
      .field("recovery_time", &ReferenceSettings::recovery_time, "s, a velocity surprise's decay (0: the robot's)")
      .field("recovery_deadband", &ReferenceSettings::recovery_deadband, "m/s (0: the robot's)")
      .finish();
  Struct<LegGains>(m, "LegGains", "The swing legs' Cartesian PD gains (body frame).")
      .field("kp", &LegGains::kp, "N/m, shape (3,)")
      .field("kd", &LegGains::kd, "N s/m, shape (3,)")
      .finish();
  Struct<JointPdGains>(m, "JointPdGains", "The drives' joint gains with DriveOutput.joint_pd (negative: derived).")
      .field("swing_kp", &JointPdGains::swing_kp, "N m/rad, shape (3,)")
      .field("swing_kd", &JointPdGains::swing_kd, "N m s/rad, shape (3,)")
      .field("stance_kd", &JointPdGains::stance_kd, "N m s/rad, shape (3,)")
      .finish();
  Struct<ControllerSettings>(m, "ControllerSettings",
                             "Everything the controller is set with (0: the robot's, where noted).")
      .field("mpc", &ControllerSettings::mpc, "MpcSettings, solved every mpc.dt s (20 x 0.02 s)")
      .field("timing", &ControllerSettings::timing, "TimingSettings")
      .field("reference", &ControllerSettings::reference, "ReferenceSettings")
      .field("swing_height", &ControllerSettings::swing_height, "m, a swing's apex (0: the robot's)")
      .field("touchdown_depth", &ControllerSettings::touchdown_depth,
             "m below the touchdown a late foot is held (negative: off)")
      .field("max_swing_reach", &ControllerSettings::max_swing_reach, "m (0: the robot's reach rule; negative: none)")
      .field("gains", &ControllerSettings::gains, "LegGains")
      .field("output", &ControllerSettings::output, "DriveOutput")
      .field("joint_gains", &ControllerSettings::joint_gains, "JointPdGains")
      .field("max_mpc_failures", &ControllerSettings::max_mpc_failures, "failed solves bridged before the safe stance")
      .field("safe_stance_time", &ControllerSettings::safe_stance_time, "s the safe stance lasts")
      .field("max_acceleration", &ControllerSettings::max_acceleration, "m/s^2, the tracked command's rate limit")
      .field("max_yaw_acceleration", &ControllerSettings::max_yaw_acceleration, "rad/s^2")
      .field("hold_gain", &ControllerSettings::hold_gain, "1/s, station keeping at zero command (0: off)")
      .field("hold_max_speed", &ControllerSettings::hold_max_speed, "m/s")
      .field("trim_time", &ControllerSettings::trim_time, "s, the velocity trim's time constant (0: off)")
      .field("trim_max_speed", &ControllerSettings::trim_max_speed, "m/s")
      .field("surprise_detector", &ControllerSettings::surprise_detector, "SurpriseDetector")
      .field("surprise_threshold", &ControllerSettings::surprise_threshold, "m/s (0: the robot's)")
      .field("surprise_bias_time", &ControllerSettings::surprise_bias_time, "s (0: off)")
      .field("surprise_holds_on_command_change", &ControllerSettings::surprise_holds_on_command_change,
             "no surprise while the command ramps")
      .field("surprise_sigmas", &ControllerSettings::surprise_sigmas, "the learnt threshold in standard deviations")
      .finish()
      .def("validate", &ControllerSettings::validate, "Raises SettingsError naming the field.");
}

void bind_settings_estimator(py::module_& m) {
  using namespace legged;
  // ---- sensors and the estimator ----
  Struct<ImuMount>(m, "ImuMount", "Where the IMU sits on the trunk.")
      .field("position", &ImuMount::position, "m, body frame from the CoM, shape (3,)")
      .field("rotation", &ImuMount::rotation, "body from IMU, shape (3, 3)")
      .finish();
  Struct<LegKinematicEstimatorSettings>(m, "EstimatorSettings",
                                        "The stock state estimator's settings (LegKinematicEstimator).")
      .field("filter", &LegKinematicEstimatorSettings::filter, "EstimatorFilter")
      .field("imu", &LegKinematicEstimatorSettings::imu, "ImuMount")
      .field("ground_height", &LegKinematicEstimatorSettings::ground_height, "m")
      .field("attitude_gain", &LegKinematicEstimatorSettings::attitude_gain, "1/s")
      .field("bias_gain", &LegKinematicEstimatorSettings::bias_gain, "1/s^2")
      .field("gravity_window", &LegKinematicEstimatorSettings::gravity_window, "s")
      .field("accel_filter_time", &LegKinematicEstimatorSettings::accel_filter_time, "s")
      .field("accel_noise", &LegKinematicEstimatorSettings::accel_noise, "m/s^2 per sqrt(s)")
      .field("position_noise", &LegKinematicEstimatorSettings::position_noise, "m/sqrt(s)")
      .field("stance_foot_noise", &LegKinematicEstimatorSettings::stance_foot_noise, "m/sqrt(s)")
      .field("swing_foot_noise", &LegKinematicEstimatorSettings::swing_foot_noise, "m/sqrt(s)")
      .field("kinematic_noise", &LegKinematicEstimatorSettings::kinematic_noise, "m")
      .field("kinematic_velocity_noise", &LegKinematicEstimatorSettings::kinematic_velocity_noise, "m/s")
      .field("foot_height_noise", &LegKinematicEstimatorSettings::foot_height_noise, "m")
      .field("slip_speed", &LegKinematicEstimatorSettings::slip_speed, "m/s")
      .field("disagree_time", &LegKinematicEstimatorSettings::disagree_time, "s")
      .field("stale_time", &LegKinematicEstimatorSettings::stale_time, "s")
      .field("lost_time", &LegKinematicEstimatorSettings::lost_time, "s")
      .field("predict_delay", &LegKinematicEstimatorSettings::predict_delay, "predict the readings' delay away")
      .field("gyro_noise", &LegKinematicEstimatorSettings::gyro_noise, "rad/s per sqrt(Hz), invariant_ekf")
      .field("gyro_bias_noise", &LegKinematicEstimatorSettings::gyro_bias_noise, "rad/s per sqrt(s), invariant_ekf")
      .field("accel_bias_noise", &LegKinematicEstimatorSettings::accel_bias_noise, "m/s^2 per sqrt(s), invariant_ekf")
      .field("orientation_noise", &LegKinematicEstimatorSettings::orientation_noise, "rad, invariant_ekf")
      .field("touchdown_time", &LegKinematicEstimatorSettings::touchdown_time,
             "s, invariant_ekf: a foot joins the filter once it has stood this long")
      .finish()
      .def("validate", &LegKinematicEstimatorSettings::validate, "Raises SettingsError naming the field.");
}

void bind_settings_sensors(py::module_& m) {
  using namespace legged;
  Struct<sim::ChannelNoise>(m, "ChannelNoise", "A sensor channel's noise (the simulated sensors).")
      .field("density", &sim::ChannelNoise::density, "white noise density, unit/sqrt(Hz)")
      .field("bias_walk", &sim::ChannelNoise::bias_walk, "bias random walk, unit/sqrt(s)")
      .field("bias_initial", &sim::ChannelNoise::bias_initial, "the bias' standard deviation at start, unit")
      .field("quantum", &sim::ChannelNoise::quantum, "resolution, unit (0: none)")
      .finish();
  Struct<sim::ImuSensorSettings>(m, "ImuSensorSettings", "The simulated IMU.")
      .field("rate", &sim::ImuSensorSettings::rate, "Hz")
      .field("delay", &sim::ImuSensorSettings::delay, "s")
      .field("gyro", &sim::ImuSensorSettings::gyro, "ChannelNoise, rad/s")
      .field("accel", &sim::ImuSensorSettings::accel, "ChannelNoise, m/s^2")
      .field("mount", &sim::ImuSensorSettings::mount, "ImuMount")
      .finish();
  Struct<sim::EncoderSensorSettings>(m, "EncoderSensorSettings", "The simulated joint encoders.")
      .field("rate", &sim::EncoderSensorSettings::rate, "Hz")
      .field("delay", &sim::EncoderSensorSettings::delay, "s")
      .field("angle", &sim::EncoderSensorSettings::angle, "ChannelNoise, rad")
      .field("velocity", &sim::EncoderSensorSettings::velocity, "ChannelNoise, rad/s")
      .finish();
  Struct<sim::ContactSensorSettings>(m, "ContactSensorSettings", "The simulated foot contact switches.")
      .field("present", &sim::ContactSensorSettings::present, "the feet have contact switches")
      .field("delay", &sim::ContactSensorSettings::delay, "s")
      .finish();
  Struct<sim::SensorSettings>(m, "SensorSettings", "The simulated sensors (a run fed its estimate).")
      .field("imu", &sim::SensorSettings::imu, "ImuSensorSettings")
      .field("joints", &sim::SensorSettings::joints, "EncoderSensorSettings")
      .field("feet", &sim::SensorSettings::feet, "ContactSensorSettings")
      .field("seed", &sim::SensorSettings::seed, "the noise's seed")
      .finish()
      .def_static("ideal", &sim::SensorSettings::ideal, "No noise, no delay.")
      .def_static("datasheet", &sim::SensorSettings::datasheet, "A datasheet's IMU and encoders (the default).")
      .def("validate", &sim::SensorSettings::validate, "Raises SettingsError naming the field.");
}

}  // namespace

void bind_settings(py::module_& m) {
  bind_settings_enums(m);
  bind_settings_mpc_and_search(m);
  bind_settings_planner(m);
  bind_settings_controller(m);
  bind_settings_estimator(m);
  bind_settings_sensors(m);
}

}  // namespace mcts_gait_python
