#include "sim/run.hpp"

#include "legged/control/robot_loop.hpp"
#include "legged/model/names.hpp"
#include "legged/model/settings_error.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <limits>
#include <optional>
#include <random>
#include <ostream>
#include <sstream>
#include <thread>

namespace sim {

void RunSettings::validate() const {
  using legged::require;
  require(std::isfinite(duration) && duration > 0 && duration <= 3600, "RunSettings::duration",
          "must be a number of seconds in (0, 3600]");
  const auto& c = command;
  require(std::isfinite(c.vx) && std::isfinite(c.vy) && std::abs(c.vx) <= 5 && std::abs(c.vy) <= 5,
          "RunSettings::command.vx/vy", "must be finite and within +-5 m/s");
  require(std::isfinite(c.yaw_rate) && std::abs(c.yaw_rate) <= 5, "RunSettings::command.yaw_rate",
          "must be finite and within +-5 rad/s");
  require(std::isfinite(x) && std::isfinite(y) && std::isfinite(yaw) && std::abs(x) <= 1e4 && std::abs(y) <= 1e4,
          "RunSettings::x/y/yaw", "the start pose must be finite, within 10 km of the origin");
  const auto& cc = command_changes;
  require(std::isfinite(cc.every) && cc.every >= 0 && (cc.every == 0 || cc.every >= 0.05),
          "RunSettings::command_changes.every", "must be 0 (no changes) or a number of seconds >= 0.05");
  require(std::isfinite(cc.vx_min) && std::isfinite(cc.vx_max) && cc.vx_min <= cc.vx_max && std::abs(cc.vx_min) <= 5 &&
              std::abs(cc.vx_max) <= 5,
          "RunSettings::command_changes.vx_min/vx_max", "must be finite, vx_min <= vx_max, within +-5 m/s");
  require(std::isfinite(cc.vy_max) && cc.vy_max >= 0 && cc.vy_max <= 5, "RunSettings::command_changes.vy_max",
          "must be in [0, 5] m/s");
  require(std::isfinite(cc.yaw_rate_max) && cc.yaw_rate_max >= 0 && cc.yaw_rate_max <= 5,
          "RunSettings::command_changes.yaw_rate_max", "must be in [0, 5] rad/s");
  require(std::isfinite(progress_every) && progress_every > 0, "RunSettings::progress_every", "must be > 0 s");
  require(std::isfinite(measure_from), "RunSettings::measure_from", "must be a finite number of seconds");
  // (a window that starts after the run ends has no sample: its figures would read 0, perfect tracking)
  require(measure_from < duration, "RunSettings::measure_from",
          "must be before the run's end (duration); negative: min(1 s, duration / 2)");
  require(state == State::truth || state == State::estimated, "RunSettings::state", "must be truth or estimated");
  sensors.validate();
  estimator.validate();
}

namespace {
constexpr legged::EnumNames<RunSettings::State, 2> state_names("RunSettings::state",
                                                               {{{RunSettings::State::truth, "truth"},
                                                                 {RunSettings::State::estimated, "estimated"}}});
}  // namespace

RunSettings::State state_named(const std::string& name) { return state_names.parse(name); }
const char* to_string(RunSettings::State s) { return state_names.name(s); }

namespace {
void print_progress(std::ostream& out, double t, const legged::Measurement& m, const legged::ControllerStatus& st,
                    std::uint64_t fallbacks, double wall) {
  // Formatted apart: the caller's stream keeps its own precision.
  std::ostringstream line;
  const auto& p = m.body.position;
  line << std::fixed << std::setprecision(2) << "t " << t << " s  x " << p.x() << " y " << p.y() << " z "
       << std::setprecision(3) << p.z() << "  vx " << std::setprecision(2) << m.body.velocity.x() << "  plans "
       << st.plans << "  mpc solves " << st.mpc_solves << "  fallbacks " << fallbacks << "  realtime "
       << t / std::max(wall, 1e-9) << "\n";
  out << line.str() << std::flush;
}

// The robot loop's pacing: on the wall clock (Timing::threaded: tick k at
// its start + k dt, on its CPU at its priority) or the ticks back to back in
// simulated time.
legged::RobotLoopSettings loop_settings_of(const RunSettings& settings) {
  const bool wall = settings.controller.timing.mode == legged::Timing::threaded;
  legged::RobotLoopSettings loop_settings;
  loop_settings.rate = wall ? 1.0 / settings.sim.dt : 0.0;
  if (wall) {
    loop_settings.loop = {settings.loop_cpu, settings.loop_priority};
    loop_settings.lock_memory = settings.loop_priority > 0;
    loop_settings.probe = settings.probe;
  }
  return loop_settings;
}

// A changing command (RunSettings::command_changes): a new one drawn,
// seeded, each time the simulated time passes the next change.
class CommandChanger {
 public:
  explicit CommandChanger(const RunSettings::CommandChanges& changes)
      : changes_(changes),
        rng_(changes.seed),
        next_(changes.every > 0 ? changes.every : std::numeric_limits<double>::infinity()) {}
  // The command for time t when one is due, else nothing.
  std::optional<legged::VelocityCommand> due(double t) {
    if (t + 1e-9 < next_) return std::nullopt;
    next_ += changes_.every;
    legged::VelocityCommand c;
    c.vx = uniform(changes_.vx_min, changes_.vx_max);
    c.vy = changes_.vy_max > 0 ? uniform(-changes_.vy_max, changes_.vy_max) : 0.0;
    c.yaw_rate = changes_.yaw_rate_max > 0 ? uniform(-changes_.yaw_rate_max, changes_.yaw_rate_max) : 0.0;
    return c;
  }

