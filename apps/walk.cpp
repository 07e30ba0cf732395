// walk: a legged robot from a config file walks in ODE on MCTS-planned or
// fixed gaits. Writes a CSV log (and the events) into --out; exits 1 when the
// robot fell, 2 for a bad option. The last line printed is the summary.
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <string>

#include "legged/gait/gait_choice.hpp"
#include "options/options.hpp"
#include "sim/run.hpp"

namespace {
// walk's shared options after its first ones (robot, command, --out): the
// world, the simulated robot, the planner, the controller, the drives, the
// sensors, in the table's order.
const std::vector<std::string> run_options = {"engine",
                                              "push",
                                              "treadmill-left",
                                              "treadmill-right",
                                              "slippery",
                                              "slippery-friction",
                                              "sim-mass-scale",
                                              "sim-inertia-scale",
                                              "sim-com-offset",
                                              "sim-link-mass-scale",
                                              "sim-joint-damping",
                                              "sim-joint-friction",
                                              "sim-motor-max-speed",
                                              "plan-iterations",
                                              "plan-rollouts",
                                              "plan-expansion-batch",
                                              "plan-rollouts-per-expansion",
                                              "plan-stable",
                                              "plan-horizon",
                                              "plan-dt",
                                              "min-swing",
                                              "hold-gain",
                                              "trim-time",
                                              "trim-max-speed",
                                              "timing",
                                              "mpc-latency",
                                              "plan-latency",
                                              "measured-latency",
                                              "mpc-solver",
                                              "friction-fraction",
                                              "mpc-velocity-weight",
                                              "plan-mpc-solver",
                                              "plan-deadline",
                                              "threads",
                                              "contact-cost",
                                              "min-stance-legs",
                                              "max-reach",
                                              "reach-cost",
                                              "raibert-gain",
                                              "recovery-time",
                                              "surprise",
                                              "surprise-threshold",
                                              "surprise-bias-time",
                                              "surprise-on-command-change",
                                              "surprise-sigmas",
                                              "touchdown-depth",
                                              "swing-reach",
                                              "no-tree-reuse",
                                              "reuse-max-error",
                                              "paper",
                                              "output",
                                              "swing-kp",
                                              "swing-kd",
                                              "swing-joint-kp",
                                              "swing-joint-kd",
                                              "stance-joint-kd",
                                              "state",
                                              "estimator",
                                              "sensors",
                                              "sensor-config",
                                              "noise-scale",
                                              "sensor-seed",
                                              "imu-rate",
                                              "imu-delay",
                                              "joint-delay",
                                              "no-contact-sensors",
                                              "command-every",
                                              "command-range",
                                              "command-seed"};
}  // namespace

