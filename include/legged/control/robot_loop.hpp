/// @file
/// The robot loop: the controller's torque tick at a fixed rate on a thread
/// set up for real time (pinned to a CPU, SCHED_FIFO, memory locked), with
/// its overruns and latencies counted. A robot's main() and the simulator's
/// wall mode call the same loop with their own read / write pair:
///
/// @code
///   legged::Controller controller(robot, settings, std::move(gait));
///   legged::RobotLoop loop({.rate = 1000, .loop = {.cpu = 0, .priority = 80}, .lock_memory = true});
///   loop.run(controller,
///            [&](legged::Measurement& m) { my_robot.read(m); },                  // sensors -> measurement
///            [&](const legged::JointTorques& tau, double) { return my_robot.write(tau); });  // false: stop
/// @endcode
///
/// The MPC and the planner run on their own threads (Timing::threaded), each
/// placed by TimingSettings (mpc_cpu, mpc_priority, plan_cpu, plan_priority).
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <stop_token>
#include <thread>
#include <type_traits>

#include "legged/control/controller.hpp"

namespace legged {

/// Where a thread runs: a CPU and a real-time priority.
struct ThreadPlacement {
  int cpu = -1;      ///< pin to this CPU (-1: anywhere)
  int priority = 0;  ///< SCHED_FIFO priority 1-99 (0: the default scheduler)
  /// Throws SettingsError naming `field` (e.g. "RobotLoopSettings::loop") for a bad CPU or priority.
  void validate(const char* field) const;
};

/// Places the calling thread. Best effort: true when every part of the
/// placement was granted (pinning needs the CPU to exist, SCHED_FIFO needs
/// root or CAP_SYS_NICE).
bool place_this_thread(const ThreadPlacement& placement);
/// Locks the process's memory (mlockall: no page fault delays a tick). Best effort: true when granted.
bool lock_memory();

/// Latencies of a loop in a fixed histogram (1 us bins up to 10 ms; the maximum is exact): counting
/// allocates nothing.
class LatencyHistogram {
 public:
  static constexpr int bins = 10'000;  ///< 1 us each; the last one holds everything longer

  /// Counts one latency of `seconds`.
  void add(double seconds) noexcept;
  /// How many were counted.
  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  /// The latency below which a fraction q of them lie (s; the bin's upper edge), 0 when empty.
  [[nodiscard]] double quantile(double q) const noexcept;
  /// How many lasted `seconds` or longer (to the bin: a bin counts whole
  /// when its lower edge is at or above `seconds`, rounded down to the us).
  [[nodiscard]] std::uint64_t count_at_least(double seconds) const noexcept;
  /// The longest one counted (s), exactly.
  [[nodiscard]] double max() const noexcept { return max_; }

 private:
  std::array<std::uint32_t, bins> counts_{};
  std::uint64_t count_ = 0;
  double max_ = 0;
};

/// What a robot loop measured.
struct LoopStats {
  std::uint64_t ticks = 0;  ///< ticks run
  /// Ticks that began more than one period after their instant (the loop fell behind).
  std::uint64_t overruns = 0;
  LatencyHistogram update;  ///< the controller's update() of each tick (wall time): what the robot waits for
  /// The same update()'s CPU time on the loop thread (CLOCK_THREAD_CPUTIME_ID):
  /// the controller's own cost, without the time the thread was not running
  /// (preempted, or its virtual CPU descheduled, where the kernel accounts
  /// steal time apart). The clock's window holds its own two reads, which
  /// on a virtual machine can take tens of us (measured: p99.9 20 us, max
  /// 39 us back to back): each tick counts min(CPU time, wall time), a
  /// bound of update()'s own CPU time tighter than either. Empty where the
  /// clock is missing.
  LatencyHistogram update_cpu;
  LatencyHistogram lateness;  ///< how long after its instant each tick began (wall time)
  /// With RobotLoopSettings::probe: the gaps of at least 1 us between two
  /// reads of the clock in the busy wait between ticks, a loop that does
  /// nothing else: time the machine took from the loop's thread, not the
  /// controller.
  LatencyHistogram probe_gaps;
  double probe_time = 0;       ///< s the probe watched (the waits between ticks)
  bool placed = true;          ///< the loop thread's placement was granted
  bool memory_locked = false;  ///< mlockall was asked for and granted
};

/// The calling thread's CPU time (s, CLOCK_THREAD_CPUTIME_ID); NaN where
/// the platform has no such clock.
double thread_cpu_time() noexcept;

/// How the robot loop paces and places its thread.
struct RobotLoopSettings {
  /// Ticks a second (the torque rate). 0: no pacing, each tick at once after
  /// the last (simulation in lockstep, tests).
  double rate = 1000;
  ThreadPlacement loop;      ///< the thread that calls run()
  bool lock_memory = false;  ///< mlockall before the first tick
  /// Of each wait for a tick's instant, the last `spin` seconds are a busy
  /// wait (the scheduler's wake-up is coarser than that).
  double spin = 200e-6;
  /// Busy-wait the whole wait between ticks (no sleep) and count its gaps
  /// (LoopStats::probe_gaps): a steal probe on the loop's own CPU, in the
  /// same run, so that a tick's wall time can be told from the machine's
  /// hiccups. Costs the CPU's idle time; for measurement.
  bool probe = false;
  /// Throws SettingsError naming the field.
  void validate() const;
};

/// The torque loop. run() places the calling thread, then each tick waits for
/// its instant (tick k at start + k / rate), reads a measurement, updates the
/// controller and writes its torques.
class RobotLoop {
 public:
  /// Throws SettingsError naming the field for bad settings.
  explicit RobotLoop(const RobotLoopSettings& settings);

