// The controller's parts, one at a time, without a simulator: the command
// shaper, the job runner, the schedule buffer, the fallback policy, the
// balance law, the swing planner and the torque law (src/legged/control).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <string>
#include <thread>

#include "balance_law.hpp"
#include "command_shaper.hpp"
#include "fallback_policy.hpp"
#include "job_runner.hpp"
#include "jobs.hpp"
#include "legged/control/controller_event.hpp"
#include "legged/model/robot_model.hpp"
#include "schedule_buffer.hpp"
#include "swing_planner.hpp"
#include "torque_law.hpp"

namespace {

using namespace legged;
using namespace legged::detail;

RobotModel quadruped() { return RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR) + "/quadruped.ini"); }

ContactMode mode(const char* bits) { return ContactMode::parse(bits); }

// ---- command shaper -----------------------------------------------------------

TEST(CommandShaper, RampsTowardsTheCommandAtTheAccelerationLimits) {
  CommandShaper shaper({.max_acceleration = 1.5, .max_yaw_acceleration = 3.0, .hold_gain = 0, .hold_max_speed = 0.3});
  shaper.set({1.0, -0.2, 1.0});
  for (int k = 1; k <= 10; ++k) {
    shaper.ramp(0.02);
    EXPECT_NEAR(shaper.tracked().vx, std::min(1.0, 0.03 * k), 1e-12);
    EXPECT_NEAR(shaper.tracked().vy, std::max(-0.2, -0.03 * k), 1e-12);
    EXPECT_NEAR(shaper.tracked().yaw_rate, std::min(1.0, 0.06 * k), 1e-12);
  }
  // Ahead: where the ramp will be, never past the command.
  const VelocityCommand a = shaper.ahead(0.1);
  EXPECT_NEAR(a.vx, 0.3 + 0.15, 1e-12);
  EXPECT_NEAR(a.vy, -0.2, 1e-12);
  EXPECT_NEAR(a.yaw_rate, 0.6 + 0.3, 1e-12);
  EXPECT_NEAR(shaper.ahead(10).vx, 1.0, 1e-12);
  EXPECT_EQ(shaper.ahead(0).vx, shaper.tracked().vx);
  EXPECT_EQ(shaper.ahead(-1).vx, shaper.tracked().vx);
  for (int k = 0; k < 100; ++k) shaper.ramp(0.02);
  EXPECT_EQ(shaper.tracked().vx, 1.0);
  EXPECT_EQ(shaper.tracked().yaw_rate, 1.0);
}

TEST(CommandShaper, StationKeepingWalksBackInTheHeadingFrameAtMostTheHoldSpeed) {
  CommandShaper shaper({.max_acceleration = 1.5, .max_yaw_acceleration = 3.0, .hold_gain = 2.0, .hold_max_speed = 0.3});
  BodyState body;
  body.position = Vec3(1.0, 2.0, 0.4);
  body.rotation = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()).toRotationMatrix();  // facing +y
  // Still: the anchor is where the robot is; no correction there.
  VelocityCommand c = shaper.held({0, 0, 0.5}, body);
  EXPECT_TRUE(shaper.holding());
  EXPECT_EQ(shaper.anchor(), body.position);
  EXPECT_NEAR(c.vx, 0, 1e-12);
  EXPECT_NEAR(c.vy, 0, 1e-12);
  EXPECT_EQ(c.yaw_rate, 0.5);
  // Carried 0.05 m along world +x (the robot's right): walk back to its left, gain x error.
  body.position.x() += 0.05;
  c = shaper.held({}, body);
  EXPECT_NEAR(c.vx, 0, 1e-12);
  EXPECT_NEAR(c.vy, 0.1, 1e-12);  // heading frame +y = world -x
  // Far away: capped at the hold speed, same direction.
  body.position.x() += 1.0;
  c = shaper.held({}, body);
  EXPECT_NEAR(std::hypot(c.vx, c.vy), 0.3, 1e-12);
  EXPECT_NEAR(c.vy, 0.3, 1e-12);
  // A command to move drops the anchor; stopping again sets a new one.
  shaper.set({0.5, 0, 0});
  c = shaper.held({0.5, 0, 0}, body);
  EXPECT_FALSE(shaper.holding());
  EXPECT_EQ(c.vx, 0.5);
  shaper.set({});
  c = shaper.held({}, body);
  EXPECT_TRUE(shaper.holding());
  EXPECT_EQ(shaper.anchor(), body.position);
}

