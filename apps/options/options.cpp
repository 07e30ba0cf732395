#include "options/options.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <thread>

#include "legged/model/settings_error.hpp"

namespace options {

std::string config_dir() { return MCTS_GAIT_CONFIG_DIR; }

const char* timing_name(legged::Timing t) {
  switch (t) {
    case legged::Timing::lockstep:
      return "lockstep";
    case legged::Timing::instant:
      return "instant";
    case legged::Timing::threaded:
      return "wall";
  }
  return "unknown";
}

namespace {

using sim::Vec3;

// An option whose value is read and shown by the functions given.
Option custom(std::string name, std::function<void(const std::string&)> set,
              std::function<std::optional<std::string>()> show, std::string help, std::vector<std::string> fields) {
  Option o;
  o.name = std::move(name);
  o.help = std::move(help);
  o.set = std::move(set);
  o.show = std::move(show);
  o.fields = std::move(fields);
  return o;
}

legged::MpcSolverSettings solver_named(const std::string& name) {
  if (name == "active_set") return legged::ActiveSetSettings{};
  if (name == "ceres") return legged::CeresSettings{};
  throw std::invalid_argument("unknown MPC solver '" + name + "' (known: active_set, ceres)");
}

// A latency option: ms on the command line, s in the settings (< 0: one period, kept -1).
Option latency(std::string name, double& seconds, std::string help, std::string field) {
  return custom(
      std::move(name),
      [&seconds](const std::string& text) {
        const double ms = read_number(text);
        seconds = ms < 0 ? -1 : ms * 1e-3;
      },
      [&seconds] { return std::optional<std::string>(text_of(seconds < 0 ? -1 : seconds * 1e3)); }, std::move(help),
      {std::move(field)});
}

// "x:y:z" (as --push's lists), or "x y z".
Vec3 read_vec3(const std::string& text) {
  std::string joined = text;
  if (text.find(':') == std::string::npos) {
    std::istringstream words(text);
    joined.clear();
    for (std::string w; words >> w;) joined += (joined.empty() ? "" : ":") + w;
  }
  const auto v = read_numbers(joined, 3);
  return {v[0], v[1], v[2]};
}

std::string vec3_text(const Vec3& v) { return text_of(v.x()) + ":" + text_of(v.y()) + ":" + text_of(v.z()); }

std::string gait_names() {
  std::string known = "mcts";
  const auto& fixed = legged::FixedGait::names();
  for (std::size_t i = 0; i < fixed.size(); ++i) known += (i + 1 == fixed.size() ? " or " : ", ") + fixed[i];
  return known;
}

// The robot, the gait, and the run: command, duration, the world.
void add_robot_and_run_options(std::vector<Option>& t, Settings& s) {
  auto& run = s.run;
  auto& g = s.run.gait;
  auto& world = s.run.sim;
  t.push_back(value("robot", s.robot,
                    "robot config (INI; it may name a URDF, urdf = FILE, or an MJCF model, mjcf = FILE, which walk "
                    "simulates in MuJoCo)"));

  // What drives the controller.
  t.push_back(value("gait", g.name, gait_names(), {"GaitChoice::name"}));
  t.push_back(value("gait-period", g.period, "s, period of a fixed gait (0: the robot's, see robot_info)",
                    {"GaitChoice::period", "FixedGait::period"}));

  // The run: command, duration, the world.
  t.push_back(
      value("vx", run.command.vx, "forward speed command, m/s (heading frame)", {"RunSettings::command.vx/vy"}));
  t.push_back(value("vy", run.command.vy, "lateral speed command, m/s", {"RunSettings::command.vx/vy"}));
  t.push_back(value("yaw-rate", run.command.yaw_rate, "turn rate command, rad/s", {"RunSettings::command.yaw_rate"}));
  t.push_back(value("duration", run.duration, "simulated time, s", {"RunSettings::duration"}));
  t.push_back(value("measure-from", run.measure_from,
                    "s: the summary's means (speed error, velocity RMS error, ...) are taken from here to the end "
                    "(negative: min(1 s, duration / 2))",
                    {"RunSettings::measure_from"}));
  t.push_back(custom(
      "engine", [&world](const std::string& text) { world.engine = sim::engine_named(text); },
      [&world] { return std::optional<std::string>(sim::to_string(world.engine)); },
      std::string("the physics engine: ode or mujoco (") +
          (sim::engine_available(sim::Engine::mujoco) ? "this build has both" : "this build has no MuJoCo") + ")",
      {"engine"}));
  t.push_back(list("push",
                   [&world](const std::string& text) {
                     const auto v = read_numbers(text, 4);
                     world.pushes.push_back({v[0], v[1], {v[2], v[3], 0.0}});
                   },
                   "push on the trunk, start:duration:fx:fy (s, s, N, N, world frame); repeatable", false, {"push"}));
  auto belt = [&world](double sim::Treadmills::*side) {
    return [&world, side](const std::string& text) {
      if (!world.treadmills) world.treadmills = sim::Treadmills{};
      (*world.treadmills).*side = read_number(text);
    };
  };
  t.push_back(custom("treadmill-left", belt(&sim::Treadmills::left_speed), {},
                     "belt speed under the left side (y > 0), m/s along +x", {"treadmill"}));
  t.push_back(custom("treadmill-right", belt(&sim::Treadmills::right_speed), {},
                     "belt speed under the right side (y <= 0), m/s along +x", {"treadmill"}));
  t.push_back(custom("slippery",
                     [&world](const std::string& text) {
                       const auto v = read_numbers(text, 4);
                       world.slippery = sim::Patch{v[0], v[1], v[2], v[3],
                                                   world.slippery ? world.slippery->friction : sim::Patch{}.friction};
                     },
                     {}, "zero-friction patch x_min:x_max:y_min:y_max (m, world)", {"slippery patch"}));
  t.push_back(custom(
      "slippery-friction",
      [&world](const std::string& text) {
        const double mu = read_number(text);
        if (world.slippery) world.slippery->friction = mu;
      },
      [&world] {
        return std::optional<std::string>(text_of(world.slippery ? world.slippery->friction : sim::Patch{}.friction));
      },
      "friction coefficient of the patch (--slippery)", {"slippery patch"}));
}

// The simulated robot against the config the controller is given (sim::ModelErrorSettings; none by default).
void add_model_error_options(std::vector<Option>& t, Settings& s) {
  auto& error = s.run.sim.model_error;
  t.push_back(value("sim-mass-scale", error.mass_scale,
                    "the simulated robot's total mass over the config's, in [0.5, 2] (the legs keep theirs, the trunk "
                    "takes the rest; its inertia does not follow: --sim-inertia-scale)",
                    {"model_error.mass_scale"}));
  t.push_back(custom(
      "sim-inertia-scale",
      [&error](const std::string& text) {
        const bool one = text.find(':') == std::string::npos && text.find(' ') == std::string::npos;
        error.inertia_scale = one ? Vec3::Constant(read_number(text)) : read_vec3(text);
      },
      [&error] {
        const Vec3& v = error.inertia_scale;
        return std::optional<std::string>(v.x() == v.y() && v.y() == v.z() ? text_of(v.x()) : vec3_text(v));
      },
      "the simulated trunk's inertia over the config's, one factor or x:y:z per body axis, each in [0.25, 4]",
      {"model_error.inertia_scale"}));
  t.push_back(custom(
      "sim-com-offset", [&error](const std::string& text) { error.com_offset = read_vec3(text); },
      [&error] { return std::optional<std::string>(vec3_text(error.com_offset)); },
      "x:y:z (or \"x y z\"), m, trunk frame: the simulated trunk's centre of mass from where the config puts it "
      "(within the trunk box); the controller is fed the config's point",
      {"model_error.com_offset"}));
  t.push_back(value("sim-link-mass-scale", error.link_mass_scale,
                    "the simulated thigh, shank and hip masses over the simulator's own (0.15, 0.15, 0.1 kg), in [0.1, "
                    "10]; the total mass stays (the trunk is lighter)",
                    {"model_error.link_mass_scale"}));
  t.push_back(value("sim-joint-damping", error.joint_damping,
                    "N m s/rad, every simulated joint's viscous friction (tau -= d qdot; at most half the shank's "
                    "inertia about the knee over dt, 1.2 for the quadruped)",
                    {"model_error.joint_damping"}));
  t.push_back(value("sim-joint-friction", error.joint_friction,
                    "N m, every simulated joint's Coulomb friction (exact static friction: ODE's hinge motor at zero "
                    "speed), at most the smallest max_joint_torque",
                    {"model_error.joint_friction"}));
  t.push_back(value("sim-motor-max-speed", error.motor_max_speed,
                    "rad/s, the simulated motors' no-load speed: the torque available falls linearly from the "
                    "config's max_joint_torque at rest to 0 there (0: no limit; else in [1, 1000])",
                    {"model_error.motor_max_speed"}));
}

// The planner.
void add_planner_options(std::vector<Option>& t, Settings& s) {
  auto& p = s.run.gait.planner;
  t.push_back(value("seed", p.search.seed, "seed of the planner's random rollouts"));
  t.push_back(value("plan-iterations", p.budget.max_iterations, "MCTS iterations (expansions) per plan, 1..100000",
                    {"PlannerSettings::budget.max_iterations"}));
  t.push_back(value("plan-rollouts", p.search.rollouts_per_node, "rollouts per new node (n_sim)",
                    {"PlannerSettings::search.rollouts_per_node"}));
  t.push_back(value("plan-expansion-batch", p.expansion_batch,
                    "new children per expansion at most, fewest legs changed first (0: from the robot, all at once up "
                    "to 4 legs, 6 beyond; negative: all at once)",
                    {"PlannerSettings::expansion_batch"}));
  t.push_back(value("plan-rollouts-per-expansion", p.rollouts_per_expansion,
                    "rollouts of one expansion at most: a node opening k children gives each max(1, min(n_sim, this / "
                    "k)) (0: from the robot, n_sim x 16 up to 4 legs, 16 beyond; negative: no cap)",
                    {"PlannerSettings::rollouts_per_expansion"}));
  t.push_back(value("plan-stable", p.budget.stable_iterations,
                    "stop a plan once its recommended path has not changed for this many iterations (0: never)"));
  t.push_back(value(
      "plan-horizon", p.horizon,
      "tree steps of the planner's tree step (the robot's, 0.1 s for the paper's robot, or --plan-dt; the paper: 6)",
      {"PlannerSettings::horizon", "GaitSource::horizon"}));
  t.push_back(value("plan-dt", p.dt,
                    "s, the tree step: the planner replans every step (0: the robot's, see robot_info; the paper's "
                    "robot: 0.1)",
                    {"PlannerSettings::dt", "GaitSource::period"}));
  t.push_back(value("min-swing", p.min_swing_time,
                    "s, a swing's shortest duration (0: the robot's in tree steps, see robot_info; the paper's robot: "
                    "0.2)",
                    {"PlannerSettings::min_swing_time"}));
  t.push_back(custom(
      "plan-mpc-solver", [&p](const std::string& text) { p.mpc_solver = solver_named(text); },
      [&p] { return std::optional<std::string>(legged::solver_name(p.mpc_solver)); },
      "the planner's rollout MPC solver: active_set or ceres (~20x slower a solve)", {}));
  t.push_back(custom(
      "plan-deadline",
      [&p](const std::string& text) {
        const double ms = read_number(text);
        if (!(ms >= 0) || ms > 1e6) throw std::invalid_argument("must be in [0, 1e6] ms");
        p.budget.time_limit =
            std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double, std::milli>(ms));
      },
      [&p] {
        return std::optional<std::string>(
            text_of(std::chrono::duration<double, std::milli>(p.budget.time_limit).count()));
      },
      "ms of wall clock per plan, the search stops there (0: none; runs then depend on the machine's speed)",
      {"PlannerSettings::budget.time_limit"}));
  t.push_back(value("threads", p.search.threads, "planner rollout threads", {"PlannerSettings::search.threads"}));
  t.push_back(value("contact-cost", p.contact_cost, "R_c: the planner's cost per leg in the air per tree step",
                    {"PlannerSettings::contact_cost"}));
  t.push_back(value("min-stance-legs", p.min_stance_legs,
                    "legs in stance at every planned step at least (0: 2 for robots of 3 or more legs, 1 for a biped; "
                    "< 0: no rule)",
                    {"PlannerSettings::min_stance_legs"}));
  t.push_back(value("max-reach", p.max_reach,
                    "m, a stance foot's horizontal reach from its hip (0: from the leg geometry, < 0: no reach rule)",
                    {"PlannerSettings::max_reach"}));
  t.push_back(value("reach-cost", p.reach_cost,
                    "the planner's cost per leg and tree step that a stance foot stays beyond --max-reach (where the "
                    "support rule leaves no other choice; 0: none)",
                    {"PlannerSettings::reach_cost"}));
  t.push_back(flag(
      "no-tree-reuse", [&p] { p.reuse_tree = false; }, "plan every time from a fresh tree"));
  t.push_back(value("reuse-max-error", p.reuse_max_velocity_error,
                    "m/s: reuse the tree only while the CoM velocity is within this of the last plan's prediction (0: "
                    "the robot's, see robot_info; < 0: always)",
                    {"PlannerSettings::reuse_max_velocity_error"}));
  t.push_back(flag(
      "no-cache", [&p] { p.cache = false; }, "solve every rollout, even of a sequence already solved in the plan"));
  t.push_back(flag(
      "paper", [&p] { p.use_paper_search(); },
      "the paper's search as written: raw c = 1.5 (no cost scaling), answer = the tree's path"));
}

// The controller.
void add_controller_options(std::vector<Option>& t, Settings& s) {
  auto& run = s.run;
  auto& c = s.run.controller;
  auto& p = s.run.gait.planner;
  t.push_back(custom(
      "timing",
      [&run](const std::string& text) {
        auto& timing = run.controller.timing;
        if (text == "lockstep")
          timing.mode = legged::Timing::lockstep;
        else if (text == "instant")
          timing.mode = legged::Timing::instant;
        else if (text == "wall" || text == "threaded")
          timing.mode = legged::Timing::threaded;
        else
          throw std::invalid_argument("'" + text + "' is not lockstep, wall or instant");
        if (timing.mode != legged::Timing::threaded) return;
        if (std::thread::hardware_concurrency() >= 2) {
          run.loop_cpu = 0;  // the simulator and the torque tick on one core, the MPC and the planner on the other
          timing.mpc_cpu = timing.plan_cpu = 1;
        }
        // Real-time priorities where allowed (root, or CAP_SYS_NICE): the loop
        // above everything, the MPC above the planner on their shared core.
        run.loop_priority = 80;
        timing.mpc_priority = 60;
      },
      [&c] { return std::optional<std::string>(timing_name(c.timing.mode)); },
      "lockstep: each computation takes effect one latency after its input, in simulated time (deterministic); "
      "wall (Timing::threaded): the simulation on the wall clock, the MPC and the planner on their own threads; "
      "instant: computation is free (the paper's idealisation)",
      {}));
  t.push_back(flag(
      "no-probe", [&run] { run.probe = false; },
      "with --timing wall: sleep between ticks (the robot loop's default) instead of busy-waiting as a "
      "steal probe that counts the gaps the machine takes from the loop's CPU"));
  t.push_back(latency("mpc-latency", c.timing.mpc_latency,
                      "ms from an MPC input to its effect (< 0: one MPC period, 20 ms; --timing instant: none)",
                      "TimingSettings::mpc_latency"));
  t.push_back(latency("plan-latency", c.timing.plan_latency,
                      "ms from a plan's input to its effect (< 0: one plan period, 100 ms; --timing instant: none)",
                      "TimingSettings::plan_latency"));
  t.push_back(flag("measured-latency", c.timing.measured,
                   "lockstep: a result takes effect after its latency or its measured computation, whichever is "
                   "longer"));
  t.push_back(custom(
      "mpc-solver", [&c](const std::string& text) { c.mpc.solver = solver_named(text); },
      [&c] { return std::optional<std::string>(legged::solver_name(c.mpc.solver)); },
      "the control MPC's solver: active_set (the exact QP) or ceres", {}));
  t.push_back(custom(
      "friction-fraction",
      [&c, &p](const std::string& text) {
        c.mpc.problem.friction_fraction = p.mpc.friction_fraction = read_number(text);
      },
      [&c] { return std::optional<std::string>(text_of(c.mpc.problem.friction_fraction)); },
      "the MPCs' friction pyramid |f_x|, |f_y| <= this x mu x f_z (0.707: inside the Coulomb cone; 1: the paper's)",
      {"MpcProblemSettings::friction_fraction"}));
  t.push_back(custom(
      "mpc-velocity-weight",
      [&c, &p](const std::string& text) { c.mpc.problem.weights.velocity = p.mpc.weights.velocity = read_vec3(text); },
      [&c] { return std::optional<std::string>(vec3_text(c.mpc.problem.weights.velocity)); },
      "x:y:z (or \"x y z\"): the MPCs' weights of the CoM velocity's error, world axes (the paper's 100:10:10)",
      {"MpcProblemSettings::weights"}));
  t.push_back(value("hold-gain", c.hold_gain,
                    "1/s: station keeping while the commanded linear velocity is zero (walk back to where it became "
                    "zero; 0: off)",
                    {"ControllerSettings::hold_gain"}));
  t.push_back(value("trim-time", c.trim_time,
                    "s: the jobs track the command minus the velocity error's integral over this time constant, at "
                    "most --trim-max-speed (0: off)",
                    {"ControllerSettings::trim_time"}));
  t.push_back(value("trim-max-speed", c.trim_max_speed, "m/s: the velocity trim's largest correction",
                    {"ControllerSettings::trim_max_speed"}));
  t.push_back(value("raibert-gain", c.reference.raibert_gain, "s, k of the foothold correction k (v - v_cmd)",
                    {"ReferenceSettings::raibert_gain"}));
  t.push_back(value("recovery-time", c.reference.recovery_time,
                    "s: after a velocity surprise the MPC reference's velocity error decays with this time constant, "
                    "the footholds by Raibert's rule on it (0: the robot's, see robot_info; < 0: the reference moves "
                    "with the command at once)",
                    {"ReferenceSettings::recovery_time"}));
  t.push_back(custom(
      "surprise", [&c](const std::string& text) { c.surprise_detector = legged::surprise_detector_named(text); },
      [&c] {
        return std::optional<std::string>(
            c.surprise_detector == legged::ControllerSettings::SurpriseDetector::prediction ? "prediction" : "command");
      },
      "what is a velocity surprise the reference recovers from: prediction (what the MPC's last solution did not "
      "predict, summed and decaying) or command (the error to the command beyond the robot's surprise velocity)",
      {"ControllerSettings::surprise_detector"}));
  t.push_back(value("surprise-threshold", c.surprise_threshold,
                    "m/s: --surprise prediction counts the part of the sum beyond this (0: half the robot's surprise "
                    "velocity)",
                    {"ControllerSettings::surprise_threshold"}));
  t.push_back(
      value("surprise-bias-time", c.surprise_bias_time,
            "s: --surprise prediction learns the MPC's usual miss over this time and counts only what is beyond "
            "it (0: every miss counts)",
            {"ControllerSettings::surprise_bias_time"}));
  t.push_back(
      value("surprise-sigmas", c.surprise_sigmas,
            "--surprise prediction: the learnt threshold, in standard deviations of walking's own sum of misses",
            {"ControllerSettings::surprise_sigmas"}));
  t.push_back(flag(
      "surprise-on-command-change", [&c] { c.surprise_holds_on_command_change = false; },
      "--surprise prediction also counts the misses while the command changes (the shaper's ramp)"));
  t.push_back(value("touchdown-depth", c.touchdown_depth,
                    "m: a foot late to touch down reaches this far below its touchdown point until it touches (< 0: "
                    "off, the stance force from the scheduled instant)",
                    {"ControllerSettings::touchdown_depth"}));
  t.push_back(value("swing-reach", c.max_swing_reach,
                    "m: a swing's target within this of its hip at touchdown (0: 0.8 x the leg's horizontal reach; < "
                    "0: no limit)",
                    {"ControllerSettings::max_swing_reach"}));
}

// What the controller hands the joints: torques, or joint PD commands.
void add_drive_options(std::vector<Option>& t, Settings& s) {
  auto& c = s.run.controller;
  t.push_back(custom(
      "output", [&c](const std::string& text) { c.output = legged::drive_output_named(text); },
      [&c] { return std::optional<std::string>(legged::to_string(c.output)); },
      "what the controller hands the joints: torque (joint torques) or joint_pd (per joint q_des, qd_des, kp, kd, "
      "tau_ff; the simulated drive makes kp (q_des - q) + kd (qd_des - qd) + tau_ff every step from its own "
      "encoder)",
      {"ControllerSettings::output"}));
  auto joint_gain = [](Eigen::Vector3d& gain) {
    return [&gain](const std::string& text) {
      const auto v = read_numbers(text, 3);
      gain = Eigen::Vector3d(v[0], v[1], v[2]);
    };
  };
  auto show_gain = [](const Eigen::Vector3d& gain) {
    return [&gain] {
      return std::optional<std::string>(text_of(gain[0]) + ":" + text_of(gain[1]) + ":" + text_of(gain[2]));
    };
  };
  t.push_back(custom("swing-kp", joint_gain(c.gains.kp), show_gain(c.gains.kp),
                     "the swing law's stiffness on the foot, x:y:z body frame, N/m (heavier legs need more)",
                     {"ControllerSettings::gains.kp"}));
  t.push_back(custom("swing-kd", joint_gain(c.gains.kd), show_gain(c.gains.kd),
                     "the swing law's damping on the foot, x:y:z body frame, N s/m", {"ControllerSettings::gains.kd"}));
  t.push_back(custom("swing-joint-kp", joint_gain(c.joint_gains.swing_kp), show_gain(c.joint_gains.swing_kp),
                     "--output joint_pd: a swing leg's joint stiffness ab/ad:hip:knee, N m/rad (negative: the swing "
                     "law's Cartesian gain mapped to the joint at the nominal posture, diag(J^T K J))",
                     {"ControllerSettings::joint_gains.swing_kp"}));
  t.push_back(custom("swing-joint-kd", joint_gain(c.joint_gains.swing_kd), show_gain(c.joint_gains.swing_kd),
                     "--output joint_pd: a swing leg's joint damping ab/ad:hip:knee, N m s/rad (negative: diag(J^T D "
                     "J) at the nominal posture)",
                     {"ControllerSettings::joint_gains.swing_kd"}));
  t.push_back(custom("stance-joint-kd", joint_gain(c.joint_gains.stance_kd), show_gain(c.joint_gains.stance_kd),
                     "--output joint_pd: a stance leg's joint damping ab/ad:hip:knee, N m s/rad, on the rates of a "
                     "foot at rest (negative: a fifth of the derived swing damping)",
                     {"ControllerSettings::joint_gains.stance_kd"}));
}

// A command that changes during the run.
void add_command_change_options(std::vector<Option>& t, Settings& s) {
  auto& run = s.run;
  t.push_back(value("command-every", run.command_changes.every,
                    "s: every this long a new command drawn at random within --command-range (0: the command holds)",
                    {"RunSettings::command_changes.every"}));
  t.push_back(custom(
      "command-range",
      [&run](const std::string& text) {
        const auto v = read_numbers(text, 4);
        run.command_changes.vx_min = v[0];
        run.command_changes.vx_max = v[1];
        run.command_changes.vy_max = v[2];
        run.command_changes.yaw_rate_max = v[3];
      },
      [&run] {
        const auto& c = run.command_changes;
        return std::optional<std::string>(text_of(c.vx_min) + ":" + text_of(c.vx_max) + ":" + text_of(c.vy_max) + ":" +
                                          text_of(c.yaw_rate_max));
      },
      "vx_min:vx_max:vy_max:yaw_rate_max: --command-every draws forward speed in [vx_min, vx_max], sideways and "
      "turning within +-vy_max (m/s), +-yaw_rate_max (rad/s)",
      {"RunSettings::command_changes"}));
  t.push_back(value("command-seed", run.command_changes.seed, "the seed of --command-every's draws",
                    {"RunSettings::command_changes.seed"}));
}

// What the controller knows: the truth, or its estimate from simulated sensors.
void add_sensor_options(std::vector<Option>& t, Settings& s) {
  auto& run = s.run;
  t.push_back(custom(
      "state", [&run](const std::string& text) { run.state = sim::state_named(text); },
      [&run] { return std::optional<std::string>(sim::to_string(run.state)); },
      "what the controller is fed: truth (the simulator's state) or estimated (simulated sensors read by the "
      "controller's state estimator inside the tick)",
      {"RunSettings::state"}));
  t.push_back(custom(
      "estimator", [&run](const std::string& text) { run.estimator.filter = legged::estimator_filter_named(text); },
      [&run] { return std::optional<std::string>(legged::to_string(run.estimator.filter)); },
      "--state estimated: the stock estimator's filter, complementary (an attitude filter and a linear Kalman "
      "filter) or invariant_ekf (one contact-aided invariant EKF, Hartley et al. 2020)",
      {"LegKinematicEstimatorSettings::filter"}));
  t.push_back(custom(
      "sensors",
      [&run](const std::string& text) {
        const std::uint64_t seed = run.sensors.seed;
        if (text == "datasheet")
          run.sensors = sim::SensorSettings::datasheet();
        else if (text == "ideal")
          run.sensors = sim::SensorSettings::ideal();
        else
          throw std::invalid_argument("'" + text + "' is not datasheet or ideal");
        run.sensors.seed = seed;
      },
      [] { return std::optional<std::string>("datasheet"); },
      "--state estimated: the sensors' errors, datasheet (a Bosch BMI088 IMU, 14-bit motor encoders behind a 6:1 "
      "gear: noise, bias, quantisation, 1 ms delay; see sim/src/sensors.cpp) or ideal (none)",
      {}));
  t.push_back(custom(
      "sensor-config",
      [&run](const std::string& path) {
        // A ConfigError names the file and the key; the option's name is added by the parser.
        sim::read_sensor_config(path, run.sensors);
      },
      [] { return std::optional<std::string>(); },
      "--state estimated: an INI whose [sensors] section sets the sensors' rates, delays, noise, biases, "
      "resolution, the IMU's mount and contact switches (SI units; keys in sim/include/sim/sensors.hpp, README); the "
      "robot's own config may carry it; over --sensors, before the options below",
      {}));
  t.push_back(custom(
      "noise-scale",
      [&run](const std::string& text) {
        const double k = read_number(text);
        if (!(k >= 0 && k <= 1000)) throw std::invalid_argument("must be a factor in [0, 1000]");
        for (sim::ChannelNoise* n :
             {&run.sensors.imu.gyro, &run.sensors.imu.accel, &run.sensors.joints.angle, &run.sensors.joints.velocity}) {
          n->density *= k;
          n->bias_walk *= k;
          n->bias_initial *= k;
        }
      },
      [] { return std::optional<std::string>("1"); },
      "--state estimated: every sensor's noise and bias times this (after --sensors)", {}));
  t.push_back(value("sensor-seed", run.sensors.seed, "--state estimated: the seed of the sensors' noise"));
  t.push_back(value("imu-rate", run.sensors.imu.rate, "--state estimated: IMU samples a second, Hz",
                    {"SensorSettings::imu.rate"}));
  t.push_back(custom(
      "imu-delay", [&run](const std::string& text) { run.sensors.imu.delay = read_number(text) * 1e-3; },
      [&run] { return std::optional<std::string>(text_of(run.sensors.imu.delay * 1e3)); },
      "--state estimated: ms from an IMU sample to the controller", {"SensorSettings::imu.delay"}));
  t.push_back(custom(
      "joint-delay", [&run](const std::string& text) { run.sensors.joints.delay = read_number(text) * 1e-3; },
      [&run] { return std::optional<std::string>(text_of(run.sensors.joints.delay * 1e3)); },
      "--state estimated: ms from an encoder sample to the controller", {"SensorSettings::joints.delay"}));
  t.push_back(flag(
      "no-contact-sensors", [&run] { run.sensors.feet.present = false; },
      "--state estimated: the feet have no contact switches (the estimator trusts the schedule alone)"));
}

}  // namespace

std::vector<Option> settings_options(Settings& s) {
  std::vector<Option> t;
  add_robot_and_run_options(t, s);
  add_model_error_options(t, s);
  add_planner_options(t, s);
  add_controller_options(t, s);
  add_drive_options(t, s);
  add_command_change_options(t, s);
  add_sensor_options(t, s);
  return t;
}

}  // namespace options