int main(int argc, char** argv) {
  options::Settings s;  // the library's defaults, and walk's command and state:
  s.run.command.vx = 0.5;
  // Fed its estimate from simulated sensors unless told --state truth (issue
  // 23: the default once its targets held; docs/results.md, "Closed loop:
  // the quadruped"; docs/history.md, 2026-12-22).
  s.run.state = sim::RunSettings::State::estimated;
  std::string out;
  bool quiet = false;
  options::Parser cli("walk",
                      "walk: a legged robot walks in ODE or MuJoCo on MCTS-planned (or fixed) gaits\n"
                      "  walk --robot examples/config/tripod.ini --gait mcts --vx 0.5 --duration 5 --out runs/tripod");
  const auto table = options::settings_options(s);
  cli.add(table, {"robot", "gait", "gait-period", "vx", "vy", "yaw-rate", "duration", "measure-from", "seed"});
  cli.add(options::value("out", out, "directory for log.csv and events.txt (none: no files)"));
  cli.add(table, run_options);
  auto quiet_option = options::flag("quiet", quiet, "no progress lines");
  quiet_option.short_name = 'q';
  cli.add(std::move(quiet_option));
  if (const auto exit_code = cli.parse(argc, argv)) return *exit_code;

  sim::RunSettings& run = s.run;
  legged::RobotModel robot;
  try {
    // The library checks the values (one place for each rule), every check
    // the run will make, before it starts; its errors name the field, which
    // the table maps back to the option.
    // A config naming an MJCF model: the model's robot, simulated in MuJoCo
    // unless --engine says otherwise (ODE then runs the generated model of it).
    const sim::LoadedRobot loaded = sim::load_robot(s.robot);
    robot = loaded.model;
    if (!loaded.mjcf.empty() && (run.sim.engine == sim::Engine::mujoco || !cli.given("engine"))) {
      run.sim.engine = sim::Engine::mujoco;
      run.sim.mjcf = loaded.mjcf;
    }
    run.validate();
    run.sim.validate(robot);
    run.controller.validate();
    run.gait.validate();  // the planner's too with a fixed gait: an option given is an option checked
    legged::Controller(robot, run.controller, legged::make_gait_source(robot, run.gait, run.controller.mpc));
  } catch (const std::exception& e) {
    std::cerr << "walk: " << cli.explain(e) << "\n";
    return 2;
  }

  try {
    if (!out.empty()) {
      std::filesystem::create_directories(out);
      run.log_path = out + "/log.csv";
    }
    if (!quiet) run.progress = &std::cout;
    std::cout << "walk: " << robot.name << " (" << robot.leg_count() << " legs), gait " << run.gait.name << " in "
              << (run.sim.engine == sim::Engine::mujoco ? "MuJoCo" : "ODE") << " (timing "
              << options::timing_name(run.controller.timing.mode) << ", MPC "
              << legged::solver_name(run.controller.mpc.solver) << ", rollouts "
              << legged::solver_name(run.gait.planner.mpc_solver) << "), command vx " << run.command.vx << " vy "
              << run.command.vy << " yaw rate " << run.command.yaw_rate << ", " << run.duration << " s, fed "
              << (run.state == sim::RunSettings::State::truth ? "the truth" : "its estimate")
              << (run.controller.output == legged::DriveOutput::joint_pd ? ", drives joint_pd" : "") << "\n";
    // A reader of the output must know when the simulated robot was not the config's.
    if (!run.sim.mjcf.empty()) std::cout << "model: " << run.sim.mjcf << " (MJCF, simulated as written)\n";
    if (!run.sim.model_error.none())
      std::cout << "model error: the simulated robot has " << run.sim.model_error.describe() << "\n";
    std::cout << std::flush;
    const sim::RunResult r = sim::run(robot, run);
    if (!out.empty()) {
      sim::write_run_description(out + "/run.json", robot, run);
      sim::write_events(out + "/events.txt", r);
    }
    for (std::size_t i = 0; i < r.event_log.size() && i < 10; ++i) std::cout << "event " << r.event_log[i] << "\n";
    if (r.fell) std::cout << "fell: " << r.fall_reason << "\n";
    std::cout << "lift-offs per leg:";
    for (int i = 0; i < robot.leg_count(); ++i)
      std::cout << ' ' << robot.legs[static_cast<std::size_t>(i)].name << ' '
                << r.lift_offs[static_cast<std::size_t>(i)];
    std::cout << "  mean forward speed " << r.mean_forward_speed << " m/s  mean yaw rate " << r.mean_yaw_rate
              << " rad/s  velocity RMS error " << r.velocity_rms_error << " m/s  mean MPC cost " << r.mean_mpc_cost
              << "  MPC failures " << r.mpc_failures << "  plan failures " << r.plan_failures << "\n";
    if (!r.plan_solves.empty())
      std::cout << "plans " << r.plan_solves.size() << "  MPC solves per plan: median " << sim::median(r.plan_solves)
                << "  max " << *std::max_element(r.plan_solves.begin(), r.plan_solves.end()) << "\n";
    if (!out.empty()) std::cout << "log: " << run.log_path << "\n";
    if (r.estimator.measured) std::cout << sim::estimator_line(r.estimator) << "\n";
    std::cout << sim::surprise_line(r) << "\n";
    if (r.wall_clock) std::cout << sim::tick_line(r) << "\n";
    std::cout << sim::summary_line(r) << "  |  engine " << sim::to_string(run.sim.engine);
    if (!run.sim.model_error.none()) std::cout << "  |  model error: " << run.sim.model_error.describe();
    std::cout << std::endl;
    return r.fell ? 1 : 0;
  } catch (const std::exception& e) {
    std::cerr << "walk: " << e.what() << "\n";
    return 2;
  }
}