TEST(CommandShaper, NoStationKeepingWhileTheTrackedCommandStillMoves) {
  CommandShaper shaper({.max_acceleration = 1.0, .max_yaw_acceleration = 3.0, .hold_gain = 2.0, .hold_max_speed = 0.3});
  shaper.set({0.2, 0, 0});
  for (int k = 0; k < 20; ++k) shaper.ramp(0.02);
  shaper.set({});  // the user stops; the tracked command is still ramping down
  BodyState body;
  EXPECT_EQ(shaper.held({}, body).vx, 0.0);
  EXPECT_FALSE(shaper.holding());
}

// The velocity trim: a steady heading-frame error integrates over the trim
// time into a correction the jobs subtract from the command (facing +y, a
// body 0.05 m/s fast and 0.02 m/s to its left for 1 s at trim time 2 s:
// 0.025 and 0.01 m/s), at most the trim speed; nothing is learnt while the
// command ramps or a surprise is reported.
TEST(CommandShaper, TheVelocityTrimIntegratesASteadyErrorOnly) {
  CommandShaper shaper({.max_acceleration = 1.5,
                        .max_yaw_acceleration = 3.0,
                        .hold_gain = 2.0,
                        .hold_max_speed = 0.3,
                        .trim_time = 2.0,
                        .trim_max_speed = 0.1});
  BodyState body;
  body.rotation = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()).toRotationMatrix();  // facing +y
  shaper.set({1.0, 0, 0});
  // Ramping up from 0: no integration, whatever the velocity.
  body.velocity = Vec3(0, 3.0, 0);
  shaper.trim(body, 0.02, false);
  shaper.ramp(0.02);
  EXPECT_EQ(shaper.trimmed().norm(), 0.0);
  for (int k = 0; k < 100; ++k) shaper.ramp(0.02);
  ASSERT_EQ(shaper.tracked().vx, 1.0);
  // Heading frame (1.05, 0.02): world (-0.02, 1.05).
  body.velocity = Vec3(-0.02, 1.05, 0);
  for (int k = 0; k < 50; ++k) shaper.trim(body, 0.02, false);
  EXPECT_NEAR(shaper.trimmed().x(), 0.025, 1e-12);
  EXPECT_NEAR(shaper.trimmed().y(), 0.01, 1e-12);
  const VelocityCommand c = shaper.held(shaper.tracked(), body);
  EXPECT_NEAR(c.vx, 1.0 - 0.025, 1e-12);
  EXPECT_NEAR(c.vy, -0.01, 1e-12);
  // A surprise: held.
  for (int k = 0; k < 50; ++k) shaper.trim(body, 0.02, true);
  EXPECT_NEAR(shaper.trimmed().x(), 0.025, 1e-12);
  // Long enough: capped at the trim speed, in the error's direction.
  for (int k = 0; k < 1000; ++k) shaper.trim(body, 0.02, false);
  EXPECT_NEAR(shaper.trimmed().norm(), 0.1, 1e-12);
  EXPECT_NEAR(shaper.trimmed().y() / shaper.trimmed().x(), 0.02 / 0.05, 1e-9);
}

// ---- job runner -----------------------------------------------------------------

struct In {
  double t_effect = 0;
  int value = 0;
};
struct Out {
  double t_effect = 0;
  double compute = 0;
  int value = 0;
};

JobRunner<In, Out>::Compute doubling(double compute) {
  return [compute](const In& in, Out& out, std::stop_token) {
    out.t_effect = in.t_effect;
    out.compute = compute;
    out.value = 2 * in.value;
  };
}

TEST(JobRunner, LockstepTakesAResultUpAtItsInstantAndIsBusyUntilThen) {
  JobRunner<In, Out> r(RunMode::lockstep, false, doubling(0.5));
  ASSERT_TRUE(r.start({0.02, 21}, 0.0));
  EXPECT_TRUE(r.busy());
  EXPECT_FALSE(r.due(0.019));
  EXPECT_FALSE(r.start({0.04, 1}, 0.01));  // one at a time
  EXPECT_TRUE(r.due(0.02));
  EXPECT_EQ(r.result().value, 42);
  r.taken();
  EXPECT_FALSE(r.busy());
  EXPECT_FALSE(r.due(1.0));
  EXPECT_EQ(r.result().value, 42);  // kept until the next
}

