// The torque-loop tick alone (Controller::update) with the MPC and the
// planner on their own threads (Timing::threaded), warm, paced at 1 kHz of
// wall time so that the jobs keep up as on a robot: what a robot waits for
// each millisecond. Manual time: only update() is timed. Counters: the
// tick's p50, p99, p99.9 and max (us) over the run, of its wall time and of
// its thread CPU time (cpu_*: CLOCK_THREAD_CPUTIME_ID, the controller's own
// cost, at most the wall time: the clock's window holds its own reads,
// whose cost cpu_clock_* gives), and the MPC solutions
// and plans taken up. Between ticks the thread
// busy-waits as a steal probe (a loop doing nothing but read the clock, on
// the tick's CPU, in the same run): probe_* count its gaps of 10 us, 100 us
// and 1 ms or more and give the longest, the machine's hiccups beside the
// tick's figures.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <thread>
#include <vector>

#ifdef __linux__
#include <pthread.h>
#include <sched.h>
#endif

#include "legged/control/controller.hpp"
#include "legged/control/robot_loop.hpp"
#include "legged/estimation/state_estimator.hpp"

#ifndef MCTS_GAIT_CONFIG_DIR
#error "MCTS_GAIT_CONFIG_DIR must name examples/config"
#endif

namespace {

using namespace legged;

void tick(benchmark::State& state, bool mcts) {
  const auto robot = RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/quadruped.ini");
  ControllerSettings s;
  s.timing.mode = Timing::threaded;
  // As walk --timing wall: the tick on one core, the jobs on the other.
  if (std::thread::hardware_concurrency() >= 2) {
    s.timing.mpc_cpu = s.timing.plan_cpu = 1;
#ifdef __linux__
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(0, &set);
    pthread_setaffinity_np(pthread_self(), sizeof set, &set);
#endif
  }
  Controller c(robot, s,
               mcts ? std::unique_ptr<GaitSource>(std::make_unique<MctsGaitSource>(robot, PlannerSettings{}))
                    : fixed_gait_source(FixedGait::named("trot", robot), s));
  c.set_command({0.5, 0.0, 0.0});
  Measurement m;
  m.body = standing_state(robot);
  const Feet feet = m.body.feet;
  JointTorques tau{};
  std::vector<double> times, cpu_times;
  times.reserve(100000);
  cpu_times.reserve(100000);
  LatencyHistogram gaps;
  double watched = 0;
  bool probing = false;
  long k = 0;
  auto start = std::chrono::steady_clock::now();
  auto one = [&] {
    // The probe: spin to the tick's instant, timing each pass.
    const auto due = start + std::chrono::milliseconds(k);
    auto t = std::chrono::steady_clock::now();
    const auto from = t;
    while (t < due) {
      const auto before = t;
      t = std::chrono::steady_clock::now();
      if (probing && t - before >= std::chrono::microseconds(1))
        gaps.add(std::chrono::duration<double>(t - before).count());
    }
    if (probing) watched += std::chrono::duration<double>(t - from).count();
    m.time = 0.001 * static_cast<double>(k);
    m.body.position.x() = 0.5 * m.time;
    m.body.feet = feet;
    m.body.feet.row(0).array() += 0.5 * m.time;
    m.body.velocity.x() = 0.5;
    const double cpu0 = thread_cpu_time();
    const auto t0 = std::chrono::steady_clock::now();
    c.update(m, tau);
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // Bounded by the wall time: the CPU clock's window holds its own reads
    // (LoopStats::update_cpu).
    cpu_times.push_back(std::min(thread_cpu_time() - cpu0, dt) * 1e6);
    ++k;
    return dt;
  };
  for (int w = 0; w < 1000; ++w) one();  // warm: 1 s, the planner's tables grown
  cpu_times.clear();
  probing = true;
  for (auto _ : state) {
    const double dt = one();
    state.SetIterationTime(dt);
    times.push_back(dt * 1e6);
  }
  auto quantiles = [&](std::vector<double>& v, const std::string& prefix) {
    std::sort(v.begin(), v.end());
    auto q = [&](double p) {
      return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
    };
    state.counters[prefix + "p50_us"] = q(0.5);
    state.counters[prefix + "p99_us"] = q(0.99);
    state.counters[prefix + "p999_us"] = q(0.999);
    state.counters[prefix + "max_us"] = v.back();
  };
  quantiles(times, "");
  quantiles(cpu_times, "cpu_");
  // What reading the CPU clock costs (it is in each cpu_ figure once, and
  // on a virtual machine its tail can be the figure's): back-to-back reads,
  // as many as ticks.
  std::vector<double> reads(times.size());
  for (auto& r : reads) {
    const double a = thread_cpu_time();
    r = (thread_cpu_time() - a) * 1e6;
  }
  std::sort(reads.begin(), reads.end());
  state.counters["cpu_clock_p50_us"] = reads[reads.size() / 2];
  state.counters["cpu_clock_p999_us"] = reads[std::min(reads.size() - 1, reads.size() * 999 / 1000)];
  state.counters["cpu_clock_max_us"] = reads.back();
  state.counters["probe_s"] = watched;
  state.counters["probe_gaps_10us"] = static_cast<double>(gaps.count_at_least(10e-6));
  state.counters["probe_gaps_100us"] = static_cast<double>(gaps.count_at_least(100e-6));
  state.counters["probe_gaps_1ms"] = static_cast<double>(gaps.count_at_least(1e-3));
  state.counters["probe_max_us"] = gaps.max() * 1e6;
  state.counters["mpc_taken"] = static_cast<double>(c.status().mpc_solves);
  state.counters["plans_taken"] = static_cast<double>(c.status().plans);
  state.counters["late_mpc"] = static_cast<double>(c.status().late_mpc);
}

void BM_TorqueTickTrot(benchmark::State& s) { tick(s, false); }
void BM_TorqueTickMcts(benchmark::State& s) { tick(s, true); }
BENCHMARK(BM_TorqueTickTrot)->UseManualTime()->Iterations(5000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TorqueTickMcts)->UseManualTime()->Iterations(5000)->Unit(benchmark::kMicrosecond);

// The stock state estimator's update alone (inside the tick of the sensor
// entry), per filter (0 complementary, 1 invariant EKF) and robot (4: the
// quadruped, 6: the hexapod): a standing trunk's readings, the legs in two
// alternating halves (half of them touching down and lifting every 100 ms).
void BM_EstimatorUpdate(benchmark::State& state) {
  const bool ekf = state.range(0) == 1;
  const auto robot = RobotModel::from_file(state.range(1) == 6 ? MCTS_GAIT_CONFIG_DIR "/hexapod.ini"
                                                               : MCTS_GAIT_CONFIG_DIR "/quadruped.ini");
  LegKinematicEstimatorSettings settings;
  settings.filter = ekf ? EstimatorFilter::invariant_ekf : EstimatorFilter::complementary;
  LegKinematicEstimator est(robot, settings);
  const BodyState start = standing_state(robot);
  est.reset(start, 0.0);
  SensorReadings r;
  r.imu.accel = Vec3(0, 0, robot.gravity);
  const LegKinematics leg = LegKinematics::of(robot);
  for (int i = 0; i < robot.leg_count(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    leg.inverse(Vec3(start.feet.col(i)) + Vec3(0, 0, robot.foot_radius) - start.position - robot.legs[k].hip,
                r.joints.q[k]);
  }
  std::string a(static_cast<std::size_t>(robot.leg_count()), '1'), b = a;
  for (std::size_t i = 0; i < a.size(); ++i) (i % 2 ? a : b)[i] = '0';
  const ContactMode modes[2] = {ContactMode::parse(a), ContactMode::parse(b)};
  Measurement m;
  long k = 0;
  for (auto _ : state) {
    ++k;
    r.time = r.imu.time = r.joints.time = 1e-3 * static_cast<double>(k);
    est.update(r, modes[(k / 100) % 2], m);
    benchmark::DoNotOptimize(m.body.position.data());
  }
}
BENCHMARK(BM_EstimatorUpdate)->ArgsProduct({{0, 1}, {4, 6}})->ArgNames({"ekf", "legs"})->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