 private:
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  RunSettings::CommandChanges changes_;
  std::mt19937_64 rng_;
  double next_;
};
}  // namespace

RunResult run(const legged::RobotModel& robot, const RunSettings& settings) {
  settings.validate();
  Simulation sim(robot, settings.sim, settings.x, settings.y, settings.yaw);
  legged::Controller controller(robot, settings.controller,
                                legged::make_gait_source(robot, settings.gait, settings.controller.mpc));
  controller.set_command(settings.command);
  const bool estimated = settings.state == RunSettings::State::estimated;
  std::optional<RunLog> log;
  if (!settings.log_path.empty()) log.emplace(settings.log_path, robot.leg_count(), estimated);

  const auto steps = static_cast<long>(std::llround(settings.duration / settings.sim.dt));
  const double settle = settings.measure_from >= 0 ? std::min(settings.measure_from, settings.duration)
                                                   : std::min(1.0, settings.duration / 2);
  const auto wall0 = std::chrono::steady_clock::now();
  legged::Measurement truth = sim.measure();
  MetricsRecorder metrics(robot, settings.command, settle, truth);
  EstimatorRecorder estimator_errors(settle);
  // Fed its estimate: the sensors read the truth, the controller's own
  // estimator (told where the IMU sits) starts from the true initial state.
  std::optional<SimulatedSensors> sensors;
  // A user's MuJoCo model with its own IMU (a gyro and an accelerometer on
  // a trunk site): the sensors read it, and the estimator is told its mount.
  const std::optional<ModelImu> model_imu = estimated ? sim.imu() : std::nullopt;
  if (estimated) {
    SensorSettings sensor_settings = settings.sensors;
    if (model_imu) sensor_settings.imu.mount = model_imu->mount;
    sensors.emplace(robot, sensor_settings);
    legged::LegKinematicEstimatorSettings es = settings.estimator;
    es.imu = sensor_settings.imu.mount;
    controller.set_estimator(std::make_unique<legged::LegKinematicEstimator>(robot, es));
    controller.reset_estimate(truth.body, truth.time);
  }
  bool fell = false;
  std::string fall_reason;
  double next_progress = settings.progress_every;
  // The library's robot loop, on the wall clock or in simulated time.
  const bool wall = settings.controller.timing.mode == legged::Timing::threaded;
  legged::RobotLoop loop(loop_settings_of(settings));
  CommandChanger changes(settings.command_changes);  // drawn between ticks
  auto write = [&](const legged::JointTorques& tau, double tick) {
    const auto& st = controller.status();
    metrics.observe(truth, st, tick);
    if (estimated) estimator_errors.observe(truth, controller.estimate(), st.estimator_fault);
    if (log)
      log->write(truth, st, controller.tracked_command(), sim.push_force(), tick,
                 estimated ? &controller.estimate() : nullptr);
    sim.set_torques(tau);
    sim.step();
    if (sim.fallen() && !fell) {
      fell = true;
      fall_reason = sim.fall_reason();
      if (settings.stop_on_fall) return false;
    }
    if (const auto c = changes.due(sim.time())) controller.set_command(*c);
    if (settings.progress && sim.time() + 1e-9 >= next_progress) {
      next_progress += settings.progress_every;
      print_progress(*settings.progress, sim.time(), truth, st, metrics.result().events,
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
    }
    return true;
  };
  // Drives with their own joint loop (ControllerSettings::output joint_pd):
  // each simulation step the simulated drive evaluates its PD law on the
  // true joint angles and rates (its own encoder), at the tick's rate; the
  // simulator saturates the torque at the robot's limit as it does any.
  legged::JointTorques drive_tau{};
  auto drive = [&](const legged::DriveCommands& commands, double tick) {
    legged::drive_torques(commands, truth.q, truth.qdot, drive_tau, robot.leg_count());
    return write(drive_tau, tick);
  };
  auto run_loop = [&](auto&& out) {
    const auto ticks = static_cast<std::uint64_t>(std::max(steps, 0L));
    if (ticks == 0) return;
    if (estimated) {
      loop.run(
          controller,
          [&](legged::SensorReadings& in) {
            truth = sim.measure();
            if (model_imu) {
              Vec3 gyro, accel;
              sim.read_imu(gyro, accel);
              sensors->read(truth, in, &gyro, &accel);
            } else {
              sensors->read(truth, in);
            }
          },
          out, ticks);
    } else {
      loop.run(
          controller,
          [&](legged::Measurement& in) {
            truth = sim.measure();
            in = truth;
          },
          out, ticks);
    }
  };
  if (settings.controller.output == legged::DriveOutput::joint_pd)
    run_loop(drive);
  else
    run_loop(write);
  const std::uint64_t overruns = loop.stats().overruns;
  RunResult r;
  metrics.finish(sim.measure(), sim.time(), controller.status(), r);
  r.fell = fell;
  r.fall_reason = fall_reason;
  r.overruns = overruns;
  r.loop = loop.stats();
  r.wall_clock = wall;
  if (estimated) {
    estimator_errors.finish(r.estimator);
    if (model_imu) r.estimator.imu_site = model_imu->site;
    r.estimator.filter = legged::to_string(settings.estimator.filter);
  }
  r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  r.realtime = r.sim_time / std::max(r.wall_time, 1e-9);
  return r;
}

}  // namespace sim
