// The real-time loop: lockstep runs repeat bit for bit, late and failing
// jobs end in their fallbacks without a fall, a threaded controller walks
// on the wall clock and stops promptly.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "sim/run.hpp"

namespace {

using legged::RobotModel;

RobotModel quadruped() { return RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/quadruped.ini"); }

sim::RunSettings mcts_run(double vx, double duration) {
  sim::RunSettings run;
  run.command.vx = vx;
  run.duration = duration;
  run.gait.planner.budget.max_iterations = 20;
  run.gait.planner.search.rollouts_per_node = 3;
  return run;
}

bool has_event(const sim::RunResult& r, const std::string& text) {
  for (const auto& e : r.event_log)
    if (e.find(text) != std::string::npos) return true;
  return false;
}

TEST(Realtime, LockstepRunsRepeatBitForBit) {
  const auto robot = quadruped();
  sim::RunSettings run = mcts_run(1.0, 2.0);
  run.gait.planner.search.seed = 3;
  const auto a = sim::run(robot, run);
  const auto b = sim::run(robot, run);
  ASSERT_FALSE(a.fell) << a.fall_reason;
  EXPECT_EQ(a.modes, b.modes);
  EXPECT_EQ(a.distance, b.distance);
  EXPECT_EQ(a.mean_mpc_cost, b.mean_mpc_cost);
  EXPECT_EQ(a.plan_solves, b.plan_solves);
  // ... and latency is charged: every result took effect one period after
  // its input, none late.
  EXPECT_EQ(a.late_plans, 0u);
  EXPECT_EQ(a.late_mpc, 0u);
  EXPECT_EQ(a.plan_times.size(), 19u);
}

// A plan slower than its period (150 ms against 100, injected at the start
// of four plans, lockstep with measured latencies): those plans take effect
// late, the ones due meanwhile are skipped, and the robot walks on through
// them on the previous plan's tail.
TEST(Realtime, ASlowPlanLeavesTheRobotWalkingOnThePreviousPlansTail) {
  const auto robot = quadruped();
  sim::RunSettings run = mcts_run(0.8, 2.5);
  run.controller.timing.measured = true;
  auto plans = std::make_shared<std::atomic<int>>(0);
  run.controller.timing.before_plan = [plans] {
    const int n = ++*plans;
    if (n >= 6 && n <= 9) std::this_thread::sleep_for(std::chrono::milliseconds(150));
  };
  run.stop_on_fall = false;
  const auto r = sim::run(robot, run);
#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
  EXPECT_GE(r.late_plans, 4u);
  EXPECT_GE(r.skipped_plans, 4u);
#else
  // Under a sanitizer every measured plan is slow, and which of them come
  // late depends on the machine (CI saw 2 of the 4 injected ones counted):
  // the late path must run, the counts are asserted in the release build.
  EXPECT_GE(r.late_plans, 1u);
  EXPECT_GE(r.skipped_plans, 1u);
#endif
  // (Under a sanitizer on a loaded machine the robot can fall, 10x late on
  // every plan, and a plan from a fallen body may fail: failures are counted
  // only while it stands. CI saw one such run.)
  if (!r.fell) {
    EXPECT_EQ(r.plan_failures, 0u);
  }
#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
  // (Under a sanitizer every measured latency is ~10x: the late path runs
  // there for its memory checks, the walk is asserted here.)
  ASSERT_FALSE(r.fell) << r.fall_reason;
  // It kept stepping: every leg lifted off several times.
  for (int i = 0; i < 4; ++i) EXPECT_GE(r.lift_offs[static_cast<std::size_t>(i)], 4) << "leg " << i;
  EXPECT_GT(r.mean_forward_speed, 0.5);
#endif
}

// A gait source that throws from its fifth answer on: each failure is
// reported, the robot follows the rest of the last plan, then stands
// (past a schedule's end every leg is down), and does not fall.
class FailingSource final : public legged::GaitSource {
 public:
  explicit FailingSource(const RobotModel& robot) : inner_(robot, small()) {}
  double period() const override { return inner_.period(); }
  double horizon() const override { return inner_.horizon(); }
  legged::GaitOutcome plan(const legged::GaitRequest& rq, legged::ContactSchedule& out) override {
    if (++calls_ >= 5) throw std::runtime_error("injected planner failure");
    return inner_.plan(rq, out);
  }

 private:
  static legged::PlannerSettings small() {
    legged::PlannerSettings p;
    p.budget.max_iterations = 20;
    p.search.rollouts_per_node = 3;
    return p;
  }
  legged::MctsGaitSource inner_;
  int calls_ = 0;
};

TEST(Realtime, AThrowingPlannerEndsInTheLastPlansTailThenStanding) {
  const auto robot = quadruped();
  sim::RunSettings run = mcts_run(0.5, 2.0);
  run.gait.custom = [](const RobotModel& r, const legged::MpcSettings&) { return std::make_unique<FailingSource>(r); };
  const auto r = sim::run(robot, run);
  ASSERT_FALSE(r.fell) << r.fall_reason;
  EXPECT_GE(r.plan_failures, 10u);
  EXPECT_TRUE(has_event(r, "plan failed (injected planner failure)")) << (r.event_log.empty() ? "" : r.event_log[0]);
  // The last good plan took effect at 0.4 s and covers 0.6 s: from 1.0 s on
  // the robot stands.
  ASSERT_GE(r.modes.size(), 90u);
  for (std::size_t k = 55; k < r.modes.size(); ++k) EXPECT_EQ(r.modes[k], legged::ContactMode::all_stance(4)) << k;
}

// An MPC job that throws (three times in a row, then again for good): the
// torque loop bridges with the last good solution, then enters the safe
// stance, and says so; the robot does not fall.
TEST(Realtime, AThrowingMpcBridgesThenStandsSafe) {
  const auto robot = quadruped();
  sim::RunSettings run;
  run.gait.name = "trot";
  run.command.vx = 0.5;
  run.duration = 2.5;
  run.controller.max_mpc_failures = 3;
  auto jobs = std::make_shared<std::atomic<int>>(0);
  run.controller.timing.before_mpc = [jobs] {
    const int n = ++*jobs;
    if ((n >= 30 && n < 33) || n >= 60) throw std::runtime_error("injected MPC failure");
  };
  const auto r = sim::run(robot, run);
  ASSERT_FALSE(r.fell) << r.fall_reason;
  EXPECT_TRUE(has_event(r, "MPC job threw (injected MPC failure): using the last good solution"));
  EXPECT_TRUE(has_event(r, "safe stance"));
  EXPECT_GE(r.mpc_failures, 40u);
}

// Threads: a controller on the wall clock walks (TSan runs this one, for
// the threads' hand-offs; there the jobs are ~10x slower than the clock
// they must keep, so only the mechanics are asserted).
TEST(Realtime, ThreadedControllerWalksOnTheWallClock) {
  const auto robot = quadruped();
  sim::RunSettings run = mcts_run(0.5, 2.0);
  run.controller.timing.mode = legged::Timing::threaded;
  run.stop_on_fall = false;
  const auto r = sim::run(robot, run);
  EXPECT_GT(r.mpc_times.size(), 0u);
  EXPECT_GT(r.plan_times.size(), 0u);
  EXPECT_LE(r.late_mpc, r.mpc_times.size());
#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
  EXPECT_FALSE(r.fell) << r.fall_reason;
  EXPECT_GE(r.mpc_times.size(), 80u);   // of 100 MPC periods
  EXPECT_GE(r.plan_times.size(), 15u);  // of 20 plan periods
  EXPECT_GT(r.distance, 0.5);
#endif
}

// A plan that would run for 10 s unless asked to stop: the controller's
// destructor asks, and returns within a fraction of a second.
class StubbornSource final : public legged::GaitSource {
 public:
  StubbornSource(std::atomic<bool>& started) : started_(started) {}
  double period() const override { return 0.1; }
  double horizon() const override { return 0.6; }
  legged::GaitOutcome plan(const legged::GaitRequest& rq, legged::ContactSchedule& out) override {
    started_ = true;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!rq.stop.stop_requested() && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    out.dt = 0.1;
    out.modes.assign(6, legged::ContactMode::all_stance(4));
    legged::GaitOutcome o;
    o.ok = true;
    return o;
  }

 private:
  std::atomic<bool>& started_;
};

TEST(Realtime, ThreadedControllerStopsPromptlyMidPlan) {
  const auto robot = quadruped();
  std::atomic<bool> started{false};
  legged::ControllerSettings s;
  s.timing.mode = legged::Timing::threaded;
  auto c = std::make_unique<legged::Controller>(robot, s, std::make_unique<StubbornSource>(started));
  legged::Measurement m;
  m.body = legged::standing_state(robot);
  legged::JointTorques tau{};
  for (int k = 0; k < 200 && !started; ++k) {
    m.time = 0.001 * k;
    c->update(m, tau);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(started.load()) << "the plan never started";
  const auto t0 = std::chrono::steady_clock::now();
  c.reset();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.5);
}

// The planner itself honours a stop: a search with a huge budget, stopped
// from another thread, returns at once with its best so far.
TEST(Realtime, PlannerStopsWhenAsked) {
  const auto robot = quadruped();
  legged::PlannerSettings p;
  p.budget = {.max_iterations = 100000, .stop_at_full_depth = false};  // the most PlannerSettings allows
  legged::GaitPlanner planner(robot, p);
  legged::BodyState x = legged::standing_state(robot);
  x.velocity.x() = 0.5;
  std::stop_source stop;
  legged::Plan plan;
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    stop.request_stop();
  });
  const auto t0 = std::chrono::steady_clock::now();
  planner.plan_into(x, legged::SwingClock::standing(4), {0.5, 0, 0}, {}, plan, {.stop = stop.get_token()});
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stopper.join();
  EXPECT_EQ(plan.stats.stop, mcts::StopReason::cancelled);
  EXPECT_LT(took, 0.5);
  EXPECT_EQ(plan.schedule.modes.size(), 6u);
  EXPECT_TRUE(std::isfinite(plan.cost));
}

}  // namespace