  /// Runs until `ticks` ticks have run (0: no limit), `write` returns false,
  /// or `stop` is requested. `read(Measurement&)` fills the tick's
  /// measurement (a robot with its own estimator, a simulator's truth), or
  /// `read(SensorReadings&)` its sensor readings (the controller's estimator
  /// then makes the measurement); `write(const JointTorques&, double update_seconds)` sends
  /// the torques (and may return false to stop); or, a `write(const
  /// DriveCommands&, double update_seconds)` (one that does not take
  /// torques), the drives' commands (Controller::update(..., DriveCommands&):
  /// joint PD targets with ControllerSettings::output joint_pd). Returns the
  /// statistics of this run (also in stats()).
  template <class Read, class Write>
  const LoopStats& run(Controller& controller, Read&& read, Write&& write, std::uint64_t ticks = 0,
                       std::stop_token stop = {}) {
    constexpr bool torques = std::is_invocable_v<Write&, const JointTorques&, double>;
    static_assert(torques || std::is_invocable_v<Write&, const DriveCommands&, double>,
                  "write takes (const JointTorques&, double) or (const DriveCommands&, double)");
    auto& out = [this]() -> auto& {
      if constexpr (torques)
        return torques_;
      else
        return commands_;
    }
    ();
    begin();
    for (std::uint64_t k = 0; (ticks == 0 || k < ticks) && !stop.stop_requested(); ++k) {
      wait_for(k);
      std::chrono::steady_clock::time_point t0, t1;
      double cpu0 = 0;
      if constexpr (std::is_invocable_v<Read&, SensorReadings&>) {
        read(readings_);
        cpu0 = thread_cpu_time();
        t0 = std::chrono::steady_clock::now();
        controller.update(readings_, out);  // the estimator inside the tick
      } else {
        read(measurement_);
        cpu0 = thread_cpu_time();
        t0 = std::chrono::steady_clock::now();
        controller.update(measurement_, out);
      }
      t1 = std::chrono::steady_clock::now();
      const double cpu = thread_cpu_time() - cpu0;
      const double update = std::chrono::duration<double>(t1 - t0).count();
      stats_.update.add(update);
      if (!std::isnan(cpu)) stats_.update_cpu.add(std::min(cpu, update));
      ++stats_.ticks;
      if constexpr (std::is_same_v<decltype(write(out, update)), bool>) {
        if (!write(out, update)) break;
      } else {
        write(out, update);
      }
    }
    return stats_;
  }

  /// What the last run() measured.
  [[nodiscard]] const LoopStats& stats() const noexcept { return stats_; }
  /// The settings it runs with.
  [[nodiscard]] const RobotLoopSettings& settings() const noexcept { return settings_; }
  /// The measurement of the last tick of a loop fed measurements (what read() filled).
  [[nodiscard]] const Measurement& measurement() const noexcept { return measurement_; }
  /// The readings of the last tick of a loop fed sensor readings (what read() filled).
  [[nodiscard]] const SensorReadings& readings() const noexcept { return readings_; }

 private:
  void begin();
  void wait_for(std::uint64_t tick);

  RobotLoopSettings settings_;
  LoopStats stats_;
  Measurement measurement_;
  SensorReadings readings_;
  JointTorques torques_{};
  DriveCommands commands_{};
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::duration period_{};
};

}  // namespace legged
