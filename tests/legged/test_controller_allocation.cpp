// A warm controller tick (torque law every ms, an MPC solve every 20 ms, an
// MCTS plan every 100 ms) allocates nothing: operator new is replaced to
// count, and so is malloc (Eigen allocates through it) where no sanitizer
// owns malloc.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <string>
#include <thread>

#include "legged/control/controller.hpp"
#include "legged/estimation/state_estimator.hpp"

namespace {
std::atomic<bool> counting{false};
std::atomic<std::size_t> allocations{0};
void count() {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void* operator new(std::size_t n) {
  count();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__) && defined(__GLIBC__)
#define COUNTS_MALLOC 1
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* malloc(std::size_t n) {
  count();
  return __libc_malloc(n);
}
#endif

namespace {

using namespace legged;

// Each timing mode's jobs: inline (instant, lockstep: the same jobs, in
// the tick) and on their own threads (threaded: the counter is global, so
// the workers' allocations count too; ticks paced at 1 kHz of wall time so
// that the workers keep up).
// joint_pd: the tick hands out drive commands (every other tick through the
// torque entry, which evaluates them).
void warm_ticks_allocate_nothing(Timing timing, const char* gait, DriveOutput output = DriveOutput::torque) {
  const auto robot = RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR) + "/quadruped.ini");
  ControllerSettings s;
  s.timing.mode = timing;
  s.output = output;
  // MCTS: the planner at a cut budget (the suite must stay fast); the
  // search, its cache and the MPC rollouts are the same code at any budget.
  PlannerSettings p;
  p.budget.max_iterations = 10;
  p.search.rollouts_per_node = 3;
  const bool mcts = std::string(gait) == "mcts";
  Controller c(robot, s,
               mcts ? std::unique_ptr<GaitSource>(std::make_unique<MctsGaitSource>(robot, p))
                    : fixed_gait_source(FixedGait::named(gait, robot), s));
  c.set_command({0.5, 0.0, 0.0});
  Measurement m;
  m.body = standing_state(robot);
  const Feet feet = m.body.feet;
  JointTorques tau{};
  DriveCommands commands{};
  const auto start = std::chrono::steady_clock::now();
  // Warm: a full gait period and more (every leg has lifted and landed),
  // with the state drifting a little as in a real loop (the feet move with
  // the body: the geometry stays one the planner can plan for).
  auto tick = [&](int k) {
    if (timing == Timing::threaded) std::this_thread::sleep_until(start + std::chrono::milliseconds(k));
    m.time = 0.001 * k;
    m.body.position.x() = 0.5 * m.time;
    m.body.feet = feet;
    m.body.feet.row(0).array() += 0.5 * m.time;
    m.body.velocity.x() = 0.5;
    for (int i = 0; i < 4; ++i) m.q[static_cast<std::size_t>(i)] = Vec3(0.0, 0.7, -1.4 + 0.001 * (k % 7));
    if (output == DriveOutput::joint_pd && k % 2 == 0)
      c.update(m, commands);
    else
      c.update(m, tau);
  };
  int k = 0;
  for (; k < 1200; ++k) tick(k);
  allocations = 0;
  counting = true;
  for (; k < 2200; ++k) tick(k);  // 1 s: 1000 torque ticks, 50 MPC solves
  counting = false;
  EXPECT_EQ(allocations.load(), 0u) << to_string(timing) << " " << gait << " plans " << c.status().plans;
  EXPECT_GT(c.status().mpc_solves, 80u) << to_string(timing) << " " << gait;
  EXPECT_EQ(c.status().mpc_failures, 0u) << to_string(timing) << " " << gait;
  if (mcts && timing != Timing::threaded) {
    EXPECT_EQ(c.status().plans, timing == Timing::instant ? 22u : 21u);  // 10 of them while counting
    EXPECT_EQ(c.status().plan_failures, 0u);
  }
}

TEST(ControllerAllocation, WarmTicksAllocateNothing) {
  for (Timing timing : {Timing::instant, Timing::lockstep})
    for (const char* gait : {"trot", "stand", "mcts"}) warm_ticks_allocate_nothing(timing, gait);
#ifndef COUNTS_MALLOC
  GTEST_SKIP() << "malloc is the sanitizer's here: only operator new was counted";
#endif
}

// The drives' commands (joint PD targets: inverse kinematics, the
// Jacobian's inverse) allocate nothing either.
TEST(ControllerAllocation, WarmJointPdTicksAllocateNothing) {
  for (const char* gait : {"trot", "mcts"}) warm_ticks_allocate_nothing(Timing::lockstep, gait, DriveOutput::joint_pd);
#ifndef COUNTS_MALLOC
  GTEST_SKIP() << "malloc is the sanitizer's here: only operator new was counted";
#endif
}

TEST(ControllerAllocation, WarmThreadedJobsAllocateNothing) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  // Ten times slower jobs meet other plans (cut by other deadlines) inside
  // the counting window than they did while warming: what this counts is
  // then the tables still growing, not a leak. The inline variant above
  // runs here, and the release build runs this one.
  GTEST_SKIP() << "timing-dependent under a sanitizer";
#endif
  for (const char* gait : {"trot", "mcts"}) warm_ticks_allocate_nothing(Timing::threaded, gait);
#ifndef COUNTS_MALLOC
  GTEST_SKIP() << "malloc is the sanitizer's here: only operator new was counted";
#endif
}