TEST(JobRunner, MeasuredLockstepWaitsForTheComputationAndImmediateDoesNot) {
  JobRunner<In, Out> measured(RunMode::lockstep, true, doubling(0.05));
  measured.start({0.02, 1}, 0.0);
  EXPECT_FALSE(measured.due(0.049));
  EXPECT_TRUE(measured.due(0.05));
  JobRunner<In, Out> immediate(RunMode::immediate, true, doubling(0.05));
  immediate.start({0.02, 1}, 0.0);
  EXPECT_TRUE(immediate.due(0.0));
}

TEST(JobRunner, ThreadedResultsAreCollectedAndALateOneIsDueAtOnce) {
  JobRunner<In, Out> r(RunMode::threaded, false, doubling(0.0),
                       {.cpu = -1, .priority = 0, .poll = std::chrono::microseconds(100)});
  // start() never waits: while the idle thread holds its lock to look for an
  // input, the post is refused (false, nothing started; the ThreadSanitizer
  // build hit that on its first try), and the next tick tries again.
  bool started = false;
  for (int k = 0; k < 5000 && !started; ++k) {
    started = r.start({0.02, 5}, 0.0);
    if (!started) {
      EXPECT_FALSE(r.busy()) << "a refused start starts nothing";
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }
  ASSERT_TRUE(started);
  EXPECT_TRUE(r.busy());
  EXPECT_FALSE(r.due(1.0));  // nothing collected yet
  bool got = false;
  for (int k = 0; k < 5000 && !got; ++k) {
    got = r.collect(0.5);  // collected at 0.5 s, far past its instant: late
    if (!got) std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  ASSERT_TRUE(got);
  EXPECT_TRUE(r.due(0.5));
  EXPECT_EQ(r.result().value, 10);
  r.taken();
  EXPECT_FALSE(r.busy());
}

// ---- schedule buffer ------------------------------------------------------------

TEST(ScheduleBuffer, AWaitingPlanCountsFromItsInstantAndALatePlanFromItsOwnClock) {
  ScheduleBuffer b(4);
  EXPECT_EQ(b.mode_at(0.0), ContactMode::all_stance(4));  // none yet: stand
  EXPECT_FALSE(b.covers(0.0));
  ContactSchedule first{0.1, {mode("1001"), mode("0110"), mode("1001")}};
  ASSERT_TRUE(b.offer(first, 0.0));
  b.adopt();
  EXPECT_EQ(b.mode_at(0.15), mode("0110"));
  // The next plan, computed for 0.2 s: before its instant the first rules, from it on the next.
  ContactSchedule second{0.1, {mode("1100"), mode("0011"), mode("1111"), mode("1010")}};
  ASSERT_TRUE(b.offer(second, 0.2));
  EXPECT_EQ(b.mode_at(0.19), mode("0110"));
  EXPECT_EQ(b.mode_at(0.2), mode("1100"));
  EXPECT_NEAR(b.end(), 0.6, 1e-12);
  // Taken up late, at 0.35 s: its tail from its own clock (step 1 at 0.35), not its start.
  b.adopt();
  EXPECT_EQ(b.mode_at(0.35), mode("0011"));
  EXPECT_EQ(b.mode_at(0.45), mode("1111"));
  EXPECT_EQ(b.mode_at(0.55), mode("1010"));
  EXPECT_TRUE(b.covers(0.59));
  // Past its end: stand.
  EXPECT_FALSE(b.covers(0.6));
  EXPECT_EQ(b.mode_at(0.6), ContactMode::all_stance(4));
  b.clear();
  EXPECT_FALSE(b.covers(0.3));
  EXPECT_EQ(b.mode_at(0.3), ContactMode::all_stance(4));
}

TEST(ScheduleBuffer, AnEmptyScheduleIsNoPlan) {
  ScheduleBuffer b(2);
  ContactSchedule empty{0.1, {}};
  EXPECT_FALSE(b.offer(empty, 0.0));
  ContactSchedule zero_dt{0.0, {mode("10")}};
  EXPECT_FALSE(b.offer(zero_dt, 0.0));
  EXPECT_FALSE(b.has_next());
}

// ---- fallback policy ------------------------------------------------------------

MpcSolution good_solution(int steps) {
  MpcSolution s;
  s.status = MpcStatus::ok;
  s.inputs.resize(static_cast<std::size_t>(steps));
  s.states.resize(static_cast<std::size_t>(steps + 1));
  s.modes.assign(static_cast<std::size_t>(steps), ContactMode::all_stance(4));
  return s;
}

TEST(FallbackPolicy, BridgesMaxFailuresThenEntersTheSafeStanceThenLeavesIt) {
  FallbackPolicy p(3, 1.0);
  ControllerEvent e;
  p.succeeded(good_solution(20), 0.0);
  const MpcFailure why{EventCause::mpc_failed, MpcStatus::solver_failed, "not positive definite"};
  for (int k = 1; k <= 3; ++k) {
    e.clear();
    EXPECT_EQ(p.failed(0.02 * k, why, e), FallbackPolicy::Action::bridge);
    EXPECT_EQ(e.kind, FallbackEvent::mpc_bridged);
    EXPECT_EQ(e.cause, EventCause::mpc_failed);
    EXPECT_EQ(e.detail(), "not positive definite");
    EXPECT_FALSE(p.safe_stance());
  }
  e.clear();
  EXPECT_EQ(p.failed(0.08, why, e), FallbackPolicy::Action::safe_stance);
  EXPECT_EQ(e.kind, FallbackEvent::safe_stance_entered);
  EXPECT_TRUE(p.safe_stance());
  EXPECT_NEAR(p.safe_until(), 1.08, 1e-12);
  EXPECT_EQ(e.text(), "MPC solver_failed (not positive definite); safe stance for 1 s");
  e.clear();
  EXPECT_EQ(p.failed(0.10, why, e), FallbackPolicy::Action::safe_stance);
  EXPECT_EQ(e.kind, FallbackEvent::balancing_without_mpc);
  EXPECT_NEAR(p.safe_until(), 1.08, 1e-12);  // not extended
  e.clear();
  EXPECT_FALSE(p.leave_if_over(1.07, e));
  EXPECT_FALSE(e);
  EXPECT_TRUE(p.leave_if_over(1.08, e));
  EXPECT_EQ(e.kind, FallbackEvent::safe_stance_left);
  EXPECT_FALSE(p.safe_stance());
  // A good solve resets the count: three more bridges.
  p.succeeded(good_solution(20), 1.1);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(p.failed(1.12, why, e), FallbackPolicy::Action::bridge);
  EXPECT_EQ(p.failures_in_a_row(), 3);
}

TEST(FallbackPolicy, WithoutAGoodSolutionAFailureIsASafeStanceAtOnce) {
  FallbackPolicy p(5, 0.5);
  ControllerEvent e;
  EXPECT_EQ(p.good_step(0.3, 0.02), -1);
  EXPECT_EQ(p.failed(0.0, {EventCause::mpc_threw, MpcStatus::solver_failed, "bad_alloc"}, e),
            FallbackPolicy::Action::safe_stance);
  EXPECT_EQ(e.text(), "MPC job threw (bad_alloc); safe stance for 0.5 s");
  p.succeeded(good_solution(20), 1.0);
  EXPECT_EQ(p.good_step(1.0, 0.02), 0);
  EXPECT_EQ(p.good_step(1.0399, 0.02), 1);
  EXPECT_EQ(p.good_step(1.4, 0.02), 20);  // past its horizon
}

// One rule for the step that covers an instant: the step it lies in, not
// the nearest (an instant 60 % into step 1 is step 1's), for the bridge's
// step and for what the jobs' predictions apply alike.
TEST(FallbackPolicy, TheStepThatCoversAnInstantIsTheOneItLiesIn) {
  FallbackPolicy p(3, 1.0);
  MpcSolution s = good_solution(20);
  for (std::size_t k = 0; k < s.inputs.size(); ++k) s.inputs[k].forces(2, 0) = static_cast<double>(k);
  AppliedInputs a;
  p.applied(1.0, 1.1, 0.02, a);
  EXPECT_FALSE(a.valid);  // no good solution yet
  p.succeeded(s, 1.0);
  EXPECT_EQ(p.good_index(1.032, 0.02), 1u);         // 1.6 steps in
  EXPECT_EQ(p.good_index(1.0399999999, 0.02), 2u);  // a rounding short of step 2: step 2
  EXPECT_EQ(p.good_index(0.9, 0.02), 0u);           // before the solution: its first step
  EXPECT_EQ(p.good_index(2.0, 0.02), 19u);          // past it: its last
  p.applied(1.032, 1.075, 0.02, a);
  ASSERT_TRUE(a.valid);
  ASSERT_EQ(a.inputs.size(), 4u);  // steps 1 to 4: [1.02, 1.10) covers [1.032, 1.075)
  EXPECT_EQ(a.inputs.front().forces(2, 0), 1.0);
  EXPECT_EQ(a.inputs.back().forces(2, 0), 4.0);
  EXPECT_NEAR(a.t_from, 1.02, 1e-12);
  EXPECT_EQ(a.dt, 0.02);
}

// A leg in the air carries nothing; a stance leg without a force takes its
// share of the weight; one with a force keeps it.
TEST(FallbackPolicy, SharingTheWeightLeavesTheAirborneLegsNothing) {
  const ContactMode mode = ContactMode::all_stance(4).with(2, false).with(3, false);
  Feet f = Feet::Zero();
  f.col(0) = Vec3(1, 2, 50);
  f.col(2) = Vec3(0, 0, 30);
  FallbackPolicy::share_weight(mode, 4, 180.0, f);
  EXPECT_EQ(f.col(0), Vec3(1, 2, 50));
  EXPECT_EQ(f.col(1), Vec3(0, 0, 90));  // half the weight: two legs down
  EXPECT_TRUE(f.col(2).isZero());
  EXPECT_TRUE(f.col(3).isZero());
}

TEST(ControllerEvent, TextsAndADetailCutAtItsCapacity) {
  ControllerEvent e;
  EXPECT_FALSE(e);
  EXPECT_EQ(e.text(), "");
  e.kind = FallbackEvent::plan_failed;
  e.cause = EventCause::plan_error;
  e.set_detail("injected planner failure");
  EXPECT_TRUE(e);
  EXPECT_EQ(e.text(), "plan failed (injected planner failure): following the rest of the last plan");
  e.cause = EventCause::plan_empty;
  EXPECT_EQ(e.text(), "plan failed (an empty schedule): following the rest of the last plan");
  e.clear();
  e.kind = FallbackEvent::safe_stance_entered;
  e.cause = EventCause::no_solution;
  e.safe_stance_time = 0.25;
  EXPECT_EQ(e.text(), "no MPC solution covers now; safe stance for 0.25 s");
  e.set_detail(std::string(1000, 'x'));
  EXPECT_EQ(e.detail().size(), ControllerEvent::detail_capacity);
  EXPECT_STREQ(to_string(FallbackEvent::mpc_bridged), "mpc_bridged");
}

// ---- balance law ----------------------------------------------------------------

TEST(BalanceLaw, StanceFeetMakeTheWrenchAndFeetInTheAirNone) {
  const RobotModel robot = quadruped();
  BalanceLaw law(robot, 0.0);
  BodyState b = standing_state(robot);
  law.hold(b);
  EXPECT_NEAR(law.held_position().z(), robot.nominal_height, 1e-12);
  // A wrench the three feet can make inside their pyramids: made exactly.
  const Vec3 f(3, -2, robot.weight()), tau(0.5, 0.8, -0.2);
  Feet out;
  const ContactMode three = mode("1110");
  law.distribute(b, three, f, tau, out);
  EXPECT_EQ(out.col(3), Vec3::Zero());
  Vec3 sum_f = Vec3::Zero(), sum_tau = Vec3::Zero();
  for (int i = 0; i < 4; ++i) {
    sum_f += out.col(i);
    sum_tau += Vec3(b.feet.col(i) - b.position).cross(Vec3(out.col(i)));
  }
  EXPECT_LT((sum_f - f).norm(), 1e-3);
  EXPECT_LT((sum_tau - tau).norm(), 1e-3);
  // At rest where it holds: the weight, shared, and nothing sideways.
  law.forces(b, ContactMode::all_stance(4), out);
  EXPECT_NEAR(out.row(2).sum(), robot.weight(), 1e-6 * robot.weight());
  EXPECT_LT(out.topRows(2).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(BalanceLaw, ForcesStayInsideTheirPyramidAndLimit) {
  const RobotModel robot = quadruped();
  BalanceLaw law(robot, 0.0);
  BodyState b = standing_state(robot);
  law.hold(b);
  b.velocity = Vec3(5, -3, 2);  // a big error: the law asks for a lot
  b.position.z() -= 0.2;
  Feet out;
  law.forces(b, ContactMode::all_stance(4), out);
  for (int i = 0; i < 4; ++i) {
    EXPECT_GE(out(2, i), 0.0);
    EXPECT_LE(out(2, i), robot.max_normal_force + 1e-9);
    EXPECT_LE(out.col(i).head<2>().norm(), robot.friction * out(2, i) + 1e-9);
  }
}

// ---- swing planner --------------------------------------------------------------

TEST(SwingPlanner, ASwingAimsAtTheSolutionsFootAtTouchdownWithinReach) {
  const RobotModel robot = quadruped();
  const double dt = 0.02;
  SwingPlanner swings(
      robot,
      {.dt = dt, .mpc_steps = 20, .height = 0.08, .max_reach = 0.1, .ground_height = 0, .touchdown_depth = 0.03});
  const BodyState b = standing_state(robot);
  swings.execute(b, 0.0, mode("0111"));  // leg 0 lifts
  ASSERT_TRUE(swings[0].active);
  EXPECT_FALSE(swings[0].landed);
  EXPECT_FALSE(swings[1].active);
  EXPECT_EQ(swings[0].trajectory.start, Vec3(b.feet.col(0)));
  // Touchdown scheduled at 0.1 s; the solution has the body still and the
  // foot 0.05 m ahead of where it lifted, then one 0.5 m ahead (beyond reach).
  MpcSolution sol = good_solution(20);
  for (auto& x : sol.states) x = b;
  sol.states[5].feet.col(0) += Vec3(0.05, 0, 0.02);
  const auto schedule = [](double t) {
    return t < 0.1 - 1e-9 ? ContactMode::parse("0111") : ContactMode::parse("1111");
  };
  swings.aim(0.0, 1.0, &sol, 0.0, Reference{}, schedule);
  EXPECT_NEAR(swings[0].trajectory.duration, 0.1, 1e-12);
  EXPECT_NEAR(swings[0].trajectory.target.x(), b.feet(0, 0) + 0.05, 1e-12);
  EXPECT_EQ(swings[0].trajectory.target.z(), 0.0);  // on the ground
  sol.states[5].feet.col(0) = b.feet.col(0) + Vec3(0.5, 0, 0);
  swings.aim(0.0, 1.0, &sol, 0.0, Reference{}, schedule);
  const Vec3 hip = b.position + b.rotation * robot.legs[0].hip;
  EXPECT_NEAR((swings[0].trajectory.target.head<2>() - hip.head<2>()).norm(), 0.1, 1e-12);
  // The forecast: a swinging foot on its trajectory, a standing one where it stands.
  FootForecast f;
  swings.forecast(b, 0.05, f);
  EXPECT_EQ(f.at.col(0), swings[0].trajectory.position(0.05));
  EXPECT_EQ(f.at.col(1), b.feet.col(1));
  // Stance again: landed only once the foot touches (when contacts are measured).
  swings.execute(b, 0.1, ContactMode::all_stance(4));
  EXPECT_FALSE(swings[0].active);
  std::array<bool, max_legs> contact{};
  swings.note_contacts(ContactMode::all_stance(4), contact, true);
  EXPECT_FALSE(swings[0].landed);
  contact[0] = true;
  swings.note_contacts(ContactMode::all_stance(4), contact, true);
  EXPECT_TRUE(swings[0].landed);
}

// ---- torque law -----------------------------------------------------------------

TEST(TorqueLaw, SaturatedStanceTorquesKeepTheForceDirection) {
  const RobotModel robot = quadruped();
  SwingPlanner swings(robot, {});
  TorqueLaw law(robot, LegGains{}, 0.03);
  Measurement m;
  m.body = standing_state(robot);
  const Vec3 q(0.1, 0.8, -1.5);
  for (int i = 0; i < 4; ++i) m.q[static_cast<std::size_t>(i)] = q;
  Feet forces = Feet::Zero();
  forces.col(0) = Vec3(300, -200, 2000);  // far beyond what the joints make
  forces.col(1) = Vec3(1, 2, 20);         // well within
  JointTorques tau;
  law(m, 0.0, ContactMode::all_stance(4), forces, swings, tau);
  const Eigen::Matrix3d jt = law.kinematics().jacobian(q).transpose();
  // Saturated: at least one joint at its limit, none beyond.
  const Vec3 limit = robot.max_joint_torque;
  EXPECT_NEAR((tau[0].cwiseAbs().array() / limit.array()).maxCoeff(), 1.0, 1e-12);
  // The foot force those torques make points where the commanded one does (body frame: -R^T f).
  const Vec3 made = jt.inverse() * tau[0];
  const Vec3 wanted = -(m.body.rotation.transpose() * Vec3(forces.col(0)));
  EXPECT_GT(made.normalized().dot(wanted.normalized()), 1 - 1e-9);
  EXPECT_LT(made.norm(), wanted.norm());
  // Unsaturated: exactly J^T F.
  EXPECT_LT((tau[1] - jt * -(m.body.rotation.transpose() * Vec3(forces.col(1)))).norm(), 1e-9);
  // Legs beyond the robot's count get nothing.
  EXPECT_EQ(tau[4], Vec3::Zero());
  EXPECT_EQ(tau[5], Vec3::Zero());
}

TEST(TorqueLaw, ALateTouchdownReachesDownInsteadOfPushing) {
  const RobotModel robot = quadruped();
  SwingPlanner swings(
      robot,
      {.dt = 0.02, .mpc_steps = 20, .height = 0.08, .max_reach = -1, .ground_height = 0, .touchdown_depth = 0.03});
  TorqueLaw law(robot, LegGains{}, 0.03);
  Measurement m;
  m.body = standing_state(robot);
  for (int i = 0; i < 4; ++i) m.q[static_cast<std::size_t>(i)] = Vec3(0.0, 0.7, -1.4);
  swings.execute(m.body, 0.0, mode("0111"));
  swings.execute(m.body, 0.1, ContactMode::all_stance(4));  // stance scheduled, the foot not down yet
  Feet forces = Feet::Zero();
  forces.col(0) = Vec3(0, 0, 100);
  JointTorques late, landed;
  law(m, 0.1, ContactMode::all_stance(4), forces, swings, late);
  std::array<bool, max_legs> contact{};
  contact[0] = true;
  swings.note_contacts(ContactMode::all_stance(4), contact, true);
  law(m, 0.1, ContactMode::all_stance(4), forces, swings, landed);
  // Landed: the stance torque of the force; late: a different (PD) torque.
  const Vec3 stance = stance_torques(law.kinematics(), m.q[0], m.body.rotation, forces.col(0), robot.max_joint_torque);
  EXPECT_LT((landed[0] - stance).norm(), 1e-12);
  EXPECT_GT((late[0] - stance).norm(), 1e-3);
}

// The same law as drive commands (DriveOutput::joint_pd), one tick with a
// leg in the air, one reaching down late and two standing, the body moving
// and turning: the swing leg's PD target is the swing's foot (forward
// kinematics within 1e-9) moving at the swing's velocity, so a drive on
// target makes its feed-forward (0); a landed stance leg's feed-forward is
// the torque the torque law gives, exactly, and its damping aims at the
// rates of a foot standing still (the ball rolling on its contact point).
TEST(TorqueLaw, DriveCommandsTargetTheSwingFootAndFeedTheStanceForward) {
  const RobotModel robot = quadruped();
  const double dt = 0.02, depth = 0.03;
  SwingPlanner swings(
      robot,
      {.dt = dt, .mpc_steps = 20, .height = 0.08, .max_reach = -1, .ground_height = 0, .touchdown_depth = depth});
  const JointPdGains gains = nominal_joint_gains(robot, LegGains{});
  TorqueLaw law(robot, LegGains{}, depth, gains);
  Measurement m;
  m.body = standing_state(robot);
  m.body.velocity = Vec3(0.5, -0.1, 0.02);
  m.body.angular_velocity = Vec3(0.1, -0.2, 0.3);
  m.body.rotation = Eigen::AngleAxisd(0.05, Vec3::UnitZ()).toRotationMatrix();
  for (int i = 0; i < 4; ++i) {
    const auto k = static_cast<std::size_t>(i);
    m.q[k] = Vec3(0.02 * i, 0.7, 1.4);
    m.qdot[k] = Vec3(0.1, -0.3, 0.2 * i);
  }
  // Leg 0 lifts at 0 towards a foothold 5 cm ahead, touchdown at 0.1 s;
  // leg 1 has swung and is scheduled down but has not touched.
  swings.execute(m.body, 0.0, mode("0011"));
  MpcSolution sol = good_solution(20);
  for (auto& x : sol.states) x = m.body;
  sol.states[5].feet.col(0) += Vec3(0.05, 0, 0);
  const auto schedule = [](double t) {
    return t < 0.1 - 1e-9 ? ContactMode::parse("0011") : ContactMode::parse("1111");
  };
  swings.aim(0.0, 1.0, &sol, 0.0, Reference{}, schedule);
  swings.execute(m.body, 0.04, mode("0111"));  // leg 1 down (scheduled), not landed
  std::array<bool, max_legs> contact{};
  contact[2] = contact[3] = true;
  swings.note_contacts(mode("0111"), contact, true);
  ASSERT_TRUE(swings[0].active);
  ASSERT_FALSE(swings[1].landed);
  Feet forces = Feet::Zero();
  forces.col(2) = Vec3(5, -3, 90);
  forces.col(3) = Vec3(-2, 4, 100);
  const double t = 0.05;
  DriveCommands cmd;
  JointTorques tau;
  law.commands(m, t, mode("0111"), forces, swings, cmd);
  law(m, t, mode("0111"), forces, swings, tau);
  const LegKinematics& leg = law.kinematics();
  const Mat3& rot = m.body.rotation;
  const Vec3 omega = rot * m.body.angular_velocity;
  // Where the swing law pulls a foot and how fast, hip frame / body axes.
  auto wanted = [&](int i, const Vec3& center, const Vec3& v, Vec3& p, Vec3& pd) {
    const Vec3 rel = center - m.body.position;
    p = rot.transpose() * rel - robot.legs[static_cast<std::size_t>(i)].hip;
    pd = rot.transpose() * (v - m.body.velocity - omega.cross(rel));
  };
  Vec3 p, pd;
  // Swing.
  const auto& s0 = swings[0];
  wanted(0, s0.trajectory.position(t - s0.lift_off) + Vec3(0, 0, robot.foot_radius),
         s0.trajectory.velocity(t - s0.lift_off), p, pd);
  EXPECT_LT((leg.foot(cmd[0].q_des) - p).norm(), 1e-9);
  EXPECT_LT((leg.jacobian(cmd[0].q_des) * cmd[0].qd_des - pd).norm(), 1e-9);
  EXPECT_GT(pd.norm(), 0.1);  // a moving target
  EXPECT_EQ(cmd[0].kp, gains.swing_kp);
  EXPECT_EQ(cmd[0].kd, gains.swing_kd);
  EXPECT_EQ(cmd[0].tau_ff, Vec3::Zero());
  EXPECT_EQ(drive_torque(cmd[0], cmd[0].q_des, cmd[0].qd_des), cmd[0].tau_ff);
  // Off target the drive pulls towards it: positive work moving the joints to q_des.
  const Vec3 pulled = drive_torque(cmd[0], m.q[0], cmd[0].qd_des);
  EXPECT_GT(pulled.dot(cmd[0].q_des - m.q[0]), 0.0);
  // Late touchdown: touchdown_depth below the touchdown point, at rest in the world.
  wanted(1, swings[1].trajectory.target + Vec3(0, 0, robot.foot_radius - depth), Vec3::Zero(), p, pd);
  EXPECT_LT((leg.foot(cmd[1].q_des) - p).norm(), 1e-9);
  EXPECT_LT((leg.jacobian(cmd[1].q_des) * cmd[1].qd_des - pd).norm(), 1e-9);
  EXPECT_EQ(cmd[1].kp, gains.swing_kp);
  EXPECT_EQ(cmd[1].tau_ff, Vec3::Zero());
  // Stance: the torque law's torque as feed-forward, exactly; no stiffness;
  // the damping's target the rates of the foot at rest in the world.
  for (int i : {2, 3}) {
    const auto k = static_cast<std::size_t>(i);
    EXPECT_EQ(cmd[k].tau_ff, tau[k]) << "leg " << i;
    EXPECT_EQ(cmd[k].kp, Vec3::Zero());
    EXPECT_EQ(cmd[k].kd, gains.stance_kd);
    EXPECT_EQ(cmd[k].q_des, m.q[k]);
    // The foot's centre moves with the body and the joints; the ball rolls
    // with the shank: the point it touches the ground with stays still.
    const Vec3& q = m.q[k];
    const Vec3& qd = cmd[k].qd_des;
    const Vec3 rel = rot * (robot.legs[k].hip + leg.foot(q));
    const Vec3 centre = m.body.velocity + omega.cross(rel) + rot * (leg.jacobian(q) * qd);
    const Vec3 shank =
        omega + rot * (qd.x() * Vec3::UnitX() + (qd.y() + qd.z()) * Vec3(0, std::cos(q.x()), std::sin(q.x())));
    const Vec3 contact_point = centre + shank.cross(Vec3(0, 0, -robot.foot_radius));
    EXPECT_LT(contact_point.norm(), 1e-9) << "leg " << i;
    EXPECT_GT(centre.norm(), 1e-3) << "leg " << i;  // the centre rolls along
  }
  // Legs past the robot's count: nothing.
  for (std::size_t k : {4u, 5u}) {
    EXPECT_EQ(cmd[k].kp, Vec3::Zero());
    EXPECT_EQ(cmd[k].kd, Vec3::Zero());
    EXPECT_EQ(cmd[k].tau_ff, Vec3::Zero());
  }
}

}  // namespace