// A tick that falls back allocates nothing either: a non-finite measurement
// (zero torques), failed MPC solves bridged with the last good solution,
// then the safe stance and the balance law (the events are enums with a
// fixed buffer, not strings). Warmed with one such episode first.
TEST(ControllerAllocation, FallbackTicksAllocateNothing) {
  const auto robot = RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR) + "/quadruped.ini");
  ControllerSettings s;
  s.timing.mode = Timing::instant;
  s.max_mpc_failures = 3;
  s.safe_stance_time = 0.1;
  Controller c(robot, s, fixed_gait_source(FixedGait::named("trot", robot), s));
  c.set_command({0.3, 0.0, 0.0});
  Measurement m;
  m.body = standing_state(robot);
  JointTorques tau{};
  int k = 0;
  std::size_t events = 0;
  // 0.2 s well, 0.01 s NaN, 0.2 s with a velocity the MPC cannot solve for
  // (1e200 m/s overflows its cost), then well again.
  auto episode = [&] {
    for (int i = 0; i < 200; ++i, ++k) {
      m.time = 0.001 * k;
      m.body.velocity.x() = 0;
      c.update(m, tau);
    }
    for (int i = 0; i < 10; ++i, ++k) {
      m.time = 0.001 * k;
      m.body.velocity.x() = std::nan("");
      c.update(m, tau);
      events += c.status().event ? 1 : 0;
    }
    for (int i = 0; i < 200; ++i, ++k) {
      m.time = 0.001 * k;
      m.body.velocity.x() = 1e200;
      c.update(m, tau);
      events += c.status().event ? 1 : 0;
    }
  };
  episode();
  const std::uint64_t failures = c.status().mpc_failures;
  allocations = 0;
  events = 0;
  counting = true;
  episode();
  counting = false;
  EXPECT_EQ(allocations.load(), 0u);
  EXPECT_GE(events, 10u + 5u);  // every NaN tick, the bridges, the safe stance and balancing
  EXPECT_GE(c.status().mpc_failures - failures, 5u);
#ifndef COUNTS_MALLOC
  GTEST_SKIP() << "malloc is the sanitizer's here: only operator new was counted";
#endif
}

// A controller tick fed sensor readings (the estimator inside) allocates
// nothing once warm either: a trot, lockstep, with torques or drive commands out.
TEST(ControllerAllocation, SensorTicksAllocateNothing) {
  const auto robot = RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR) + "/quadruped.ini");
  for (DriveOutput output : {DriveOutput::torque, DriveOutput::joint_pd}) {
    ControllerSettings s;
    s.timing.mode = Timing::lockstep;
    s.output = output;
    Controller c(robot, s, fixed_gait_source(FixedGait::named("trot", robot), s));
    c.set_command({0.3, 0.0, 0.0});
    c.reset_estimate(standing_state(robot), 0.0);
    SensorReadings r;
    r.imu.accel = Vec3(0, 0, robot.gravity);
    for (auto& q : r.joints.q) q = Vec3(0.0, 0.7, -1.4);
    JointTorques tau{};
    DriveCommands commands{};
    auto tick = [&](int k) {
      r.time = r.imu.time = r.joints.time = 1e-3 * k;
      if (output == DriveOutput::joint_pd)
        c.update(r, commands);
      else
        c.update(r, tau);
    };
    int k = 1;
    for (; k <= 1200; ++k) tick(k);
    allocations = 0;
    counting = true;
    for (; k <= 2200; ++k) tick(k);
    counting = false;
    EXPECT_EQ(allocations.load(), 0u) << to_string(output);
    EXPECT_GT(c.status().mpc_solves, 80u) << to_string(output);
  }
#ifndef COUNTS_MALLOC
  GTEST_SKIP() << "malloc is the sanitizer's here: only operator new was counted";
#endif
}

// The stock state estimator's tick allocates nothing (it runs in the 1 kHz
// tick), with either filter; feet touch down and lift (the EKF places and
// drops them) and the IMU gives its orientation every other second.
TEST(ControllerAllocation, EstimatorTicksAllocateNothing) {
  for (const EstimatorFilter filter : {EstimatorFilter::complementary, EstimatorFilter::invariant_ekf}) {
    const auto robot = RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR) + "/quadruped.ini");
    LegKinematicEstimatorSettings settings;
    settings.filter = filter;
    LegKinematicEstimator est(robot, settings);
    const BodyState start = standing_state(robot);
    est.reset(start, 0.0);
    SensorReadings r;
    r.imu.accel = Vec3(0, 0, robot.gravity);
    for (auto& q : r.joints.q) q = Vec3(0.0, 0.7, -1.4);
    Measurement m;
    auto tick = [&](int k) {
      r.time = r.imu.time = r.joints.time = 1e-3 * k;
      r.imu.gyro = Vec3(0.01 * std::sin(k * 0.01), 0, 0.02);
      r.imu.has_orientation = k % 2000 >= 1000;
      est.update(r, k % 200 < 100 ? ContactMode::parse("1001") : ContactMode::parse("0110"), m);
    };
    int k = 1;
    for (; k <= 100; ++k) tick(k);
    allocations = 0;
    counting = true;
    for (; k <= 2100; ++k) tick(k);
    counting = false;
    EXPECT_EQ(allocations.load(), 0u) << to_string(filter);
  }
#ifndef COUNTS_MALLOC
  GTEST_SKIP() << "malloc is the sanitizer's here: only operator new was counted";
#endif
}

}  // namespace
